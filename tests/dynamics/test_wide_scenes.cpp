// The explicit solvers and the quadrature on scenes over the whole range of the flags
// (tests/support/random_scenes.hpp, random_wide_scene: silos 1 cm - 1 m, columns from
// 1e-3 to 1e6 decay masses M_x of H, pistons 0 or 1 g - 1 t, every constant over its
// range), against independent references: the long-double tanh-sinh quadrature and
// dopri5 at rtol 1e-11, which must agree with each other first.
//
// The cases behind it: dopri5 stepped over the end of a discharge whose solution is a
// polynomial in t (M quadratic, s linear above the knee of H), where it integrates
// exactly and its steps grow without bound: one step from M > 0 to M > 0 held the whole
// end (a short wide silo: twice the time, Q_end = 0), or reached from the straight part
// of a tall free discharge over its knee (2e-3 early at every rtol). And the quadrature
// took H/u^2 from its Taylor series over a whole decay mass when the column was 4e5 M_x
// tall and arrested 1 M_x above the bottom (1.6e-4 off at every rtol).
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

double time_of(discharge_solver& runner, const scene<double>& s, double m0, model m, solver method, double rtol) {
    discharge_options o;
    o.chosen = m;
    o.method = method;
    o.rtol = rtol;
    return runner.solve(s, m0, o).discharge_time;
}

double reference_time(const scene<double>& s, double m0, bool orifice_plate) {
    quadrature_solver<long double> q;
    return static_cast<double>(q.solve(s.cast<long double>(), static_cast<long double>(m0), orifice_plate, 1e-12L)
                                   .discharge_time);
}

struct solver_case {
    solver method;
    double rtol;
};

}  // namespace

TEST_CASE("dopri5 ends a short wide silo where M reaches 0, not after it") {
    // D_s 0.3 m, D_o 0.2 m, d 3 mm, M_p 5 g, M0 10 g: dopri5 gave 0.029977 s with Q_end = 0.
    scene<double> s;
    s.silo.silo_diameter = 0.3;
    s.silo.orifice_diameter = 0.2;
    s.grains.diameter = 0.003;
    s.piston_mass = 0.005;
    const double m0 = 0.01;
    discharge_solver runner;
    for (bool op : {false, true}) {
        const double t_ref = reference_time(s, m0, op);
        const model m = op ? model::orifice_plate : model::quasi_static;
        CHECK(time_of(runner, s, m0, m, solver::rk4, 1e-8) == rel(t_ref).epsilon(1e-7));  // independent
        for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
            CAPTURE(op);
            CAPTURE(rtol);
            discharge_options o;
            o.chosen = m;
            o.method = solver::dopri5;
            o.rtol = rtol;
            const auto r = runner.solve(s, m0, o);
            CHECK(r.end == outcome::emptied);
            CHECK(r.discharge_time == rel(t_ref).epsilon(10 * rtol));
            const quasi_static_system qs(s, m0, op);
            CHECK(r.flow_rate_end == rel(qs.flow_rate(0.0)).epsilon(10 * rtol));  // > 0: a piston
        }
    }
}

TEST_CASE("dopri5 resolves the knee of a tall free discharge") {
    // 3.2e4 decay masses tall: dopri5 gave 14.5107 s at every rtol (14.5387 s).
    scene<double> s;
    s.silo.silo_diameter = 0.011323198373252812;
    s.silo.orifice_diameter = 0.010044907259134784;
    s.grains.diameter = 0.0035705081559235584;
    s.grains.material_density = 744.7702201590067;
    s.grains.packing_fraction = 0.37958829696403523;
    s.gravity = 5.422285788757622;
    s.constants.k = 0.06958150131337548;
    s.constants.beta = 1.3648378650068835;
    s.constants.mu_o = 0.37848197219412416;
    s.constants.outlet_density_ratio = 0.5719572699426466;
    s.piston_mass = 0;
    s.constants.tan_delta = 1.5623241170223574;
    s.grains.wall_friction = 1.1012357230211636;
    s.constants.alpha = 6.196652391291669;
    s.constants.gamma = 1.5579788253422846;
    const double m0 = 1.6401494520204118;
    discharge_solver runner;
    const double t_ref = reference_time(s, m0, false);
    CHECK(time_of(runner, s, m0, model::quasi_static, solver::rk4, 1e-6) == rel(t_ref).epsilon(1e-5));
    for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
        CAPTURE(rtol);
        CHECK(time_of(runner, s, m0, model::quasi_static, solver::dopri5, rtol) == rel(t_ref).epsilon(10 * rtol));
    }
}

TEST_CASE("quadrature: a tall column arresting one decay mass above the bottom") {
    // D_s 10 mm, D_o 4 mm, mu_o 0.19, alpha 3.5, M0 500 kg (4.3e5 M_x), arrest at 0.94 M_x:
    // the quadrature gave 5094.6635 s at every rtol (5095.4644 s). References: dopri5 at
    // 1e-11 and RK4 at 1e-6 (independent of the quadrature and of each other).
    scene<double> s;
    s.silo.silo_diameter = 0.01;
    s.silo.orifice_diameter = 0.004;
    s.piston_mass = 0;
    s.constants.mu_o = 0.19;
    s.constants.alpha = 3.5;
    const double m0 = 500;
    discharge_solver runner;
    const double t_dopri = time_of(runner, s, m0, model::quasi_static, solver::dopri5, 1e-11);
    CHECK(time_of(runner, s, m0, model::quasi_static, solver::rk4, 1e-6) == rel(t_dopri).epsilon(1e-6));
    for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
        CAPTURE(rtol);
        discharge_options o;
        o.chosen = model::quasi_static;
        o.method = solver::quadrature;
        o.rtol = rtol;
        const auto r = runner.solve(s, m0, o);
        CHECK(r.end == outcome::arrested);
        CHECK(r.discharge_time == rel(t_dopri).epsilon(std::max(10 * rtol, 1e-10)));
    }
    CHECK(reference_time(s, m0, false) == rel(t_dopri).epsilon(1e-10));  // long double too
}

TEST_CASE("wide random scenes: dopri5 and the quadrature within 10 rtol of two agreeing references") {
    std::mt19937_64 rng(20260917);
    discharge_solver runner;
    const int n_scenes = 150;
    int emptied = 0, arrested = 0, tall = 0;
    double worst = 0;  // largest error / rtol
    for (int k = 0; k < n_scenes; ++k) {
        const auto [s, m0] = grandis_test::random_wide_scene(rng);
        const bool op = k % 2 == 1;
        const model m = op ? model::orifice_plate : model::quasi_static;
        CAPTURE(k);
        CAPTURE(s.silo.silo_diameter);
        CAPTURE(s.silo.orifice_diameter);
        CAPTURE(s.grains.diameter);
        CAPTURE(s.piston_mass);
        CAPTURE(m0);
        CAPTURE(op);
        quadrature_solver<long double> q;
        const auto ref = q.solve(s.cast<long double>(), static_cast<long double>(m0), op, 1e-12L);
        const double t_ref = static_cast<double>(ref.discharge_time);
        if (t_ref == 0) continue;  // arrested at once (H(M0) <= 0): every solver says so (test_arrest)
        (ref.end == outcome::emptied ? emptied : arrested)++;
        if (m0 > 1e3 * head_function<double>(s).decay_mass()) ++tall;
        discharge_options o;
        o.chosen = m;
        o.method = solver::dopri5;
        o.rtol = 1e-11;
        const auto d = runner.solve(s, m0, o);
        REQUIRE(d.end == ref.end);
        REQUIRE(d.discharge_time == rel(t_ref).epsilon(1e-9));  // the two references agree
        const solver_case cases[] = {
            {solver::dopri5, 1e-5}, {solver::dopri5, 1e-8}, {solver::quadrature, 1e-6}, {solver::quadrature, 1e-10}};
        for (const auto& c : cases) {
            const std::string method_name = to_string(c.method);
            CAPTURE(method_name);
            CAPTURE(c.rtol);
            o.method = c.method;
            o.rtol = c.rtol;
            const auto r = runner.solve(s, m0, o);
            CHECK(r.end == ref.end);
            const double e = std::abs(r.discharge_time / t_ref - 1);
            worst = std::max(worst, e / std::max(c.rtol, 1e-9));
            CHECK(e <= std::max(10 * c.rtol, 1e-9));
        }
    }
    MESSAGE("emptied " << emptied << ", arrested " << arrested << ", taller than 1e3 M_x " << tall << " of "
                       << n_scenes << "; worst " << worst << " rtol");
    CHECK(emptied >= 30);
    CHECK(arrested >= 10);
    CHECK(tall >= 30);
}

TEST_CASE("extreme outflows: a right answer or a refusal naming the input, never a hang or a NaN") {
    // rho_o/rho_b log-uniform 1e-320 - 1 and g 1e-300 - 1e300 on the wide scenes: the
    // prefactor of Eq. (diff) was sqrt(g / c), c = 1/(2 (rho_o A_e)^2), which is 0 once
    // (rho_o A_e)^2 underflows (rho_o/rho_b = 1e-160: CVODE and RK4 never returned, dopri5
    // reported a NaN time). Reference: the long-double quadrature, whose exponent range
    // holds these scales (its prefactor is rho_o A_e sqrt(2 g), in long double).
    std::mt19937_64 rng(20260918);
    std::uniform_real_distribution<double> u(0, 1);
    discharge_solver runner;
    int refused = 0, answered = 0;
    for (int k = 0; k < 60; ++k) {
        auto [s, m0] = grandis_test::random_wide_scene(rng);
        s.constants.outlet_density_ratio = std::exp(std::log(1e-320) * u(rng));
        s.gravity = std::exp(std::log(1e-300) + 2 * std::log(1e300) * u(rng));
        CAPTURE(k);
        CAPTURE(s.constants.outlet_density_ratio);
        CAPTURE(s.gravity);
        CAPTURE(m0);
        const long double b = static_cast<long double>(outlet_density(s.cast<long double>())) *
                              orifice_area(s.cast<long double>());
        const long double b2 = b * b, p2 = 2 * static_cast<long double>(s.gravity) * b2;
        const bool in_range = b2 > 1e-289L && b2 < 1e289L && p2 > 1e-289L && p2 < 1e289L;
        for (auto method : {solver::quadrature, solver::cvode_bdf, solver::dopri5, solver::rk4}) {
            const std::string method_name = to_string(method);
            CAPTURE(method_name);
            discharge_options o;
            o.method = method;
            o.rtol = 1e-6;
            discharge_result r;
            try {
                r = runner.solve(s, m0, o);
            } catch (const invalid_parameter& e) {
                ++refused;
                CHECK(!e.valid_range().empty());
                if (e.parameter() == "outlet_density_ratio" || e.parameter() == "gravity") CHECK(!in_range);
                continue;
            }
            ++answered;
            REQUIRE(in_range);
            quadrature_solver<long double> q;
            const auto ref = q.solve(s.cast<long double>(), static_cast<long double>(m0), false, 1e-12L);
            CHECK(r.end == ref.end);
            CHECK(std::isfinite(r.discharge_time));
            if (ref.discharge_time == 0) CHECK(r.discharge_time == 0.0);  // arrested at once
            // 10 rtol; CVODE 100 rtol: on the quasi-static models it is the least accurate
            // solver near the bottom of a tall column (docs/reports/dynamics_numerics.md, "Random sweep").
            else CHECK(r.discharge_time == rel(static_cast<double>(ref.discharge_time))
                                               .epsilon(method == solver::cvode_bdf ? 1e-4 : 1e-5));
        }
    }
    MESSAGE(answered << " answered, " << refused << " refused");
    CHECK(refused >= 40);
    CHECK(answered >= 40);
}
