// mu(I) and the three dissipation terms, each against the form it was derived from.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <grandis/rheology/dissipation.hpp>
#include <grandis/rheology/mu_of_i.hpp>

namespace rh = grandis::rheology;

TEST_CASE("mu(I): quasistatic limit, midpoint at I_0, limit mu_2") {
    rh::jop_rheology<double> r;
    CHECK(rh::friction(r, 0.0) == 0.38);
    CHECK(rh::quasistatic_friction(r) == 0.38);
    CHECK(rh::friction(r, 0.279) == rel((0.38 + 0.64) / 2).epsilon(1e-15));
    CHECK(rh::friction(r, 1e12) == rel(0.64).epsilon(1e-11));
    // the Jop form mu_s + dmu/(I_0/I + 1)
    for (double I : {1e-4, 0.01, 0.3, 3.0}) CHECK(rh::friction(r, I) == rel(0.38 + 0.26 / (0.279 / I + 1)).epsilon(1e-15));
    CHECK(rh::is_quasistatic(0.005));
    CHECK_FALSE(rh::is_quasistatic(0.02));
    CHECK_THROWS_WITH_AS(rh::friction(r, -0.1), doctest::Contains("inertial_number"), grandis::invalid_parameter);
}

TEST_CASE("inertial number: I = gamma_dot d / sqrt(p/rho), plane shear v d sqrt(rho)/(L sqrt(sigma))") {
    const double v = 0.1, L = 0.02, d = 0.001, p = 500, rho = 2500;
    CHECK(rh::inertial_number_plane_shear(v, L, d, p, rho) == rel(v * d * std::sqrt(rho) / (L * std::sqrt(p))).epsilon(1e-15));
    CHECK(rh::inertial_number(v / L, d, p, rho) == rel(rh::inertial_number_plane_shear(v, L, d, p, rho)).epsilon(1e-15));
    CHECK_THROWS_WITH_AS(rh::inertial_number(1.0, d, 0.0, rho), doctest::Contains("pressure"), grandis::invalid_parameter);
}

namespace {
grandis::scene<double> reference() { return {}; }
}

TEST_CASE("side-wall dissipation equals mu_o <sigma_rr> (pi D_s 2 z_cm) (2 v_cm), Eq. (eq:wd1)") {
    auto s = reference();
    const double rb_as = grandis::bulk_density(s) * grandis::silo_area(s);
    for (double m : {0.01, 0.3, 1.0}) {
        const double q = 0.004;
        const grandis::discharge_state<double> x{m, -q, 0};
        const double z_cm = m / rb_as / 2, v_cm = q / (2 * rb_as);  // Eqs. (equiv), (q-vcm)
        const auto w = grandis::stress::make_walters(s);
        const double expected = 0.2 * grandis::stress::mean_sigma_rr(w, 2 * z_cm) * (M_PI * 0.03 * 2 * z_cm) * 2 * v_cm;
        CHECK(rh::side_wall_dissipation(s, x) == rel(expected).epsilon(1e-14));
    }
}

TEST_CASE("cone dissipation: Eq. (wd) is Eq. (eq:wd2) with alpha_wd2 = 2 pi alpha_wd") {
    auto s = reference();
    const double m = 0.2, q = 0.004;
    const grandis::discharge_state<double> x{m, -q, 0};
    const double rb_as = grandis::bulk_density(s) * grandis::silo_area(s);
    const auto w = grandis::stress::make_walters(s);
    const double rs = 0.015, ro = grandis::effective_orifice_diameter(s) / 2;
    const double s0 = grandis::stress::base_sigma_zz(w, m / rb_as);
    const double alpha_wd2 = rh::cone_alpha_eq_wd2(2.5);
    CHECK(alpha_wd2 == rel(5 * M_PI).epsilon(1e-15));
    const double eq_wd2 = alpha_wd2 * 0.2 * s0 * rs * (rs - ro) * q / rb_as;  // Eq. (eq:wd2), -dM/dt = q
    CHECK(rh::cone_dissipation(s, x) == rel(eq_wd2).epsilon(1e-14));
}

TEST_CASE("the cone integral Eq. (eq:wcint) integrates to the paper's closed form") {
    // v_r = Q/(Omega rho_b r^2), sigma_r_theta = sigma_o r sin(omega)/R_s, from R_o/sin to R_s/sin
    boost::math::quadrature::gauss_kronrod<double, 31> gk;
    const double rs = 0.015, ro = 0.00214, rb = 1500, q = 0.004, sigma_o = 321.0;
    for (double omega_deg : {20.0, 35.0, 60.0}) {
        const double om = omega_deg * M_PI / 180, Om = 2 * M_PI * (1 - std::cos(om));
        auto integrand = [&](double r) { return q / (Om * rb * r * r) * sigma_o * r * std::sin(om) / rs * 2 * M_PI * r * std::sin(om); };
        const double integral = gk.integrate(integrand, ro / std::sin(om), rs / std::sin(om));
        const double closed = sigma_o * M_PI * std::sin(om) / (1 - std::cos(om)) * rs * (rs - ro) * q / (rb * M_PI * rs * rs);
        CHECK(integral == rel(closed).epsilon(1e-13));
    }
}

TEST_CASE("piston dissipation: pressure g M_p/A_s on A_s at slip speed gamma 2 v_cm, Eq. (eq:wd3)") {
    auto s = reference();
    const double q = 0.01;
    const double rb_as = grandis::bulk_density(s) * grandis::silo_area(s);
    const double p = grandis::piston_pressure(s), area = grandis::silo_area(s), v_cm = q / (2 * rb_as);
    const grandis::discharge_state<double> x{0.1, -q, 0};
    CHECK(rh::piston_dissipation(s, x) == rel(0.2 * p * area * 1.5 * 2 * v_cm).epsilon(1e-14));
    // Eq. (wd) written out: -mu_o M' [<s_rr> 2 pi R_s z + alpha s0 2 pi R_s (R_s - R_o) + gamma g M_p] / (rho_b A_s)
    const auto w = grandis::stress::make_walters(s);
    const double z = 0.1 / rb_as, rs = 0.015, ro = grandis::effective_orifice_diameter(s) / 2;
    const double wd = 0.2 * q / rb_as *
                      (grandis::stress::mean_sigma_rr(w, z) * 2 * M_PI * rs * z + 2.5 * grandis::stress::base_sigma_zz(w, z) * 2 * M_PI * rs * (rs - ro) +
                       1.5 * 9.81 * 6.0);
    CHECK(rh::total_dissipation(s, x) == rel(wd).epsilon(1e-14));
    s.piston_mass = 0;
    CHECK(rh::piston_dissipation(s, x) == 0.0);
}

TEST_CASE("alpha from the cone geometry: small-angle limit, and the angle the paper's alpha = 2.5 implies") {
    grandis::scene<double> s;
    const auto w = grandis::stress::make_walters(s);
    // omega -> 0: a -> B/tan(phi), sin/(2(1 - cos)) -> 1/omega
    const double om = 1e-4;
    CHECK(rh::cone_alpha(w.B, w.stress_ratio, om) * om == rel(w.stress_ratio).epsilon(1e-4));
    // the cone integral with sigma_o = mu_o sigma_zz a(omega) reproduces Eq. (wd) with this alpha
    boost::math::quadrature::gauss_kronrod<double, 31> gk;
    const double rs = 0.015, ro = grandis::effective_orifice_diameter(s) / 2, rb = 1500, q = 0.004, szz = 500, mu = 0.2;
    for (double omega : {0.3, 0.5, 0.9}) {
        const double sigma_o = mu * szz * rh::cone_normal_stress_factor(w.B, w.stress_ratio, omega);
        const double Om = 2 * M_PI * (1 - std::cos(omega));
        auto f = [&](double r) { return q / (Om * rb * r * r) * sigma_o * r * std::sin(omega) / rs * 2 * M_PI * r * std::sin(omega); };
        const double integral = gk.integrate(f, ro / std::sin(omega), rs / std::sin(omega));
        const double alpha = rh::cone_alpha(w.B, w.stress_ratio, omega);
        const double eq_wd = mu * alpha * szz * 2 * M_PI * rs * (rs - ro) * q / (rb * M_PI * rs * rs);
        CHECK(integral == rel(eq_wd).epsilon(1e-12));
    }
    // alpha(omega) falls through 2.5 at omega = 0.4074 rad (23.3 deg): the paper's alpha
    // corresponds to a stagnant cone at 23 deg to the axis
    CHECK(rh::cone_alpha(w.B, w.stress_ratio, 0.35) > 2.5);
    CHECK(rh::cone_alpha(w.B, w.stress_ratio, 0.45) < 2.5);
    const double omega_paper = rh::cone_angle_for_alpha(w.B, w.stress_ratio, 2.5);
    CHECK(omega_paper == rel(0.40743).epsilon(1e-4));
    CHECK(rh::cone_alpha(w.B, w.stress_ratio, omega_paper) == rel(2.5).epsilon(1e-13));
    CHECK_THROWS_WITH_AS(rh::cone_angle_for_alpha(w.B, w.stress_ratio, 0.1), doctest::Contains("alpha"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(rh::cone_alpha(w.B, w.stress_ratio, 2.0), doctest::Contains("cone_angle"), grandis::invalid_parameter);
}
