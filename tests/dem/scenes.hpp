#pragma once
// Seeded random scenes for the DEM kernel tests: grains dropped from a jittered lattice
// into a closed cylinder (side wall, plugged base). Ranges: 60-240 grains, mean radius
// 0.3-0.7 mm, polydispersity 0-10 %, e 0.3-0.95, mu (pair and wall) 0.1-1, Y 2e7-2e8 Pa,
// initial speeds up to 0.3 m/s; dt 0.2 of the pair Hertz time at 1 m/s.
#include <cmath>
#include <cstdint>
#include <random>

#include <grandis/dem/dem.hpp>

namespace grandis_test {

inline grandis::dem::particle_system random_box(std::uint64_t seed, int threads) {
    using namespace grandis::dem;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
    const double r = in(0.3e-3, 0.7e-3), poly = in(0, 0.1), rho = 2500;
    const auto n = static_cast<std::size_t>(in(60, 240));
    const material m{std::exp(in(std::log(2e7), std::log(2e8))), 0.25};
    particle_system s;
    s.pp = contact_constants::make(m, m, in(0.3, 0.95), in(0.1, 1.0));
    s.pw = contact_constants::make(m, m, in(0.3, 0.95), in(0.1, 1.0));
    const double mass = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    s.dt = 0.2 * hertz_contact_time(s.pp.Y_eff, r / 2, mass / 2, 1.0);
    s.skin = 0.2 * r;
    s.threads = threads;
    s.walls.side = true;
    s.walls.silo_radius = 6 * r;
    s.walls.base = true;
    s.walls.plugged = true;
    const double a = 2.3 * r;
    std::size_t k = 0;
    for (int layer = 0; k < n; ++layer)
        for (int ix = -3; ix <= 3 && k < n; ++ix)
            for (int iy = -3; iy <= 3 && k < n; ++iy) {
                const double px = ix * a + 0.1 * r * (u(rng) - 0.5), py = iy * a + 0.1 * r * (u(rng) - 0.5);
                if (std::hypot(px, py) > s.walls.silo_radius - 1.2 * r) continue;
                s.add(px, py, 1.2 * r + layer * a, r * (1 + poly * (2 * u(rng) - 1)), rho, in(-0.3, 0.3), in(-0.3, 0.3),
                      in(-0.3, 0.0));
                ++k;
            }
    s.initialise();
    return s;
}

}  // namespace grandis_test
