#pragma once
// What the DEM kernel reports besides the grain state: the error that stops a run
// (run_error), the worst overlap of a force evaluation (overlap_record), the forces,
// powers and energies of a step (step_tally) and the log of removed grains
// (removal_record).

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace grandis::dem {

/// A run that cannot go on: a grain with a non-finite position, one that escaped the
/// domain, went through a wall, or overlaps a partner or a wall beyond the limit. The
/// message names the grain, the step and the quantity; the state is left as it was when
/// the problem was found (nothing is written after it).
class run_error : public std::runtime_error {
public:
    /// `what`: the message; `grain`: the grain's id; `step`: the step count when it was
    /// found; `quantity`: what went wrong (e.g. "x", "overlap", "grains_lost").
    run_error(const std::string& what, std::uint32_t grain, std::uint64_t step, std::string quantity)
        : std::runtime_error(what), grain_(grain), step_(step), quantity_(std::move(quantity)) {}
    [[nodiscard]] std::uint32_t grain() const noexcept { return grain_; }       ///< the grain's id
    [[nodiscard]] std::uint64_t step() const noexcept { return step_; }         ///< the step it happened in
    [[nodiscard]] const std::string& quantity() const noexcept { return quantity_; } ///< e.g. "x", "overlap"

private:
    std::uint32_t grain_;
    std::uint64_t step_;
    std::string quantity_;
};

/// The largest overlap beyond the limit found in one force evaluation (indices of the
/// current order; wall: -1 a pair, else the wall_kind).
struct overlap_record {
    double ratio{0};          ///< overlap / (r_i + r_j), or / (2 r_i) for a wall
    double overlap{0};        ///< m
    /// \var grain
    /// index of the overlapping grain
    /// \var partner
    /// index of the other grain of a pair (a wall: the grain itself)
    std::size_t grain{0}, partner{0};
    /// -1: a pair; a wall: 0 side wall, 1 base plane, 2 orifice rim edge, 3 piston
    int wall{-1};
    /// Keeps `o` instead if its ratio is larger.
    void keep_worse(const overlap_record& o) {
        if (o.ratio > ratio) *this = o;
    }
};

/// What one step's forces cost the grains, summed over the step (for the energy terms).
struct step_tally {
    double dissipation{0};     ///< power dissipated in all contacts (W)
    double base_force{0};      ///< downward force of the grains on base + plug (N)
    double side_force{0};      ///< radial force on the side wall (N)
    double piston_force{0};    ///< upward force of the grains on the piston (N)
    double piston_power{0};    ///< power of the piston on the grains (W)
    double elastic_normal{0};  ///< sum of the normal springs' elastic energies (J; Hertz: 8/15 Y* sqrt(R*) delta^(5/2))
    double elastic_tangential{0}; ///< sum |F_t|^2 / (2 k_t) (J)
    overlap_record worst_overlap{}; ///< the worst contact beyond max_overlap_fraction (ratio 0: none)
    /// Adds another thread's tally: sums the forces, powers and energies, keeps the worse overlap.
    void add(const step_tally& o) {
        dissipation += o.dissipation; base_force += o.base_force; side_force += o.side_force;
        piston_force += o.piston_force; piston_power += o.piston_power;
        elastic_normal += o.elastic_normal; elastic_tangential += o.elastic_tangential;
        worst_overlap.keep_worse(o.worst_overlap);
    }
};

/// A grain that left through z = removal_z.
struct removal_record {
    /// simulated time of the step that removed it (s)
    double time;
    /// its mass (kg, > 0)
    double mass;
    /// its id (particle_system::add())
    std::uint32_t id;
};

} // namespace grandis::dem
