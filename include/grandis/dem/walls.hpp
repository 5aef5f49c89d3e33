#pragma once
// The silo's walls in the DEM kernel: their description (wall_setup: the cylinder, the
// base plane with its orifice and rim edge, the plug, the piston), the rows of wall-contact
// histories kept for the grains that loaded a wall spring (wall_history_rows), and the
// wall loop of one grain (wall_forces: which walls it touches, with what normal and
// overlap; the forces come from force_loop.hpp's wall_contact with the run's law).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <grandis/dem/force_loop.hpp>

namespace grandis::dem {

/// The walls of the silo. The silo axis is z, the base is the plane z = 0.
struct wall_setup {
    bool side{false};            ///< cylinder x^2 + y^2 = R_s^2
    double silo_radius{0};       ///< R_s (m)
    bool base{false};            ///< base plane z = 0 (an annulus R_o <= r <= R_s)
    double orifice_radius{0};    ///< R_o (m); 0: closed base
    bool plugged{true};          ///< plug closes the orifice: the base is a full plane
    bool piston{false};          ///< rigid disc z = z_p, pressing down on the grains
    double piston_mass{0};       ///< M_p (kg)
    double piston_radius{0};     ///< slightly less than R_s; frictionless against the wall
    double removal_z{-1e300};    ///< grains whose centre falls below this are removed (m)
};

/// The kinds of wall contact (overlap_record::wall, run_error messages).
enum wall_kind : int { side_wall = 0, base_plane, rim_edge, piston_disc };

/// The wall's name in a run_error message ("a grain" for -1, a pair).
inline const char* wall_name(int w) {
    switch (w) {
        case side_wall: return "the side wall";
        case base_plane: return "the base (or plug)";
        case rim_edge: return "the orifice rim";
        case piston_disc: return "the piston";
        default: return "a grain";
    }
}

/// The rows of wall-contact histories: a grain gets a row of 9 values (the side wall's,
/// the base's or the orifice rim's, the piston's history, 3 components each) when it
/// first loads a wall's tangential spring (particle_system::wall_slot, wall_shear).
namespace wall_history_rows {
/// wall_slot of a grain without a row
inline constexpr std::uint32_t no_slot = std::numeric_limits<std::uint32_t>::max();
/// Doubles per row: 3 wall kinds (side, base or rim, piston) times 3 components
inline constexpr std::size_t row = 9;
/// Which history of a row: the side wall, the base plane or its orifice rim, the piston.
enum kind : int { side = 0, base = 1, piston = 2 };

/// A history that a grain without a row loaded in a force evaluation: stored after the
/// parallel region, in thread order (rows are only appended there).
struct fresh_history {
    std::uint32_t grain; ///< the grain's index
    int kind;            ///< its kind
    double h[3];         ///< the history
};

/// Keeps h for grain i's wall `kind` in `fresh` if it is not zero.
inline void keep_new(std::vector<fresh_history>& fresh, std::size_t i, int kind, const double h[3]) {
    if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) fresh.push_back({static_cast<std::uint32_t>(i), kind, {h[0], h[1], h[2]}});
}

/// Gives every grain in the lists a row (if it has none) and stores its new histories,
/// list by list (thread order); empties the lists.
inline void store(std::vector<std::vector<fresh_history>>& lists, std::vector<std::uint32_t>& slot, std::vector<double>& shear) {
    for (auto& list : lists) {
        for (const auto& e : list) {
            std::uint32_t& r = slot[e.grain];
            if (r == no_slot) {
                r = static_cast<std::uint32_t>(shear.size() / row);
                shear.resize(shear.size() + row, 0.0);
            }
            double* h = &shear[row * r + 3 * static_cast<std::size_t>(e.kind)];
            h[0] = e.h[0]; h[1] = e.h[1]; h[2] = e.h[2];
        }
        list.clear();
    }
}

/// At a rebuild (after the grains were permuted): drops the rows whose nine values are
/// all zero and renumbers the others in grain order.
inline void compact(std::vector<std::uint32_t>& slot, std::vector<double>& shear) {
    std::vector<double> out;
    std::uint32_t rows = 0;
    for (auto& r : slot) {
        if (r == no_slot) continue;
        const double* h = &shear[row * r];
        if (std::all_of(h, h + row, [](double v) { return v == 0.0; })) {
            r = no_slot;
            continue;
        }
        out.insert(out.end(), h, h + row);
        r = rows++;
    }
    shear = std::move(out);
}
} // namespace wall_history_rows

/// The wall loop of a force evaluation: the walls, the piston's state and the run's
/// settings, and for each grain its wall contacts with the law.
template <contact_law Law>
struct wall_loop {
    Law law;                    ///< the particle-wall law
    grain_pointers g;           ///< the grain arrays
    const std::uint32_t* slot;  ///< particle_system::wall_slot
    double* rows;               ///< particle_system::wall_shear
    wall_setup walls;           ///< the walls
    double piston_z;            ///< the piston's height (m)
    double piston_v;            ///< its velocity (m/s)
    double profile_dz;          ///< bin height of the side-wall force profile (m)
    bool energy_tally;          ///< particle_system::energy_tally
    double dt;                  ///< the time step (s)
    double max_overlap_fraction; ///< particle_system::max_overlap_fraction

    /// The wall contacts of grain i: forces and torques on it, the walls' forces (side,
    /// base and plug, piston, its power) in acc, the side-wall force in the profile bins
    /// `prof` (nbins; nullptr: none), histories advanced when `advance`; a grain without
    /// a history row that loads a wall spring goes to `fresh`.
    void grain(std::size_t i, step_tally& acc, double* prof, std::size_t nbins, bool advance,
               std::vector<wall_history_rows::fresh_history>& fresh) const {
        using namespace wall_history_rows;
        const double ri = g.radius[i];
        const double zero[3] = {0, 0, 0};
        double f[3];
        auto clear = [](double* h) {
            if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) h[0] = h[1] = h[2] = 0.0;
        };
        auto contact = [&](int wall, const double n[3], double delta, const double vw[3], double* h) {
            return wall_contact(law, g, i, wall, n, delta, vw, h, acc, f, advance, energy_tally, dt, max_overlap_fraction);
        };
        // The grain's history row, or none: then every history is zero, and a contact
        // evaluates a zero history in `tmp` and keeps it (keep_new) if it loaded it.
        double* row_i = slot[i] == no_slot ? nullptr : &rows[row * slot[i]];
        const double x = g.x[i], y = g.y[i];
        const double r2xy = x * x + y * y;
        const double inner = walls.silo_radius - ri;
        if (walls.side && inner > 0 && r2xy < inner * inner) {
            if (row_i) clear(row_i + 3 * side); // far from the wall: no square root
        } else if (walls.side) {
            const double rxy = std::sqrt(r2xy);
            const double delta = ri - (walls.silo_radius - rxy);
            double tmp[3] = {0, 0, 0};
            double* h = row_i ? row_i + 3 * side : tmp;
            if (delta > 0 && rxy > 0) {
                const double n[3] = {-x / rxy, -y / rxy, 0};
                const double fnm = contact(side_wall, n, delta, zero, h);
                if (!row_i) keep_new(fresh, i, side, tmp);
                acc.side_force += fnm;
                if (prof && g.z[i] >= 0) {
                    const auto b = static_cast<std::size_t>(g.z[i] / profile_dz);
                    if (b < nbins) prof[b] += fnm;
                }
            } else if (row_i) {
                h[0] = h[1] = h[2] = 0;
            }
        }
        const double z = g.z[i];
        if (walls.base && z >= ri) {
            if (row_i) clear(row_i + 3 * base); // above the base plane and its rim
        } else if (walls.base) {
            double tmp[3] = {0, 0, 0};
            double* h = row_i ? row_i + 3 * base : tmp;
            const double rxy = std::sqrt(x * x + y * y);
            bool touch = false;
            if (walls.plugged || rxy >= walls.orifice_radius) {
                // Plane (or plug): contact from above (or, outside the orifice, from below).
                const double dist = std::abs(z);
                if (dist < ri && (z > 0 || !walls.plugged) && rxy <= walls.silo_radius + ri) {
                    const double n[3] = {0, 0, z >= 0 ? 1.0 : -1.0};
                    contact(base_plane, n, ri - dist, zero, h);
                    acc.base_force += f[2];
                    touch = true;
                }
            } else if (rxy > 0) {
                // Rim edge: the circle r = R_o, z = 0.
                const double ex = x - walls.orifice_radius * x / rxy, ey = y - walls.orifice_radius * y / rxy;
                const double d2 = ex * ex + ey * ey + z * z;
                if (d2 < ri * ri) {
                    const double d = std::sqrt(d2);
                    const double n[3] = {ex / d, ey / d, z / d};
                    contact(rim_edge, n, ri - d, zero, h);
                    acc.base_force += f[2];
                    touch = true;
                }
            }
            if (touch && !row_i) keep_new(fresh, i, base, tmp);
            if (!touch && row_i) h[0] = h[1] = h[2] = 0;
        }
        if (walls.piston) {
            double tmp[3] = {0, 0, 0};
            double* h = row_i ? row_i + 3 * piston : tmp;
            const double delta = ri - (piston_z - z);
            if (delta > 0) {
                const double n[3] = {0, 0, -1};
                const double vw[3] = {0, 0, piston_v};
                contact(piston_disc, n, delta, vw, h);
                if (!row_i) keep_new(fresh, i, piston, tmp);
                acc.piston_force -= f[2];
                acc.piston_power += f[2] * piston_v;
            } else if (row_i) {
                h[0] = h[1] = h[2] = 0;
            }
        }
    }
};

} // namespace grandis::dem
