#pragma once
// Seeded scenes for the rate-dependent (mu(I)) tests: random_balance_scene (its ranges in
// random_scenes.hpp) with a rheology mu_s = mu_o, mu_2 - mu_s 0.05-0.5, I_0 0.05-0.5 and a
// shear band 2-50 d wide (log-uniform).
#include <random>

#include <grandis/rheology/mu_of_i.hpp>

#include "draws.hpp"
#include "random_scenes.hpp"

namespace grandis_test {

/// A scene, its column mass, a mu(I) rheology and a band width (m).
struct mu_of_i_draw {
    grandis::scene<double> s;                     ///< the scene
    double mass;                                  ///< M (kg)
    grandis::rheology::jop_rheology<double> r;    ///< mu(I)
    double band;                                  ///< the shear band's width (m)
};

inline mu_of_i_draw random_mu_of_i_scene(std::mt19937_64& rng) {
    const auto d = random_balance_scene(rng);
    mu_of_i_draw out{d.s, d.mass, {}, 0};
    out.r.mu_s = d.s.constants.mu_o;
    out.r.mu_2 = out.r.mu_s + uniform(rng, 0.05, 0.5);
    out.r.I_0 = uniform(rng, 0.05, 0.5);
    out.band = d.s.grains.diameter * log_uniform(rng, 2, 50);
    return out;
}

}  // namespace grandis_test
