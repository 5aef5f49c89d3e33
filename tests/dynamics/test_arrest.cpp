// Where a quasi-static column stops (dynamics::arrest_mass), against a brute-force scan of
// H(M) on 20001 points of [0, M0] (an independent way to find the sign changes), over
// random scenes, and on a scene whose dip of H below zero is narrower than M0/32.
//
// Scenes (log-uniform unless said): D_s 0.01-1 m; D_o/D_s 0.03-0.9; d 0.1-5 mm;
// rho 500-1e4 kg/m^3; phi 0.3-0.74 (uniform); M_p = 0 for 20 % of the scenes, else
// 1e-3-1e3 kg; M0 1e-3-1e3 kg; g 1-30 m/s^2; uniform: k 0.2-3, beta 0.2-1, mu_o 0.05-0.5,
// alpha 0.5-10, gamma 0.2-6, tan_delta 0.1-1.6, mu_wall 0.1-1, rho_o/rho_b 0.3-1.
// 600 accepted scenes in Release, 100 under the sanitizers.
#include <doctest/doctest.h>

#include "draws.hpp"
#include "relative.hpp"

#include <cmath>
#include <random>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

#ifdef GRANDIS_SANITIZE_BUILD
constexpr int scenes = 100;
#else
constexpr int scenes = 600;
#endif

using grandis_test::log_uniform;
using grandis_test::uniform;

bool draw(std::mt19937_64& rng, scene<double>& s, double& m0) {
    s = scene<double>{};
    s.silo.silo_diameter = log_uniform(rng, 0.01, 1);
    s.silo.orifice_diameter = s.silo.silo_diameter * log_uniform(rng, 0.03, 0.9);
    s.grains.diameter = log_uniform(rng, 1e-4, 5e-3);
    s.grains.material_density = log_uniform(rng, 500, 1e4);
    s.grains.packing_fraction = uniform(rng, 0.3, 0.74);
    s.piston_mass = uniform(rng, 0, 1) < 0.2 ? 0.0 : log_uniform(rng, 1e-3, 1e3);
    m0 = log_uniform(rng, 1e-3, 1e3);
    s.gravity = log_uniform(rng, 1, 30);
    auto& k = s.constants;
    k.k = uniform(rng, 0.2, 3);
    k.beta = uniform(rng, 0.2, 1.0);
    k.mu_o = uniform(rng, 0.05, 0.5);
    k.alpha = uniform(rng, 0.5, 10);
    k.gamma = uniform(rng, 0.2, 6);
    k.tan_delta = uniform(rng, 0.1, 1.6);
    s.grains.wall_friction = uniform(rng, 0.1, 1);
    k.outlet_density_ratio = uniform(rng, 0.3, 1);
    try {
        validate(s);
        validate_mass("initial_mass", m0);
        return true;
    } catch (const invalid_parameter&) {
        return false;
    }
}

}  // namespace

TEST_CASE("arrest_mass equals the largest sign change of H found by a 20001-point scan") {
    std::mt19937_64 rng(20261214);
    int done = 0, arrests = 0, narrow = 0;
    while (done < scenes) {
        scene<double> s;
        double m0 = 0;
        if (!draw(rng, s, m0)) continue;
        const head_function<double> h(s);
        if (!(h.head(m0) > 0)) continue;  // arrested at once: not this function's case
        ++done;
        const double ma = arrest_mass(h, m0);
        INFO("scene " << done << ": M0 = " << m0 << " kg, M_p = " << s.piston_mass << " kg, arrest at " << ma);
        REQUIRE(ma >= 0);
        REQUIRE(ma < m0);
        const int n = 20000;
        double last_negative = -1;  // the largest scanned M with H < 0 (or H = 0 above M = 0)
        for (int i = n - 1; i >= 0; --i) {
            const double m = m0 * i / n;
            const double hm = h.head(m);
            if (hm < 0 || (hm == 0 && i > 0)) { last_negative = m; break; }
        }
        // H > 0 on (ma, M0] (checked on the scan), and H(ma) = 0 to rounding of its terms.
        for (int i = n; i >= 0; --i) {
            const double m = m0 * i / n;
            if (m <= ma * (1 + 1e-9)) break;
            CHECK(h.head(m) > 0);
        }
        if (last_negative >= 0) {
            ++arrests;
            CHECK(ma >= last_negative);
            CHECK(ma <= last_negative + m0 / n);
        }
        if (ma > 0) {
            const double scale = std::abs(h.head(m0)) + (ma + s.piston_mass) / h.mass_per_height();
            CHECK(std::abs(h.head(ma)) <= 1e-9 * scale);
            if (last_negative < 0) ++narrow;  // a dip narrower than the scan's step
        }
    }
    MESSAGE(arrests << " of " << done << " scenes arrest; " << narrow << " dips narrower than M0/20000");
    CHECK(arrests > done / 20);  // the sample holds arrests to check
}

TEST_CASE("a dip of H below zero narrower than M0/32 is an arrest (the 32-sample scan called it emptied)") {
    // A scene of the random sweep: H > 0 at M0 = 345 kg and at M = 0, negative only on a
    // narrow band near 8.5 kg, which 32 samples of [0, M0] (10.8 kg apart) missed; the
    // quadrature then reported 'emptied' while the inertial model's flow stops at 8.51 kg.
    scene<double> s;
    s.silo.silo_diameter = 0.054778945012825951;
    s.silo.orifice_diameter = 0.0085127627875926752;
    s.grains.diameter = 0.0030363172626457417;
    s.grains.material_density = 2667.4253065829416;
    s.grains.packing_fraction = 0.48206285039399638;
    s.piston_mass = 118.53695309849782;
    s.gravity = 1.5459477961342711;
    s.constants.k = 0.31446792420820169;
    s.constants.beta = 0.60274247973341422;
    s.constants.mu_o = 0.19329653427625892;
    s.constants.alpha = 0.64034826160069547;
    s.constants.gamma = 2.8914307338943739;
    s.constants.tan_delta = 1.1731197681377019;
    s.grains.wall_friction = 0.25413350517490257;
    s.constants.beverloo_C = 0.66423682823095376;
    s.constants.chi = 0.89048779669588263;
    s.constants.outlet_density_ratio = 0.52967624759983445;
    const double m0 = 345.4761110699198;
    const head_function<double> h(s);
    REQUIRE(h.head(m0) > 0);
    REQUIRE(h.head(0.0) > 0);
    const double ma = arrest_mass(h, m0);
    CHECK(ma > 0);
    CHECK(h.head(ma * 0.999) < 0);  // H < 0 just below the arrest
    discharge_options o;
    o.method = solver::quadrature;
    const auto q = solve_discharge(s, m0, o);
    CHECK(q.end == outcome::arrested);
    CHECK(q.mass_left == rel(ma).epsilon(1e-12));
    o.method = solver::cvode_bdf;
    const auto c = solve_discharge(s, m0, o);
    CHECK(c.end == outcome::arrested);
    CHECK(c.mass_left == rel(ma).epsilon(1e-6));
    CHECK(c.discharge_time == rel(q.discharge_time).epsilon(1e-6));
}

TEST_CASE("a light piston's narrow dip near M = 0: quadrature and the ODE solvers agree on the arrest") {
    // A sweep scene with M_p = 32 g: H(0) > 0 but H < 0 on a band below 0.263 kg. With the
    // 32-sample scan every solver called it emptied, and the quadrature (integrating
    // 1/sqrt(H) through the dip's neighbourhood) was 2.9 % off the others.
    scene<double> s;
    s.silo.silo_diameter = 0.17511349113538827;
    s.silo.orifice_diameter = 0.027466006224049367;
    s.grains.diameter = 0.0034716496136079802;
    s.grains.material_density = 3393.9421228437568;
    s.grains.packing_fraction = 0.47092010268214934;
    s.piston_mass = 0.0316251;
    s.gravity = 11.959322280484352;
    s.constants.k = 1.0717239178836062;
    s.constants.beta = 0.43088992267724469;
    s.constants.mu_o = 0.085692005111335734;
    s.constants.alpha = 7.4633588514461708;
    s.constants.gamma = 5.5545560012662705;
    s.constants.tan_delta = 0.96200987051677378;
    s.grains.wall_friction = 0.62376010302910434;
    s.constants.beverloo_C = 0.5573990631416087;
    s.constants.chi = 0.85614096590859212;
    s.constants.outlet_density_ratio = 0.9515927728966751;
    const double m0 = 78.213870650593066;
    discharge_options o;
    o.chosen = model::orifice_plate;
    o.method = solver::quadrature;
    const auto q = solve_discharge(s, m0, o);
    CHECK(q.end == outcome::arrested);
    // The ODE solvers' error on this arrest is not proportional to rtol: measured against
    // the quadrature, 4.5-82 rtol at rtol 1e-6, 155-265 at 1e-8, 100-260 at 1e-10, 43-390 at
    // 1e-12 (CVODE BDF, Adams, dopri5; docs/reports/dynamics_numerics.md); at 1e-12 that is <= 4e-10.
    o.rtol = 1e-12;
    for (const solver m : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5}) {
        o.method = m;
        const auto r = solve_discharge(s, m0, o);
        INFO(to_string(m));
        CHECK(r.end == outcome::arrested);
        CHECK(r.discharge_time == rel(q.discharge_time).epsilon(1e-9));
        CHECK(r.mass_left == rel(q.mass_left).epsilon(1e-6));
    }
}
