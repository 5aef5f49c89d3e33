// Kernel invariants: energy conservation without dissipation, the cell list against an
// O(N^2) search, contact history across rebuilds, determinism with threads.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <grandis/dem/dem.hpp>

#include "scenes.hpp"

using namespace grandis::dem;

namespace {

constexpr double Y = 70e6, nu = 0.25, rho = 2500;

// Grains in a closed cylinder (plugged base, side wall), dropped from a loose lattice.
particle_system closed_box(double e, double mu, int threads, std::size_t n = 150, std::uint64_t seed = 7,
                           double dt = 2e-6) {
    particle_system s;
    const material m{Y, nu};
    s.pp = s.pw = contact_constants::make(m, m, e, mu);
    s.dt = dt;
    s.skin = 0.1e-3;
    s.threads = threads;
    s.walls.side = true;
    s.walls.silo_radius = 3e-3;
    s.walls.base = true;
    s.walls.plugged = true;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    std::size_t k = 0;
    for (int layer = 0; k < n; ++layer)
        for (int ix = -2; ix <= 2 && k < n; ++ix)
            for (int iy = -2; iy <= 2 && k < n; ++iy) {
                const double px = ix * 1.1e-3, py = iy * 1.1e-3;
                if (px * px + py * py > 2.4e-3 * 2.4e-3) continue;
                s.add(px, py, 0.6e-3 + layer * 1.1e-3, 0.5e-3 * (1 + 0.05 * u(rng)), rho, 0.1 * u(rng), 0.1 * u(rng),
                      -0.2);
                ++k;
            }
    s.initialise();
    return s;
}

double total_energy(const particle_system& s) {
    double e = s.tally.elastic_normal + s.tally.elastic_tangential;
    for (std::size_t i = 0; i < s.size(); ++i) e += s.kinetic(i) - s.mass[i] * s.gravity[2] * s.z[i];
    return e;
}

} // namespace

TEST_CASE("energy is conserved with e = 1 and mu = 0 (drift below 0.1 % of the peak kinetic energy)") {
    particle_system s = closed_box(1.0, 0.0, 1);
    const double e0 = total_energy(s);
    double k0 = 0;
    for (std::size_t i = 0; i < s.size(); ++i) k0 += s.kinetic(i);
    // 40 ms: the grains fall about 8 mm, collide with the base, with each other and the wall.
    double worst = 0, kmax = k0, zmin = 1;
    for (int k = 0; k < 20000; ++k) {
        s.step();
        for (std::size_t i = 0; i < s.size(); ++i) zmin = std::min(zmin, s.z[i] - s.radius[i]);
        if (k % 100 == 0) {
            worst = std::max(worst, std::abs(total_energy(s) - e0));
            double kin = 0;
            for (std::size_t i = 0; i < s.size(); ++i) kin += s.kinetic(i);
            kmax = std::max(kmax, kin);
        }
    }
    INFO("max |E - E0| = " << worst << " J, max kinetic energy " << kmax << " J");
    CHECK(zmin < 0); // the grains hit the base: collisions were exercised
    CHECK(worst < 1e-3 * kmax);
    CHECK(s.tally.dissipation == 0.0);
}

namespace {
// Relative mismatch (E_0 - E_1)/D - 1 of 20 ms in the closed box: E the mechanical energy
// (kinetic, gravity, Hertz and tangential-spring energy), D the booked dissipation.
double balance_mismatch(double e, double mu, std::uint64_t seed, double dt) {
    particle_system s = closed_box(e, mu, 1, 60, seed, dt);
    const double e0 = total_energy(s);
    double dissipated = 0;
    const int steps = static_cast<int>(std::lround(0.02 / dt));
    for (int k = 0; k < steps; ++k) {
        s.step();
        dissipated += s.tally.dissipation * s.dt;
    }
    const double e1 = total_energy(s);
    INFO("e " << e << " mu " << mu << " seed " << seed << " dt " << dt << ": E0 " << e0 << " E1 " << e1
              << " dissipated " << dissipated);
    REQUIRE(dissipated > 0.1 * e0); // the run exercised the losses
    return (e0 - e1) / dissipated - 1;
}
} // namespace

// Seeded scenes: restitution e in [0.3, 1], friction mu in [0.1, 1] (and mu = 0), 60 grains dropped in
// the closed box for 20 ms at dt = 2 us (0.12 Rayleigh times) and at dt/2. The booked
// power uses the half-step velocities, so the balance closes at first order in dt: the
// mismatch m halves with dt and its extrapolation 2 m(dt/2) - m(dt) is zero up to the
// next order (measured |.| <= 1.1e-2, at e = 1, mu = 1; below 3e-3 elsewhere; m(2 us)
// between -1.8 % and -11 %). Booking only gamma v^2 and -F_t . v_t (no stiffening of the
// loaded tangential spring, -F_t . v_t when the Coulomb cap bites) leaves a dt-independent
// gap of up to 10 % (2.5 % at e = 0.5, mu = 0.5).
TEST_CASE("the dissipated energy closes the balance at first order in dt (seeded e, mu)") {
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> ue(0.3, 1.0), umu(0.1, 1.0);
    std::vector<std::pair<double, double>> scenes{{0.5, 0.5}, {1.0, 1.0}, {0.5, 0.0}};
    for (int k = 0; k < 5; ++k) scenes.emplace_back(ue(rng), umu(rng));
    std::uint64_t seed = 1;
    for (const auto& [e, mu] : scenes) {
        const double dt = 2e-6;
        const double m1 = balance_mismatch(e, mu, seed, dt), m2 = balance_mismatch(e, mu, seed, dt / 2);
        INFO("e " << e << " mu " << mu << ": mismatch " << m1 << " at dt, " << m2 << " at dt/2");
        CHECK(std::abs(m1) < 0.12);
        CHECK(std::abs(m2) < 0.6 * std::abs(m1) + 1e-3); // first order: halves with dt
        CHECK(std::abs(2 * m2 - m1) < 0.015);             // the extrapolated balance closes
        ++seed;
    }
}

TEST_CASE("the cell list finds exactly the pairs of an O(N^2) search") {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 6; ++trial) {
        particle_system s;
        s.skin = (trial % 2 ? 0.05 : 0.2) * 1e-3;
        s.threads = 1 + trial % 2;
        const double box = trial < 4 ? 8e-3 : 40e-3; // dense and sparse
        const std::size_t n = 400 + 100 * static_cast<std::size_t>(trial);
        for (std::size_t i = 0; i < n; ++i)
            s.add(box * u(rng), box * u(rng), 0.5 * box * u(rng), 0.5e-3 * (0.7 + 0.6 * u(rng)), rho);
        std::set<std::pair<std::uint32_t, std::uint32_t>> brute;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = i + 1; j < n; ++j) {
                const double dx = s.x[i] - s.x[j], dy = s.y[i] - s.y[j], dz = s.z[i] - s.z[j];
                const double c = s.radius[i] + s.radius[j] + s.skin;
                if (dx * dx + dy * dy + dz * dz < c * c) brute.emplace(std::min(s.id[i], s.id[j]), std::max(s.id[i], s.id[j]));
            }
        const auto cells = s.pairs_within(s.skin);
        const std::set<std::pair<std::uint32_t, std::uint32_t>> found(cells.begin(), cells.end());
        CHECK(cells.size() == found.size()); // no pair listed twice
        CHECK(found == brute);
        CHECK(!brute.empty());
    }
}

TEST_CASE("contact history survives a rebuild that reorders the grains") {
    particle_system s = closed_box(0.95, 0.5, 1, 120);
    for (int k = 0; k < 15000; ++k) s.step(); // settled: many sticking contacts
    s.compute_forces();
    std::vector<double> before(s.size());
    std::size_t loaded = 0;
    for (std::size_t i = 0; i < s.size(); ++i) before[s.id[i]] = s.fx[i];
    for (std::size_t k = 0; k < s.shear.size(); k += 3) loaded += s.shear[k] != 0 || s.shear[k + 1] != 0;
    REQUIRE(loaded > 10);
    // A rebuild re-sorts the grains by cell and maps every history to its new slot;
    // forces recomputed from the same state must agree with the unrebuilt copy.
    particle_system t = s;
    t.rebuild();
    t.compute_forces();
    s.compute_forces();
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        const std::size_t j = s.index_of(t.id[i]);
        worst = std::max(worst, std::abs(t.fx[i] - s.fx[j]));
        scale = std::max(scale, std::abs(s.fx[j]));
    }
    CHECK(worst <= 1e-9 * scale);
    // And a wiped history changes them.
    particle_system w = s;
    w.clear_pair_history();
    w.compute_forces();
    double diff = 0;
    for (std::size_t i = 0; i < w.size(); ++i) diff = std::max(diff, std::abs(w.fx[i] - s.fx[i]));
    CHECK(diff > 1e-3 * scale);
}

TEST_CASE("deterministic for a fixed thread count; 1 and 2 threads agree closely") {
    auto run = [](int threads) {
        particle_system s = closed_box(0.95, 0.5, threads, 150);
        for (int k = 0; k < 4000; ++k) s.step();
        std::vector<double> z(s.size());
        for (std::size_t i = 0; i < s.size(); ++i) z[s.id[i]] = s.z[i];
        return z;
    };
    const auto a = run(2), b = run(2), c = run(1);
    CHECK(a == b);
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - c[i]));
    CHECK(worst < 1e-6); // chaotic divergence from summation order stays small over 8 ms
}

TEST_CASE("teams of 2 to 4 threads give one thread's forces to rounding (seeded boxes)") {
    // Each extra thread clears and adds only the grains its rows' pairs reach: a grain
    // left out would miss a whole contact force, far above the rounding of the order of
    // summation checked here. Scenes: tests/dem/scenes.hpp, 1500 steps (most grains resting in contact).
    for (std::uint64_t seed = 21; seed <= 26; ++seed) {
        particle_system one = grandis_test::random_box(seed, 1);
        for (int k = 0; k < 1500; ++k) one.step();
        for (int threads = 2; threads <= 4; ++threads) {
            particle_system many = one;
            many.threads = threads;
            many.invalidate();
            many.refresh_forces();
            particle_system ref = one;
            ref.invalidate();
            ref.refresh_forces();
            double worst = 0, scale = 0;
            using field = const grain_array<double> particle_system::*;
            const field forces[3] = {&particle_system::fx, &particle_system::fy, &particle_system::fz};
            const field torques[3] = {&particle_system::tx, &particle_system::ty, &particle_system::tz};
            for (std::size_t i = 0; i < ref.size(); ++i) {
                const double weight = std::abs(ref.mass[i] * ref.gravity[2]); // each grain's own scale
                for (int c = 0; c < 3; ++c) {
                    const double f = (ref.*forces[c])[i], t = (ref.*torques[c])[i];
                    worst = std::max(worst, std::abs((many.*forces[c])[i] - f) / (std::abs(f) + weight));
                    worst = std::max(worst, std::abs((many.*torques[c])[i] - t) / (std::abs(t) + weight * ref.radius[i]));
                    scale = std::max(scale, std::abs(f));
                }
            }
            INFO("seed " << seed << ", " << threads << " threads, " << ref.size() << " grains, " << ref.nbr.size()
                         << " list entries");
            REQUIRE(scale > 0);
            CHECK(worst < 1e-9);
        }
    }
}
