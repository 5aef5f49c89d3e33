// The LIGGGHTS deck writer (liggghts.hpp) with the heavy piston:
// - the decks of M_p = 0 and M_p > 0 differ, and the piston deck carries the scene's
//   piston: the dummy atom's mass is M_p, the disc's radius R_s - d_min/4, the header's
//   pressure M_p g / A_s, the grain-piston friction grandis' (the wall friction) or the
//   one asked for (random scenes: D_s 6-16 mm, D_o 0.3-0.6 D_s, d 0.8-1.2 mm,
//   polydispersity 0-10 %, M_p 1-50 g; no LIGGGHTS needed);
// - in Debian's LIGGGHTS 3.8 (skipped with a message when `liggghts` is not on PATH):
//   * a piston dropped on one grain resting on the base bounces to the peak force of the
//     undamped Hertz contacts in series, M_p g (h + 2 delta) = 2 (8/15) Y* sqrt(r)
//     delta^(5/2), within 2 %, and its bounces do not grow (a one-step lag in the force
//     that drives the dummy atom grows them by 3.4 % in 0.1 s);
//   * a forced deck of 300 grains (D_s = 10 mm, D_o = 5 mm, 10 g piston) runs: placed
//     above the column, the piston falls freely (v = -g t) until it touches; its momentum
//     balance holds (sum of F dt - M_p g T = M_p dv: the printed force is the one that
//     moves a body of mass M_p); during the first 30 % of the discharge it descends by
//     the discharged mass over a packing fraction in [0.45, 0.75].
#include <doctest/doctest.h>

#include "liggghts_data.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>
#include <grandis/dem/liggghts.hpp>
#include "files.hpp"

using namespace grandis::dem;

namespace {

constexpr auto slurp = &grandis_test::read_bytes;  // the whole file

namespace fs = std::filesystem;

bool liggghts_on_path() { return std::system("command -v liggghts > /dev/null 2>&1") == 0; }

// Runs the deck in `dir` serially; true on success.
bool run_liggghts(const fs::path& dir) {
    const std::string cmd = "cd '" + dir.string() + "' && liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1";
    return std::system(cmd.c_str()) == 0;
}

silo_config forced_scene(std::size_t grains, double piston_mass) {
    silo_config c;
    c.physics.silo.silo_diameter = 10e-3;
    c.physics.silo.orifice_diameter = 5e-3;
    c.physics.piston_mass = piston_mass;
    c.grains = grains;
    c.dt = 5e-6;
    c.pour = false;
    c.progress = false;
    return c;
}

// The data file's atom line of type 3 (the dummy): id, diameter, density, x, y, z.
struct dummy_line {
    bool found{false};
    long id{0};
    double diameter{0}, density{0}, x{0}, y{0}, z{0};
};
dummy_line read_dummy(const fs::path& data) {
    dummy_line d;
    for (const auto& a : grandis_test::read_data_atoms(data))
        if (a.type == 3) d = {true, a.id, a.diameter, a.density, a.x, a.y, a.z};
    return d;
}

// Largest vertex radius of an ASCII STL.
double stl_radius(const fs::path& stl) {
    std::ifstream f(stl);
    std::string word;
    double r = 0;
    while (f >> word)
        if (word == "vertex") {
            double x = 0, y = 0, z = 0;
            f >> x >> y >> z;
            r = std::max(r, std::hypot(x, y));
        }
    return r;
}

} // namespace

TEST_CASE("liggghts deck: a poured fill, with no grains inserted yet, is refused") {
    silo_config c = forced_scene(200, 0.01);
    c.pour = true;
    silo_simulation sim(c);
    REQUIRE(sim.sys.size() == 0);
    const fs::path dir = fs::temp_directory_path() / "grandis_liggghts_deck_poured";
    fs::remove_all(dir);
    fs::create_directories(dir);
    liggghts_case lc;
    CHECK_THROWS_AS(write_liggghts_case(dir.string(), sim, lc), grandis::invalid_parameter);
    CHECK(!fs::exists(dir / "in.silo"));
    fs::remove_all(dir);
}

TEST_CASE("liggghts deck: the piston of the scene, absent at M_p = 0") {
    std::mt19937_64 rng(20261218);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 20; ++k) {
        silo_config c;
        const double d = 0.8e-3 + 0.4e-3 * u(rng), Ds = 6e-3 + 10e-3 * u(rng);
        c.physics.grains.diameter = d;
        c.physics.silo.silo_diameter = Ds;
        c.physics.silo.orifice_diameter = std::max(3.5 * d, (0.3 + 0.3 * u(rng)) * Ds);
        c.polydispersity = 0.1 * u(rng);
        c.grains = 60 + static_cast<std::size_t>(200 * u(rng));
        c.dt = 2e-6;
        c.pour = false;
        c.progress = false;
        const double Mp = std::exp(std::log(1e-3) + std::log(50.0) * u(rng));
        CAPTURE(k);
        CAPTURE(Mp);
        const fs::path free_dir = fs::temp_directory_path() / "grandis_liggghts_deck_free";
        const fs::path forced_dir = fs::temp_directory_path() / "grandis_liggghts_deck_forced";
        for (const auto& p : {free_dir, forced_dir}) {
            fs::remove_all(p);
            fs::create_directories(p);
        }
        liggghts_case lc;
        {
            silo_simulation sim(c);
            write_liggghts_case(free_dir.string(), sim, lc);
        }
        c.physics.piston_mass = Mp;
        silo_simulation sim(c);
        write_liggghts_case(forced_dir.string(), sim, lc);
        const std::string free_deck = slurp(free_dir / "in.silo"), forced_deck = slurp(forced_dir / "in.silo");
        CHECK(free_deck != forced_deck);
        CHECK(free_deck.find("move/mesh") == std::string::npos);
        CHECK(!fs::exists(free_dir / "piston.stl"));
        CHECK(!read_dummy(free_dir / "data.grains").found);
        CHECK(forced_deck.find("move/mesh mesh pist linear/variable") != std::string::npos);
        // The grains' data are the same in both decks (same inserted lattice).
        const std::string free_data = slurp(free_dir / "data.grains"), forced_data = slurp(forced_dir / "data.grains");
        const auto first_atom = free_data.find("\nAtoms\n");
        CHECK(forced_data.find(free_data.substr(first_atom, 200)) != std::string::npos);
        // The dummy's mass is M_p, the disc is grandis' piston.
        const dummy_line dm = read_dummy(forced_dir / "data.grains");
        REQUIRE(dm.found);
        const double dummy_mass = dm.density * std::numbers::pi / 6 * dm.diameter * dm.diameter * dm.diameter;
        CHECK(dummy_mass == rel(Mp).epsilon(1e-12));
        const double Rs = Ds / 2;
        CHECK(stl_radius(forced_dir / "piston.stl") == rel(Rs - d * (1 - c.polydispersity) / 4).epsilon(1e-9));
        // The dummy touches nothing: beyond the side wall and the base meshes (r <= R_s + d), inside the box.
        CHECK(std::hypot(dm.x, dm.y) - dm.diameter / 2 > Rs + d);
        CHECK(dm.x + dm.diameter / 2 < Rs + d);
        // The header states the piston's pressure M_p g / A_s.
        const auto at = forced_deck.find("M_p g / A_s = ");
        REQUIRE(at != std::string::npos);
        const double p_header = std::stod(forced_deck.substr(at + 14));
        CHECK(p_header == rel(Mp * c.physics.gravity / (std::numbers::pi * Rs * Rs)).epsilon(1e-9));
        CHECK(forced_deck.find("piston M_p = ") != std::string::npos);
        // Friction pairs 1-1, 1-2, 1-3: grains, wall, piston (grandis: the wall friction).
        auto friction_13 = [](const std::string& deck) {
            const auto f = deck.find("coefficientFriction peratomtypepair 3 ");
            REQUIRE(f != std::string::npos);
            std::istringstream is(deck.substr(f + 38));
            double a = 0, b = 0, p = -1;
            is >> a >> b >> p;
            return p;
        };
        CHECK(friction_13(forced_deck) == c.physics.grains.wall_friction);
        liggghts_case smooth = lc;
        smooth.piston_friction = 0;
        write_liggghts_case(forced_dir.string(), sim, smooth);
        CHECK(friction_13(slurp(forced_dir / "in.silo")) == 0.0);
    }
}

TEST_CASE("liggghts piston on one grain: the undamped Hertz peak, no growth") {
    if (!liggghts_on_path()) {
        MESSAGE("skipped: liggghts is not on PATH");
        return;
    }
    silo_config c = forced_scene(1, 0.01);
    c.polydispersity = 0;
    const fs::path dir = fs::temp_directory_path() / "grandis_liggghts_one_grain";
    fs::remove_all(dir);
    fs::create_directories(dir);
    silo_simulation sim(c);
    liggghts_case lc;
    lc.settle_time = 0.05; // the grain starts on the base's first lattice layer
    lc.static_window = 1e-3;
    lc.piston_settle_time = 0.1;
    lc.discharge_time = 0;
    lc.print_interval = c.dt;
    write_liggghts_case(dir.string(), sim, lc);
    REQUIRE(run_liggghts(dir));
    const auto rows = read_liggghts_rows((dir / "out_piston.txt").string());
    REQUIRE(rows.size() > 1000);
    REQUIRE(rows.front().has_piston);
    // The elastic Hertz prediction (the grain's weight, 1e-4 of M_p g, left out): both
    // wall contacts have Y* = Y / (2 (1 - nu^2)), R* = r.
    const auto& g = c.physics.grains;
    const material m{g.young_modulus, g.poisson_ratio};
    const contact_constants cc = contact_constants::make(m, m, 1.0, 0.0);
    const double r = g.diameter / 2, h = 1e-3 * g.diameter, W = c.physics.piston_mass * c.physics.gravity;
    double lo = 0, hi = g.diameter;
    for (int it = 0; it < 200; ++it) { // W (h + 2 delta) = 2 E_el(delta)
        const double mid = 0.5 * (lo + hi);
        (2 * hertz_elastic_energy(cc, r, mid) > W * (h + 2 * mid) ? hi : lo) = mid;
    }
    const double delta = 0.5 * (lo + hi);
    const double F_peak = hertz(cc, r, 1.0, delta).kn * delta;
    double first = 0, last = 0;
    const std::size_t third = rows.size() / 3;
    for (std::size_t i = 0; i < third; ++i) first = std::max(first, rows[i].piston_force);
    for (std::size_t i = 2 * third; i < rows.size(); ++i) last = std::max(last, rows[i].piston_force);
    CAPTURE(F_peak);
    CAPTURE(first);
    CAPTURE(last);
    CHECK(first == rel(F_peak).epsilon(0.02));
    CHECK(last < 1.01 * first);
    CHECK(last > 0.95 * first);
}

TEST_CASE("liggghts forced deck: free fall, momentum balance, descent with the discharge") {
    if (!liggghts_on_path()) {
        MESSAGE("skipped: liggghts is not on PATH");
        return;
    }
    const double Mp = 0.01;
    silo_config c = forced_scene(300, Mp);
    const fs::path dir = fs::temp_directory_path() / "grandis_liggghts_forced";
    fs::remove_all(dir);
    fs::create_directories(dir);
    silo_simulation sim(c);
    liggghts_case lc;
    lc.settle_time = 0.08;
    lc.static_window = 1e-3;
    lc.piston_settle_time = 0.05;
    lc.discharge_time = 0.1;
    lc.print_interval = c.dt;
    write_liggghts_case(dir.string(), sim, lc);
    REQUIRE(run_liggghts(dir));
    const auto pst = read_liggghts_rows((dir / "out_piston.txt").string());
    const auto dis = read_liggghts_rows((dir / "out_discharge.txt").string());
    REQUIRE(pst.size() > 100);
    REQUIRE(dis.size() > 100);
    const double W = Mp * c.physics.gravity;
    // Free fall from the placement until the first contact.
    const double t0 = pst.front().t - c.dt;
    int free_rows = 0;
    for (const auto& r : pst) {
        if (r.piston_force != 0) break;
        CHECK(r.piston_v == rel(-c.physics.gravity * (r.t - t0)).epsilon(1e-6));
        ++free_rows;
    }
    CHECK(free_rows > 0);
    // Momentum: sum F dt - W T = M_p (v_end - v_start), rows one step apart.
    double impulse = 0;
    for (std::size_t i = 1; i < pst.size(); ++i) impulse += pst[i].piston_force * c.dt;
    const double T = static_cast<double>(pst.size() - 1) * c.dt;
    CAPTURE(impulse);
    CHECK(std::abs(impulse - W * T - Mp * (pst.back().piston_v - pst.front().piston_v)) < 1e-3 * W * T);
    // Discharge: the piston descends by the discharged volume.
    std::size_t end = 0; // the first 30 % of the grains' mass
    while (end + 1 < dis.size() && dis[end].mass_in_silo > 0.7 * dis.front().mass_in_silo) ++end;
    const double dm = dis.front().mass_in_silo - dis[end].mass_in_silo;
    const double dz = dis.front().piston_z - dis[end].piston_z;
    CAPTURE(dm);
    CAPTURE(dz);
    REQUIRE(dm > 10 * grandis::grain_mass(c.physics));
    REQUIRE(dz > 0);
    const double Rs = c.physics.silo.silo_diameter / 2;
    const double phi = dm / (std::numbers::pi * Rs * Rs * dz) / c.physics.grains.material_density;
    CHECK(phi > 0.45);
    CHECK(phi < 0.75);
}
