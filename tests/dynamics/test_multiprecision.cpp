// The quadrature reference is templated on the scalar: in 50-digit arithmetic it reaches
// the Torricelli closed form to ~1e-45 and confirms the long double reference used by
// the other tests to its own precision (its unit roundoff times H's condition number).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <boost/multiprecision/cpp_bin_float.hpp>

#include <grandis/dynamics/models.hpp>
#include <grandis/dynamics/quadrature.hpp>

using namespace grandis;
using namespace grandis::dynamics;
using mp50 = boost::multiprecision::cpp_bin_float_50;

TEST_CASE("50-digit quadrature: Torricelli closed form and the long double reference") {
    for (int piston : {0, 6}) {
        // The scene built in 50 digits (exact decimal inputs), mu_o = 0: H = (M + M_p)/a.
        scene<mp50> s;
        s.constants.mu_o = 0;
        s.piston_mass = piston;
        quadrature_solver<mp50> q(12);
        const auto r = q.solve(s, mp50(1), false, mp50(1e-25));
        const mp50 a = bulk_density(s) * silo_area(s);
        const mp50 p = outlet_density(s) * orifice_area(s) * sqrt(mp50(2) * s.gravity);
        const mp50 exact = mp50(2) * sqrt(a) / p * (sqrt(mp50(1) + s.piston_mass) - sqrt(s.piston_mass));
        CHECK(static_cast<double>(abs(r.discharge_time / exact - 1)) < 1e-40);
    }
    for (double piston : {0.0, 6.0}) {
        scene<double> sd;
        sd.piston_mass = piston;
        quadrature_solver<mp50> q(12);
        quadrature_solver<long double> ql;
        const auto r50 = q.solve(sd.cast<mp50>(), mp50(1), false, mp50(1e-20));
        const auto rl = ql.solve(sd.cast<long double>(), 1.0L, false, 1e-9L);
        const double rel = std::abs(static_cast<double>(rl.discharge_time / static_cast<long double>(r50.discharge_time) - 1));
        // long double carries H to its unit roundoff times H's condition number sum |h_i| / H
        // (a heavy piston: its weight M_p/(rho_b A_s) ~ 6 m nearly cancels its friction where
        // H ~ 1 mm); the time, an integral of H^-1/2, to the same order.
        double cond = 1;
        const head_function<double> h(sd);
        for (double m : {0.0, 0.25, 0.5, 0.75, 1.0}) cond = std::max(cond, h.balance().head_magnitude(m) / h.head(m));
        const double bound = 4 * std::numeric_limits<long double>::epsilon() * cond;
        CAPTURE(piston);
        CAPTURE(cond);
        CHECK(rel < bound);
        CHECK(bound < 5e-15);  // cond 500 (free) and 9300 (6 kg piston) for this silo
    }
}

TEST_CASE("50-digit quadrature with its default tolerances (root epsilon of the type)") {
    // The defaults of solve() and mass_on_grid() are sqrt(epsilon) of the scalar, ~1e-25
    // here: the free-discharge Torricelli time to well below double precision, and M(t)
    // on the closed form M(t) = (sqrt(M0) - p t / (2 sqrt(a)))^2.
    scene<mp50> s;
    s.constants.mu_o = 0;
    s.piston_mass = 0;
    quadrature_solver<mp50> q(12);
    const auto r = q.solve(s, mp50(1), false);
    const mp50 a = bulk_density(s) * silo_area(s);
    const mp50 p = outlet_density(s) * orifice_area(s) * sqrt(mp50(2) * s.gravity);
    const mp50 exact = mp50(2) * sqrt(a) / p;
    CHECK(static_cast<double>(abs(r.discharge_time / exact - 1)) < 1e-24);
    const mp50 t = exact / 3;
    const auto m = q.mass_on_grid({t}, r.discharge_time);
    const mp50 root = mp50(1) - p * t / (mp50(2) * sqrt(a));
    CHECK(static_cast<double>(abs(m[0] / (root * root) - 1)) < 1e-24);
}
