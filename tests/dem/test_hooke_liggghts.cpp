// The Hooke law against LIGGGHTS (Debian's 3.8, serial; skipped with a message when
// `liggghts` is not on PATH), on the scene of test_liggghts.cpp's Hertz check: a 10 g
// piston dropped on one grain resting on the base, both contacts (piston-grain,
// grain-base) wall contacts with R* = r, m* = m of the grain, so k_n is the same for both
// and the piston rides on k_n / 2. The grain is 7700 times lighter than the piston, whose
// force therefore oscillates as an undamped spring-mass system (the damping, of the grain's
// m*, is 1e-4 of critical for the piston):
//   * first peak: M_p g (h + x) = k x^2 / 2, k = k_n / 2, so F_peak = W + sqrt(W^2 + 2 k W h)
//     (h = 1e-3 d_min, the placement gap);
//   * period T = 2 pi sqrt(M_p / k) (the grain's mass adds 1e-4).
// grandis (`--contact-law hooke`, the same lattice, the same V) and LIGGGHTS' deck
// (`model hooke tangential history`, `characteristicVelocity`) both run it; their peak
// forces and periods are compared with the closed forms and with each other. The
// tolerances: against the closed forms 0.5 % on the periods (a k_n off by 1 % shifts T by
// 0.5 %: the check sees the characteristic velocity's k_n ~ V^(2/5) at 2.5 % in V; the
// grain's mass and the peaks' sampling, dt / 6T = 6e-5, are below 1e-4) and 2 % on the
// first peak (as the Hertz check; it depends on the placement gap and the grain's residual
// motion); between the codes, which run the same law on the same grain, 1e-3 on both (a V
// off by 0.5 % fails it; measured: 6e-6 on the peak, and the peaks fall on the same steps).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>
#include <grandis/dem/liggghts.hpp>
#include "files.hpp"

using namespace grandis::dem;

namespace {

namespace fs = std::filesystem;

bool liggghts_on_path() { return std::system("command -v liggghts > /dev/null 2>&1") == 0; }

bool run_liggghts(const fs::path& dir) {
    const std::string cmd = "cd '" + dir.string() + "' && liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1";
    return std::system(cmd.c_str()) == 0;
}

silo_config one_grain_scene() {
    silo_config c;
    c.physics.silo.silo_diameter = 10e-3;
    c.physics.silo.orifice_diameter = 5e-3;
    c.physics.piston_mass = 0.01;
    c.grains = 1;
    c.polydispersity = 0;
    c.dt = 5e-6;
    c.pour = false;
    c.progress = false;
    c.contact_law = contact_model::hooke;
    c.characteristic_velocity = 1.0;
    return c;
}

// The piston force's peaks above 1.5 W (one per oscillation): their times and values.
struct peaks {
    std::vector<double> t, f;
};
peaks force_peaks(const std::vector<double>& t, const std::vector<double>& f, double W) {
    peaks p;
    for (std::size_t i = 0; i < f.size();) {
        if (f[i] <= 1.5 * W) { ++i; continue; }
        std::size_t best = i;
        for (; i < f.size() && f[i] > 1.5 * W; ++i)
            if (f[i] > f[best]) best = i;
        p.t.push_back(t[best]);
        p.f.push_back(f[best]);
    }
    return p;
}

double mean_period(const peaks& p) { return (p.t.back() - p.t.front()) / static_cast<double>(p.t.size() - 1); }

} // namespace

TEST_CASE("hooke against LIGGGHTS: a piston on one grain, its first peak and its period") {
    if (!liggghts_on_path()) {
        MESSAGE("skipped: liggghts is not on PATH");
        return;
    }
    const silo_config c = one_grain_scene();
    const double window = 0.1; // s of piston settling compared
    // The closed forms.
    const auto& g = c.physics.grains;
    const double r = g.diameter / 2, m = g.material_density * 4.0 / 3 * std::numbers::pi * r * r * r;
    const contact_constants cc = contact_constants::make({g.young_modulus, g.poisson_ratio}, {g.young_modulus, g.poisson_ratio},
                                                         g.restitution, g.wall_friction, false, c.characteristic_velocity);
    const double kn = hooke(cc, r, m).kn, k = kn / 2, Mp = c.physics.piston_mass, W = Mp * c.physics.gravity;
    const double h = 1e-3 * g.diameter;
    const double F_peak = W + std::sqrt(W * W + 2 * k * W * h);
    const double T = 2 * std::numbers::pi * std::sqrt(Mp / k);

    // grandis: the protocol to the piston, then `window` of piston settling.
    std::vector<double> gt, gf;
    {
        silo_simulation sim(c);
        while (sim.ph != phase::piston_settling) sim.advance();
        const double t0 = sim.sys.time;
        while (sim.ph == phase::piston_settling && sim.sys.time < t0 + window) {
            sim.advance();
            gt.push_back(sim.sys.time);
            gf.push_back(sim.sys.tally.piston_force);
        }
    }
    // LIGGGHTS: the deck of the same scene.
    const fs::path dir = fs::temp_directory_path() / "grandis_hooke_liggghts";
    fs::remove_all(dir);
    fs::create_directories(dir);
    silo_simulation sim(c);
    liggghts_case lc;
    lc.settle_time = 0.05; // the grain starts on the base's first lattice layer
    lc.static_window = 1e-3;
    lc.piston_settle_time = window;
    lc.discharge_time = 0;
    lc.print_interval = c.dt;
    write_liggghts_case(dir.string(), sim, lc);
    REQUIRE(run_liggghts(dir));
    const auto rows = read_liggghts_rows((dir / "out_piston.txt").string());
    REQUIRE(rows.size() > 1000);
    std::vector<double> lt, lf;
    for (const auto& row : rows) {
        lt.push_back(row.t);
        lf.push_back(row.piston_force);
    }
    const peaks pg = force_peaks(gt, gf, W), pl = force_peaks(lt, lf, W);
    REQUIRE(pg.t.size() >= 5);
    REQUIRE(pl.t.size() >= 5);
    const double Tg = mean_period(pg), Tl = mean_period(pl);
    std::ostringstream os;
    os.precision(7);
    os << "k_n = " << kn << " N/m; first peak / W: closed form " << F_peak / W << ", grandis " << pg.f.front() / W
       << ", LIGGGHTS " << pl.f.front() / W << "; period (ms): closed form " << 1e3 * T << ", grandis " << 1e3 * Tg << " ("
       << pg.t.size() << " peaks), LIGGGHTS " << 1e3 * Tl << " (" << pl.t.size() << " peaks)";
    MESSAGE(os.str());
    CHECK(Tg == rel(T).epsilon(0.005));
    CHECK(Tl == rel(T).epsilon(0.005));
    CHECK(Tg == rel(Tl).epsilon(1e-3));
    CHECK(pg.f.front() == rel(pl.f.front()).epsilon(1e-3));
    CHECK(pg.f.front() == rel(F_peak).epsilon(0.02));
    CHECK(pl.f.front() == rel(F_peak).epsilon(0.02));
    // The deck names the law and its velocity.
    const std::string deck = grandis_test::read_bytes(dir / "in.silo");
    CHECK(deck.find("model hooke tangential history") != std::string::npos);
    CHECK(deck.find("characteristicVelocity scalar 1") != std::string::npos);
    fs::remove_all(dir);
}
