#pragma once
// The fill of the silo: the jittered, alternately offset square lattice the grains are
// drawn on, either added at once (silo_config::pour = false) or kept and poured layer by
// layer just above the highest grain (silo_fill), and the re-insertion of discharged
// grains above the column (reinsert_grains).

#include <algorithm>
#include <array>
#include <cstddef>
#include <utility>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/random.hpp>
#include <grandis/dem/silo_config.hpp>
#include <grandis/dem/system.hpp>

namespace grandis::dem {

/// The fill of a run: the lattice drawn at the start and, when pouring, the layers still
/// to pour and their schedule (part of a checkpoint).
struct silo_fill {
    /// A grain still to pour: its lattice position (z relative to its layer), radius and
    /// horizontal velocity.
    struct pending_grain {
        /// \var x
        /// position x (m)
        /// \var y
        /// position y (m)
        /// \var z
        /// height above its layer's level (m)
        /// \var r
        /// radius (m)
        /// \var vx
        /// velocity x (m/s)
        /// \var vy
        /// velocity y (m/s)
        double x, y, z, r, vx, vy;
    };
    double top_of_fill{0};                 ///< top of the lattice (m): the fall time and the profile bins follow it
    std::vector<pending_grain> pending;    ///< grains still to pour, layer by layer
    std::vector<std::size_t> layer_end;    ///< end index in `pending` of each layer
    std::size_t pour_layer{0};             ///< the next layer to pour
    double pour_next{0};                   ///< simulated time of the next layer (s)
    double pour_layer_spacing{0};          ///< the lattice spacing a (m)
    double last_insert{0};                 ///< simulated time of the last layer poured (s)

    /// Whether layers are still to pour.
    [[nodiscard]] bool pouring() const { return pour_layer < layer_end.size(); }

    /// Lattice insertion: layers of a square lattice (alternately offset) with spacing
    /// slightly above the largest diameter, jittered, so that no two grains overlap. Adds
    /// them to sys at once, or keeps them to pour (cfg.pour); sizes sys's wall profile.
    void draw(const silo_config& cfg, random_engine& rng, particle_system& sys) {
        const auto& g = cfg.physics.grains;
        const double rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
        const double a = 2 * rmax * 1.05;
        const double jitter = 0.4 * (a - 2 * rmax);
        const double R = sys.walls.silo_radius - rmax * 1.02 - jitter;
        const auto u = [](random_engine& e) { return uniform_real(e, -1.0, 1.0); }; // portable across standard libraries
        if (R < 0)
            throw invalid_parameter("silo_diameter", cfg.physics.silo.silo_diameter,
                                    "> 2.2 (1 + polydispersity) d: the grains must fit in the silo");
        std::vector<std::pair<double, double>> layer[2];
        for (int L = 0; L < 2; ++L) {
            const double off = L * 0.5 * a;
            const int k = static_cast<int>(R / a) + 2;
            for (int ix = -k; ix <= k; ++ix)
                for (int iy = -k; iy <= k; ++iy) {
                    const double px = ix * a + off, py = iy * a + off;
                    if (px * px + py * py <= R * R) layer[L].emplace_back(px, py);
                }
        }
        if (layer[0].empty() && layer[1].empty())
            throw invalid_parameter("silo_diameter", cfg.physics.silo.silo_diameter, "wide enough for one grain");
        std::size_t placed = 0;
        double zl = rmax * 1.02 + jitter;
        const double phi_guess = 0.58;
        for (int L = 0; placed < cfg.grains; ++L, zl += a) {
            std::vector<pending_grain> layer_grains;
            for (const auto& [px, py] : layer[L % 2]) {
                if (placed == cfg.grains) break;
                const double r = 0.5 * g.diameter * (1 + cfg.polydispersity * u(rng));
                layer_grains.push_back({px + jitter * u(rng), py + jitter * u(rng), jitter * u(rng), r, 0.05 * u(rng),
                                        0.05 * u(rng)});
                ++placed;
            }
            if (!cfg.pour) {
                for (const auto& q : layer_grains) sys.add(q.x, q.y, zl + q.z, q.r, g.material_density, q.vx, q.vy, 0.0);
            } else {
                pending.insert(pending.end(), layer_grains.begin(), layer_grains.end());
                layer_end.push_back(pending.size());
            }
        }
        if (cfg.pour) {
            // Highest insertion: 3 d above the estimated final column.
            const double h_final = static_cast<double>(cfg.grains) * grain_mass(cfg.physics) /
                                   (phi_guess * g.material_density * silo_area(cfg.physics));
            zl = h_final + 3 * g.diameter;
            pour_layer_spacing = a;
            pour_next = 0;
        }
        top_of_fill = zl + a;
        sys.profile_dz = g.diameter;
        sys.profile_force.assign(static_cast<std::size_t>(top_of_fill / g.diameter) + 4, 0.0);
    }

    /// Drops the next lattice layer just above everything already in the silo, falling at
    /// cfg.pour_speed, and schedules the one after it.
    void pour_next_layer(const silo_config& cfg, particle_system& sys) {
        const auto& g = cfg.physics.grains;
        const std::size_t b = pour_layer == 0 ? 0 : layer_end[pour_layer - 1], e = layer_end[pour_layer];
        // Just above the highest grain (the column or the previous, still falling layer).
        double ztop = 0;
        for (std::size_t i = 0; i < sys.size(); ++i) ztop = std::max(ztop, sys.z[i] + sys.radius[i]);
        const double rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
        const double zl = ztop + 1.1 * rmax + 0.4 * (pour_layer_spacing - 2 * rmax);
        for (std::size_t k = b; k < e; ++k) {
            const auto& q = pending[k];
            sys.add(q.x, q.y, zl + q.z, q.r, g.material_density, q.vx, q.vy, -cfg.pour_speed);
        }
        ++pour_layer;
        last_insert = sys.time;
        // The previous layer falls at least v t: spacing plus a margin before the next.
        pour_next = sys.time + 1.2 * pour_layer_spacing / cfg.pour_speed;
        if (pour_layer == layer_end.size()) { pending.clear(); pending.shrink_to_fit(); }
    }
};

/// Drops `k` grains at random points 1.5 d above the highest grain, at rest (the
/// re-insertion of discharged grains); adds their potential energy m g z to `inserted_u`.
inline void reinsert_grains(const silo_config& cfg, random_engine& rng, particle_system& sys, std::size_t k, double& inserted_u) {
    const auto& g = cfg.physics.grains;
    double zmax = 0;
    for (std::size_t i = 0; i < sys.size(); ++i) zmax = std::max(zmax, sys.z[i]);
    const double rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
    const double R = sys.walls.silo_radius - 1.02 * rmax;
    const auto u = [](random_engine& e) { return uniform_real(e, -1.0, 1.0); }; // portable across standard libraries
    std::vector<std::array<double, 3>> placed;
    const double z_ins = zmax + 1.5 * g.diameter;
    for (std::size_t q = 0; q < k; ++q) {
        double px = 0, py = 0, pz = z_ins;
        for (int attempt = 0;; ++attempt) {
            px = R * u(rng);
            py = R * u(rng);
            if (px * px + py * py > R * R) continue;
            bool ok = true;
            for (const auto& p : placed)
                if ((p[0] - px) * (p[0] - px) + (p[1] - py) * (p[1] - py) + (p[2] - pz) * (p[2] - pz) <
                    4.4 * rmax * rmax)
                    ok = false;
            if (ok) break;
            if (attempt > 200) { pz += 2.2 * rmax; attempt = 0; }
        }
        const double r = 0.5 * g.diameter * (1 + cfg.polydispersity * u(rng));
        sys.add(px, py, pz, r, g.material_density);
        placed.push_back({px, py, pz});
        const std::size_t i = sys.size() - 1;
        inserted_u += sys.mass[i] * cfg.physics.gravity * pz;
    }
}

} // namespace grandis::dem
