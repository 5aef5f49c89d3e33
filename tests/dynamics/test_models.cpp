// The model layer: H and its derivatives, the orifice-plate factor, and the energy
// balance of each model checked against the independent power terms of energy/.
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <grandis/dynamics/discharge.hpp>
#include <grandis/dynamics/models.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/flow/asymptotic.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/quasi_static.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {
scene<double> forced(double mp) {
    scene<double> s;
    s.piston_mass = mp;
    return s;
}
} // namespace

TEST_CASE("head_function equals flow::quasi_static_model::head, and its derivatives are right") {
    for (double mp : {0.0, 0.5, 6.0, 40.0}) {
        const auto s = forced(mp);
        const head_function<double> h(s);
        const flow::quasi_static_model<double> lead(s);
        const head_function<long double> hl(s.cast<long double>());
        for (double m : {1e-9, 1e-3, 0.05, 0.3, 1.0, 3.0}) {
            const auto v = h(m);
            CHECK(v.head == rel(lead.head(m)).epsilon(1e-12).scale(1e-12));
            // Central differences in long double: step ~ eps^(1/3) M.
            const long double dm = 1e-5L * (m + 0.01L);
            const long double lm = m;
            const long double d1 = (hl.head(lm + dm) - hl.head(lm - dm)) / (2 * dm);
            const long double d2 = (hl.head(lm + dm) - 2 * hl.head(lm) + hl.head(lm - dm)) / (dm * dm);
            CHECK(v.slope == rel(static_cast<double>(d1)).epsilon(1e-8));
            // For a tall column H'' ~ e^{-4Bz/D_s} is far below the difference quotient's noise
            // (~1e-9): compare relatively, with a floor of 1e-7 of H''(0).
            const double c0 = std::abs(h(0.0).curvature);
            CHECK(std::abs(v.curvature - static_cast<double>(d2)) <= 1e-4 * std::abs(static_cast<double>(d2)) + 1e-7 * c0);
        }
    }
}

TEST_CASE("orifice-plate factor: closed form, and it is the inertial model's steady rate") {
    auto s = forced(6.0);
    // With rho_o = rho_b/2: 1/sqrt(1 - (A_o/A_s)^2/16) = 1/sqrt(1 - (D_e/D_s)^4/16).
    const double r = effective_orifice_diameter(s) / s.silo.silo_diameter;
    CHECK(orifice_plate_factor(s) == rel(1 / std::sqrt(1 - std::pow(r, 4) / 16)).epsilon(1e-14));
    s.constants.outlet_density_ratio = 1.0;  // a fluid-like column: 1/sqrt(1 - (A_o/A_s)^2/4)
    CHECK(orifice_plate_factor(s) == rel(1 / std::sqrt(1 - std::pow(r, 4) / 4)).epsilon(1e-14));
    s.constants.outlet_density_ratio = 0.5;
    const inertial_system in(s, 0.7, start::quasi_static);
    const quasi_static_system op(s, 0.7, true), qs(s, 0.7, false);
    for (double m : {0.0, 0.1, 0.7}) {
        CHECK(in.steady_rate(m) == rel(op.flow_rate(m)).epsilon(1e-13));
        CHECK(op.flow_rate(m) == rel(orifice_plate_factor(s) * qs.flow_rate(m)).epsilon(1e-13));
        CHECK(qs.flow_rate(m) == rel(flow::quasi_static_model<double>(s).rate(m).flow_rate).epsilon(1e-12));
    }
    // Started on its steady rate, the inertial model has Q' = 0 only where the steady rate
    // does not change... but its bracket g H - c Q^2 vanishes exactly.
    state2 y{}, dy{};
    REQUIRE(in.initial_state(y));
    REQUIRE(in.rhs(y, dy));
    CHECK(std::abs(dy[1]) < 1e-12 * std::abs(dy[0]));
}

TEST_CASE("each model satisfies the work-energy balance of energy/ term by term") {
    for (double mp : {0.0, 6.0}) {
        const auto s = forced(mp);
        const double m = 0.4;
        // Inertial: the full balance (both terms of Eq. k-in, piston acceleration) with
        // an arbitrary state off the steady rate.
        const inertial_system in(s, 1.0, start::rest);
        const double q = 0.6 * in.steady_rate(m);
        state2 y{m / in.mass_scale(), q / in.rate_scale()}, dy{};
        REQUIRE(in.rhs(y, dy));
        const double qdot = dy[1] * in.rate_scale();
        const auto b = energy::evaluate_balance(s, discharge_state<double>{m, -q, -qdot});
        const double scale = std::abs(b.gravity) + std::abs(b.piston) + std::abs(b.outflow) + std::abs(b.dissipation());
        CHECK(std::abs(b.residual()) < 1e-12 * scale);

        // Quasi-static: dK/dt = 0 and no piston acceleration: W_g + W_p - W_out - W_d = 0.
        const quasi_static_system qs(s, 1.0, false);
        const double qq = qs.flow_rate(m);
        const discharge_state<double> xq{m, -qq, 0.0};
        const auto bq = energy::evaluate_balance(s, xq);
        CHECK(std::abs(bq.gravity + bq.piston - bq.outflow - bq.dissipation()) < 1e-12 * (bq.gravity + bq.piston));

        // Orifice plate: the mass-loss term of Eq. (k-in) kept, the acceleration term not.
        const quasi_static_system op(s, 1.0, true);
        const double qo = op.flow_rate(m);
        const discharge_state<double> xo{m, -qo, 0.0};
        const auto bo = energy::evaluate_balance(s, xo);
        CHECK(std::abs(bo.gravity + bo.piston - bo.outflow - bo.dissipation() - energy::kinetic_rate_mass_loss(s, xo)) <
              1e-12 * (bo.gravity + bo.piston));
    }
}

TEST_CASE("the regular quasi-static system conserves s^2 = H along its flow direction") {
    const auto s = forced(6.0);
    const quasi_static_system qs(s, 1.0, false);
    // d(s^2)/dt = 2 s s' must equal H'(M) dM/dt at any state on the manifold s = sqrt(H).
    for (double m : {0.05, 0.5, 0.9}) {
        const auto h = qs.head()(m);
        state2 y{m / qs.mass_scale(), 0}, dy{};
        const auto p0 = qs.physical({1.0, 1.0});
        const double s_ref = p0.flow_rate / qs.prefactor();
        y[1] = std::sqrt(h.head) / s_ref;
        REQUIRE(qs.rhs(y, dy));
        const double sdot = dy[1] * s_ref, mdot = dy[0] * qs.mass_scale();
        CHECK(2 * std::sqrt(h.head) * sdot == rel(h.slope * mdot).epsilon(1e-13));
        CHECK(-mdot == rel(qs.flow_rate(m)).epsilon(1e-13));
    }
}

TEST_CASE("the analytic Jacobians match difference quotients") {
    const auto s = forced(2.0);
    const inertial_system in(s, 1.0, start::rest);
    const quasi_static_system qs(s, 1.0, false);
    auto check = [](const auto& sys, state2 y) {
        jacobian2 J{};
        sys.jacobian(y, J);
        for (int j = 0; j < 2; ++j) {
            const double h = 1e-6 * (std::abs(y[j]) + 1e-3);
            state2 yp = y, ym = y, fp{}, fm{};
            yp[j] += h;
            ym[j] -= h;
            REQUIRE(sys.rhs(yp, fp));
            REQUIRE(sys.rhs(ym, fm));
            for (int i = 0; i < 2; ++i) {
                const double fd = (fp[i] - fm[i]) / (2 * h);
                CHECK(J[i][j] == rel(fd).epsilon(1e-5).scale(1e-9));
            }
        }
    };
    check(in, {0.5, 0.3});
    check(in, {0.01, 0.9});
    check(qs, {0.5, 0.7});
    check(qs, {0.02, 0.9});
}

TEST_CASE("arrest_mass: the largest zero of H below M0, or 0") {
    auto s = forced(0.0);
    CHECK(arrest_mass(head_function<double>(s), 1.0) == 0.0);  // free discharge empties
    s.piston_mass = 6;
    CHECK(arrest_mass(head_function<double>(s), 1.0) == 0.0);
    // Heavy friction at the piston: H(0) < 0, so a column that starts flowing stops early.
    s.constants.mu_o = 0.1;
    s.constants.gamma = 12.0;
    const head_function<double> h(s);
    const double m0 = 10.0;
    REQUIRE(h.head(m0) > 0);
    REQUIRE(h.head(0.0) < 0);
    const double ma = arrest_mass(h, m0);
    CHECK(ma > 0);
    CHECK(ma < m0);
    // the root to rounding, relative to the head's own scale, and bracketed by a sign change
    CHECK(std::abs(h.head(ma)) < 1e-10 * (std::abs(h.head(0.0)) + h.head(m0)));
    CHECK(h.head(ma * (1 - 1e-9)) < 0);
    CHECK(h.head(ma * (1 + 1e-9)) > 0);
}

TEST_CASE("under the Hagen closure a tall column discharges at Hagen's rate for any piston") {
    for (double mp : {0.0, 6.0, 20.0}) {
        const auto s = forced(mp);
        const auto c = flow::hagen_closure(s.constants.mu_o, s.constants.beta);
        const auto sc = flow::with_closure(s, c);
        const head_function<double> h(sc, stress::make_walters(sc, c.tan_phi, c.B));
        const quasi_static_system qs(sc, stress::make_walters(sc, c.tan_phi, c.B), 3.0, false);
        // H = D_e. With a heavy piston H is a small difference of large heads (M_p/(rho_b A_s)
        // ~ 20 m against D_e ~ 4 mm): the attainable relative error is the condition number
        // sum |h_i| / H times a few unit roundoffs.
        const double cond = h.balance().head_magnitude(3.0) / effective_orifice_diameter(s);
        const double tol = std::max(1e-14, 16 * std::numeric_limits<double>::epsilon() * cond);
        CHECK(h.head(3.0) == rel(effective_orifice_diameter(s)).epsilon(tol));
        CHECK(qs.flow_rate(3.0) == rel(flow::hagen_rate(s)).epsilon(tol));
        CHECK(tol < 1e-10);  // the bound itself stays meaningful (cond ~ 1e4 at M_p = 20 kg)
    }
}

TEST_CASE("random scenes: the inertial right-hand side closes the work-energy balance of the power terms") {
    // ranges: tests/support/random_scenes.hpp
    std::mt19937_64 rng(7331);
    int checked = 0;
    for (int i = 0; i < 300; ++i) {
        const auto [s, m] = grandis_test::random_balance_scene(rng);
        CAPTURE(i);
        const auto w = stress::make_walters(s);
        const inertial_system sys(s, w, m, start::rest);
        const double q0 = sys.steady_rate(m);
        if (!(q0 > 0)) continue;
        ++checked;
        for (double fraction : {0.0, 0.3, 1.0, 1.7}) {
            const double q = fraction * q0;
            const state2 y{1.0, q / sys.rate_scale()};
            state2 dy{};
            REQUIRE(sys.rhs(y, dy));
            const double qdot = dy[1] * sys.rate_scale();
            // the paper-grouped powers (gravity, piston, outflow, dissipation, dK_in/dt) at
            // (M, -Q, -dQ/dt): W_g + W_p - W_out - W_d - dK/dt = 0
            const discharge_state<double> x{m, -q, -qdot};
            const auto b = energy::evaluate_balance(s, w, x);
            const double big = std::max({std::abs(b.gravity), std::abs(b.piston), std::abs(b.outflow),
                                         std::abs(b.dissipation()), std::abs(b.kinetic_rate), 1e-300});
            CHECK(std::abs(b.residual()) <= 1e-12 * big);
        }
    }
    CHECK(checked > 150);
}

TEST_CASE("run() integrates a hand-built model through the generic path; one solver, interleaved scenes, no state carried") {
    const auto a = forced(6.0);
    auto b = forced(0.0);
    b.silo.silo_diameter = 0.02;
    discharge_options o;
    o.method = solver::cvode_bdf;
    o.rtol = 1e-8;
    o.chosen = model::orifice_plate;
    discharge_solver shared;
    // a model built by hand, run through the public generic driver, equals solve()'s
    const auto w = stress::make_walters(a);
    const quasi_static_system op(a, w, 1.0, true);
    discharge_result by_hand;
    shared.run(op, a, w, 1.0, o, by_hand);
    const auto solved = discharge_solver().solve(a, 1.0, o);
    CHECK(by_hand.discharge_time == rel(solved.discharge_time).epsilon(1e-12));
    CHECK(by_hand.flow_rate_end == rel(solved.flow_rate_end).epsilon(1e-12));
    CHECK(by_hand.end == solved.end);
    // the quadrature solver integrates no ODE: run() refuses it
    discharge_options quad = o;
    quad.method = solver::quadrature;
    CHECK_THROWS_AS(shared.run(op, a, w, 1.0, quad, by_hand), std::invalid_argument);
    // interleaving scenes and models on one solver gives what fresh solvers give
    for (model m : {model::quasi_static, model::inertial, model::orifice_plate}) {
        o.chosen = m;
        const auto ra = shared.solve(a, 1.0, o);
        const auto rb = shared.solve(b, 0.3, o);
        CHECK(ra.discharge_time == discharge_solver().solve(a, 1.0, o).discharge_time);
        CHECK(rb.discharge_time == discharge_solver().solve(b, 0.3, o).discharge_time);
    }
}
