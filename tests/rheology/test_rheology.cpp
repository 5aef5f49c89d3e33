// mu(I) and the three dissipation terms, each against the form it was derived from.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>

#include <random>

#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/quadrature/tanh_sinh.hpp>

#include <grandis/energy/power_terms.hpp>

#include <grandis/rheology/dissipation.hpp>
#include <grandis/rheology/mu_of_i.hpp>

namespace rh = grandis::rheology;

TEST_CASE("mu(I): quasistatic limit, midpoint at I_0, limit mu_2") {
    rh::jop_rheology<double> r;
    CHECK(rh::friction(r, 0.0) == 0.38);
    CHECK(rh::quasistatic_friction(r) == 0.38);
    CHECK(rh::friction(r, 0.279) == rel((0.38 + 0.64) / 2).epsilon(1e-15));
    CHECK(rh::friction(r, 1e12) == rel(0.64).epsilon(1e-11));
    // the Jop form mu_s + dmu/(I_0/I + 1) inverted: (mu - mu_s)/(mu_2 - mu) = I/I_0, linear in I
    for (double I : {1e-4, 0.01, 0.3, 3.0}) {
        const double mu = rh::friction(r, I);
        CHECK((mu - 0.38) / (0.64 - mu) == rel(I / 0.279).epsilon(1e-12));
    }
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

TEST_CASE("cone dissipation equals the quadrature of the cone integral Eq. (eq:wcint) over the cone surface") {
    // Eq. (eq:wcint): v_r = Q/(Omega rho_b r^2) on the cone of half-angle omega, shear stress
    // sigma_r_theta = sigma_o r sin(omega)/R_s, sigma_o = mu_o sigma^0_zz a(omega) with a from
    // cone_normal_stress_factor; integrated over r from R_o/sin(omega) to R_s/sin(omega) it
    // must give cone_dissipation's closed form Eq. (wd) when alpha = cone_alpha(omega).
    boost::math::quadrature::gauss_kronrod<double, 31> gk;
    for (double omega : {0.25, 0.6, 1.0}) {
        for (double m : {0.02, 0.3}) {
            auto s = reference();
            const auto w = grandis::stress::make_walters(s);
            s.constants.alpha = rh::cone_alpha(w.B, w.stress_ratio, omega);
            const double q = 0.004, rb = grandis::bulk_density(s), rb_as = rb * grandis::silo_area(s);
            const double rs = s.silo.silo_diameter / 2, ro = grandis::effective_orifice_diameter(s) / 2;
            const double s0 = grandis::stress::base_sigma_zz(w, m / rb_as);
            const double sigma_o = s.constants.mu_o * s0 * rh::cone_normal_stress_factor(w.B, w.stress_ratio, omega);
            const double Om = 2 * M_PI * (1 - std::cos(omega));
            auto power_density = [&](double r) {
                const double v_r = q / (Om * rb * r * r), tau = sigma_o * r * std::sin(omega) / rs;
                return tau * v_r * 2 * M_PI * r * std::sin(omega);  // per unit length along the cone
            };
            const double integral = gk.integrate(power_density, ro / std::sin(omega), rs / std::sin(omega));
            const grandis::discharge_state<double> x{m, -q, 0};
            CHECK(rh::cone_dissipation(s, x) == rel(integral).epsilon(1e-12));
        }
    }
}

TEST_CASE("side wall: the closed form equals mu_o sigma_rr(h) v integrated over the wall (tanh-sinh)") {
    // Plug flow: every grain at the wall slides at v = -M'/(rho_b A_s); the wall power is
    // int_0^z mu_o sigma_rr(h) pi D_s v dh, here by quadrature of sigma_rr, not its mean.
    boost::math::quadrature::tanh_sinh<double> ts;
    for (double mp : {0.0, 6.0}) {
        for (double m : {0.005, 0.2, 1.5}) {
            auto s = reference();
            s.piston_mass = mp;
            const auto w = grandis::stress::make_walters(s);
            const double q = 0.004, rb_as = grandis::bulk_density(s) * grandis::silo_area(s), z = m / rb_as;
            const double v = q / rb_as;
            const double integral = ts.integrate([&](double h) { return grandis::stress::sigma_rr(w, h); }, 0.0, z);
            const double direct = s.constants.mu_o * M_PI * s.silo.silo_diameter * v * integral;
            CHECK(rh::side_wall_dissipation(s, grandis::discharge_state<double>{m, -q, 0}) == rel(direct).epsilon(1e-12));
        }
    }
}

TEST_CASE("piston dissipation is mu_o gamma times the piston's quasi-static power; W_d is the sum of its terms") {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 50; ++k) {
        auto s = reference();
        s.piston_mass = 100 * u(rng);
        s.constants.gamma = 3 * u(rng);
        s.constants.mu_o = 0.05 + 0.4 * u(rng);
        const grandis::discharge_state<double> x{0.001 + u(rng), -0.05 * u(rng), 0.01 * (u(rng) - 0.5)};
        const double wp = grandis::energy::piston_power_quasistatic(s, x);  // g M_p v, Eq. (energy-balance)
        CHECK(rh::piston_dissipation(s, x) == rel(s.constants.mu_o * s.constants.gamma * wp).epsilon(1e-14));
        CHECK(rh::total_dissipation(s, x) ==
              rel(rh::side_wall_dissipation(s, x) + rh::cone_dissipation(s, x) + rh::piston_dissipation(s, x)).epsilon(1e-15));
    }
    auto s = reference();
    s.piston_mass = 0;
    CHECK(rh::piston_dissipation(s, grandis::discharge_state<double>{0.1, -0.01, 0}) == 0.0);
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
