// The flat-base term (rheology/flat_base.hpp): its head's slope and curvature in M against
// central differences of its value, its limits (lambda = 0: nothing; z -> infinity: nothing;
// z = 0, lambda = 1: the base annulus in the plate form of Eq. (eq:wd3) replaces the cone),
// and bad input.
//
// Random scenes: tests/support/random_scenes.hpp (its ranges), lambda 0-2, ell 1 mm-0.3 m
// (log-uniform).
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <cmath>
#include <limits>
#include <random>

#include <grandis/core/error.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/rheology/flat_base.hpp>

using namespace grandis;

namespace {
constexpr int scenes = grandis_test::balance_property_scenes;
}  // namespace

TEST_CASE("flat base: the head's slope and curvature are the derivatives of its value") {
    std::mt19937_64 rng(20261218);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < scenes; ++i) {
        auto [s, mass] = grandis_test::random_balance_scene(rng);
        const double lambda = 2 * u(rng), ell = std::exp(std::log(1e-3) + u(rng) * std::log(300.0));
        const auto w = stress::make_walters(s);
        const stress::walters_stress<double> sm(w);
        const rheology::flat_base_friction_term<double> term(s, lambda, ell);
        const double a = bulk_density(s) * silo_area(s);
        auto value = [&](double m) { return term.head(column_at(sm, a, m)).value; };
        auto slope = [&](double m) { return term.head(column_at(sm, a, m)).slope; };
        // step: a small fraction of the smallest mass scale (M, the transition's, Walters')
        const double scale = std::fmin(mass, std::fmin(a * ell, a * s.silo.silo_diameter / (4 * w.B)));
        const double h = 1e-4 * scale;
        const auto j = term.head(column_at(sm, a, mass));
        const double fd1 = (value(mass + h) - value(mass - h)) / (2 * h);
        const double fd2 = (slope(mass + h) - slope(mass - h)) / (2 * h);
        // O(h^2) truncation and rounding over h: 1e-6 of the jet's natural size
        CHECK(std::abs(fd1 - j.slope) <= 1e-6 * (std::abs(j.slope) + std::abs(j.value) / scale));
        CHECK(std::abs(fd2 - j.curvature) <= 1e-6 * (std::abs(j.curvature) + std::abs(j.slope) / scale +
                                                      std::abs(j.value) / (scale * scale)));
        CHECK(j.value <= 0.0);  // a dissipation: never feeds the flow
    }
}

TEST_CASE("flat base: lambda = 0 adds nothing; a tall column does not see it; at M = 0 with lambda = 1 the base replaces the cone") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < scenes; ++i) {
        auto [s, mass] = grandis_test::random_balance_scene(rng);
        const double ell = 1e-3 + 0.05 * u(rng);
        const auto w = stress::make_walters(s);
        const stress::walters_stress<double> sm(w);
        const double a = bulk_density(s) * silo_area(s);
        const auto zero = rheology::flat_base_friction_term<double>(s, 0.0, ell).head(column_at(sm, a, mass));
        CHECK(zero.value == 0.0);
        CHECK(zero.slope == 0.0);
        CHECK(zero.curvature == 0.0);
        // 60 transition heights up: e^{-60} = 9e-27 of the base-stress head
        const rheology::flat_base_friction_term<double> full(s, 1.0, ell);
        const double tall = 60 * ell * a;
        const double cone = rheology::cone_friction_term<double>(s).head(column_at(sm, a, tall)).value;
        CHECK(std::abs(full.head(column_at(sm, a, tall)).value) <= 1e-25 * std::abs(cone));
        // z = 0: the cone's head plus this term is the plate form of the base annulus, written
        // out: W_base / (g Q) = mu_o 2 alpha sigma^0_zz (A_s - A_o) / (g rho_b A_s), sigma^0_zz = beta P
        const auto c0 = column_at(sm, a, 0.0);
        const double both = rheology::cone_friction_term<double>(s).head(c0).value + full.head(c0).value;
        const double area_ratio = orifice_area(s) / silo_area(s);
        const double base = -s.constants.mu_o * 2 * s.constants.alpha * s.constants.beta * piston_pressure(s) *
                            (1 - area_ratio) / (s.gravity * bulk_density(s));
        if (s.piston_mass > 0) CHECK(both == rel(base).epsilon(1e-12));
        else CHECK(both == 0.0);
    }
}

TEST_CASE("flat base: bad input names the parameter") {
    scene<double> s;
    CHECK_THROWS_AS(rheology::flat_base_friction_term<double>(s, -0.1, 0.01), invalid_parameter);
    CHECK_THROWS_AS(rheology::flat_base_friction_term<double>(s, std::nan(""), 0.01), invalid_parameter);
    CHECK_THROWS_AS(rheology::flat_base_friction_term<double>(s, 1.0, 0.0), invalid_parameter);
    CHECK_THROWS_AS(rheology::flat_base_friction_term<double>(s, 1.0, std::numeric_limits<double>::infinity()), invalid_parameter);
    try {
        rheology::flat_base_friction_term<double>(s, 1.0, -2.0);
        FAIL("no exception");
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "transition_height");
        CHECK(e.value() == -2.0);
    }
    // the paper's cone (alpha = 2.5, omega = 23.3 deg): (R_s - R_o)/tan(omega) for D_s = 30 mm, D_e = 4.28 mm
    const double h = rheology::stagnant_cone_height(s, stress::make_walters(s));
    const double omega = rheology::cone_angle_for_alpha(stress::make_walters(s).B, stress::make_walters(s).stress_ratio, 2.5);
    CHECK(h == rel((0.015 - 0.00214) / std::tan(omega)).epsilon(1e-12));
    CHECK(omega == rel(0.4074).epsilon(1e-3));
}
