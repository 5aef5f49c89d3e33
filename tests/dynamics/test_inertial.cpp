// The inertial model: the independent reference cases, the automatic model choice on
// both sides of its boundary, tolerance proportionality, stiffness (counted in
// right-hand-side evaluations), the singular end point and arrests.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

scene<double> make_scene(double ds, double d0, double mp) {
    scene<double> s;
    s.silo.silo_diameter = ds;
    s.silo.orifice_diameter = d0;
    s.piston_mass = mp;
    return s;
}

double time_of(discharge_solver& ds, const scene<double>& s, double m0, model m, start from, double rtol = 1e-10,
               solver method = solver::cvode_bdf) {
    discharge_options o;
    o.chosen = m;
    o.from = from;
    o.rtol = rtol;
    o.method = m == model::inertial ? method : solver::quadrature;
    const auto r = ds.solve(s, m0, o);
    REQUIRE(r.end == outcome::emptied);
    return r.discharge_time;
}

} // namespace

TEST_CASE("independent reference cases: inertial vs quasi-static discharge times") {
    discharge_solver solver;
    // Ds = 60 mm, Do = 6 mm, Mp = 20 kg, M0 = 0.5 kg: 0.08 %.
    auto s1 = make_scene(0.06, 0.006, 20);
    const double d1 = time_of(solver, s1, 0.5, model::inertial, start::rest) /
                          time_of(solver, s1, 0.5, model::quasi_static, start::rest) - 1;
    CHECK(d1 > 0.0007);
    CHECK(d1 < 0.0009);
    // Ds = 10 mm, Do = 5 mm, Mp = 0.5 kg, M0 = 0.01 kg: more than 50 %.
    auto s2 = make_scene(0.01, 0.005, 0.5);
    const double d2 = time_of(solver, s2, 0.01, model::inertial, start::rest) /
                          time_of(solver, s2, 0.01, model::quasi_static, start::rest) - 1;
    CHECK(d2 > 0.5);
}

TEST_CASE("the error estimate from the scene's numbers tracks the inertial model") {
    discharge_solver solver;
    struct sc { double ds, d0, mp, m0; };
    for (const sc c : {sc{0.03, 0.006, 6, 1.0}, sc{0.06, 0.006, 20, 0.5}, sc{0.03, 0.006, 0, 1.0}, sc{0.02, 0.006, 2, 0.3}}) {
        for (auto from : {start::rest, start::quasi_static}) {
            const auto s = make_scene(c.ds, c.d0, c.mp);
            const auto e = solver.estimate_model_errors(s, c.m0, from);
            CAPTURE(c.ds);
            CAPTURE(c.mp);
            CAPTURE(static_cast<int>(from));
            REQUIRE(e.relaxation_rate_start * e.discharge_time > 100);  // the perturbative regime
            const double t_op = time_of(solver, s, c.m0, model::orifice_plate, from);
            const double t_qs = time_of(solver, s, c.m0, model::quasi_static, from);
            const double t_in = time_of(solver, s, c.m0, model::inertial, from);
            CHECK(e.quasi_static_vs_orifice_plate == rel(t_qs / t_op - 1).epsilon(1e-6));
            const double actual = std::abs(t_in / t_op - 1);
            if (actual > 1e-6) {
                CHECK(e.orifice_plate_vs_inertial == rel(actual).epsilon(0.1));
            } else {
                CHECK(e.orifice_plate_vs_inertial < 3e-6);
            }
        }
    }
}

TEST_CASE("model::automatic on both sides of its boundaries") {
    discharge_solver solver;
    auto pick = [&](const scene<double>& s, double m0, start from, double rtol) {
        discharge_options o;
        o.chosen = model::automatic;
        o.from = from;
        o.rtol = rtol;
        return solver.solve(s, m0, o);
    };
    {   // Forced, from rest: the inertial correction is 1.87e-3.
        const auto s = make_scene(0.03, 0.006, 6);
        const double t_in = time_of(solver, s, 1.0, model::inertial, start::rest);
        const auto loose = pick(s, 1.0, start::rest, 3e-3);
        CHECK(loose.used == model::quasi_static);
        CHECK(loose.model_error_estimate > 1e-3);
        CHECK(loose.model_error_estimate < 3e-3);
        CHECK(std::abs(loose.discharge_time / t_in - 1) < 3e-3);  // the estimate holds
        const auto tight = pick(s, 1.0, start::rest, 1e-3);
        CHECK(tight.used == model::inertial);
        CHECK(tight.discharge_time == rel(t_in).epsilon(1e-3));
        CHECK(std::abs(loose.discharge_time / t_in - 1) > 1e-3);  // the cheap model would fail
    }
    {   // Free discharge started on the steady rate: only the orifice-plate factor matters.
        const auto s = make_scene(0.03, 0.006, 0);
        const double t_in = time_of(solver, s, 1.0, model::inertial, start::quasi_static);
        const auto loose = pick(s, 1.0, start::quasi_static, 5e-5);
        CHECK(loose.used == model::quasi_static);
        CHECK(std::abs(loose.discharge_time / t_in - 1) < 5e-5);
        const auto tight = pick(s, 1.0, start::quasi_static, 5e-6);
        CHECK(tight.used == model::orifice_plate);
        CHECK(std::abs(tight.discharge_time / t_in - 1) < 5e-6);
        CHECK(std::abs(loose.discharge_time / t_in - 1) > 5e-6);
    }
    // The narrow, light case: inertia dominates at any sensible tolerance.
    CHECK(pick(make_scene(0.01, 0.005, 0.5), 0.01, start::rest, 1e-2).used == model::inertial);
    // An arrest has no first-order estimate: the inertial model decides.
    auto f = make_scene(0.03, 0.006, 6);
    f.constants.mu_o = 0.1;
    f.constants.gamma = 12;
    CHECK(pick(f, 10.0, start::rest, 1e-2).used == model::inertial);
}

TEST_CASE("inertial tolerance proportionality against a tight reference") {
    discharge_solver solver;
    struct sc { double ds, mp, m0; };
    for (const sc c : {sc{0.03, 6, 1.0}, sc{0.03, 0, 0.2}}) {
        for (auto from : {start::rest, start::quasi_static}) {
            const auto s = make_scene(c.ds, 0.006, c.mp);
            discharge_options o;
            o.chosen = model::inertial;
            o.from = from;
            o.rtol = 1e-11;
            const auto ref0 = solver.solve(s, c.m0, o);
            REQUIRE(ref0.end == outcome::emptied);
            for (int i = 0; i <= 40; ++i) o.grid.push_back(0.98 * ref0.discharge_time * i / 40);
            const auto ref = solver.solve(s, c.m0, o);
            for (auto method : {solver::cvode_bdf, solver::cvode_adams}) {
                for (double rtol : {1e-4, 1e-6, 1e-8}) {
                    o.method = method;
                    o.rtol = rtol;
                    const auto r = solver.solve(s, c.m0, o);
                    CAPTURE(c.mp);
                    CAPTURE(static_cast<int>(from));
                    CAPTURE(to_string(method));
                    CAPTURE(rtol);
                    REQUIRE(r.end == outcome::emptied);
                    CHECK(std::abs(r.discharge_time / ref.discharge_time - 1) <= 10 * rtol);
                    double em = 0;
                    for (std::size_t k = 0; k < r.mass.size(); ++k)
                        em = std::max(em, std::abs(r.mass[k] - ref.mass[k]) / c.m0);
                    CHECK(em <= 10 * rtol);
                }
            }
            o.method = solver::cvode_bdf;
        }
    }
}

TEST_CASE("stiffness: a wide silo costs explicit methods many times BDF's evaluations") {
    // Ds/Do = 10: the relaxation rate times the discharge time is ~1e4.
    discharge_solver solver;
    const auto s = make_scene(0.06, 0.006, 6);
    const double m0 = 0.2;
    discharge_options o;
    o.chosen = model::inertial;
    o.from = start::quasi_static;
    o.rtol = 1e-11;
    const auto ref = solver.solve(s, m0, o);
    const auto e = solver.estimate_model_errors(s, m0, start::quasi_static);
    CHECK(e.relaxation_rate_start * e.discharge_time > 1e3);
    o.rtol = 1e-6;
    o.method = solver::cvode_bdf;
    const auto bdf = solver.solve(s, m0, o);
    o.method = solver::dopri5;
    const auto dp = solver.solve(s, m0, o);
    CHECK(std::abs(bdf.discharge_time / ref.discharge_time - 1) <= 10 * o.rtol);
    CHECK(std::abs(dp.discharge_time / ref.discharge_time - 1) <= 10 * o.rtol);
    CHECK(dp.rhs_evaluations > 20 * bdf.rhs_evaluations);
    // RK4 at the step its accuracy alone would suggest is unstable: it refuses, and says why.
    o.method = solver::rk4;
    CHECK_THROWS_WITH_AS(solver.solve(s, m0, o), doctest::Contains("stability limit"), solver_failure);
    // A step that makes Q overshoot through zero where H > 0 would look like an arrest (or,
    // seen before this check, an 'emptied' 84 % too early): it is refused too.
    {
        discharge_options w;
        w.chosen = model::inertial;
        w.method = solver::rk4;
        w.rtol = 1e-3;
        CHECK_THROWS_WITH_AS(solver.solve(make_scene(0.03, 0.006, 6), 1.0, w), doctest::Contains("unstable"),
                             solver_failure);
    }
    // Below the stability limit it works, at the price of many evaluations.
    o.rk4_step = 0.005;
    const auto rk = solver.solve(s, m0, o);
    CHECK(std::abs(rk.discharge_time / ref.discharge_time - 1) <= 10 * o.rtol);
    CHECK(rk.rhs_evaluations > 20 * bdf.rhs_evaluations);
}

TEST_CASE("the singular end of the inertial free discharge ends cleanly") {
    discharge_solver solver;
    const auto s = make_scene(0.012, 0.006, 0.0);  // narrow: dopri5 stays affordable
    const double m0 = 0.02;
    discharge_options o;
    o.chosen = model::inertial;
    o.rtol = 1e-8;
    const auto ref0 = solver.solve(s, m0, o);
    for (int i = 0; i <= 60; ++i) o.grid.push_back(1.02 * ref0.discharge_time * i / 60);
    for (auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5}) {
        o.method = method;
        const auto r = solver.solve(s, m0, o);
        CAPTURE(to_string(method));
        CHECK(r.end == outcome::emptied);
        CHECK(r.mass_left == 0.0);
        CHECK(r.flow_rate_end == 0.0);
        CHECK(r.discharge_time == rel(ref0.discharge_time).epsilon(1e-6));
        for (std::size_t k = 0; k < r.mass.size(); ++k) {
            CHECK(r.mass[k] >= 0);
            CHECK(std::isfinite(r.flow_rate[k]));
            if (k > 0) CHECK(r.mass[k] <= r.mass[k - 1] * (1 + 1e-12));
        }
        CHECK(r.mass.back() == 0.0);
    }
}

TEST_CASE("inertial arrests: at once, and after flowing (past the quasi-static arrest)") {
    discharge_solver solver;
    scene<double> s;
    s.constants.mu_o = 0.5;
    discharge_options o;
    o.chosen = model::inertial;
    o.rtol = 1e-8;
    for (auto from : {start::rest, start::quasi_static}) {
        o.from = from;
        const auto r = solver.solve(s, 2.0, o);
        CHECK(r.end == outcome::arrested);
        CHECK(r.mass_left == 2.0);
        CHECK(r.discharge_time == 0.0);
    }
    auto f = make_scene(0.03, 0.006, 6);
    f.constants.mu_o = 0.1;
    f.constants.gamma = 12;
    quadrature_solver<double> q;
    const auto qs = q.solve(f, 10.0, false);
    REQUIRE(qs.end == outcome::arrested);
    for (auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5}) {
        o.method = method;
        o.from = start::rest;
        const auto r = solver.solve(f, 10.0, o);
        CAPTURE(to_string(method));
        CHECK(r.end == outcome::arrested);
        CHECK(std::isfinite(r.discharge_time));
        CHECK(r.mass_left > 0);
        CHECK(r.mass_left <= qs.mass_left * (1 + 1e-9));  // momentum carries it a little further
        CHECK(r.mass_left > 0.5 * qs.mass_left);
    }
}
