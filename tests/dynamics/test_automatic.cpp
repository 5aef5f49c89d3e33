// solver::automatic, the default: the quadrature for the separable models, dopri5 for the
// inertial model where it is not stiff, CVODE BDF where it is, each falling back on the
// other; and model::automatic on it, whose total error (model and numerics) stays within
// rtol. References are independent of the solver that ran: the long-double quadrature for
// the separable models, for the inertial model the other explicit or implicit method at a
// tight tolerance.
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

double long_double_quadrature(const scene<double>& s, double m0, bool orifice_plate) {
    quadrature_solver<long double> q;
    return static_cast<double>(q.solve(s.cast<long double>(), static_cast<long double>(m0), orifice_plate, 1e-12L)
                                   .discharge_time);
}

/// dopri5's stability-bound step count of the inertial model at rtol (its stop mass).
double stability_steps(const scene<double>& s, double m0, start from, double rtol) {
    inertial_system sys(s, m0, from);
    const double mx = sys.head().decay_mass();
    const double depth = std::isfinite(mx) ? std::min(1.0, mx / m0) : 1.0;
    sys.set_stop_mass_fraction(0.1 * std::pow(rtol, 2.0 / 3.0) * depth);
    return discharge_solver::stability_steps(sys, s.piston_mass);
}

/// The inertial discharge time to ~1e-10: dopri5 at 1e-11 where it is cheap (under 2e5
/// stability-bound steps), else CVODE BDF at 1e-11 or 1e-10; none if all fail.
std::optional<double> inertial_reference(discharge_solver& runner, const scene<double>& s, double m0, start from,
                                         solver avoid) {
    discharge_options o;
    o.chosen = model::inertial;
    o.from = from;
    const bool dopri5_cheap = stability_steps(s, m0, from, 1e-11) < 2e5;
    const solver order[2] = {dopri5_cheap && avoid != solver::dopri5 ? solver::dopri5 : solver::cvode_bdf,
                             dopri5_cheap && avoid != solver::dopri5 ? solver::cvode_bdf : solver::dopri5};
    for (const solver m : order) {
        if (m == solver::dopri5 && !dopri5_cheap) continue;
        for (const double rtol : {1e-11, 1e-10}) {
            o.method = m;
            o.rtol = rtol;
            try {
                return runner.solve(s, m0, o).discharge_time;
            } catch (const solver_failure&) {
            }
        }
    }
    return std::nullopt;
}

scene<double> overflow_scene() {
    // `--model auto --rtol 1e-3` on it picked quasi-static with CVODE BDF at rtol 1e-4 and
    // returned 274.81 s, 2.75 % off, with a model estimate of 9e-5.
    scene<double> s;
    s.silo.silo_diameter = 0.8658127409531028;
    s.silo.orifice_diameter = 0.1511373317884847;
    s.grains.diameter = 0.00029973427305064255;
    s.grains.material_density = 1043.5285792600166;
    s.grains.packing_fraction = 0.5872166159095705;
    s.piston_mass = 0;
    s.constants.mu_o = 0.16181964522745174;
    s.constants.alpha = 3.70744214108156;
    return s;
}

}  // namespace

TEST_CASE("solver::automatic is the default and is named auto") {
    CHECK(discharge_options{}.method == solver::automatic);
    CHECK(std::string(to_string(solver::automatic)) == "auto");
    discharge_options o;
    o.method = static_cast<solver>(6);
    CHECK_THROWS_AS(solve_discharge(scene<double>{}, 0.5, o), invalid_parameter);
}

TEST_CASE("solver::automatic: the quadrature for the separable models, dopri5 or BDF for the inertial one") {
    discharge_solver runner;
    const scene<double> s;  // the paper's silo, M_p = 6 kg
    for (const model m : {model::quasi_static, model::orifice_plate}) {
        discharge_options o;
        o.chosen = m;
        o.rtol = 1e-8;
        const auto r = runner.solve(s, 1.0, o);
        CHECK(r.method == solver::quadrature);
        CHECK(r.used == m);
        CHECK(r.discharge_time == rel(long_double_quadrature(s, 1.0, m == model::orifice_plate)).epsilon(1e-10));
    }
    // Forced, Ds/Do = 5: not stiff (dopri5, ~1000 steps at 1e-8, cheaper than BDF).
    discharge_options o;
    o.chosen = model::inertial;
    o.rtol = 1e-8;
    CHECK(stability_steps(s, 1.0, start::rest, 1e-8) < discharge_solver::stiff_steps);
    const auto forced = runner.solve(s, 1.0, o);
    CHECK(forced.method == solver::dopri5);
    o.method = solver::cvode_bdf;
    o.rtol = 1e-11;
    const double t_forced = runner.solve(s, 1.0, o).discharge_time;
    CHECK(forced.discharge_time == rel(t_forced).epsilon(1e-7));
    // Free, Ds/Do = 5, M0 = 0.2 kg: stiff at its singular end (dopri5 1e6 evaluations at
    // 1e-6, BDF 670): the prediction says so and BDF solves it.
    scene<double> free = s;
    free.piston_mass = 0;
    const double predicted = stability_steps(free, 0.2, start::rest, 1e-6);
    CHECK(predicted > 100 * discharge_solver::stiff_steps);
    o.method = solver::automatic;
    o.rtol = 1e-6;
    const auto stiff = runner.solve(free, 0.2, o);
    CHECK(stiff.method == solver::cvode_bdf);
    o.method = solver::dopri5;
    const auto explicit_run = runner.solve(free, 0.2, o);
    CHECK(stiff.discharge_time == rel(explicit_run.discharge_time).epsilon(1e-5));
    // The prediction is dopri5's step count where stability bounds the step.
    CHECK(static_cast<double>(explicit_run.steps) == rel(predicted).epsilon(0.5));
    // model::automatic with solver quadrature on a scene that needs the inertial model.
    o.chosen = model::automatic;
    o.method = solver::quadrature;
    o.rtol = 1e-6;
    const auto a = runner.solve(s, 1.0, o);
    CHECK(a.used == model::inertial);
    CHECK(a.method == solver::dopri5);
}

TEST_CASE("model::automatic bounds model and numerical error together: the 274.81 s scene") {
    const scene<double> s = overflow_scene();
    const double m0 = 1366.5488248607674;
    discharge_solver runner;
    // The quasi-static time, independently: long-double quadrature, dopri5 at 1e-11.
    const double t_qs = 267.447198;
    CHECK(long_double_quadrature(s, m0, false) == rel(t_qs).epsilon(1e-8));
    discharge_options q;
    q.chosen = model::quasi_static;
    q.method = solver::dopri5;
    q.rtol = 1e-11;
    CHECK(runner.solve(s, m0, q).discharge_time == rel(t_qs).epsilon(1e-8));
    // The inertial time (the truth model::automatic aims at) lies within the estimate.
    const auto t_in = inertial_reference(runner, s, m0, start::rest, solver::automatic);
    REQUIRE(t_in);
    for (const double rtol : {1e-3, 1e-4, 1e-6, 1e-8}) {
        CAPTURE(rtol);
        discharge_options o;
        o.chosen = model::automatic;
        o.rtol = rtol;
        const auto r = runner.solve(s, m0, o);
        CHECK(r.discharge_time == rel(*t_in).epsilon(rtol));
        if (r.used != model::inertial) {
            CHECK(r.method == solver::quadrature);
            CHECK(r.discharge_time == rel(r.used == model::quasi_static ? t_qs : t_qs / orifice_plate_factor(s))
                                          .epsilon(1e-9));
            CHECK(std::abs(*t_in / t_qs - 1) <= 1.01 * r.model_error_estimate + 1e-9);
        }
        if (rtol == 1e-3) {
            CHECK(r.used == model::quasi_static);
            CHECK(r.discharge_time == rel(t_qs).epsilon(rtol));
        }
    }
}

TEST_CASE("solver::automatic falls back on dopri5 where CVODE BDF fails") {
    // BDF at rtol 1e-11 fails near t = 494.5 s (CV_ERR_FAILURE) on this free inertial
    // discharge from rest; stiff by the prediction, so BDF runs first, then dopri5.
    scene<double> s;
    s.silo.silo_diameter = 0.07354439621179693;
    s.silo.orifice_diameter = 0.007540164387943936;
    s.grains.diameter = 0.0008071283092041375;
    s.grains.material_density = 1175.1643621600306;
    s.grains.packing_fraction = 0.5513036349025309;
    s.piston_mass = 0;
    const double m0 = 1.6099419706602938;
    discharge_solver runner;
    discharge_options o;
    o.chosen = model::inertial;
    o.from = start::rest;
    o.rtol = 1e-11;
    o.method = solver::cvode_bdf;
    CHECK_THROWS_AS(runner.solve(s, m0, o), solver_failure);
    o.method = solver::automatic;
    const auto r = runner.solve(s, m0, o);
    CHECK(r.method == solver::dopri5);
    CHECK(r.end == outcome::emptied);
    o.method = solver::cvode_bdf;
    o.rtol = 1e-10;
    CHECK(r.discharge_time == rel(runner.solve(s, m0, o).discharge_time).epsilon(1e-9));
    CHECK(r.discharge_time == rel(571.5326835).epsilon(1e-9));
}

TEST_CASE("wide random scenes: solver::automatic within 10 rtol of an independent reference, every model") {
    std::mt19937_64 rng(20260921);
    std::uniform_int_distribution<int> pick(0, 2);
    discharge_solver runner;
#ifdef GRANDIS_SANITIZE_BUILD
    const int n_scenes = 24;
#else
    const int n_scenes = 120;
#endif
    int solved = 0, unreferenced = 0, failed = 0, dopri5_runs = 0, bdf_runs = 0;
    double worst = 0;  // largest error / rtol
    for (int k = 0; k < n_scenes; ++k) {
        const auto [s, m0] = grandis_test::random_wide_scene(rng);
        const double rtol = std::array{1e-4, 1e-6, 1e-8}[static_cast<std::size_t>(pick(rng))];
        const start from = k % 2 == 0 ? start::rest : start::quasi_static;
        CAPTURE(k);
        CAPTURE(s.silo.silo_diameter);
        CAPTURE(s.silo.orifice_diameter);
        CAPTURE(s.piston_mass);
        CAPTURE(m0);
        CAPTURE(rtol);
        std::optional<double> t_inertial;
        bool inertial_tried = false;
        for (const model m : {model::quasi_static, model::orifice_plate, model::inertial, model::automatic}) {
            const std::string model_name = to_string(m);
            CAPTURE(model_name);
            discharge_options o;
            o.chosen = m;
            o.rtol = rtol;
            o.from = from;
            discharge_result r;
            try {
                r = runner.solve(s, m0, o);
            } catch (const solver_failure& e) {
                ++failed;  // every solver of the path failed: worded, counted below
                MESSAGE("auto failed: " << e.what());
                continue;
            }
            CHECK(r.method != solver::automatic);
            if (r.used == model::inertial) (r.method == solver::dopri5 ? dopri5_runs : bdf_runs)++;
            else CHECK(r.method == solver::quadrature);
            std::optional<double> t_ref;
            if (m == model::quasi_static || m == model::orifice_plate) {
                t_ref = long_double_quadrature(s, m0, m == model::orifice_plate);
            } else {
                if (!inertial_tried) t_inertial = inertial_reference(runner, s, m0, from, r.method);
                inertial_tried = true;
                t_ref = t_inertial;
            }
            if (!t_ref) {
                ++unreferenced;
                continue;
            }
            ++solved;
            if (*t_ref == 0) {
                CHECK(r.discharge_time == 0.0);  // arrested at once
                continue;
            }
            const double e = std::abs(r.discharge_time / *t_ref - 1);
            worst = std::max(worst, e / rtol);
            CHECK(e <= 10 * rtol);
        }
    }
    MESSAGE(solved << " solves referenced, " << unreferenced << " without a reference, " << failed
                   << " failures; inertial on dopri5 " << dopri5_runs << ", on BDF " << bdf_runs << "; worst " << worst
                   << " rtol");
    CHECK(failed <= n_scenes / 50);
    CHECK(unreferenced <= n_scenes / 20);
    CHECK(dopri5_runs >= n_scenes / 10);
    CHECK(bdf_runs >= n_scenes / 10);
}
