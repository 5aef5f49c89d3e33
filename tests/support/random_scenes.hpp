#pragma once
// Seeded random scenes for the balance and model tests, spanning the continuum model's
// range: D_s 10-63 mm, D_o/D_s 0.1-0.45, d = D_o/(4-20), M 1 g-1 kg (log-uniform),
// M_p 0 (30 %) or 1 g-10 kg (log-uniform), mu_o 0.05-0.5, alpha 0.5-5, gamma 0-3,
// beta 0.3-1, tan(delta) 0.1-0.6; the rest the paper's. random_wide_scene draws over far
// wider ranges, every flag of `grandis discharge` (below).
#include <algorithm>
#include <cmath>
#include <random>

#include <grandis/core/parameters.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/stress/walters.hpp>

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

/// A scene drawn over the whole range `grandis discharge` accepts in practice, for the
/// dynamics solvers: (log-uniform unless said) D_s 0.01-1 m; D_o/D_s 0.03-0.95 (uniform);
/// d = D_o/n, n 4-300 (so D_e = D_o - k d >= D_o/4 for k <= 3); rho 300-2e4 kg/m^3;
/// phi 0.3-0.74 (uniform); g 1-30 m/s^2; uniform: k 0-3, beta 0-1.5, mu_o 0.05-0.6,
/// alpha 0-10, gamma 0-6, tan(delta) 0.1-1.6, particle-wall friction 0.1-1.2;
/// rho_o/rho_b 0.01-1; M_p = 0 for 30 %, else 1e-3-1e3 kg; M0 = x M_x with x 1e-3-1e6
/// (M_x = rho_b A_s D_s/(4B), the decay mass of H: from columns far shorter than their
/// knee to columns a million decay masses tall), at least one grain.
inline scene_draw random_wide_scene(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
    auto log_in = [&](double lo, double hi) { return std::exp(in(std::log(lo), std::log(hi))); };
    grandis::scene<double> s;
    s.silo.silo_diameter = log_in(0.01, 1);
    s.silo.orifice_diameter = s.silo.silo_diameter * in(0.03, 0.95);
    s.grains.diameter = s.silo.orifice_diameter / log_in(4, 300);
    s.grains.material_density = log_in(300, 2e4);
    s.grains.packing_fraction = in(0.3, 0.74);
    s.gravity = log_in(1, 30);
    auto& c = s.constants;
    c.k = in(0, 3);
    c.beta = in(0, 1.5);
    c.mu_o = in(0.05, 0.6);
    c.alpha = in(0, 10);
    c.gamma = in(0, 6);
    c.tan_delta = in(0.1, 1.6);
    s.grains.wall_friction = in(0.1, 1.2);
    c.outlet_density_ratio = log_in(0.01, 1);
    s.piston_mass = u(rng) < 0.3 ? 0.0 : log_in(1e-3, 1e3);
    const double x = log_in(1e-3, 1e6);
    const double mx = grandis::energy::make_quasi_static_balance(s, grandis::stress::make_walters(s)).decay_mass();
    const double grain = s.grains.material_density * 3.141592653589793 * std::pow(s.grains.diameter, 3) / 6;
    return {s, std::max(x * mx, grain)};
}

}  // namespace grandis_test
