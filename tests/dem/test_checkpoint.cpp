// A checkpoint is checked before it is trusted: flipped bits, truncations, a foreign
// format, out-of-range indices, phases and time steps, non-finite positions and a
// different scene are each refused with an error that says what is wrong; a good file
// restarts the identical state.
//
// Ranges: a 60-grain scene (D_s = 8 mm, D_o = 5 mm, d = 1 mm) saved while pouring and
// while discharging (piston M_p = 0 and 0.01 kg); 320 single-bit flips at seeded random
// bit positions of each file (every byte of header, payload and checksum can be hit) and
// 60 truncations at random lengths in [0, size).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <csignal>
#include <random>
#include <string>

#include <grandis/dem/dem.hpp>
#include "files.hpp"

using namespace grandis::dem;

namespace grandis::dem {
/// The only way past the read-only grain arrays, for this test alone: it builds states
/// the checkpoint loader must refuse (wrong lengths, neighbours out of range).
struct raw_access {
    template <class T>
    static std::vector<T>& of(const grain_array<T>& a) { return const_cast<grain_array<T>&>(a).v_; }
};
} // namespace grandis::dem

namespace {

using grandis_test::read_bytes;
using grandis_test::write_bytes;

silo_config small(std::size_t n, double piston_mass) {
    silo_config c;
    c.physics.silo.silo_diameter = 8e-3;
    c.physics.silo.orifice_diameter = 5e-3;
    c.physics.piston_mass = piston_mass;
    c.grains = n;
    c.dt = 5e-6;
    c.ke_threshold = 1e-9;
    c.static_window = 2e-3;
    c.stall_time = 0.1;
    c.progress = false;
    return c;
}

std::string temp_path(const std::string& name) {
    return (std::filesystem::temp_directory_path() / ("grandis_ckpt_test_" + name)).string();
}

// Rewrites the checksum of a checkpoint image after an edit (a "valid" file holding
// edited content: what a buggy writer or another build could produce).
std::string reseal(std::string bytes) {
    const std::size_t body = bytes.size() - checkpoint_format::trailer_bytes;
    const std::uint64_t sum = fnv1a64(bytes.data(), body);
    std::memcpy(bytes.data() + body, &sum, sizeof sum);
    return bytes;
}

// The restart's message, or "" if it was accepted.
template <class Error = checkpoint_error>
std::string refusal(const std::string& path, const silo_config& c) {
    try {
        silo_simulation s = silo_simulation::restart(path, c);
        return "";
    } catch (const Error& e) {
        return e.what();
    }
}

// A simulation advanced to `steps`, saved to `path`.
silo_simulation saved_at(const silo_config& c, std::uint64_t steps, const std::string& path) {
    silo_simulation s(c);
    while (s.sys.step_count < steps && s.ph != phase::done) s.advance();
    s.save(path);
    return s;
}

} // namespace

TEST_CASE("a checkpoint restores the identical state, and loading it again gives the same file") {
    const silo_config c = small(60, 0.0);
    const std::string path = temp_path("roundtrip.bin"), again = temp_path("roundtrip2.bin");
    silo_simulation a = saved_at(c, 3000, path);
    silo_simulation b = silo_simulation::restart(path, c);
    b.save(again);
    CHECK(read_bytes(path) == read_bytes(again)); // every saved byte is state (no padding)
    CHECK(b.sys.x == a.sys.x);
    CHECK(b.sys.shear == a.sys.shear);
    CHECK(b.ph == a.ph);
    std::filesystem::remove(path);
    std::filesystem::remove(again);
}

TEST_CASE("a checkpoint of format version 2 (dense wall histories) restarts the same trajectory") {
    // Version 2 stored 9 wall-history values per grain; version 3 stores rows for the
    // grains that have one. The same state saved both ways must load to the same
    // histories and continue bit for bit, and the two restarts written in version 2 are
    // the same file. Scenes: 60 grains (D_s = 6 mm, D_o = 4 mm) with a 10 g piston, saved while
    // settling under the piston and while discharging (side wall, base, rim and piston
    // contacts), 1 and 2 threads.
    for (const auto& [when, threads] : {std::pair{phase::piston_settling, 1}, std::pair{phase::discharging, 2}}) {
        silo_config c = small(60, 0.01);
        c.physics.silo.silo_diameter = 6e-3;
        c.physics.silo.orifice_diameter = 4e-3;
        c.threads = threads;
        const std::string v3 = temp_path("v3.bin"), v2 = temp_path("v2.bin"), v2again = temp_path("v2again.bin");
        silo_simulation a(c);
        while (a.ph != when) a.advance();
        for (int k = 0; k < 300; ++k) a.advance();
        a.save(v3);
        a.save(v2, 2);
        CHECK(read_bytes(v2).substr(8, 4) == std::string("\x02\0\0\0", 4));
        silo_simulation from3 = silo_simulation::restart(v3, c), from2 = silo_simulation::restart(v2, c);
        // Both restarts written in version 2: the same bytes (a restart while discharging
        // resets the speed's step count, so the files of `a` itself differ there).
        from2.save(v2again, 2);
        from3.save(v2, 2);
        CHECK(read_bytes(v2again) == read_bytes(v2));
        std::size_t loaded[3] = {0, 0, 0};
        for (int kind = 0; kind < 3; ++kind) {
            const std::vector<double> h = a.sys.wall_histories(kind);
            CHECK(from2.sys.wall_histories(kind) == h);
            CHECK(from3.sys.wall_histories(kind) == h);
            for (double v : h) loaded[kind] += v != 0.0;
        }
        INFO("step " << a.sys.step_count << ", phase " << static_cast<int>(a.ph));
        REQUIRE(loaded[0] > 0); // the side wall's and the base's histories are in use
        REQUIRE(loaded[1] > 0);
        for (int k = 0; k < 3000 && a.ph != phase::done; ++k) {
            a.advance();
            from2.advance();
            from3.advance();
        }
        for (const silo_simulation* s : {&from2, &from3}) {
            CHECK(s->sys.x == a.sys.x);
            CHECK(s->sys.vz == a.sys.vz);
            CHECK(s->sys.wy == a.sys.wy);
            CHECK(s->sys.shear == a.sys.shear);
            CHECK(s->sys.piston_z == a.sys.piston_z);
            for (int kind = 0; kind < 3; ++kind) CHECK(s->sys.wall_histories(kind) == a.sys.wall_histories(kind));
        }
        for (const auto& p : {v3, v2, v2again}) std::filesystem::remove(p);
    }
    CHECK_THROWS_AS(archive_out(1), std::invalid_argument);
    CHECK_THROWS_AS(archive_out(checkpoint_format::version + 1), std::invalid_argument);
}

TEST_CASE("every single-bit flip and every truncation of a checkpoint is refused") {
    std::mt19937_64 rng(20260413);
    for (const auto& [piston, steps] : {std::pair{0.0, 6000ULL}, std::pair{0.01, 40000ULL}}) {
        const silo_config c = small(60, piston);
        const std::string path = temp_path("flip_src.bin"), bad = temp_path("flip.bin");
        saved_at(c, steps, path);
        const std::string good = read_bytes(path);
        REQUIRE(good.size() > 1000);
        REQUIRE(refusal(path, c).empty());
        int refused = 0;
        const int flips = 320;
        for (int k = 0; k < flips; ++k) {
            const std::size_t bit = std::uniform_int_distribution<std::size_t>(0, 8 * good.size() - 1)(rng);
            std::string b = good;
            b[bit / 8] = static_cast<char>(b[bit / 8] ^ (1 << (bit % 8)));
            write_bytes(bad, b);
            const std::string why = refusal(bad, c);
            INFO("bit " << bit << " of " << 8 * good.size());
            CHECK(!why.empty());
            if (!why.empty()) ++refused;
        }
        CHECK(refused == flips);
        for (int k = 0; k < 60; ++k) {
            const std::size_t len = std::uniform_int_distribution<std::size_t>(0, good.size() - 1)(rng);
            write_bytes(bad, good.substr(0, len));
            INFO("truncated to " << len << " of " << good.size() << " bytes");
            CHECK(refusal(bad, c).find("checkpoint " + bad) == 0);
        }
        write_bytes(bad, good + "x");
        CHECK(refusal(bad, c).find("truncated or extended") != std::string::npos);
        std::filesystem::remove(path);
        std::filesystem::remove(bad);
    }
}

TEST_CASE("a file of another format, version or build is refused by name") {
    const silo_config c = small(60, 0.0);
    const std::string path = temp_path("format.bin"), bad = temp_path("format_bad.bin");
    saved_at(c, 3000, path);
    const std::string good = read_bytes(path);
    // The first format: a length-prefixed magic string and no checksum.
    std::string old(8, '\0');
    const std::string magic1 = "grandis-dem-checkpoint-1";
    old[0] = static_cast<char>(magic1.size());
    write_bytes(bad, old + magic1 + good.substr(64));
    CHECK(refusal(bad, c).find("format version 1 (an earlier build") != std::string::npos);
    std::string m = good;
    m[0] = 'X';
    write_bytes(bad, m);
    CHECK(refusal(bad, c).find("not a grandis DEM checkpoint") != std::string::npos);
    std::string v = good;
    v[8] = 1; // format version 1 with a valid checksum
    write_bytes(bad, reseal(v));
    CHECK(refusal(bad, c).find("format version 1") != std::string::npos);
    std::string l = good;
    l[12] ^= 0x40; // layout fingerprint of another build
    write_bytes(bad, reseal(l));
    CHECK(refusal(bad, c).find("layout") != std::string::npos);
    CHECK(refusal(temp_path("does_not_exist.bin"), c).find("no such file") != std::string::npos);
    CHECK(refusal("", c).find("no file name") != std::string::npos);
    write_bytes(bad, "");
    CHECK(refusal(bad, c).find("truncated") != std::string::npos);
    std::filesystem::remove(path);
    std::filesystem::remove(bad);
}

TEST_CASE("an array size beyond the file is refused before anything is allocated") {
    const std::string path = temp_path("huge.bin");
    archive_out w;
    w.put(std::uint64_t{1} << 34); // the size of a vector<double> of 128 GiB
    w.put(1.0);
    w.commit(path);
    archive_in r(path);
    std::vector<double> v;
    try {
        r.get(v);
        FAIL("accepted an array of 2^34 elements");
    } catch (const checkpoint_error& e) {
        CHECK(std::string(e.what()).find("17179869184 elements") != std::string::npos);
    }
    CHECK(v.capacity() == 0);
    std::filesystem::remove(path);
}

TEST_CASE("a checksum-valid checkpoint holding an impossible state is refused, naming what is wrong") {
    const silo_config c = small(60, 0.01);
    const std::string base_path = temp_path("state_base.bin"), path = temp_path("state.bin");
    // Saved while discharging: neighbour list, piston and removals are all in use.
    {
        silo_simulation base(c);
        while (base.ph != phase::discharging || base.sys.nbr.empty()) base.advance();
        for (int k = 0; k < 200; ++k) base.advance();
        REQUIRE(base.ph == phase::discharging);
        base.save(base_path);
    }
    silo_config taking_dt = c;
    taking_dt.dt = 0; // the saved dt is taken, and checked
    auto refused_after = [&](const std::string& what, auto edit) {
        silo_simulation s = silo_simulation::restart(base_path, taking_dt);
        edit(s);
        s.save(path);
        const std::string why = refusal(path, taking_dt);
        INFO(what << ": " << why);
        CHECK(why.find(what) != std::string::npos);
    };
    for (double dt : {0.0, 1e-3, 1.0, -5e-6, std::nan("")})
        refused_after("dt ", [dt](silo_simulation& s) { s.cfg.dt = s.sys.dt = dt; });
    refused_after("x[0] is not finite", [](silo_simulation& s) { s.sys.edit([](auto& g) { g.x[0] = std::nan(""); }); });
    refused_after("position outside the silo", [](silo_simulation& s) { s.sys.edit([](auto& g) { g.z[3] = 1e6; }); });
    refused_after("neighbour", [](silo_simulation& s) { raw_access::of(s.sys.nbr)[0] = static_cast<std::uint32_t>(s.sys.size() + 5); });
    refused_after("neighbour", [](silo_simulation& s) { raw_access::of(s.sys.nbr).back() = 0; });
    refused_after("array row_start", [](silo_simulation& s) { raw_access::of(s.sys.row_start).push_back(s.sys.row_start.vec().back()); });
    refused_after("array shear", [](silo_simulation& s) { raw_access::of(s.sys.shear).pop_back(); });
    refused_after("array vz", [](silo_simulation& s) { raw_access::of(s.sys.vz).push_back(0); });
    refused_after("array wall_slot", [](silo_simulation& s) { raw_access::of(s.sys.wall_slot).pop_back(); });
    refused_after("not a multiple of 9", [](silo_simulation& s) { raw_access::of(s.sys.wall_shear).push_back(0); });
    refused_after("outside the", [](silo_simulation& s) {
        raw_access::of(s.sys.wall_slot)[0] = static_cast<std::uint32_t>(s.sys.wall_shear.size() / particle_system::wall_row);
    });
    refused_after("share wall history row", [](silo_simulation& s) {
        REQUIRE(s.sys.wall_shear.size() >= particle_system::wall_row);
        auto& slot = raw_access::of(s.sys.wall_slot);
        slot[0] = slot[1] = 0;
    });
    refused_after("share an id", [](silo_simulation& s) { s.sys.edit([](auto& g) { g.id[1] = g.id[0]; }); });
    refused_after("radius", [](silo_simulation& s) { s.sys.edit([](auto& g) { g.radius[2] *= 3; }); });
    for (int p : {5, 7, -1})
        refused_after("phase " + std::to_string(p), [p](silo_simulation& s) { s.ph = static_cast<phase>(p); });
    refused_after("plug or piston", [](silo_simulation& s) { s.ph = phase::settling; });
    refused_after("plug or piston", [](silo_simulation& s) { s.sys.walls.piston = false; });
    refused_after("walls differ", [](silo_simulation& s) { s.sys.walls.orifice_radius *= 0.5; });
    refused_after("contact constants", [](silo_simulation& s) { s.sys.pp.friction = 2; });
    refused_after("time and step count", [](silo_simulation& s) { s.sys.time *= 2; });
    refused_after("more than the 60", [](silo_simulation& s) {
        for (int k = 0; k < 80; ++k) s.sys.add(0, 0, 0.01 + 1e-3 * k, 0.5e-3, 2500);
    });
    std::filesystem::remove(base_path);
    std::filesystem::remove(path);
}

TEST_CASE("a restart with a scene other than the saved one is refused, naming the parameter") {
    const silo_config c = small(60, 0.0);
    const std::string path = temp_path("scene.bin");
    saved_at(c, 3000, path);
    auto mismatch = [&](const std::string& name, auto edit) {
        silo_config d = c;
        edit(d);
        try {
            silo_simulation s = silo_simulation::restart(path, d);
            FAIL("restarted with a different " << name);
        } catch (const scene_mismatch& e) {
            CHECK(e.parameter() == name);
            CHECK(e.valid_range().find("the value saved in checkpoint " + path) != std::string::npos);
        }
    };
    mismatch("grains", [](silo_config& d) { d.grains = 61; });
    mismatch("orifice_diameter", [](silo_config& d) { d.physics.silo.orifice_diameter = 4e-3; });
    mismatch("seed", [](silo_config& d) { d.seed = 2; });
    mismatch("reinsert", [](silo_config& d) { d.reinsert = true; });
    mismatch("sample_interval", [](silo_config& d) { d.sample_interval = 0.02; });
    mismatch("dt", [](silo_config& d) { d.dt = 4e-6; });
    // dt = 0 takes the saved step; threads, t_max and the intervals of files may change.
    silo_config d = c;
    d.dt = 0;
    d.threads = 2;
    d.t_max = 0.05;
    d.checkpoint_every = 0.01;
    silo_simulation s = silo_simulation::restart(path, d);
    CHECK(s.sys.dt == c.dt);
    CHECK(s.sys.threads == 2);
    std::filesystem::remove(path);
}

// Writes the read-only grain arrays must refuse (each concept is false for particle_system).
template <class S> concept writes_x = requires(S& s) { s.x[0] = 1.0; };
template <class S> concept writes_radius = requires(S& s) { s.radius[0] *= 2; };
template <class S> concept writes_through_vec = requires(S& s) { s.x.vec()[0] = 1.0; };
template <class S> concept assigns_array = requires(S& s) { s.x = s.y; };
template <class S> concept writes_nbr = requires(S& s) { s.nbr[0] = 1u; };
template <class S> concept writes_history = requires(S& s) { s.wall_shear[0] = 1.0; };
template <class S> concept writes_through_data = requires(S& s) { *s.vz.data() = 1.0; };
template <class S> concept writes_through_iterator = requires(S& s) { *s.z.begin() = 1.0; };
template <class G> concept resizes_in_edit = requires(G& g) { g.x.push_back(1.0); };
template <class S> concept reads_x = requires(const S& s) { { s.x[0] } -> std::convertible_to<double>; };

TEST_CASE("edits of grain data through the system rebuild the neighbour list") {
    // Two grains 1.5 mm apart (gap 0.5 mm, beyond the 0.1 mm skin): no list entry. Grown
    // to overlap, they must repel at the next step. A direct write is ill-formed: the
    // arrays are read-only views, so no caller can change a grain behind the list.
    auto two_grains = [] {
        particle_system s;
        s.gravity[2] = 0;
        s.dt = 1e-7;
        s.skin = 1e-4;
        const material m{};
        s.pp = s.pw = contact_constants::make(m, m, 0.9, 0.5);
        s.add(0, 0, 0, 0.5e-3, 2500);
        s.add(1.5e-3, 0, 0, 0.5e-3, 2500);
        s.initialise();
        REQUIRE(s.nbr.empty());
        return s;
    };
    // Compile-time: every way of writing a grain array from outside is ill-formed.
    static_assert(!writes_x<particle_system> && !writes_radius<particle_system> && !writes_through_vec<particle_system>);
    static_assert(!assigns_array<particle_system> && !writes_nbr<particle_system> && !writes_history<particle_system>);
    static_assert(!writes_through_data<particle_system> && !writes_through_iterator<particle_system>);
    static_assert(!resizes_in_edit<particle_system::grain_arrays>); // edit() cannot change a length
    static_assert(reads_x<particle_system>);                            // reading stays as it was
    particle_system edited = two_grains();
    REQUIRE(!edited.dirty());
    const std::size_t g0 = edited.index_of(0);
    edited.edit([g0](particle_system::grain_arrays& g) { g.radius[g0] = 1.1e-3; });
    CHECK(edited.dirty());
    const std::uint64_t rebuilds = edited.rebuilds;
    edited.step();
    CHECK(edited.rebuilds == rebuilds + 1);
    CHECK(edited.nbr.size() == 1);
    edited.step();
    const std::size_t a = edited.index_of(0), b = edited.index_of(1);
    CHECK(edited.fx[a] < 0); // pushed away from grain 1 (at +x)
    CHECK(edited.fx[b] == -edited.fx[a]);
    // A teleport by set_position is seen too, and edit() refuses a change of the count.
    particle_system moved = two_grains();
    moved.set_position(moved.index_of(1), 0.95e-3, 0, 0);
    moved.step();
    CHECK(moved.fx[moved.index_of(1)] > 0);
    CHECK_THROWS_AS(moved.set_position(5, 0, 0, 0), std::out_of_range);
}

namespace {
// An observer that asks for a stop from the start (as a signal caught before the run) and
// counts its reports.
struct stopping_observer final : run_observer {
    int signal{SIGINT};
    int polls{0}, reports{0};
    bool last_done{false};
    int stop_requested() override {
        ++polls;
        return signal;
    }
    void progress(const run_progress& p) override {
        ++reports;
        last_done = p.done;
    }
};
}  // namespace

TEST_CASE("a stop request goes through the run's observer; without one a run has no stop and no process-wide flag") {
    silo_config c = small(40, 0.0);
    c.t_max = 0.01;
    c.progress = true;  // reports to the observer (the library itself prints nothing)
    c.out_dir = temp_path("stop_dir");
    std::filesystem::remove_all(c.out_dir);
    stopping_observer stop;
    silo_simulation first(c);
    first.set_observer(&stop);
    CHECK(first.observer() == &stop);
    const silo_result r1 = first.run();
    CHECK(r1.outcome == "interrupted");
    CHECK(r1.stop_signal == SIGINT);
    CHECK(stop.polls == 1);  // polled after the first step, which then ends the run
    CHECK(stop.reports == 1);
    CHECK(stop.last_done);   // the run's last report
    // another run in the same process, without an observer, completes
    silo_simulation second(c);
    const silo_result r2 = second.run();
    CHECK(r2.outcome != "interrupted");
    CHECK(r2.stop_signal == 0);
    CHECK(second.ph == phase::done);
    // with an observer that never asks, it completes too, and reports every progress_every
    silo_config often = c;
    often.progress_every = 1e-9;
    stopping_observer quiet;
    quiet.signal = 0;
    silo_simulation third(often);
    third.set_observer(&quiet);
    const silo_result r3 = third.run();
    CHECK(r3.outcome == r2.outcome);
    CHECK(quiet.reports > 10);
    CHECK(quiet.last_done);
    std::filesystem::remove_all(c.out_dir);
}

TEST_CASE("a t_max beyond 2^50 steps of dt is refused by name; up to it a run is accepted") {
    // Over dt 1e-7 to 1e-4 s (log-spaced): 2^50 dt (about 1e8 to 1e11 s) is the bound.
    for (double dt : {1e-7, 1e-6, 5e-6, 1e-5, 1e-4}) {
        silo_config c = small(20, 0.0);
        c.dt = dt;
        for (double t_max : {1e50, std::nextafter(0x1p50 * dt, 1e300), 0x1p51 * dt}) {
            c.t_max = t_max;
            c.reinsert = true;
            try {
                silo_simulation s(c);
                FAIL("accepted t_max = " << t_max << " with dt = " << dt);
            } catch (const grandis::invalid_parameter& e) {
                INFO(e.what());
                CHECK(e.parameter() == "t_max");
                CHECK(e.valid_range().find("2^50 steps") != std::string::npos);
            }
        }
    }
    // The bound itself: time still advances there (dt above half an ulp of 4 t_max).
    const double dt = 5e-6, t_max = 0x1p50 * dt;
    CHECK(4 * t_max + dt > 4 * t_max);
    silo_config c = small(20, 0.0);
    c.t_max = t_max;
    CHECK_NOTHROW(silo_simulation{c});
}
