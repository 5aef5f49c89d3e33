// Rate-dependent terms (core/components.hpp, has_rate_head): the side wall's friction mu(I)
// (rheology::side_wall_mu_of_i_term) in the balance of Eq. (diff) (energy::make_mu_of_i_balance).
//
// On 300 seeded scenes (tests/support/random_scenes.hpp: random_balance_scene, its ranges
// there) with rheologies mu_s = mu_o, mu_2 - mu_s 0.05-0.5, I_0 0.05-0.5 and bands 2-50 d:
// - mu_s = mu_2 = mu_o is Eq. (diff): the same Q(M) to rounding;
// - the rate solves g H(M, Q) = c Q^2, and lies between the rates of the constant frictions
//   mu_s and mu_2 on the wall (the friction lies between them at every rate);
// - a very wide band (I -> 0) gives back Eq. (diff)'s rate;
// - the term's slopes in M and in Q, and dQ/dM, equal central differences;
// - at the quasi-static rate the balance's powers close (the residual vanishes).
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include <grandis/energy/balance.hpp>

#include "draws.hpp"
#include "mu_of_i_scenes.hpp"
#include "random_scenes.hpp"
#include "relative.hpp"

using namespace grandis;
using grandis_test::log_uniform;
using grandis_test::uniform;

namespace {

using draw_t = grandis_test::mu_of_i_draw;

draw_t draw(std::mt19937_64& rng) { return grandis_test::random_mu_of_i_scene(rng); }

// Eq. (diff) with the side wall's constant friction mu (the cone and the piston keep mu_o)
energy::work_energy_balance<stress::walters_stress<double>, energy::gravity_term<double>, energy::piston_weight_term<double>,
                            rheology::cone_friction_term<double>, rheology::piston_friction_term<double>,
                            energy::outflow_term<double>, rheology::side_wall_friction_term<double>>
constant_wall_friction(const scene<double>& s, double mu) {
    scene<double> wall = s;
    wall.constants.mu_o = mu;
    return energy::make_quasi_static_balance(s).without<rheology::side_wall_friction_term<double>>().plus(
        rheology::side_wall_friction_term<double>(wall));
}

}  // namespace

TEST_CASE("mu(I): a constant friction mu_o is Eq. (diff)") {
    std::mt19937_64 rng(4242);
    for (int i = 0; i < grandis_test::balance_property_scenes; ++i) {
        auto d = draw(rng);
        d.r.mu_2 = d.r.mu_s;
        const auto paper = energy::make_quasi_static_balance(d.s);
        const auto b = energy::make_mu_of_i_balance(d.s, stress::make_walters(d.s), d.r, d.band);
        static_assert(decltype(b)::rate_dependent);
        for (double m : {d.mass, 0.3 * d.mass, 0.0}) {
            CAPTURE(i);
            const double q = paper.flow_rate(m);
            if (q > 0) CHECK(b.flow_rate(m) == rel(q).epsilon(1e-12));
            else CHECK(b.flow_rate(m) == 0.0);
        }
    }
}

TEST_CASE("mu(I): the rate solves the balance and lies between the constant frictions' rates") {
    std::mt19937_64 rng(99);
    int flowing = 0;
    for (int i = 0; i < grandis_test::balance_property_scenes; ++i) {
        const auto d = draw(rng);
        const auto b = energy::make_mu_of_i_balance(d.s, stress::make_walters(d.s), d.r, d.band);
        const double m = d.mass;
        const double q = b.flow_rate(m);
        const double q_static = constant_wall_friction(d.s, d.r.mu_s).flow_rate(m);
        const double q_limit = constant_wall_friction(d.s, d.r.mu_2).flow_rate(m);
        CAPTURE(i);
        CHECK(q <= q_static * (1 + 1e-12));
        CHECK(q >= q_limit * (1 - 1e-12));
        if (!(q > 0)) continue;
        ++flowing;
        // g H(M, Q) = c Q^2
        const double g = d.s.gravity, c = b.rate_cubed();
        CHECK(g * b.rate_head(m, q).value == rel(c * q * q).epsilon(1e-10));
        // the powers close at the quasi-static rate (no inertia: dQ/dt does not enter)
        const discharge_state<double> x{m, -q, 0.0};
        double largest = 0;
        for (double p : b.powers(x)) largest = std::max(largest, std::abs(p));
        CHECK(std::abs(b.residual(x)) <= 1e-9 * largest);
        // a band 1e6 times wider: I -> 0, the friction mu_s
        const auto wide = energy::make_mu_of_i_balance(d.s, stress::make_walters(d.s), d.r, 1e6 * d.band);
        CHECK(wide.flow_rate(m) == rel(q_static).epsilon(1e-5));
    }
    CHECK(flowing > grandis_test::balance_property_scenes / 3);  // the rest arrest at M0
}

TEST_CASE("mu(I): the slopes equal central differences") {
    std::mt19937_64 rng(7);
    for (int i = 0; i < grandis_test::balance_property_scenes; ++i) {
        const auto d = draw(rng);
        const auto b = energy::make_mu_of_i_balance(d.s, stress::make_walters(d.s), d.r, d.band);
        const double m = d.mass, q = b.flow_rate(m);
        if (!(q > 0)) continue;
        CAPTURE(i);
        const auto j = b.rate_head(m, q);
        const double hq = 1e-5 * q, hm = 1e-5 * m;
        const double dq = (b.rate_head(m, q + hq).value - b.rate_head(m, q - hq).value) / (2 * hq);
        const double dm = (b.rate_head(m + hm, q).value - b.rate_head(m - hm, q).value) / (2 * hm);
        const double scale_q = std::abs(b.rate_head(m, q).value) / q, scale_m = std::abs(b.rate_head(m, q).value) / m;
        CHECK(std::abs(j.rate_slope - dq) <= 1e-6 * scale_q + 1e-6 * std::abs(dq));
        CHECK(std::abs(j.slope - dm) <= 1e-6 * scale_m + 1e-6 * std::abs(dm));
        const double qm = (b.flow_rate(m + hm) - b.flow_rate(m - hm)) / (2 * hm);
        CHECK(b.flow_rate_slope(m) == rel(qm).epsilon(1e-5));
    }
}

TEST_CASE("mu(I): bad input names the parameter") {
    scene<double> s;
    rheology::jop_rheology<double> r;
    CHECK_THROWS_WITH_AS(rheology::side_wall_mu_of_i_term<double>(s, r, 0.0), doctest::Contains("band_width"), invalid_parameter);
    r.mu_2 = 0.1;
    CHECK_THROWS_WITH_AS(rheology::side_wall_mu_of_i_term<double>(s, r, 0.01), doctest::Contains("mu_2"), invalid_parameter);
    r = {};
    r.I_0 = 0;
    CHECK_THROWS_WITH_AS(rheology::side_wall_mu_of_i_term<double>(s, r, 0.01), doctest::Contains("I_0"), invalid_parameter);
}
