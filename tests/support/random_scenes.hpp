#pragma once
// Seeded random scenes for the balance and model tests, spanning the continuum model's
// range: D_s 10-63 mm, D_o/D_s 0.1-0.45, d = D_o/(4-20), M 1 g-1 kg (log-uniform),
// M_p 0 (30 %) or 1 g-10 kg (log-uniform), mu_o 0.05-0.5, alpha 0.5-5, gamma 0-3,
// beta 0.3-1, tan(delta) 0.1-0.6; the rest the paper's.
#include <cmath>
#include <random>

#include <grandis/core/parameters.hpp>

namespace grandis_test {

/// Scenes per property test drawn from random_balance_scene (fewer under the sanitizers).
#ifdef GRANDIS_SANITIZE_BUILD
inline constexpr int balance_property_scenes = 40;
#else
inline constexpr int balance_property_scenes = 300;
#endif

/// A scene and a column mass (kg) drawn from the ranges above.
struct scene_draw {
    grandis::scene<double> s;
    double mass;
};

inline scene_draw random_balance_scene(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
    auto log_in = [&](double lo, double hi) { return std::exp(in(std::log(lo), std::log(hi))); };
    grandis::scene<double> s;
    s.silo.silo_diameter = in(0.010, 0.063);
    s.silo.orifice_diameter = s.silo.silo_diameter * in(0.1, 0.45);
    s.grains.diameter = s.silo.orifice_diameter / in(4, 20);
    s.piston_mass = u(rng) < 0.3 ? 0.0 : log_in(1e-3, 10);
    s.constants.mu_o = in(0.05, 0.5);
    s.constants.alpha = in(0.5, 5);
    s.constants.gamma = in(0, 3);
    s.constants.beta = in(0.3, 1);
    s.constants.tan_delta = in(0.1, 0.6);
    return {s, log_in(1e-3, 1)};
}

}  // namespace grandis_test
