// Walters' stresses: closed-form values, limits, stability where the naive formulas
// cancel, agreement with 50-digit evaluations of the same templates (rounding only: they
// share any error of the formula), and, for the formulas themselves, independent mpmath
// values of the printed equations, a tanh-sinh quadrature of the column mean, and the
// equilibrium ODE and Janssen limit on seeded scenes.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <boost/math/quadrature/tanh_sinh.hpp>
#include <boost/multiprecision/cpp_bin_float.hpp>

#include <grandis/core/parameters.hpp>
#include <grandis/stress/janssen.hpp>
#include <grandis/stress/walters.hpp>

namespace st = grandis::stress;
using mp50 = boost::multiprecision::cpp_bin_float_50;

namespace {

double ulps_between(double a, double reference) {
    return std::abs(a - reference) / (std::numeric_limits<double>::epsilon() * std::abs(reference));
}

// Distance in ulps of the double result from the 50-digit one, rounded to double.
double ulps(double value, const mp50& reference) { return ulps_between(value, static_cast<double>(reference)); }

}  // namespace

TEST_CASE("Jenike's rule picks sin(delta) or mu_wall") {
    const double td = 0.204, sd = td / std::sqrt(1 + td * td);
    CHECK(st::jenike_tan_phi(td, 0.5) == rel(sd).epsilon(1e-15));  // sin(delta) < mu_wall
    CHECK(st::jenike_tan_phi(td, 0.1) == 0.1);                                  // sin(delta) >= mu_wall
}

TEST_CASE("the paper's closure: tan(delta) = 0.204 gives tan(phi) = 0.20 and B = 0.25") {
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    CHECK(w.tan_phi == rel(0.20).epsilon(1e-3));  // paper: delta = 11.5 deg, phi = 11.3 deg
    CHECK(w.B == rel(0.25).epsilon(5e-3));
    CHECK(std::atan(0.204) * 180 / M_PI == rel(11.53).epsilon(1e-3));
    CHECK(std::atan(w.tan_phi) * 180 / M_PI == rel(11.30).epsilon(1e-3));
    // B by Eq. (eq-B) written out in the paper's own (naive) form, where it is well conditioned
    const double td = 0.204, tp = w.tan_phi, dl = std::atan(td), c = tp * tp / (td * td);
    const double y = 2 / (3 * c) * (1 - std::pow(1 - c, 1.5));
    const double b = tp * std::cos(dl) * std::cos(dl) / (1 + std::sin(dl) * std::sin(dl) - 2 * y * std::sin(dl));
    CHECK(w.B == rel(b).epsilon(1e-14));
}

TEST_CASE("y(c) limits: y(0) = 1, y(1) = 2/3, y ~ 1 - c/4 for small c") {
    CHECK(st::walters_y(0.0) == 1.0);
    CHECK(st::walters_y(1.0) == rel(2.0 / 3.0).epsilon(1e-15));
    for (double c : {1e-3, 1e-6, 1e-9})
        CHECK(st::walters_y(c) == rel(1 - c / 4 - c * c / 24 - c * c * c / 64 - c * c * c * c / 128).epsilon(1e-15));
    for (double c : {1e-300, 1e-12, 1e-3, 0.1, 0.3, 0.49, 0.5, 0.9}) {
        // below c ~ 1e-20, 1 - y rounds to 0 even in 50 digits: use the same series there
        const mp50 reference = c < 1e-20 ? st::walters_one_minus_y(mp50(c)) : mp50(1) - st::walters_y(mp50(c));
        CHECK(ulps(st::walters_one_minus_y(c), reference) <= 4);
    }
    CHECK(st::walters_y(1e-300) == 1.0);
}

TEST_CASE("y(c) and B agree with 50-digit evaluations to a few ulps; the naive y loses every digit") {
    double worst_y = 0, worst_b = 0, worst_naive_small = 0;
    std::vector<double> cs;
    for (double c = 1e-300; c < 1; c *= 7.3) cs.push_back(c);
    for (double c = 0.5; c < 1; c += 0.0137) cs.push_back(c);
    for (double c : cs) {
        const mp50 ref = st::walters_y(mp50(c));
        worst_y = std::max(worst_y, ulps(st::walters_y(c), ref));
        if (c < 1e-17) worst_naive_small = std::max(worst_naive_small, std::abs(st::walters_y_naive(c) - 1.0));
    }
    CHECK(worst_y <= 4);
    // where c < 1e-17, 1 - c rounds to 1 and the naive form returns 0 instead of 1
    CHECK(worst_naive_small == 1.0);
    // at c = 1e-10 the naive form has lost about 6 of 16 digits
    const double rel_naive = std::abs(st::walters_y_naive(1e-10) - static_cast<double>(st::walters_y(mp50(1e-10))));
    CHECK(rel_naive > 1e-9);
    CHECK(std::abs(st::walters_y(1e-10) - static_cast<double>(st::walters_y(mp50(1e-10)))) < 4e-16);

    for (double td : {0.05, 0.204, 0.5, 1.0, 3.0}) {
        for (double frac : {0.0, 1e-200, 1e-12, 1e-6, 0.1, 0.5, 0.9, 0.999, 1.0}) {
            const double tp = frac * td;
            const double b = st::walters_B(td, tp);
            const mp50 bref = st::walters_B(mp50(td), mp50(tp));
            if (tp == 0) {
                CHECK(b == 0.0);
                continue;
            }
            worst_b = std::max(worst_b, ulps(b, bref));
        }
    }
    MESSAGE("worst y ulps " << worst_y << ", worst B ulps " << worst_b);
    CHECK(worst_b <= 4);
}

TEST_CASE("Walters' B rejects tan(phi) > tan(delta) (complex B)") {
    CHECK_THROWS_WITH_AS(st::walters_B(0.2, 0.3), doctest::Contains("tan_phi"), grandis::invalid_parameter);
    CHECK_THROWS_AS(st::walters_B(0.0, 0.0), grandis::invalid_parameter);
}

TEST_CASE("sigma_zz: surface value beta P, saturation g rho_b D_s/(4B), frictionless wall is hydrostatic") {
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    CHECK(st::sigma_zz(w, 0.0) == rel(0.7 * grandis::piston_pressure(s)).epsilon(1e-15));
    CHECK(st::sigma_zz(w, 100.0) == rel(st::base_sigma_zz_tall(w)).epsilon(1e-14));
    CHECK(st::base_sigma_zz_tall(w) == rel(9.81 * 1500 * 0.03 / (4 * w.B)).epsilon(1e-15));
    // Eq. (eq-walters2) as printed, at a depth where it is well conditioned
    const double h = 0.07, x = 4 * w.B * h / 0.03, p = grandis::piston_pressure(s);
    CHECK(st::sigma_zz(w, h) == rel(9.81 * 1500 * 0.03 / (4 * w.B) * (1 - std::exp(-x)) + 0.7 * p * std::exp(-x)).epsilon(1e-14));
    CHECK(st::sigma_rr(w, h) == rel(w.B / w.tan_phi * st::sigma_zz(w, h)).epsilon(1e-14));

    grandis::scene<double> f = s;
    f.grains.wall_friction = 0;  // tan(phi) = 0, B = 0
    const auto wf = st::make_walters(f);
    CHECK(wf.B == 0.0);
    CHECK(std::isfinite(wf.stress_ratio));
    CHECK(st::sigma_zz(wf, 0.2) == rel(1500 * 9.81 * 0.2 + 0.7 * p).epsilon(1e-14));
    CHECK(st::mean_sigma_rr(wf, 0.2) == rel(wf.stress_ratio * (1500 * 9.81 * 0.1 + 0.7 * p)).epsilon(1e-14));
}

TEST_CASE("column mean of sigma_rr: exact at z = 0 and z = 1e-300, limits at z -> 0 and z -> infinity") {
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    const double empty = st::mean_sigma_rr_empty(w);
    CHECK(st::mean_sigma_rr(w, 0.0) == rel(empty).epsilon(1e-15));
    CHECK(st::mean_sigma_rr(w, 1e-300) == rel(empty).epsilon(1e-15));
    // the printed form is 0/0 at z = 0 and garbage at tiny z
    CHECK(std::isnan(st::mean_sigma_rr_naive(w, 0.0)));
    const double naive_tiny = st::mean_sigma_rr_naive(w, 1e-300);
    CHECK((std::isnan(naive_tiny) || std::abs(naive_tiny / empty - 1) > 1e-3));
    // approach to z -> 0: difference O(z)
    double prev = std::abs(st::mean_sigma_rr(w, 1e-2) - empty);
    for (double z = 1e-3; z > 1e-9; z /= 10) {
        const double d = std::abs(st::mean_sigma_rr(w, z) - empty);
        CHECK(d < prev / 5);
        prev = d;
    }
    // approach to z -> infinity: the tall-column form of Eq. (eq-asint-inf) is exact up to e^-x/x
    for (double z : {0.5, 1.0, 2.0, 5.0}) {
        const double x = 4 * w.B * z / 0.03;
        const double rel = std::abs(st::mean_sigma_rr(w, z) / st::mean_sigma_rr_tall(w, z) - 1);
        CHECK(rel <= 2 * std::exp(-x) + 1e-15);
    }
    CHECK(st::mean_sigma_rr_tall(w, 1e12) == rel(9.81 * 0.03 * 1500 / (4 * w.tan_phi)).epsilon(1e-6));
}

TEST_CASE("column mean agrees with 50-digit evaluations across the range (few ulps)") {
    double worst = 0, worst_naive = 0;
    for (double td : {0.1, 0.204, 0.6}) {
        for (double mu_wall : {0.05, 0.5}) {
            for (double mp : {0.0, 6.0, 60.0}) {
                grandis::scene<double> s;
                s.constants.tan_delta = td;
                s.grains.wall_friction = mu_wall;
                s.piston_mass = mp;
                const auto w = st::make_walters(s);
                const auto wm = st::make_walters(s.cast<mp50>());
                for (double z = 1e-300; z < 50; z *= 3.1) {
                    const double v = st::mean_sigma_rr(w, z);
                    const mp50 ref = st::mean_sigma_rr(wm, mp50(z));
                    worst = std::max(worst, ulps(v, ref));
                    if (mp == 0 && z < 1e-9 && z > 1e-200) {
                        const double naive = st::mean_sigma_rr_naive(w, z);
                        worst_naive = std::max(worst_naive, std::isfinite(naive) ? std::abs(naive / static_cast<double>(ref) - 1) : 1.0);
                    }
                }
            }
        }
    }
    MESSAGE("worst column-mean ulps " << worst << ", worst naive relative error " << worst_naive);
    CHECK(worst <= 8);
    // with no piston the printed form subtracts two numbers ~ g rho_b D_s/(4 tan phi) to get
    // one ~ g rho_b z: for z < 1e-9 m every digit is gone
    CHECK(worst_naive > 0.1);
}

TEST_CASE("column mean equals the tanh-sinh quadrature of sigma_rr over the column (independent reference)") {
    boost::math::quadrature::tanh_sinh<double> integrator;
    for (double mp : {0.0, 6.0}) {
        grandis::scene<double> s;
        s.piston_mass = mp;
        const auto w = st::make_walters(s);
        for (double z : {1e-4, 0.01, 0.1, 0.5, 2.0}) {
            const double integral = integrator.integrate([&](double h) { return st::sigma_rr(w, h); }, 0.0, z);
            CHECK(st::mean_sigma_rr(w, z) == rel(integral / z).epsilon(1e-13));
        }
    }
}

TEST_CASE("the algebraic form equals the paper's Eq. (eq-walters3) where that is well conditioned") {
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    for (double z : {0.05, 0.2, 1.0})
        CHECK(st::mean_sigma_rr(w, z) == rel(st::mean_sigma_rr_naive(w, z)).epsilon(1e-12));
}

TEST_CASE("column_stresses (one exponential) equals base_sigma_zz and mean_sigma_rr") {
    for (double mp : {0.0, 6.0}) {
        grandis::scene<double> s;
        s.piston_mass = mp;
        const auto w = st::make_walters(s);
        for (double z = 1e-7; z < 20; z = z * 1.7 + 1e-6) {
            const auto c = st::column_stresses(w, z);
            CHECK(c.base_sigma_zz == rel(st::base_sigma_zz(w, z)).epsilon(4e-16 * 4));
            CHECK(c.mean_sigma_rr == rel(st::mean_sigma_rr(w, z)).epsilon(4e-16 * 4));
        }
    }
}

// Independent references: Eq. (eq-B) and the quadrature of Eq. (eq-walters2) evaluated
// directly from the paper's printed forms with mpmath at 50 digits (not grandis's
// templates), by this script (python3, mpmath 1.3):
//   from mpmath import mp, mpf, sqrt, atan, sin, cos, exp, pi, quad
//   mp.dps = 50
//   def y(c): return 2 / (3 * c) * (1 - (1 - c) ** mpf(1.5))
//   def B(td, tp):
//       d = atan(td); c = tp**2 / td**2
//       return tp * cos(d)**2 / ((1 + sin(d)**2) - 2 * y(c) * sin(d))
//   g, rb, Ds, beta, Mp = mpf('9.81'), mpf(1500), mpf('0.03'), mpf('0.7'), mpf(6)
//   td = mpf('0.204'); tp = sin(atan(td)); b = B(td, tp)      # Jenike: mu_wall 0.5 > sin(delta)
//   def szz(h): return g*rb*Ds/(4*b)*(1 - exp(-4*b*h/Ds)) + beta*4*g*Mp/(pi*Ds**2)*exp(-4*b*h/Ds)
//   mean(z) = quad(lambda h: b / tp * szz(h), [0, z]) / z;  base(z) = szz(z)
TEST_CASE("y(c), B and the reference column's stresses against independent mpmath values of the printed equations") {
    const std::vector<std::pair<double, double>> y_table{{1e-12, 0.99999999999975},          {1e-3, 0.99974995831770051627},
                                                         {0.1, 0.97456687836358386907},       {0.5, 0.8619288125423016504},
                                                         {0.9, 0.71731646177653052347},       {1.0, 0.66666666666666666667}};
    for (const auto& [c, ref] : y_table) CHECK(st::walters_y(c) == rel(ref).epsilon(1e-15));
    struct b_row { double td, tp, B; };
    const std::vector<b_row> b_table{{0.05, 0.025, 0.027429675084833083885}, {0.5, 0.45, 0.68595791729702913246},
                                     {1.0, 0.999, 0.89937296514188032872},   {3.0, 3e-6, 0.00011392099786251081811},
                                     {3.0, 2.9, 0.50960313319675322567}};
    for (const auto& r : b_table) CHECK(st::walters_B(r.td, r.tp) == rel(r.B).epsilon(1e-14));
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    CHECK(w.B == rel(0.25098773743926195262).epsilon(1e-14));
    struct z_row { double z, mean_rr, base_zz; };
    const std::vector<z_row> z_table{{0.001, 71989.741015836376795, 56385.015818543097308},
                                     {0.05, 35818.679815743953785, 11294.301629700437025},
                                     {0.5, 4893.3589171302613472, 439.71584652495666987}};
    for (const auto& r : z_table) {
        CHECK(st::mean_sigma_rr(w, r.z) == rel(r.mean_rr).epsilon(1e-13));
        CHECK(st::base_sigma_zz(w, r.z) == rel(r.base_zz).epsilon(1e-13));
    }
}

namespace {
// Fourth-order central difference of f at x with step h.
template <class F>
double derivative(F f, double x, double h) {
    return (8 * (f(x + h) - f(x - h)) - (f(x + 2 * h) - f(x - 2 * h))) / (12 * h);
}
}  // namespace

// Seeded scenes: tan(delta) 0.05-2, mu_wall 0.02-1 (Jenike), M_p 0 (1 in 4) or 0.01-100 kg,
// D_s 0.01-1 m, beta 0.3-1, depths 1e-3 D_s to 10 D_s (log-uniform). The identities are the
// differential forms behind Eqs. (eq-walters2) and (eq-walters3), independent of how
// their closed forms are written.
TEST_CASE("Walters' equilibrium: d sigma_zz/dh = g rho_b - 4 B sigma_zz/D_s, d(z <sigma_rr>)/dz = sigma_rr(z), Janssen at B = K mu_w") {
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u(0, 1);
    auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
    double worst_ode = 0, worst_mean = 0, worst_janssen = 0;
    for (int k = 0; k < 300; ++k) {
        grandis::scene<double> s;
        s.constants.tan_delta = log_uniform(0.05, 2.0);
        s.grains.wall_friction = log_uniform(0.02, 1.0);
        s.piston_mass = k % 4 == 0 ? 0.0 : log_uniform(0.01, 100.0);
        s.silo.silo_diameter = log_uniform(0.01, 1.0);
        s.silo.orifice_diameter = 0.2 * s.silo.silo_diameter;
        s.constants.beta = 0.3 + 0.7 * u(rng);
        const auto w = st::make_walters(s);
        const double ds = s.silo.silo_diameter, z = ds * log_uniform(1e-3, 10.0), step = 1e-3 * z;
        const double slope = derivative([&](double h) { return st::sigma_zz(w, h); }, z, step);
        const double rhs = w.gravity * w.bulk_density - 4 * w.B * st::sigma_zz(w, z) / ds;
        // the two sides are differences of terms ~ g rho_b and 4 B sigma/D_s: compare on that scale
        const double scale = w.gravity * w.bulk_density + 4 * w.B * st::sigma_zz(w, z) / ds;
        worst_ode = std::max(worst_ode, std::abs(slope - rhs) / scale);
        const double d_total = derivative([&](double h) { return h * st::mean_sigma_rr(w, h); }, z, step);
        worst_mean = std::max(worst_mean, std::abs(d_total / st::sigma_rr(w, z) - 1));
        // Walters' sigma_zz is Janssen's with K = B/tan(phi), mu_w = tan(phi), surcharge beta P
        const st::janssen_parameters<double> j{w.bulk_density, ds, w.stress_ratio, w.tan_phi, w.gravity,
                                               w.beta * w.piston_pressure};
        worst_janssen = std::max(worst_janssen, std::abs(st::janssen_vertical_stress(j, z) / st::sigma_zz(w, z) - 1));
    }
    MESSAGE("worst ODE residual " << worst_ode << ", worst d(z<s_rr>)/dz " << worst_mean << ", worst Janssen " << worst_janssen);
    CHECK(worst_ode < 1e-8);
    CHECK(worst_mean < 1e-8);
    CHECK(worst_janssen < 1e-13);
}
