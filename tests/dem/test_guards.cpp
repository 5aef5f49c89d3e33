// A run that cannot go on stops with a run_error naming the grain, the step and the
// quantity: a non-finite position, a grain far outside the others (the cell index would
// convert it to an out-of-range integer), a grain through the plug in one step, an
// overlap beyond max_overlap_fraction; in the silo a grain lost while the orifice is
// plugged. The last checkpoint stays as it was. Before the start the silo refuses grains
// too soft for the impacts or the load (Y, M_p named) and time steps that cannot end.
// Scenes: tests/dem/scenes.hpp (seeded; ranges there); the grain hit is drawn at random.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "relative.hpp"
#include "scenes.hpp"

using namespace grandis::dem;

namespace {

// Steps until the system throws; returns the error (fails if none within `steps`).
run_error stop_of(particle_system& s, int steps) {
    for (int k = 0; k < steps; ++k) {
        try {
            s.step();
        } catch (const run_error& e) {
            return e;
        }
    }
    FAIL("no run_error within " << steps << " steps");
    return run_error("", 0, 0, "");
}

void names(const run_error& e, std::uint32_t grain, const std::string& quantity, std::uint64_t step) {
    INFO(std::string(e.what()));
    CHECK(e.grain() == grain);
    CHECK(e.quantity() == quantity);
    CHECK(e.step() == step);
    const std::string w = e.what();
    CHECK(w.find("grain " + std::to_string(grain)) != std::string::npos);
    CHECK(w.find("step " + std::to_string(step)) != std::string::npos);
}

silo_config small(std::size_t n) {
    silo_config c;
    c.physics.silo.silo_diameter = 8e-3;
    c.physics.silo.orifice_diameter = 5e-3;
    c.grains = n;
    c.dt = 5e-6;
    c.ke_threshold = 1e-9;
    c.static_window = 2e-3;
    c.stall_time = 0.1;
    c.progress = false;
    return c;
}

}  // namespace

TEST_CASE("a NaN or infinite position stops the run naming the grain, the step and the axis") {
    std::mt19937_64 rng(3);
    for (std::uint64_t seed = 31; seed <= 34; ++seed) {
        particle_system s = grandis_test::random_box(seed, 1 + static_cast<int>(seed % 2));
        for (int k = 0; k < 200; ++k) s.step();
        const std::size_t i = rng() % s.size();
        const std::uint32_t grain = s.id[i];
        const bool inf = seed % 2 == 0;
        s.edit([&](auto& a) { (seed < 33 ? a.x : a.z)[i] = inf ? std::numeric_limits<double>::infinity() : std::nan(""); });
        const run_error e = stop_of(s, 1);
        names(e, grain, seed < 33 ? "x" : "z", s.step_count);
    }
}

TEST_CASE("a grain far outside the others stops the run before the cell index") {
    for (std::uint64_t seed = 41; seed <= 44; ++seed) {
        particle_system s = grandis_test::random_box(seed, 1);
        for (int k = 0; k < 100; ++k) s.step();
        const std::size_t i = seed % s.size();
        const std::uint32_t grain = s.id[i];
        const double far = seed % 2 ? 1e30 : 5e3; // 1e33 cells, and 5 km: beyond 2^20 cells of ~1 mm
        s.edit([&](auto& a) { (seed < 43 ? a.z : a.y)[i] = far; });
        const run_error e = stop_of(s, 1);
        names(e, grain, seed < 43 ? "z" : "y", s.step_count);
    }
}

TEST_CASE("a grain through the closed plug in one step stops the run") {
    particle_system s = grandis_test::random_box(51, 1);
    for (int k = 0; k < 100; ++k) s.step();
    std::size_t low = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
        if (s.z[i] < s.z[low]) low = i;
    // Faster than a radius per step: no contact force can stop it.
    s.set_velocity(low, 0, 0, -3 * s.z[low] / s.dt);
    const std::uint32_t grain = s.id[low];
    const run_error e = stop_of(s, 1);
    names(e, grain, "z", s.step_count);
}

TEST_CASE("an overlap beyond max_overlap_fraction stops the run; below it the run goes on") {
    for (std::uint64_t seed = 61; seed <= 64; ++seed) {
        particle_system s = grandis_test::random_box(seed, 1);
        s.max_overlap_fraction = 0.1;
        for (int k = 0; k < 1500; ++k) REQUIRE_NOTHROW(s.step()); // ordinary impacts stay below 0.1 d
        // Push the lowest grain into the base: overlap 0.3 d, beyond 0.1 d.
        std::size_t low = 0;
        for (std::size_t i = 0; i < s.size(); ++i)
            if (s.z[i] < s.z[low]) low = i;
        s.edit([&](auto& a) { a.z[low] = 0.4 * a.radius[low]; a.vz[low] = 0; });
        s.invalidate();
        const run_error e = stop_of(s, 1);
        INFO(std::string(e.what()));
        CHECK(e.quantity() == "overlap");
        CHECK(std::string(e.what()).find("the base") != std::string::npos);
    }
}

TEST_CASE("a head-on impact too fast for the stiffness stops at the pair overlap limit") {
    // Two equal grains (r 0.3-0.7 mm, Y 2e7-2e8 Pa, e = 0.9) approach at the speed whose
    // undamped peak overlap is 0.3 (r_i + r_j): the run stops before the overlap exceeds
    // the limit plus the skin; at the speed for 0.05 (r_i + r_j) the collision goes through.
    std::mt19937_64 rng(81);
    std::uniform_real_distribution<double> u(0, 1);
    for (int scene = 0; scene < 6; ++scene) {
        const double r = 0.3e-3 + 0.4e-3 * u(rng), Y = std::exp(std::log(2e7) + std::log(10.0) * u(rng)), rho = 2500;
        const material m{Y, 0.25};
        const double mass = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
        auto collide = [&](double peak_fraction) {
            particle_system s;
            s.pp = s.pw = contact_constants::make(m, m, 0.9, 0.3);
            s.gravity[2] = 0;
            s.skin = 0.2 * r;
            s.max_overlap_fraction = 0.1;
            // delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) solved for v.
            const double dmax = peak_fraction * 2 * r, ms = mass / 2, Rs = r / 2;
            const double v = std::sqrt(std::pow(dmax, 2.5) * 16 * s.pp.Y_eff * std::sqrt(Rs) / (15 * ms));
            s.dt = 0.02 * hertz_contact_time(s.pp.Y_eff, Rs, ms, v);
            s.add(-r - 0.1 * r, 0, 0, r, rho, 0.5 * v, 0, 0);
            s.add(r + 0.1 * r, 0, 0, r, rho, -0.5 * v, 0, 0);
            s.initialise();
            for (int k = 0; k < 400; ++k) s.step();
            return s;
        };
        INFO("r " << r << " m, Y " << Y << " Pa");
        CHECK_NOTHROW(collide(0.05));
        try {
            collide(0.3);
            FAIL("no run_error");
        } catch (const run_error& e) {
            INFO(std::string(e.what()));
            CHECK(e.quantity() == "overlap");
            CHECK(std::string(e.what()).find("overlaps grain") != std::string::npos);
            const auto at = std::string(e.what()).find(" m = ");
            const double ratio = std::stod(std::string(e.what()).substr(at + 5));
            CHECK(ratio > 0.1);
            CHECK(ratio < 0.1 + 0.2 * r / (2 * r) + 0.02);
        }
    }
}

TEST_CASE("the silo stops on a NaN and leaves the last checkpoint as it was") {
    silo_config c = small(60);
    const auto dir = std::filesystem::temp_directory_path() / "grandis_dem_guard";
    std::filesystem::remove_all(dir);
    c.out_dir = dir.string();
    c.checkpoint_every = 0.02;
    silo_simulation s(c);
    const auto ckpt = dir / "checkpoint.bin";
    std::filesystem::create_directories(dir);
    while (!std::filesystem::exists(ckpt) || s.sys.size() < 20) s.advance();
    for (int k = 0; k < 10; ++k) s.advance();
    auto bytes = [](const std::filesystem::path& p) {
        std::ifstream f(p, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(f), {});
    };
    const std::string before = bytes(ckpt);
    const std::uint32_t grain = s.sys.id[7];
    s.sys.edit([](auto& a) { a.z[7] = std::nan(""); });
    try {
        for (int k = 0; k < 100000; ++k) s.advance(); // more than a checkpoint interval
        FAIL("no run_error");
    } catch (const run_error& e) {
        names(e, grain, "z", s.sys.step_count);
    }
    CHECK(bytes(ckpt) == before);
    CHECK(!std::filesystem::exists(dir / "checkpoint.bin.tmp"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("grains too soft for the impacts or the load, and endless time steps, are refused before the start") {
    // Seeded scenes: Y log-uniform 1e3-1e9 Pa, M_p 0 (1/3) or log-uniform 1e-3-1e2 kg, 60-200 grains.
    std::mt19937_64 rng(71);
    std::uniform_real_distribution<double> u(0, 1);
    int refused_Y = 0, refused_Mp = 0, accepted = 0;
    for (int scene = 0; scene < 40; ++scene) {
        silo_config c = small(static_cast<std::size_t>(60 + 140 * u(rng)));
        c.dt = 0;
        c.physics.grains.young_modulus = std::pow(10.0, 3 + 6 * u(rng));
        c.physics.piston_mass = u(rng) < 1.0 / 3 ? 0.0 : std::pow(10.0, -3 + 5 * u(rng));
        try {
            silo_simulation s(c);
            ++accepted;
            // What the rules accept stays within the overlap limit: the impact and the load overlaps.
            CHECK(s.limits.impact_overlap <= c.max_overlap_fraction);
            CHECK(s.limits.load_overlap <= c.load_overlap_fraction);
        } catch (const grandis::invalid_parameter& e) {
            INFO(std::string(e.what()));
            const bool named = e.parameter() == "young_modulus" || e.parameter() == "piston_mass";
            CHECK(named);
            refused_Y += e.parameter() == "young_modulus";
            refused_Mp += e.parameter() == "piston_mass";
            // The stated bound is the edge: at it the scene is accepted.
            silo_config d = c;
            const std::string r = e.valid_range();
            if (e.parameter() == "young_modulus") d.physics.grains.young_modulus = 1.001 * std::stod(r.substr(1));
            else d.physics.piston_mass = 0.999 * std::stod(r.substr(r.find(", ") + 2));
            CHECK_NOTHROW(silo_simulation{d});
        }
    }
    CHECK(refused_Y > 0);
    CHECK(refused_Mp > 0);
    CHECK(accepted > 0);
    // The reported cases: a 50 kg piston on a 12 mm silo, Y = 1 kPa, dt = 5e-23 s and 1e-20 s.
    silo_config c;
    c.grains = 200;
    c.physics.piston_mass = 50;
    CHECK_THROWS_AS(silo_simulation{c}, grandis::invalid_parameter);
    c.physics.piston_mass = 0;
    c.physics.grains.young_modulus = 1e3;
    CHECK_THROWS_AS(silo_simulation{c}, grandis::invalid_parameter);
    c.physics.grains.young_modulus = 70e6;
    for (double dt : {5e-23, 1e-20}) {
        c.dt = dt;
        try {
            silo_simulation s(c);
            FAIL("accepted dt = " << dt);
        } catch (const grandis::invalid_parameter& e) {
            CHECK(e.parameter() == "dt");
        }
    }
}

TEST_CASE("the skin follows the grain diameter unless set") {
    silo_config c = small(40);
    c.physics.grains.diameter = 1e-4;
    c.physics.silo.silo_diameter = 1.2e-3;
    c.physics.silo.orifice_diameter = 0.5e-3;
    c.dt = 0;
    silo_simulation s(c);
    CHECK(s.sys.skin == rel(1e-5));
}

TEST_CASE("the paper's material is accepted at up to 100 kPa with the paper's time step") {
    // Seeded scenes: the paper's grains (Y = 7e7 Pa, nu = 0.25, e = 0.95, mu = 0.5, d = 1 mm,
    // glass), D_s log-uniform 8-40 d, D_o 3-9 d (below D_s), columns of 1-6 D_s, base
    // pressures (column and piston) log-uniform 1-100 kPa; dt = 5e-6 s.
    std::mt19937_64 rng(2509);
    std::uniform_real_distribution<double> u(0, 1);
    for (int scene = 0; scene < 40; ++scene) {
        silo_config c;
        c.progress = false;
        c.dt = 5e-6;
        const double d = c.physics.grains.diameter;
        REQUIRE(c.physics.grains.young_modulus == rel(7e7));
        c.physics.silo.silo_diameter = d * 8 * std::pow(5.0, u(rng));
        c.physics.silo.orifice_diameter = std::min(d * (3 + 6 * u(rng)), 0.8 * c.physics.silo.silo_diameter);
        const double area = std::numbers::pi / 4 * std::pow(c.physics.silo.silo_diameter, 2);
        const double height = c.physics.silo.silo_diameter * (1 + 5 * u(rng));
        c.grains = static_cast<std::size_t>(0.6 * area * height / (std::numbers::pi / 6 * d * d * d));
        const double column = static_cast<double>(c.grains) * grain_mass(c.physics);
        const double pressure = std::pow(10.0, 3 + 2 * u(rng));
        c.physics.piston_mass = std::max(0.0, pressure * area / c.physics.gravity - column);
        INFO("D_s = " << c.physics.silo.silo_diameter << " m, " << c.grains << " grains, M_p = " << c.physics.piston_mass
                      << " kg");
        silo_simulation s(c);
        CHECK(s.limits.load_overlap <= c.load_overlap_fraction);
        CHECK(s.limits.safe >= 5e-6);
    }
    // At the overlap limit the step is still stable, with a margin of 2: the guard
    // catches a broken run, not the material (the smallest grains, r = 0.95 d / 2).
    const silo_config c;
    const material m{c.physics.grains.young_modulus, c.physics.grains.poisson_ratio};
    const double r = 0.5 * c.physics.grains.diameter * (1 - c.polydispersity);
    const double mass = c.physics.grains.material_density * std::numbers::pi / 6 * std::pow(2 * r, 3);
    const double at_limit = verlet_stability_bound_at_overlap(effective_young(m, m), r / 2, mass / 2,
                                                              c.max_overlap_fraction * 2 * r);
    CHECK(at_limit > 2 * 5e-6);
    CHECK(at_limit < 2.2 * 5e-6);
}

TEST_CASE("a piston crushing the last layers ends a forced discharge with outcome crushed, not an error") {
    // A soft 150-grain column (Y = 1e7 Pa) under a 30 kPa piston on the 8 mm silo, the
    // default overlap limit (0.3): the piston, sinking onto the last layers, presses a
    // contact beyond it.
    silo_config c = small(150);
    c.physics.grains.young_modulus = 1e7;
    c.dt = 0;
    c.physics.piston_mass = 0.2;
    silo_simulation s(c);
    const silo_result r = s.run();
    INFO(r.end_note);
    REQUIRE(r.outcome == "crushed");
    CHECK(r.end_note.find("overlaps") != std::string::npos);
    CHECK(r.end_note.find("d above the base, crushed the last layers") != std::string::npos);
    CHECK(r.discharged_grains > 0);
    CHECK(r.discharged_grains < c.grains);
    CHECK(r.discharge_time > 0);
}
