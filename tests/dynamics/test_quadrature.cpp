// The tanh-sinh reference: closed-form limits, precision against long double, the
// substitution at the 1/sqrt end point, arrests, and M(t) by inversion.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <vector>

#include <grandis/dynamics/quadrature.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {
// mu_o = 0 removes all dissipation: H = (M + M_p)/(rho_b A_s) and
// t(M) = 2 sqrt(a)/p [sqrt(M0 + Mp) - sqrt(M + Mp)] exactly (Torricelli with a piston).
template <class T>
T torricelli_time(const scene<T>& s, const T& m0, const T& m) {
    using std::sqrt;
    const T a = bulk_density(s) * silo_area(s);
    const T p = outlet_density(s) * orifice_area(s) * sqrt(T(2) * s.gravity);
    return T(2) * sqrt(a) / p * (sqrt(m0 + s.piston_mass) - sqrt(m + s.piston_mass));
}
template <class T>
scene<T> frictionless(double mp) {
    scene<double> s;
    s.constants.mu_o = 0;
    s.piston_mass = mp;
    return s.cast<T>();
}
} // namespace

TEST_CASE("quadrature: Torricelli limit (mu_o = 0) to 1e-14, with and without a piston") {
    for (double mp : {0.0, 0.01, 6.0}) {
        const auto s = frictionless<double>(mp);
        quadrature_solver<double> q;
        const auto r = q.solve(s, 0.8, false);
        REQUIRE(r.end == outcome::emptied);
        CHECK(r.discharge_time == rel(torricelli_time(s, 0.8, 0.0)).epsilon(1e-14));
        CHECK(r.mass_left == 0.0);
        CHECK(r.evaluations < 400);
        // Orifice plate: the same time divided by the factor.
        const auto ro = q.solve(s, 0.8, true);
        CHECK(ro.discharge_time * orifice_plate_factor(s) == rel(r.discharge_time).epsilon(1e-14));
    }
}

TEST_CASE("quadrature: double agrees with a long double reference on the full model") {
    // In double the time is limited by H itself, not by the quadrature: for a tall column
    // H is a difference of terms ~700 times larger (mu_o ~ tan(phi), the Hagen choice),
    // so H carries ~1e-13 relative rounding. The long double run is the reference.
    for (double mp : {0.0, 0.3, 6.0}) {
        scene<double> s;
        s.piston_mass = mp;
        quadrature_solver<double> qd;
        quadrature_solver<long double> ql;
        const auto rd = qd.solve(s, 1.0, false);
        const auto rl = ql.solve(s.cast<long double>(), 1.0L, false, 1e-9L);
        REQUIRE(rd.end == outcome::emptied);
        const double rel = std::abs(rd.discharge_time / static_cast<double>(rl.discharge_time) - 1);
        CHECK(rel < 1e-12);
    }
    // A heavy piston on a short column: H(M0) < 0 with the paper's constants.
    scene<double> s;
    s.piston_mass = 40;
    quadrature_solver<double> q;
    CHECK(q.solve(s, 1.0, false).end == outcome::arrested);
}

TEST_CASE("quadrature: the substitution is what makes an arrest's 1/sqrt end point integrable") {
    // At an arrest H(M_a) = 0 with M_a > 0: tanh-sinh samples M_a + 1e-300, which rounds to
    // M_a, where H is rounding noise. Integrating 1/Q(M) directly in M fails (Boost throws
    // on the singular value, or the result is noise); in u = sqrt(M - M_a) with the Taylor
    // form of H/u^2 the arrest time agrees with a long double reference. (At M = 0, the end
    // of a free discharge, tanh-sinh copes with 1/sqrt(M) directly: no rounding there.)
    scene<double> f;
    f.piston_mass = 6;
    f.constants.mu_o = 0.1;
    f.constants.gamma = 12.0;
    quadrature_solver<double> q;
    const auto r = q.solve(f, 10.0, false);
    REQUIRE(r.end == outcome::arrested);
    quadrature_solver<long double> ql;
    const double ref = static_cast<double>(ql.solve(f.cast<long double>(), 10.0L, false, 1e-9L).discharge_time);
    CHECK(std::abs(r.discharge_time / ref - 1) < 1e-11);
    const head_function<double> h(f);
    const double p = outlet_density(f) * orifice_area(f) * std::sqrt(2 * f.gravity);
    boost::math::quadrature::tanh_sinh<double> ts(10);
    auto direct = [&](double m) {
        const double hh = h.head(m);
        return hh > 0 ? 1 / (p * std::sqrt(hh)) : std::numeric_limits<double>::infinity();
    };
    bool failed = false;
    try {
        const double t = ts.integrate(direct, r.mass_left, 10.0);
        failed = !(std::abs(t / ref - 1) < 1e-8);
    } catch (const std::exception&) {
        failed = true;
    }
    CHECK(failed);
}

TEST_CASE("quadrature: M(t) by inversion matches the closed form on a grid") {
    for (double mp : {0.0, 6.0}) {
        const auto s = frictionless<double>(mp);
        quadrature_solver<double> q;
        const auto r = q.solve(s, 0.8, false);
        std::vector<double> grid;
        for (int i = 0; i <= 40; ++i) grid.push_back(r.discharge_time * 1.05 * i / 40);
        const auto masses = q.mass_on_grid(grid, r.discharge_time);
        REQUIRE(masses.size() == grid.size());
        const double a = bulk_density(s) * silo_area(s);
        const double p = outlet_density(s) * orifice_area(s) * std::sqrt(2 * s.gravity);
        for (std::size_t i = 0; i < grid.size(); ++i) {
            // sqrt(M + Mp) = sqrt(M0 + Mp) - p t / (2 sqrt(a))
            const double root = std::sqrt(0.8 + mp) - p * grid[i] / (2 * std::sqrt(a));
            const double exact = grid[i] >= r.discharge_time ? 0.0 : root * root - mp;
            // to rounding of the mass scale M0 + M_p (the square of sqrt(M + M_p) cancels to it)
            CHECK(std::abs(masses[i] - exact) < 1e-12 * (0.8 + mp));
            CHECK(masses[i] >= 0);
        }
    }
}

TEST_CASE("quadrature: arrests (at once, and after flowing) are outcomes, not NaNs") {
    scene<double> s;
    // mu_o > tan(phi) for a tall column: the bracket is negative, no flow at all.
    s.constants.mu_o = 0.5;
    quadrature_solver<double> q;
    auto r = q.solve(s, 2.0, false);
    CHECK(r.end == outcome::arrested);
    CHECK(r.mass_left == 2.0);
    CHECK(r.discharge_time == 0.0);
    CHECK(r.flow_rate_start == 0.0);
    // Piston friction large: flows from a tall column, stops where H = 0 with grains left.
    scene<double> f;
    f.piston_mass = 6;
    f.constants.mu_o = 0.1;
    f.constants.gamma = 12.0;
    r = q.solve(f, 10.0, false);
    CHECK(r.end == outcome::arrested);
    CHECK(r.mass_left > 0);
    CHECK(r.mass_left < 10.0);
    CHECK(std::isfinite(r.discharge_time));
    CHECK(r.discharge_time > 0);
    CHECK(r.flow_rate_end == 0.0);
    // Against long double: the arrest time to ~1e-11 (the integrand near an arrest is a
    // difference of O(1) terms; see quadrature.hpp).
    quadrature_solver<long double> ql;
    const auto rl = ql.solve(f.cast<long double>(), 10.0L, false, 1e-9L);
    CHECK(rl.end == outcome::arrested);
    CHECK(std::abs(r.discharge_time / static_cast<double>(rl.discharge_time) - 1) < 1e-10);
    CHECK(r.mass_left == rel(static_cast<double>(rl.mass_left)).epsilon(1e-12));
}

TEST_CASE("quadrature: rejects bad input with the parameter's name") {
    scene<double> s;
    quadrature_solver<double> q;
    CHECK_THROWS_AS(q.solve(s, -1.0, false), invalid_parameter);
    CHECK_THROWS_AS(q.solve(s, std::nan(""), false), invalid_parameter);
    s.silo.orifice_diameter = 0.0001;
    CHECK_THROWS_AS(q.solve(s, 1.0, false), invalid_parameter);
}
