// rheology/friction_hill.hpp: the friction hill's orifice pressure p_o / P.
//
// Property tests over 2000 seeded layers (400 under the sanitizers): R_s 4-50 mm (log-uniform), R_o / R_s 0-0.8,
// h 0.05 mm-1 m (log-uniform), mu 0-1 (0 in one draw of ten), so u = 2 mu (R_s - R_o) / h
// runs from 0 to about 1600 (the identity is checked up to u = 700; p_o / P underflows to 0
// near 740):
// - the load identity p_o (pi R_o^2 + integral 2 pi r e^{2 mu (r - R_o)/h} dr) = P pi R_s^2,
//   the integral by adaptive Gauss-Kronrod quadrature (Boost), scaled by e^{-u};
// - no friction or a thick layer: p_o = P; a thin layer: (mu R_s / h) e^{-u} (1 + O(h / (mu L)));
// - p_o / P rises with h and falls with mu (up to u = 600), and is continuous where the evaluation switches
//   form (u = 1e-3, u = 1).
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <grandis/rheology/friction_hill.hpp>

#include "draws.hpp"
#include "relative.hpp"

namespace rh = grandis::rheology;
using grandis_test::log_uniform;
using grandis_test::uniform;

namespace {
#ifdef GRANDIS_SANITIZE_BUILD
constexpr int layers = 400;  // the adaptive quadrature is slow under ASan/UBSan
#else
constexpr int layers = 2000;
#endif
struct layer {
    double rs, ro, h, mu;
};
layer draw(std::mt19937_64& rng) {
    layer l;
    l.rs = log_uniform(rng, 0.004, 0.05);
    l.ro = l.rs * uniform(rng, 0, 0.8);
    l.h = log_uniform(rng, 5e-5, 1.0);
    l.mu = uniform(rng, 0, 1) < 0.1 ? 0.0 : uniform(rng, 0, 1);
    return l;
}
}  // namespace

TEST_CASE("friction hill: the orifice pressure carries the piston's load") {
    std::mt19937_64 rng(1881);
    for (int i = 0; i < layers; ++i) {
        const layer l = draw(rng);
        const double a = 2 * l.mu / l.h, u = a * (l.rs - l.ro);
        if (u > 700) continue;
        const double ratio = rh::friction_hill_pressure_ratio(l.rs, l.ro, l.h, l.mu);
        // integral of 2 r e^{a (r - R_o)} dr over [R_o, R_s], times e^{-u}
        const double scaled = boost::math::quadrature::gauss_kronrod<double, 31>::integrate(
            [&](double r) { return 2 * r * std::exp(a * (r - l.rs)); }, l.ro, l.rs, 15, 1e-13);
        INFO("R_s " << l.rs << " R_o " << l.ro << " h " << l.h << " mu " << l.mu << " u " << u);
        CHECK(ratio * (l.ro * l.ro * std::exp(-u) + scaled) == rel(l.rs * l.rs * std::exp(-u)).epsilon(1e-9));
        CHECK(ratio > 0);
        CHECK(ratio <= 1 + 1e-15);
    }
}

TEST_CASE("friction hill: limits") {
    std::mt19937_64 rng(7);
    for (int i = 0; i < 500; ++i) {
        const layer l = draw(rng);
        // no friction: the layer passes the piston's pressure on
        CHECK(rh::friction_hill_pressure_ratio(l.rs, l.ro, l.h, 0.0) == rel(1.0).epsilon(1e-14));
        if (l.mu == 0) continue;
        const double length = l.rs - l.ro;
        // a layer 1e6 times thicker than mu L: p_o = P (1 - O(u))
        CHECK(rh::friction_hill_pressure_ratio(l.rs, l.ro, 1e6 * l.mu * length, l.mu) == rel(1.0).epsilon(1e-5));
        // a thin layer, h = mu L / 200 (u = 400): (mu R_s / h) e^{-u}, to O(h / (mu L)) = 0.5 %
        const double h = l.mu * length / 200;
        const double thin = (l.mu * l.rs / h) * std::exp(-2 * l.mu * length / h);
        CHECK(rh::friction_hill_pressure_ratio(l.rs, l.ro, h, l.mu) == rel(thin).epsilon(0.012));
        // rises with h, falls with mu (where it has not underflowed: u < 600)
        if (2 * 1.1 * l.mu * length / l.h < 600) CHECK(rh::friction_hill_pressure_ratio(l.rs, l.ro, 1.1 * l.h, l.mu) > rh::friction_hill_pressure_ratio(l.rs, l.ro, l.h, l.mu));
        if (2 * 1.1 * l.mu * length / l.h < 600) CHECK(rh::friction_hill_pressure_ratio(l.rs, l.ro, l.h, 1.1 * l.mu) < rh::friction_hill_pressure_ratio(l.rs, l.ro, l.h, l.mu));
        // continuous where the evaluation changes form
        for (double u_switch : {1e-3, 1.0}) {
            const double h_switch = 2 * l.mu * length / u_switch;
            CHECK(rh::friction_hill_pressure_ratio(l.rs, l.ro, h_switch * (1 + 1e-13), l.mu) ==
                  rel(rh::friction_hill_pressure_ratio(l.rs, l.ro, h_switch * (1 - 1e-13), l.mu)).epsilon(1e-11));
        }
    }
}

TEST_CASE("friction hill: bad input names the argument") {
    CHECK_THROWS_WITH_AS(rh::friction_hill_pressure_ratio(0.0, 0.0, 0.001, 0.5), doctest::Contains("silo_radius"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(rh::friction_hill_pressure_ratio(0.006, 0.006, 0.001, 0.5), doctest::Contains("orifice_radius"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(rh::friction_hill_pressure_ratio(0.006, 0.003, 0.0, 0.5), doctest::Contains("layer_thickness"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(rh::friction_hill_pressure_ratio(0.006, 0.003, 0.001, -0.1), doctest::Contains("friction"), grandis::invalid_parameter);
    CHECK_THROWS_AS(rh::friction_hill_pressure_ratio(0.006, 0.003, std::nan(""), 0.5), grandis::invalid_parameter);
}
