// Any balance integrated in time: discharge_solver::solve(balance, M0, options) runs a
// energy::work_energy_balance (the paper's, one extended with plus(), a final-stage
// variant) through every solver, with no scene.
//
// Checked over seeded random scenes (tests/support/random_scenes.hpp, random_balance_scene:
// D_s 10-63 mm, D_o/D_s 0.1-0.45, d = D_o/(4-20), M0 1 g-1 kg, M_p 0 (30 %) or 1 g-10 kg,
// mu_o 0.05-0.5, alpha 0.5-5, gamma 0-3, beta 0.3-1, tan(delta) 0.1-0.6):
//  * the paper's balances through the generic path give the scene path's answers, whose
//    arrest comes from another algorithm (the convexity of the paper's H, against a scan);
//  * a researcher's term (a base friction of strength f in 0-0.9 of the column's own
//    head, so that a part of the scenes arrests): M(t) of CVODE BDF and Adams, dopri5, RK4
//    and the automatic choice on a 25-point grid equals the tanh-sinh quadrature of the
//    balance's own Q(M), t(M) = int dM / Q, inverted (within 50 rtol of M0; the times
//    within 20 rtol, CVODE's arrests within 500); the outcome and the arrest mass too,
//    and the arrest mass is a zero of H with H > 0 on a 4000-point scan above it;
//  * the same term in the inertial balance: dopri5 and CVODE BDF agree, and the discharge
//    time tends to the orifice-plate balance's from above (the lag of the inertia);
//  * the flat-base variant (final stage) empties with Q_end = its own Q(0).
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <grandis/dynamics/discharge.hpp>
#include <grandis/energy/final_stage.hpp>

using namespace grandis;
using namespace grandis::dynamics;
using grandis_test::rel;

namespace {

// A dissipation term grandis does not ship (examples/snippets/custom_term.cpp): a head
// loss k sigma^0_zz at the base (k in m/Pa).
template <class T>
struct base_friction {
    static constexpr std::string_view name = "base_friction";
    T head_per_stress;
    mass_jet<T> head(const column_point<T>& c) const { return T(-head_per_stress) * c.base_sigma_zz(); }
};

#ifdef GRANDIS_SANITIZE_BUILD
constexpr int scenes = 6;
#else
constexpr int scenes = 40;
#endif

// k such that the extra head is f times the hydrostatic head sigma_zz / (rho_b g).
double head_per_stress(const scene<double>& s, double f) { return f / (bulk_density(s) * s.gravity); }

// a and b agree to eps relatively (both 0: a column that never flows, or an empty silo).
bool close(double a, double b, double eps) { return a == b || std::abs(a - b) <= eps * std::max(std::abs(a), std::abs(b)); }

}  // namespace

TEST_CASE("the paper's balances through solve(balance) give the scene's models: time, outcome and arrest") {
    std::mt19937_64 rng(20261224);
    discharge_solver solver;
    int arrested = 0;
    for (int n = 0; n < scenes; ++n) {
        const auto draw = grandis_test::random_balance_scene(rng);
        CAPTURE(n);
        CAPTURE(draw.mass);
        discharge_options o;
        o.rtol = 1e-8;
        o.method = solver::quadrature;
        o.chosen = model::quasi_static;
        const auto by_scene = solver.solve(draw.s, draw.mass, o);
        const auto by_balance = solver.solve(energy::make_quasi_static_balance(draw.s), draw.mass, o);
        CHECK(by_balance.used == model::quasi_static);
        CHECK(by_balance.end == by_scene.end);
        CHECK(close(by_balance.discharge_time, by_scene.discharge_time, 1e-9));
        CHECK(std::abs(by_balance.mass_left - by_scene.mass_left) <= 1e-12 * draw.mass);
        if (by_scene.end == outcome::arrested) ++arrested;
        // The inertial balance: dopri5 (generic) against the scene's inertial model (its default)
        o.method = solver::dopri5;
        o.chosen = model::inertial;
        const auto in_scene = solver.solve(draw.s, draw.mass, o);
        const auto in_balance = solver.solve(energy::make_inertial_balance(draw.s), draw.mass, o);
        CHECK(in_balance.used == model::inertial);
        CHECK(in_balance.end == in_scene.end);
        CHECK(close(in_balance.discharge_time, in_scene.discharge_time, 10 * o.rtol));
    }
    MESSAGE(arrested << " of " << scenes << " paper's scenes arrest");
}

TEST_CASE("a researcher's term: M(t) from every solver is the quadrature of the balance's own Q(M)") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    discharge_solver solver;
    int arrested = 0, emptied = 0;
    double worst_mass = 0, worst_time = 0;
    for (int n = 0; n < scenes; ++n) {
        const auto draw = grandis_test::random_balance_scene(rng);
        const double f = 0.9 * u(rng);
        const auto balance = energy::make_quasi_static_balance(draw.s).plus(base_friction<double>{head_per_stress(draw.s, f)});
        CAPTURE(n);
        CAPTURE(f);
        CAPTURE(draw.mass);
        CAPTURE(draw.s.piston_mass);
        if (!(balance.head(draw.mass).value > 0)) continue;  // no flow at M0 (checked below)
        discharge_options q;
        q.method = solver::quadrature;
        q.rtol = 1e-10;
        const auto ref0 = solver.solve(balance, draw.mass, q);
        REQUIRE(ref0.discharge_time > 0);
        std::vector<double> grid;
        for (int i = 0; i <= 24; ++i) grid.push_back(ref0.discharge_time * (i / 24.0) * 1.02);  // a little past the end
        q.grid = grid;
        const auto ref = solver.solve(balance, draw.mass, q);
        (ref.end == outcome::arrested ? arrested : emptied) += 1;
        if (ref.end == outcome::arrested) {
            // The arrest mass is a zero of H, with H > 0 on a fine scan above it.
            const double ma = ref.mass_left;
            CHECK(ma > 0);
            const double h_scale = balance.head_magnitude(draw.mass);
            CHECK(std::abs(balance.head(ma).value) <= 1e-9 * h_scale);
            for (int k = 1; k <= 4000; ++k) {
                const double m = ma + (draw.mass - ma) * k / 4000.0;
                if (!(balance.head(m).value > 0)) {
                    FAIL_CHECK("H <= 0 at " << m << " kg above the arrest at " << ma << " kg");
                    break;
                }
            }
        }
        for (auto [method, rtol] : {std::pair{solver::cvode_bdf, 1e-8}, std::pair{solver::cvode_adams, 1e-8},
                                    std::pair{solver::dopri5, 1e-8}, std::pair{solver::rk4, 1e-6},
                                    std::pair{solver::automatic, 1e-8}}) {
            const std::string name = to_string(method);
            CAPTURE(name);
            discharge_options o;
            o.method = method;
            o.rtol = rtol;
            o.grid = grid;
            const auto r = solver.solve(balance, draw.mass, o);
            CHECK(r.end == ref.end);
            // CVODE's time to an arrest is its least accurate case (docs/reports/dynamics_numerics.md,
            // "Random sweep"): measured up to 180 rtol here, against 20 for the others.
            const bool cvode = method == solver::cvode_bdf || method == solver::cvode_adams;
            const double time_tol = cvode && ref.end == outcome::arrested ? 500 * rtol : 20 * rtol;
            CHECK(r.discharge_time == rel(ref.discharge_time).epsilon(time_tol));
            CHECK(std::abs(r.mass_left - ref.mass_left) <= 20 * rtol * draw.mass);
            worst_time = std::max(worst_time, std::abs(r.discharge_time / ref.discharge_time - 1) / rtol);
            for (std::size_t i = 0; i < grid.size(); ++i) {
                const double e = std::abs(r.mass[i] - ref.mass[i]) / draw.mass;
                worst_mass = std::max(worst_mass, e / rtol);
                CHECK(e <= 50 * rtol);
            }
        }
    }
    MESSAGE(emptied << " emptied, " << arrested << " arrested; worst error: time " << worst_time << " rtol, M(t) "
                    << worst_mass << " rtol of M0");
    CHECK(arrested >= scenes / 10);  // the range of f makes both outcomes (measured: 8 and 10 of 40)
    CHECK(emptied >= scenes / 8);
}

TEST_CASE("a researcher's term in the inertial balance: dopri5 and BDF agree, and the inertia only delays") {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    discharge_solver solver;
    int compared = 0;
    for (int n = 0; n < scenes; ++n) {
        const auto draw = grandis_test::random_balance_scene(rng);
        const double f = 0.5 * u(rng);
        const base_friction<double> term{head_per_stress(draw.s, f)};
        const auto inertial = energy::make_inertial_balance(draw.s).plus(term);
        const auto plate = energy::make_orifice_plate_balance(draw.s, stress::make_walters(draw.s)).plus(term);
        CAPTURE(n);
        CAPTURE(f);
        if (!(plate.head(draw.mass).value > 0)) continue;
        discharge_options o;
        o.rtol = 1e-8;
        o.method = solver::quadrature;
        const auto steady = solver.solve(plate, draw.mass, o);
        if (steady.end != outcome::emptied) continue;  // the models differ on whether an arrest holds
        o.method = solver::dopri5;
        o.from = start::rest;
        const auto a = solver.solve(inertial, draw.mass, o);
        o.method = solver::cvode_bdf;
        const auto b = solver.solve(inertial, draw.mass, o);
        CHECK(a.end == outcome::emptied);
        CHECK(b.discharge_time == rel(a.discharge_time).epsilon(10 * o.rtol));
        // From rest, the inertial column lags its steady (orifice-plate) rate: it takes longer,
        // by the start-up and the lag (model_error_estimates), a few per cent at most here.
        CHECK(a.discharge_time >= steady.discharge_time * (1 - 1e-7));
        CHECK(a.discharge_time <= steady.discharge_time * 1.2);
        ++compared;
    }
    CHECK(compared >= scenes / 3);  // measured: 16 of 40 (the rest arrest or never flow)
}

TEST_CASE("the flat-base variant (final stage) integrates in time: Q_end is its own Q(0)") {
    scene<double> s;  // the paper's silo
    const auto w = stress::make_walters(s);
    const auto flat = energy::make_flat_base_balance(s, w, 1.0, 0.01);
    discharge_solver solver;
    discharge_options o;
    o.rtol = 1e-9;
    o.method = solver::quadrature;
    const auto q = solver.solve(flat, 0.1, o);
    o.method = solver::dopri5;
    const auto d = solver.solve(flat, 0.1, o);
    REQUIRE(q.end == outcome::emptied);
    CHECK(d.end == outcome::emptied);
    CHECK(d.discharge_time == rel(q.discharge_time).epsilon(1e-7));
    CHECK(q.flow_rate_end == rel(flat.flow_rate(0.0)).epsilon(1e-12));
    CHECK(d.flow_rate_end == rel(flat.flow_rate(0.0)).epsilon(1e-6));
    // The flat base slows the end: longer than the paper's balance.
    const auto paper = solver.solve(energy::make_quasi_static_balance(s, w), 0.1, o);
    CHECK(d.discharge_time > paper.discharge_time);
}

namespace {
// A head of constant value (m): a drive (> 0) or a loss (< 0) whatever the column; NaN for
// a term with a mistake in it.
struct constant_head {
    static constexpr std::string_view name = "constant_head";
    double value;
    mass_jet<double> head(const column_point<double>&) const { return {value, 0, 0}; }
};
}  // namespace

TEST_CASE("solve(balance) says where its model or its numerics break down") {
    scene<double> s;  // the paper's silo
    s.piston_mass = 0;
    discharge_solver solver;
    discharge_options o;
    o.rtol = 1e-8;
    const auto b = energy::make_quasi_static_balance(s);
    // A term whose head is NaN is a mistake, not a column that does not flow.
    try {
        solver.solve(b.plus(constant_head{std::nan("")}), 0.5, o);
        FAIL("a NaN head was accepted");
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "head");
    }
    // An inertial balance with H(0) > 0 and no inertia at M = 0 has a singular end that
    // the closed-form tail (M ~ tau^2) does not describe: refused, naming the head there.
    const double h0 = 0.01;
    try {
        solver.solve(energy::make_inertial_balance(s).plus(constant_head{h0}), 0.5, o);
        FAIL("an inertial balance with H(0) > 0 and no piston was accepted");
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "head at M = 0");
        CHECK(e.value() == rel(h0).epsilon(1e-12));
    }
    // The same drive in the first-order balance is regular: it empties at Q(0) = p sqrt(H(0)).
    const auto driven = b.plus(constant_head{h0});
    const auto r = solver.solve(driven, 0.5, o);
    CHECK(r.end == outcome::emptied);
    CHECK(r.flow_rate_end == rel(driven.flow_rate(0.0)).epsilon(1e-6));
}

TEST_CASE("solve(balance) refuses what does not apply, naming it") {
    scene<double> s;
    const auto b = energy::make_quasi_static_balance(s);
    discharge_solver solver;
    discharge_options o;
    CHECK_THROWS_AS(solver.solve(b, -1.0, o), invalid_parameter);
    try {
        solver.solve(b, -1.0, o);
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "initial_mass");
    }
    o.rtol = 0.5;
    CHECK_THROWS_AS(solver.solve(b, 0.1, o), invalid_parameter);
    o.rtol = 1e-6;
    o.closure = flow::hagen_closure(0.3, 0.6);
    CHECK_THROWS_AS(solver.solve(b, 0.1, o), std::invalid_argument);
    o.closure.reset();
    o.method = solver::quadrature;
    CHECK_THROWS_AS(solver.solve(energy::make_inertial_balance(s), 0.1, o), std::invalid_argument);
    // A column that cannot flow at M0 (H <= 0) is arrested at once, not an error.
    const auto stuck = b.plus(base_friction<double>{head_per_stress(s, 50.0)});
    o.method = solver::automatic;
    const auto r = solver.solve(stuck, 0.1, o);
    CHECK(r.end == outcome::arrested);
    CHECK(r.discharge_time == 0);
    CHECK(r.mass_left == 0.1);
}
