// The power terms of Eq. (energy-balance): each against the energy it is the rate of
// (autodiff in time along a prescribed M(t)), the piston term against Newton's law, and
// the balance with K_in = E_el = 0 solved for Q against Eq. (diff).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <limits>

#include <boost/math/differentiation/autodiff.hpp>

#include <grandis/energy/balance.hpp>
#include <grandis/flow/quasi_static.hpp>

using boost::math::differentiation::make_fvar;
using grandis::discharge_state;

namespace {

// A smooth discharge M(t) = M0 - a t - b t^2 and its derivatives at t (autodiff order 2).
struct trajectory {
    double m0 = 0.4, a = 0.003, b = 0.0007;
    template <class T>
    T mass(const T& t) const { return T(m0 - a * t - b * t * t); }
};

}  // namespace

TEST_CASE("W_g = -dU_g/dt with U_g = g M^2/(2 rho_b A_s); K_in rate = d/dt (M v_cm^2/2)") {
    grandis::scene<double> s;
    const double rb_as = grandis::bulk_density(s) * grandis::silo_area(s);
    trajectory tr;
    for (double t0 : {0.0, 1.3, 7.0}) {
        const auto t = make_fvar<double, 2>(t0);
        const auto m = tr.mass(t);
        const discharge_state<double> x{m.derivative(0), m.derivative(1), m.derivative(2)};
        // U_g(t) and K(t) as functions of t; their derivatives by autodiff of order 1
        const auto t1 = make_fvar<double, 1>(t0);
        const auto m1 = tr.mass(t1);
        const auto u = 9.81 * m1 * m1 / (2 * rb_as);
        CHECK(grandis::energy::gravity_power(s, x) == rel(-u.derivative(1)).epsilon(1e-14));
        // K = M Mdot^2/(8 rho_b^2 A_s^2): need Mdot(t) as an fvar too: Mdot = -a - 2 b t
        const auto mdot1 = -tr.a - 2 * tr.b * t1;
        const auto k = m1 * mdot1 * mdot1 / (8 * rb_as * rb_as);
        CHECK(grandis::energy::kinetic_rate(s, x) == rel(k.derivative(1)).epsilon(1e-14));
        CHECK(grandis::energy::kinetic_energy(s, x) == rel(k.derivative(0)).epsilon(1e-14));
    }
}

TEST_CASE("W_p from Newton's law for the piston: force on the grains M_p (g + z''), power -F z'") {
    grandis::scene<double> s;
    const double rb_as = grandis::bulk_density(s) * grandis::silo_area(s);
    trajectory tr;
    const auto t = make_fvar<double, 2>(2.0);
    const auto m = tr.mass(t);
    const discharge_state<double> x{m.derivative(0), m.derivative(1), m.derivative(2)};
    const double zdot = x.mass_rate / rb_as, zddot = x.mass_acceleration / rb_as;
    const double normal_force = s.piston_mass * (s.gravity + zddot);  // M_p z'' = N - M_p g
    CHECK(grandis::energy::piston_power(s, x) == rel(-normal_force * zdot).epsilon(1e-14));
    // a piston in free fall (z'' = -g) pushes nothing: W_p = 0 exactly; the paper's sign
    // (M_p (g - z'')) would give twice the quasi-static power instead
    const discharge_state<double> falling{0.3, -0.01, -s.gravity * rb_as};
    CHECK(grandis::energy::piston_power(s, falling) == rel(0.0).epsilon(1e-15).scale(1));
    // there the acceleration part cancels the quasi-static one (g M_p v > 0): the paper's
    // sign, quasi-static minus acceleration part, would double it instead of cancelling
    CHECK(grandis::energy::piston_power_quasistatic(s, falling) > 0);
    CHECK(grandis::energy::piston_power_acceleration(s, falling) == rel(-grandis::energy::piston_power_quasistatic(s, falling)).epsilon(1e-14));
    // W_p is the rate of the work the grains do against the piston's weight and inertia:
    // d/dt (M_p g z + M_p z'^2/2) = -W_p along M(t) of the trajectory (autodiff in t)
    for (double t0 : {0.0, 1.3, 7.0}) {
        const auto t2 = make_fvar<double, 2>(t0);
        const auto m2 = tr.mass(t2);
        const discharge_state<double> y{m2.derivative(0), m2.derivative(1), m2.derivative(2)};
        const auto t1 = make_fvar<double, 1>(t0);
        const auto z1 = tr.mass(t1) / rb_as;
        const auto zdot1 = (-tr.a - 2 * tr.b * t1) / rb_as;
        const auto piston_energy = s.piston_mass * (s.gravity * z1 + 0.5 * zdot1 * zdot1);
        CHECK(grandis::energy::piston_power(s, y) == rel(-piston_energy.derivative(1)).epsilon(1e-13));
    }
}

TEST_CASE("W_out: kinetic energy flux of grains leaving at v_out = -M'/(rho_o A_o)") {
    grandis::scene<double> s;
    const discharge_state<double> x{0.2, -0.005, 0};
    const double v = grandis::energy::outflow_speed(s, x);
    CHECK(v == rel(0.005 / (750 * grandis::orifice_area(s))).epsilon(1e-15));
    CHECK(grandis::energy::outflow_power(s, x) == rel(0.5 * 0.005 * v * v).epsilon(1e-14));
}

TEST_CASE("the balance with K_in = 0, E_el = 0, solved for Q, is exactly Eq. (diff)") {
    for (double mp : {0.0, 0.5, 6.0, 40.0}) {
        grandis::scene<double> s;
        s.piston_mass = mp;
        const grandis::flow::quasi_static_model<double> model(s);
        for (double m : {1e-6, 0.01, 0.1, 0.5, 1.5}) {
            // W_g + W_p - W_d is linear in Q and W_out is cubic: the balance is Q (a - b Q^2) = 0
            const discharge_state<double> unit{m, -1.0, 0.0};
            const auto b1 = grandis::energy::evaluate_balance(grandis::scene<double>(s), unit);
            const double a = b1.gravity + grandis::energy::piston_power_quasistatic(s, unit) - b1.dissipation();
            const double b = b1.outflow;
            const auto r = model.rate(m);
            if (a <= 0) {
                CHECK_FALSE(r.flowing);  // no real positive root: arrest
                continue;
            }
            REQUIRE(r.flowing);
            // a is a difference of terms up to ~3000 times larger (the head is small next to
            // M_p/(rho_b A_s)): allow the rounding that conditioning implies, no more
            const double terms = std::abs(b1.gravity) + std::abs(grandis::energy::piston_power_quasistatic(s, unit)) + std::abs(b1.dissipation());
            const double tolerance = 8 * std::numeric_limits<double>::epsilon() * terms / a;
            CHECK(r.flow_rate == rel(std::sqrt(a / b)).epsilon(tolerance));
            // and at that Q every term balances (residual relative to the largest term)
            const discharge_state<double> x{m, -r.flow_rate, 0.0};
            auto bal = grandis::energy::evaluate_balance(s, x);
            bal.kinetic_rate = 0;
            const double scale = std::abs(bal.gravity) + std::abs(bal.piston) + std::abs(bal.outflow) + std::abs(bal.dissipation());
            CHECK(std::abs(bal.residual()) <= 1e-13 * scale);
        }
    }
}

TEST_CASE("no dissipation, no piston: Torricelli v_out = sqrt(2 g h), Eq. (bernoulli)") {
    grandis::scene<double> s;
    s.piston_mass = 0;
    s.constants.mu_o = 0;
    const grandis::flow::quasi_static_model<double> model(s);
    for (double m : {0.01, 0.2, 2.0}) {
        const auto r = model.rate(m);
        const double h = grandis::column_height(s, m);
        const discharge_state<double> x{m, -r.flow_rate, 0};
        CHECK(grandis::energy::outflow_speed(s, x) == rel(std::sqrt(2 * 9.81 * h)).epsilon(1e-14));
    }
}

TEST_CASE("keeping the M'^3 term of K_in multiplies Eq. (diff) by the orifice-plate factor") {
    int checked = 0;
    for (double ds : {0.0086, 0.012, 0.03, 0.3}) {  // D_e/D_s from 0.5 to 0.014
        grandis::scene<double> s;
        s.silo.silo_diameter = ds;
        s.piston_mass = 0.2;
        const grandis::flow::quasi_static_model<double> model(s);
        const double factor = grandis::flow::orifice_plate_factor(s);
        const double de = grandis::effective_orifice_diameter(s);
        CHECK(factor == rel(1 / std::sqrt(1 - std::pow(de / ds, 4) / 16)).epsilon(1e-15).scale(0));
        for (double m : {0.001, 0.05}) {
            // balance Q (a - b Q^2) = dK/dt = -c Q^3 with c from kinetic_rate_mass_loss at Q = 1
            const discharge_state<double> unit{m, -1.0, 0.0};
            const auto b1 = grandis::energy::evaluate_balance(s, unit);
            const double a = b1.gravity + grandis::energy::piston_power_quasistatic(s, unit) - b1.dissipation();
            const double c = -grandis::energy::kinetic_rate_mass_loss(s, unit);
            if (a <= 0) {
                CHECK_FALSE(model.rate(m).flowing);
                continue;
            }
            const double q = std::sqrt(a / (b1.outflow - c));
            CHECK(q == rel(model.rate(m).flow_rate * factor).epsilon(1e-13).scale(0));
            ++checked;
        }
    }
    CHECK(checked >= 7);
}
