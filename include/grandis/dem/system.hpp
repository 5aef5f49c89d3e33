#pragma once
// The DEM kernel: spheres in struct-of-arrays storage, velocity Verlet (LIGGGHTS' fix
// nve/sphere), linked cells + half Verlet lists with a skin, contact history carried
// across rebuilds and particle re-sorting, the silo's walls (cylinder, base with orifice
// and rim edge, plug, heavy piston moving along z), and OpenMP threads.
//
// Determinism: for a fixed thread count every run is bit-identical. Pair forces of a
// thread go to its own buffers (thread 0: the main arrays), reduced in thread order;
// the work split depends only on the neighbour list and the thread count. The thread
// count is the team OpenMP actually starts (omp_get_num_threads() inside the region),
// which can be less than `threads` (OMP_THREAD_LIMIT, nested parallelism, a build
// without OpenMP): every grain is still integrated, and the run equals one with the
// smaller `threads`.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <grandis/core/error.hpp>
#include <grandis/dem/contact.hpp>

namespace grandis::dem {

/// Turns OpenMP's dynamic adjustment of team sizes (OMP_DYNAMIC, omp_set_dynamic) off for
/// the calling thread while it lives, and restores the previous setting: every parallel
/// region of a run then starts the same team, so the run's thread count, and with it its
/// trajectory, does not depend on the machine's load. Without OpenMP it does nothing.
class fixed_openmp_team {
public:
    /// Saves the setting and turns dynamic adjustment off.
    fixed_openmp_team() {
#ifdef _OPENMP
        was_dynamic_ = omp_get_dynamic() != 0;
        omp_set_dynamic(0);
#endif
    }
    /// Restores the saved setting.
    ~fixed_openmp_team() {
#ifdef _OPENMP
        omp_set_dynamic(was_dynamic_ ? 1 : 0);
#endif
    }
    fixed_openmp_team(const fixed_openmp_team&) = delete;
    fixed_openmp_team& operator=(const fixed_openmp_team&) = delete;

private:
    bool was_dynamic_{false};
};

/// The team a parallel region of `threads` threads starts here (from this thread, at
/// this nesting level), with dynamic adjustment off: `threads`, or fewer under
/// OMP_THREAD_LIMIT, inside another parallel region, or 1 without OpenMP. The team that
/// particle_system::team() then reports.
[[nodiscard]] inline int openmp_team(int threads) {
#ifdef _OPENMP
    const fixed_openmp_team fixed;
    int team = 1;
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
    {
#pragma omp master
        team = omp_get_num_threads();
    }
    return team;
#else
    (void)threads;
    return 1;
#endif
}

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
    double elastic_normal{0};  ///< sum 8/15 Y* sqrt(R*) delta^(5/2) (J)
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

/// A read-only view of one of particle_system's arrays: indexing, iteration, size(),
/// data() and comparison are const, so a caller cannot write a grain's state past the
/// system (which would leave the cells and neighbour list stale). The system writes the
/// storage itself; edit() hands a callback the mutable arrays (particle_system::arrays).
template <class T>
class grain_array {
public:
    grain_array() = default;
    /// Copies the values (a snapshot of the array, detached from the system).
    grain_array(const grain_array&) = default;
    /// Moves the values.
    grain_array(grain_array&&) noexcept = default;
    ~grain_array() = default;

    /// Element i, unchecked (i < size()).
    [[nodiscard]] const T& operator[](std::size_t i) const { return v_[i]; }
    /// Element i; std::out_of_range if i >= size().
    [[nodiscard]] const T& at(std::size_t i) const { return v_.at(i); }
    /// The contiguous storage, read-only.
    [[nodiscard]] const T* data() const noexcept { return v_.data(); }
    /// Number of elements (grains; 3 per grain for the wall histories).
    [[nodiscard]] std::size_t size() const noexcept { return v_.size(); }
    /// Whether the array has no element.
    [[nodiscard]] bool empty() const noexcept { return v_.empty(); }
    /// Const iterator to the first element.
    [[nodiscard]] auto begin() const noexcept { return v_.cbegin(); }
    /// Const iterator past the last element.
    [[nodiscard]] auto end() const noexcept { return v_.cend(); }
    /// The underlying vector, read-only.
    [[nodiscard]] const std::vector<T>& vec() const noexcept { return v_; }
    /// The underlying vector, read-only (for functions taking a const std::vector&).
    operator const std::vector<T>&() const noexcept { return v_; } // NOLINT: a read-only view
    /// A read-only span over the elements.
    operator std::span<const T>() const noexcept { return v_; }    // NOLINT
    friend bool operator==(const grain_array& a, const grain_array& b) { return a.v_ == b.v_; }

private:
    friend class particle_system;
    friend struct raw_access; // not defined by the library: a test that builds an impossible state defines it
    template <class Archive, class System>
    friend void system_fields(Archive& a, System& s);
    template <class Archive, class System>
    friend void wall_history_fields(Archive& a, System& s);
    explicit grain_array(std::vector<T> v) : v_(std::move(v)) {}
    grain_array& operator=(const grain_array&) = default;
    grain_array& operator=(grain_array&&) noexcept = default;
    std::vector<T> v_;
};

/// The particle system and its integrator.
class particle_system {
public:
    // ---- particle data (struct of arrays; index order changes at every rebuild). Read
    //      only from outside: write through edit(), set_position(), set_velocity(),
    //      add(), mark_dead(), so the cells and neighbour list are rebuilt. ----
    /// \var x
    /// centre x (m); the silo axis is x = y = 0
    /// \var y
    /// centre y (m)
    /// \var z
    /// centre z (m), height above the base plane
    /// \var vx
    /// velocity x (m/s); after a step, v(t) (the full step's velocity)
    /// \var vy
    /// velocity y (m/s)
    /// \var vz
    /// velocity z (m/s)
    /// \var wx
    /// angular velocity x (rad/s)
    /// \var wy
    /// angular velocity y (rad/s)
    /// \var wz
    /// angular velocity z (rad/s)
    /// \var fx
    /// total force x on the grain, contacts and gravity (N)
    /// \var fy
    /// total force y (N)
    /// \var fz
    /// total force z (N)
    /// \var tx
    /// torque x on the grain about its centre (N m)
    /// \var ty
    /// torque y (N m)
    /// \var tz
    /// torque z (N m)
    grain_array<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
    /// \var radius
    /// grain radius r (m, > 0)
    /// \var mass
    /// grain mass m = rho 4/3 pi r^3 (kg)
    /// \var inv_mass
    /// 1/m (1/kg)
    /// \var inv_inertia
    /// 1/I of a solid sphere, I = 2/5 m r^2 (1/(kg m^2))
    grain_array<double> radius, mass, inv_mass, inv_inertia;
    /// \var x0
    /// centre x at the last rebuild (m; the skin test compares with it)
    /// \var y0
    /// centre y at the last rebuild (m)
    grain_array<double> x0, y0, z0;                      ///< positions at the last rebuild
    /// Row of grain i's wall-contact histories in `wall_shear`, or no_wall_slot: a grain
    /// gets a row when it first loads a wall's tangential spring; at every rebuild the
    /// rows left all zero are dropped and the others renumbered in grain order (most
    /// grains touch no wall, so the histories cost 4 bytes per grain and 72 per row
    /// instead of 72 per grain).
    grain_array<std::uint32_t> wall_slot;
    /// The wall contacts' tangential histories xi (m), 9 per row: the side wall's, the
    /// base's (or the orifice rim's) and the piston's, 3 components each (0: no contact).
    /// Read one with wall_history().
    grain_array<double> wall_shear;
    /// Grain ids (from add(); unique, stable across re-sorting, < next_id)
    grain_array<std::uint32_t> id;

    // ---- global state ----
    /// Simulated time (s), advanced by dt each step
    double time{0};
    /// Steps taken
    std::uint64_t step_count{0};
    /// Time step (s, > 0); silo_simulation checks it against the Rayleigh and Verlet limits
    double dt{5e-6};
    /// Gravitational acceleration vector (m/s^2)
    double gravity[3]{0, 0, -9.81};
    /// Verlet skin (m, > 0): pairs closer than r_i + r_j + skin are listed
    double skin{1e-4};
    /// OpenMP threads requested, >= 1 (the team started may be smaller, see the file comment)
    int threads{1};
    /// Book the energies (step_tally's dissipation, elastic_normal, elastic_tangential).
    /// false: they stay 0 and the contact law skips their arithmetic (the forces, the
    /// histories and so the trajectory are the same to the bit): for runs that need no
    /// energy balance
    bool energy_tally{true};
    /// A contact whose overlap exceeds this fraction of r_i + r_j (a wall: of 2 r_i) stops
    /// the run with a run_error: Hertz' law no longer describes it, and a grain that
    /// goes on sinking passes through its partner or the wall. Walls are checked at every
    /// force evaluation, pairs in the first one after each neighbour-list rebuild
    /// (between two rebuilds no grain moves more than skin/2, so an overlap grows by at
    /// most skin unchecked). Off (infinite) by default
    /// for the bare kernel (a stability study drives contacts far in on purpose); the
    /// silo sets silo_config::max_overlap_fraction (0.3).
    double max_overlap_fraction{std::numeric_limits<double>::infinity()};
    /// The walls and the piston's mass and radius
    wall_setup walls{};
    /// \var pp
    /// constants of grain-grain contacts
    contact_constants pp{}, pw{};   ///< particle-particle and particle-wall constants
    /// \var piston_z
    /// height z_p of the piston disc (m)
    /// \var piston_v
    /// piston velocity along z (m/s, negative: moving down)
    double piston_z{0}, piston_v{0}, piston_f{0}; ///< piston state; piston_f: last total force
    /// The id the next add() gives
    std::uint32_t next_id{0};
    /// Neighbour-list rebuilds so far
    std::uint64_t rebuilds{0};

    // ---- neighbour list (CSR, half: owner index < partner index) ----
    /// \var row_start
    /// CSR row starts: the partners of grain i are nbr[row_start[i]] .. nbr[row_start[i+1]-1] (size() + 1 entries)
    /// \var nbr
    /// partner indices of the half list (each > its owner's index)
    grain_array<std::uint32_t> row_start{std::vector<std::uint32_t>{0}}, nbr;
    grain_array<double> shear; ///< 3 per list entry, oriented with n from partner to owner

    // ---- tallies of the last step ----
    /// Forces on the walls, powers and energies of the last force evaluation
    step_tally tally{};
    std::vector<removal_record> removed_log; ///< appended by step()
    double out_energy{0};     ///< kinetic energy carried across z = 0 during the last step (J)
    double out_mass{0};       ///< mass carried across z = 0 downwards, net, last step (kg)
    // Side-wall force profile: bins of height profile_dz from z = 0, accumulated by step().
    /// Bin height of the side-wall force profile (m); 0: no profile
    double profile_dz{0};
    /// Radial force on the side wall per bin [b dz, (b+1) dz), summed over the steps since
    /// the caller last cleared it (N times steps; grains above the last bin are not counted)
    std::vector<double> profile_force;

    /// Number of grains
    [[nodiscard]] std::size_t size() const { return x.v_.size(); }

    /// wall_slot of a grain without a wall history row
    static constexpr std::uint32_t no_wall_slot = std::numeric_limits<std::uint32_t>::max();
    /// Doubles per row of wall_shear: 3 wall kinds (side, base or rim, piston) times 3 components
    static constexpr std::size_t wall_row = 9;
    /// Which wall history: the side wall, the base plane or its orifice rim, the piston.
    enum wall_history_kind : int { side_history = 0, base_history = 1, piston_history = 2 };

    /// The tangential history xi (m) of grain i's contact with wall `kind` (0 side,
    /// 1 base or rim, 2 piston): zeros when the grain has none.
    [[nodiscard]] std::array<double, 3> wall_history(std::size_t i, int kind) const {
        const std::uint32_t r = wall_slot.v_.at(i);
        if (kind < 0 || kind > 2) throw std::out_of_range("particle_system::wall_history: kind is not 0, 1 or 2");
        if (r == no_wall_slot) return {0.0, 0.0, 0.0};
        const double* h = &wall_shear.v_[wall_row * r + 3 * static_cast<std::size_t>(kind)];
        return {h[0], h[1], h[2]};
    }
    /// Every grain's history with wall `kind` (as wall_history()), 3 per grain in index order.
    [[nodiscard]] std::vector<double> wall_histories(int kind) const {
        std::vector<double> out(3 * size());
        for (std::size_t i = 0; i < size(); ++i) {
            const auto h = wall_history(i, kind);
            std::copy(h.begin(), h.end(), out.begin() + static_cast<std::ptrdiff_t>(3 * i));
        }
        return out;
    }
    /// Bytes of grain state per grain: the per-grain arrays, the wall history rows, the
    /// neighbour list with its shear histories (the force buffers of extra threads, 48
    /// bytes per grain each, are not counted).
    [[nodiscard]] double memory_per_grain() const {
        const double n = std::max<double>(1, static_cast<double>(size()));
        const double per_grain = 22 * sizeof(double) + 2 * sizeof(std::uint32_t); // 22 doubles, id, wall_slot
        const double rows = static_cast<double>(wall_shear.size()) * sizeof(double);
        const double list = static_cast<double>(nbr.size()) * (sizeof(std::uint32_t) + 3 * sizeof(double)) +
                            static_cast<double>(row_start.size()) * sizeof(std::uint32_t);
        return per_grain + (rows + list) / n;
    }

    /// Adds a sphere; returns its id. Call rebuild() (or step()) afterwards.
    std::uint32_t add(double px, double py, double pz, double r, double density, double pvx = 0, double pvy = 0,
                      double pvz = 0) {
        const double m = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
        x.v_.push_back(px); y.v_.push_back(py); z.v_.push_back(pz);
        vx.v_.push_back(pvx); vy.v_.push_back(pvy); vz.v_.push_back(pvz);
        for (auto* a : {&wx.v_, &wy.v_, &wz.v_, &fx.v_, &fy.v_, &fz.v_, &tx.v_, &ty.v_, &tz.v_}) a->push_back(0.0);
        radius.v_.push_back(r); mass.v_.push_back(m); inv_mass.v_.push_back(1.0 / m);
        inv_inertia.v_.push_back(1.0 / (0.4 * m * r * r));
        x0.v_.push_back(px); y0.v_.push_back(py); z0.v_.push_back(pz);
        wall_slot.v_.push_back(no_wall_slot);
        id.v_.push_back(next_id);
        dirty_ = true;
        return next_id++;
    }

    /// Index of the grain with this id, or size() if it is gone.
    [[nodiscard]] std::size_t index_of(std::uint32_t which) const {
        const auto it = std::find(id.v_.begin(), id.v_.end(), which);
        return static_cast<std::size_t>(it - id.v_.begin());
    }

    /// Removes the grains flagged in `dead` (by index) at the next rebuild.
    void mark_dead(std::size_t i) { dead_.push_back(static_cast<std::uint32_t>(i)); dirty_ = true; }

    /// Computes forces for the current state (needed once before the first step); the
    /// contact histories are not advanced (see refresh_forces()).
    void initialise() {
        rebuild();
        refresh_forces();
    }

    /// One velocity-Verlet step (LIGGGHTS fix nve/sphere order: half kick, drift,
    /// forces, half kick).
    void step() {
        if (!initialised_ || dirty_) refresh_forces();
        const std::size_t n = size();
        const double h = 0.5 * dt;
        double maxd2 = 0, sumd2 = 0; // sumd2: infinite or NaN if a position is
        bool below = false, bad = false;
        const double ro2 = walls.orifice_radius * walls.orifice_radius;
        out_energy = 0;
        out_mass = 0;
        // Half kick and drift; detect crossings of z = 0 for W_out, and removals.
        {
            std::vector<double> part_out(static_cast<std::size_t>(threads) * 3, 0.0);
#pragma omp parallel num_threads(threads) reduction(max : maxd2) reduction(+ : sumd2) reduction(|| : below, bad)
            {
                const auto [lo, hi] = chunk(n);
                double eo = 0, mo = 0;
                for (std::size_t i = lo; i < hi; ++i) {
                    const double a = h * inv_mass.v_[i], b = h * inv_inertia.v_[i];
                    vx.v_[i] += a * fx.v_[i]; vy.v_[i] += a * fy.v_[i]; vz.v_[i] += a * fz.v_[i];
                    wx.v_[i] += b * tx.v_[i]; wy.v_[i] += b * ty.v_[i]; wz.v_[i] += b * tz.v_[i];
                    const double zold = z.v_[i];
                    x.v_[i] += dt * vx.v_[i]; y.v_[i] += dt * vy.v_[i]; z.v_[i] += dt * vz.v_[i];
                    if ((zold > 0) != (z.v_[i] > 0)) {
                        const double ke = kinetic(i);
                        const double s = zold > 0 ? 1.0 : -1.0;
                        eo += s * ke;
                        mo += s * mass.v_[i];
                        // Across the base plane or the plug: only the open orifice lets a grain through.
                        bad = bad || (walls.base && (walls.plugged || x.v_[i] * x.v_[i] + y.v_[i] * y.v_[i] >= ro2));
                    }
                    below = below || z.v_[i] < walls.removal_z;
                    const double ddx = x.v_[i] - x0.v_[i], ddy = y.v_[i] - y0.v_[i], ddz = z.v_[i] - z0.v_[i];
                    const double d2 = ddx * ddx + ddy * ddy + ddz * ddz;
                    maxd2 = std::max(maxd2, d2);
                    sumd2 += d2;
                }
                part_out[static_cast<std::size_t>(thread_id()) * 3] = eo;
                part_out[static_cast<std::size_t>(thread_id()) * 3 + 1] = mo;
            }
            for (int t = 0; t < threads; ++t) {
                out_energy += part_out[static_cast<std::size_t>(t) * 3];
                out_mass += part_out[static_cast<std::size_t>(t) * 3 + 1];
            }
        }
        if (walls.piston) {
            piston_v += h * piston_f / walls.piston_mass;
            piston_z += dt * piston_v;
        }
        time += dt;
        ++step_count;
        if (bad || !(sumd2 <= std::numeric_limits<double>::max())) stop_on_position(true);
        if (below)
            for (std::size_t i = 0; i < n; ++i)
                if (z.v_[i] < walls.removal_z) {
                    removed_log.push_back({time, mass.v_[i], id.v_[i]});
                    mark_dead(i);
                }
        if (dirty_ || 4.0 * maxd2 > skin * skin) rebuild();
        compute_forces(h); // with the second half kick, in the same parallel region
        if (walls.piston) piston_v += h * piston_f / walls.piston_mass;
        piston_fresh_ = false;
        stop_on_overlap();
    }

    /// Forces for the current state without advancing any contact history (LIGGGHTS'
    /// setup evaluation, shearupdate = 0), for a state that changed between steps:
    /// grains added, a wall changed (invalidate(), place_piston()). After a step, the
    /// velocities are v(t) = v(t - dt/2) + dt/2 F/m: the evaluation takes that half kick
    /// back (the forces of a step see the half-step velocities), evaluates, and applies
    /// it again with the new forces. Without a change the forces and the trajectory are
    /// those of a run without the call, to rounding.
    void refresh_forces() {
        if (dirty_) rebuild();
        const std::size_t n = size();
        const double h = 0.5 * dt;
        const bool redo = step_count > 0;
        const bool piston_redo = redo && walls.piston && !piston_fresh_;
        if (redo)
            for (std::size_t i = 0; i < n; ++i) {
                const double a = h * inv_mass.v_[i], b = h * inv_inertia.v_[i];
                vx.v_[i] -= a * fx.v_[i]; vy.v_[i] -= a * fy.v_[i]; vz.v_[i] -= a * fz.v_[i];
                wx.v_[i] -= b * tx.v_[i]; wy.v_[i] -= b * ty.v_[i]; wz.v_[i] -= b * tz.v_[i];
            }
        if (piston_redo) piston_v -= h * piston_f / walls.piston_mass;
        evaluate<false>(redo ? h : 0.0);
        if (piston_redo) piston_v += h * piston_f / walls.piston_mass;
        initialised_ = true;
        stop_on_overlap();
    }

    /// Translational + rotational kinetic energy of grain i (J).
    [[nodiscard]] double kinetic(std::size_t i) const {
        return 0.5 * mass.v_[i] * (vx.v_[i] * vx.v_[i] + vy.v_[i] * vy.v_[i] + vz.v_[i] * vz.v_[i]) +
               0.2 * mass.v_[i] * radius.v_[i] * radius.v_[i] * (wx.v_[i] * wx.v_[i] + wy.v_[i] * wy.v_[i] + wz.v_[i] * wz.v_[i]);
    }

    /// Every pair (id_a < id_b) whose surfaces are closer than `cutoff`, from the cells
    /// (the test compares it with an O(N^2) search).
    [[nodiscard]] std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_within(double cutoff) {
        rebuild();
        std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
        for (std::size_t i = 0; i < size(); ++i)
            for (std::uint32_t k = row_start.v_[i]; k < row_start.v_[i + 1]; ++k) {
                const std::size_t j = nbr.v_[k];
                const double dx = x.v_[i] - x.v_[j], dy = y.v_[i] - y.v_[j], dz = z.v_[i] - z.v_[j];
                const double c = radius.v_[i] + radius.v_[j] + cutoff;
                if (dx * dx + dy * dy + dz * dz < c * c)
                    out.emplace_back(std::min(id.v_[i], id.v_[j]), std::max(id.v_[i], id.v_[j]));
            }
        std::sort(out.begin(), out.end());
        return out;
    }

    /// Rebuilds cells and the neighbour list: drops dead grains, sorts the rest by cell
    /// (memory locality), carries every contact's shear history over.
    void rebuild() {
        ++rebuilds;
        const std::size_t n_old = size();
        std::vector<char> alive(n_old, 1);
        for (auto i : dead_) alive[i] = 0;
        dead_.clear();
        // Cell grid over the bounding box of the live grains.
        double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, rmax = 0;
        for (std::size_t i = 0; i < n_old; ++i) {
            if (!alive[i]) continue;
            const double p[3] = {x.v_[i], y.v_[i], z.v_[i]};
            for (int a = 0; a < 3; ++a) { lo[a] = std::min(lo[a], p[a]); hi[a] = std::max(hi[a], p[a]); }
            rmax = std::max(rmax, radius.v_[i]);
        }
        double cell = 2.0 * rmax + skin;
        check_positions(alive, lo, hi, cell);
        int nc[3] = {1, 1, 1};
        std::size_t ncell = 1;
        const std::size_t n_alive = n_old - static_cast<std::size_t>(std::count(alive.begin(), alive.end(), 0));
        for (int grow = 0; rmax > 0 && grow < 200; ++grow) {
            for (int a = 0; a < 3; ++a)
                nc[a] = std::max(1, std::min(1 << 20, static_cast<int>((hi[a] - lo[a]) / cell) + 1));
            ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
            if (ncell <= 8 * n_alive + 64) break;
            cell *= 1.26; // sparse configuration: coarser cells keep the grid O(N)
        }
        auto cell_of = [&](std::size_t i, int c[3]) {
            const double p[3] = {x.v_[i], y.v_[i], z.v_[i]};
            for (int a = 0; a < 3; ++a) c[a] = std::min(nc[a] - 1, static_cast<int>((p[a] - lo[a]) / cell));
        };
        std::vector<std::uint32_t> cid(n_old), count(ncell + 1, 0);
        for (std::size_t i = 0; i < n_old; ++i) {
            if (!alive[i]) continue;
            int c[3];
            cell_of(i, c);
            cid[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(c[2]) * nc[1] + c[1]) * nc[0] + c[0]);
            ++count[cid[i] + 1];
        }
        std::partial_sum(count.begin(), count.end(), count.begin()); // cell starts
        std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
        const std::size_t n = count[ncell];
        std::vector<std::uint32_t> old_of(n), new_of(n_old, UINT32_MAX);
        for (std::size_t i = 0; i < n_old; ++i)
            if (alive[i]) { old_of[fill[cid[i]]] = static_cast<std::uint32_t>(i); new_of[i] = fill[cid[i]]++; }

        // Permute the particle arrays.
        for (auto* a : {&x.v_, &y.v_, &z.v_, &vx.v_, &vy.v_, &vz.v_, &wx.v_, &wy.v_, &wz.v_, &fx.v_, &fy.v_, &fz.v_, &tx.v_, &ty.v_, &tz.v_, &radius.v_, &mass.v_,
                        &inv_mass.v_, &inv_inertia.v_})
            permute(*a, old_of, 1);
        permute(id.v_, old_of, 1);
        permute(wall_slot.v_, old_of, 1);
        compact_wall_rows();
        x0.v_ = x.v_; y0.v_ = y.v_; z0.v_ = z.v_;

        // New half list: pairs (i < j) within 2 r_max + skin... per pair r_i + r_j + skin.
        std::vector<std::uint32_t> new_start(n + 1, 0);
        std::vector<std::vector<std::uint32_t>> rows_t(static_cast<std::size_t>(threads));
        std::vector<std::vector<std::uint32_t>> len_t(static_cast<std::size_t>(threads));
        std::vector<std::uint32_t> row_len(n, 0);
        int list_team = 1; // the team that built rows_t (the copy below follows its split)
#pragma omp parallel num_threads(threads)
        {
#pragma omp master
            list_team = team_size();
            auto& mine = rows_t[static_cast<std::size_t>(thread_id())];
            const auto [a0, a1] = chunk(n);
            for (std::size_t i = a0; i < a1; ++i) {
                int c[3];
                cell_of(i, c);
                const std::size_t before = mine.size();
                for (int dz = -1; dz <= 1; ++dz) {
                    const int cz = c[2] + dz;
                    if (cz < 0 || cz >= nc[2]) continue;
                    for (int dy = -1; dy <= 1; ++dy) {
                        const int cy = c[1] + dy;
                        if (cy < 0 || cy >= nc[1]) continue;
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int cx = c[0] + dx;
                            if (cx < 0 || cx >= nc[0]) continue;
                            const std::size_t cc = (static_cast<std::size_t>(cz) * nc[1] + cy) * nc[0] + cx;
                            for (std::uint32_t j = std::max<std::uint32_t>(count[cc], static_cast<std::uint32_t>(i + 1));
                                 j < count[cc + 1]; ++j) {
                                const double ex = x.v_[i] - x.v_[j], ey = y.v_[i] - y.v_[j], ez = z.v_[i] - z.v_[j];
                                const double cut = radius.v_[i] + radius.v_[j] + skin;
                                if (ex * ex + ey * ey + ez * ez < cut * cut) mine.push_back(j);
                            }
                        }
                    }
                }
                std::sort(mine.begin() + static_cast<std::ptrdiff_t>(before), mine.end());
                row_len[i] = static_cast<std::uint32_t>(mine.size() - before);
            }
        }
        for (std::size_t i = 0; i < n; ++i) new_start[i + 1] = new_start[i] + row_len[i];
        std::vector<std::uint32_t> new_nbr(new_start[n]);
        std::vector<double> new_shear(3 * static_cast<std::size_t>(new_start[n]), 0.0);
#pragma omp parallel num_threads(threads)
        {
            // Thread u of the first region listed rows [n u / U, n (u + 1) / U).
            const auto U = static_cast<std::size_t>(list_team);
            for (auto u = static_cast<std::size_t>(thread_id()); u < U; u += static_cast<std::size_t>(team_size()))
                std::copy(rows_t[u].begin(), rows_t[u].end(), new_nbr.begin() + new_start[n * u / U]);
            const auto [a0, a1] = chunk(n);
            // History transfer: the old owner of a pair was the smaller old index.
            if (!nbr.v_.empty())
                for (std::size_t a = a0; a < a1; ++a)
                    for (std::uint32_t k = new_start[a]; k < new_start[a + 1]; ++k) {
                        const std::uint32_t oa = old_of[a], ob = old_of[new_nbr[k]];
                        const std::uint32_t own = std::min(oa, ob), oth = std::max(oa, ob);
                        if (own + 1 >= row_start.v_.size()) continue; // both grains are new
                        for (std::uint32_t q = row_start.v_[own]; q < row_start.v_[own + 1]; ++q)
                            if (nbr.v_[q] == oth) {
                                const double s = (own == oa) ? 1.0 : -1.0;
                                for (int c = 0; c < 3; ++c) new_shear[3 * k + c] = s * shear.v_[3 * q + c];
                                break;
                            }
                    }
        }
        row_start.v_ = std::move(new_start);
        nbr.v_ = std::move(new_nbr);
        shear.v_ = std::move(new_shear);
        dirty_ = false;
        split_.clear();
        check_pairs_ = true;
    }

    /// Forces and torques on every grain and on the piston for the current positions and
    /// (half-step) velocities, advancing every contact history by v_t dt (the force
    /// evaluation of a step); fills `tally`.
    /// kick > 0: also applies the half kick v += kick F/m (the second half of a step).
    void compute_forces(double kick = 0.0) { evaluate<true>(kick); }

    /// Sets the piston's position and velocity (placing it on the column).
    void place_piston(double zp, double mp, double rp) {
        walls.piston = true;
        walls.piston_mass = mp;
        walls.piston_radius = rp;
        piston_z = zp;
        piston_v = 0;
        piston_f = 0;
        for (std::size_t r = 0; r < wall_shear.v_.size(); r += wall_row)
            for (std::size_t c = 0; c < 3; ++c) wall_shear.v_[r + 3 * piston_history + c] = 0.0;
        initialised_ = false;
        piston_fresh_ = true;
    }

    /// After loading a checkpoint: the saved list and forces are valid as they are.
    void restored() { dirty_ = false; initialised_ = true; split_.clear(); dead_.clear(); }

    /// Forces must be recomputed (e.g. after a wall change).
    void invalidate() { initialised_ = false; }

    /// The OpenMP team of the last force evaluation: the threads that actually ran it
    /// (at most `threads`; fewer under OMP_THREAD_LIMIT, nested in a parallel region,
    /// without OpenMP). 0 before the first evaluation.
    [[nodiscard]] int team() const noexcept { return team_ >= (1 << 30) ? 0 : team_; }

    /// The grain arrays, writable, for edit(): each a span over the system's storage (the
    /// lengths cannot change; use add() or mark_dead()). Index i is the grain at index i
    /// of the system (index_of() finds it by id).
    struct grain_arrays {
        /// \var x
        /// particle_system::x, writable
        /// \var y
        /// particle_system::y, writable
        /// \var z
        /// particle_system::z, writable
        /// \var vx
        /// particle_system::vx, writable
        /// \var vy
        /// particle_system::vy, writable
        /// \var vz
        /// particle_system::vz, writable
        /// \var wx
        /// particle_system::wx, writable
        /// \var wy
        /// particle_system::wy, writable
        /// \var wz
        /// particle_system::wz, writable
        /// \var fx
        /// particle_system::fx, writable (recomputed before the next step)
        /// \var fy
        /// particle_system::fy, writable (recomputed before the next step)
        /// \var fz
        /// particle_system::fz, writable (recomputed before the next step)
        /// \var tx
        /// particle_system::tx, writable (recomputed before the next step)
        /// \var ty
        /// particle_system::ty, writable (recomputed before the next step)
        /// \var tz
        /// particle_system::tz, writable (recomputed before the next step)
        std::span<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
        /// \var radius
        /// particle_system::radius, writable (keep mass, inv_mass and inv_inertia consistent)
        /// \var mass
        /// particle_system::mass, writable
        /// \var inv_mass
        /// particle_system::inv_mass, writable
        /// \var inv_inertia
        /// particle_system::inv_inertia, writable
        std::span<double> radius, mass, inv_mass, inv_inertia;
        /// particle_system::id, writable (ids must stay unique and below next_id)
        std::span<std::uint32_t> id;
    };

    /// Changes grain data from outside the kernel: `f(arrays)` may write any grain array
    /// through the grain_arrays it is handed; the cells and neighbour list are rebuilt
    /// and the forces recomputed before the next step. The public arrays are read-only,
    /// so this (with add(), mark_dead(), set_position(), set_velocity()) is the only way
    /// in.
    template <class F>
    void edit(F&& f) {
        grain_arrays a{x.v_, y.v_, z.v_, vx.v_, vy.v_, vz.v_, wx.v_, wy.v_, wz.v_, fx.v_, fy.v_, fz.v_,
                       tx.v_, ty.v_, tz.v_, radius.v_, mass.v_, inv_mass.v_, inv_inertia.v_,
                       id.v_};
        dirty_ = true; // also when f throws half-way
        initialised_ = false;
        f(a);
    }
    /// Forgets every pair contact's shear history (as if all contacts were new); the
    /// forces are recomputed before the next step.
    void clear_pair_history() {
        std::fill(shear.v_.begin(), shear.v_.end(), 0.0);
        initialised_ = false;
    }
    /// Moves grain i (through edit()).
    void set_position(std::size_t i, double px, double py, double pz) {
        if (i >= size()) throw std::out_of_range("particle_system::set_position: grain index out of range");
        edit([&](grain_arrays& a) { a.x[i] = px; a.y[i] = py; a.z[i] = pz; });
    }
    /// Sets the velocity and spin of grain i (through edit()).
    void set_velocity(std::size_t i, double pvx, double pvy, double pvz, double pwx = 0, double pwy = 0, double pwz = 0) {
        if (i >= size()) throw std::out_of_range("particle_system::set_velocity: grain index out of range");
        edit([&](grain_arrays& a) {
            a.vx[i] = pvx; a.vy[i] = pvy; a.vz[i] = pvz;
            a.wx[i] = pwx; a.wy[i] = pwy; a.wz[i] = pwz;
        });
    }
    /// Whether the cells and neighbour list are stale (grains added, removed or edited):
    /// the next step or refresh_forces() rebuilds them first.
    [[nodiscard]] bool dirty() const { return dirty_; }
    /// Whether the stored forces belong to the current state (else the next step, or
    /// refresh_forces(), evaluates them).
    [[nodiscard]] bool forces_current() const { return initialised_ && !dirty_; }

private:
    template <bool Advance>
    void evaluate(double kick) {
        if (dirty_) rebuild();
        const std::size_t n = size();
        const bool profiling = Advance && profile_dz > 0; // a re-evaluation adds no samples
        const bool check_pairs = check_pairs_ || !Advance;
        check_pairs_ = false;
        const std::size_t nbins = profile_force.size();
        // Buffers for the team seen last time; re-made inside the region if OpenMP starts
        // a different team (the split and the reduction must cover the team that runs).
        int T = std::max(1, std::min(team_, threads));
        std::vector<step_tally> part;
        std::vector<double> prof;
        auto prepare = [&](int team) {
            T = team;
            if (split_.size() != static_cast<std::size_t>(T) + 1) make_split(T);
            buf_.resize(static_cast<std::size_t>(T - 1) * 6 * n);
            part.assign(static_cast<std::size_t>(T), step_tally{});
            wall_new_.resize(static_cast<std::size_t>(T));
            prof.assign(profiling ? static_cast<std::size_t>(T) * nbins : 0, 0.0);
        };
        prepare(T);
        const hertz_factors wall_law = hertz_factors::of(pw);
#pragma omp parallel num_threads(threads)
        {
            if (team_size() != T) { // the same for the whole team
#pragma omp barrier
#pragma omp single
                prepare(team_size());
            }
            const int t = thread_id(), team = T; // T is final here: keep it in a register
            double* F[6];
            if (t == 0) {
                F[0] = fx.v_.data(); F[1] = fy.v_.data(); F[2] = fz.v_.data(); F[3] = tx.v_.data(); F[4] = ty.v_.data(); F[5] = tz.v_.data();
            } else {
                for (int c = 0; c < 6; ++c) F[c] = buf_.data() + (static_cast<std::size_t>(t - 1) * 6 + c) * n;
            }
            const std::size_t r0 = split_[static_cast<std::size_t>(t)], r1 = split_[static_cast<std::size_t>(t) + 1];
            // Only the range this thread's pairs reach is cleared (and summed below); the
            // grains beyond thread 0's reach are cleared after the barrier, by their owners.
            const std::size_t z0 = t == 0 ? 0 : r0, z1 = reach_[static_cast<std::size_t>(t)];
            for (int c = 0; c < 6; ++c) std::fill(F[c] + z0, F[c] + z1, 0.0);
            step_tally& acc = part[static_cast<std::size_t>(t)];
            if (energy_tally) {
                if (check_pairs) pair_forces<Advance, true, true>(r0, r1, F, acc);
                else pair_forces<Advance, false, true>(r0, r1, F, acc);
            } else {
                if (check_pairs) pair_forces<Advance, true, false>(r0, r1, F, acc);
                else pair_forces<Advance, false, false>(r0, r1, F, acc);
            }
#pragma omp barrier
            const std::size_t lo = wall_split_[static_cast<std::size_t>(t)], hi = wall_split_[static_cast<std::size_t>(t) + 1];
            {
                double* M[6] = {fx.v_.data(), fy.v_.data(), fz.v_.data(), tx.v_.data(), ty.v_.data(), tz.v_.data()};
                const std::size_t c0 = std::max(lo, reach_[0]);
                if (c0 < hi)
                    for (int c = 0; c < 6; ++c) std::fill(M[c] + c0, M[c] + hi, 0.0);
            }
            double* pf = profiling ? prof.data() + static_cast<std::size_t>(t) * nbins : nullptr;
            auto& fresh = wall_new_[static_cast<std::size_t>(t)];
            for (int u = 1; u < team; ++u) { // in thread order: the sums do not depend on timing
                const double* B = buf_.data() + static_cast<std::size_t>(u - 1) * 6 * n;
                const std::size_t b0 = std::max(lo, split_[static_cast<std::size_t>(u)]);
                const std::size_t b1 = std::min(hi, reach_[static_cast<std::size_t>(u)]);
                for (std::size_t i = b0; i < b1; ++i) {
                    fx.v_[i] += B[i]; fy.v_[i] += B[n + i]; fz.v_[i] += B[2 * n + i];
                    tx.v_[i] += B[3 * n + i]; ty.v_[i] += B[4 * n + i]; tz.v_[i] += B[5 * n + i];
                }
            }
            for (std::size_t i = lo; i < hi; ++i) {
                fx.v_[i] += mass.v_[i] * gravity[0]; fy.v_[i] += mass.v_[i] * gravity[1]; fz.v_[i] += mass.v_[i] * gravity[2];
                wall_forces(wall_law, i, acc, pf, nbins, Advance, fresh);
                if (kick > 0) {
                    const double a = kick * inv_mass.v_[i], b = kick * inv_inertia.v_[i];
                    vx.v_[i] += a * fx.v_[i]; vy.v_[i] += a * fy.v_[i]; vz.v_[i] += a * fz.v_[i];
                    wx.v_[i] += b * tx.v_[i]; wy.v_[i] += b * ty.v_[i]; wz.v_[i] += b * tz.v_[i];
                }
            }
        }
        team_ = T;
        store_new_wall_histories();
        tally = {};
        for (const auto& p : part) tally.add(p);
        if (profiling)
            for (int t = 0; t < T; ++t)
                for (std::size_t b = 0; b < nbins; ++b) profile_force[b] += prof[static_cast<std::size_t>(t) * nbins + b];
        if (walls.piston) piston_f = tally.piston_force + walls.piston_mass * gravity[2];
    }

    // A wall history that grain `grain` (without a row) loaded in this evaluation: stored
    // after the parallel region, in thread order (wall_slot rows are only appended there).
    struct new_wall_history {
        std::uint32_t grain;
        int kind;
        double h[3];
    };
    std::vector<std::uint32_t> dead_;
    bool dirty_{true};
    bool initialised_{false};
    std::vector<double> buf_;
    std::vector<std::size_t> split_;
    std::vector<std::size_t> reach_; ///< reach_[u]: one past the last grain thread u's pairs write
    std::vector<std::size_t> wall_split_; ///< thread u's grains for walls, reduction and kick: [wall_split_[u], wall_split_[u + 1])
    std::vector<std::vector<new_wall_history>> wall_new_; ///< per thread: wall histories of grains without a row
    int team_{1 << 30}; ///< the team of the last force evaluation (capped by `threads`)
    bool piston_fresh_{false}; ///< placed since the last step: at rest, never kicked
    bool check_pairs_{true};   ///< the next evaluation checks pair overlaps (set by rebuild())

    static int thread_id() {
#ifdef _OPENMP
        return omp_get_thread_num();
#else
        return 0;
#endif
    }
    /// The size of the team running the current region (1 outside any region).
    static int team_size() {
#ifdef _OPENMP
        return omp_get_num_threads();
#else
        return 1;
#endif
    }
    /// This thread's share [lo, hi) of n items, split over the team that actually runs.
    [[nodiscard]] static std::pair<std::size_t, std::size_t> chunk(std::size_t n) {
        const auto t = static_cast<std::size_t>(thread_id()), T = static_cast<std::size_t>(team_size());
        return {n * t / T, n * (t + 1) / T};
    }

    // Before the cell index converts positions to integers: every live grain finite, and
    // the grains span at most 2^20 cells along each axis (a grain beyond that escaped).
    void check_positions(const std::vector<char>& alive, const double lo[3], const double hi[3], double cell) const {
        for (std::size_t i = 0; i < alive.size(); ++i)
            if (alive[i] && !(std::isfinite(x.v_[i]) && std::isfinite(y.v_[i]) && std::isfinite(z.v_[i]))) stop_on_position(false);
        const double max_span = static_cast<double>(1 << 20) * cell;
        const std::vector<double>* coord[3] = {&x.v_, &y.v_, &z.v_};
        const char* axis[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a) {
            if (!(hi[a] - lo[a] > max_span)) continue;
            // The escaped grain: the one farthest from the median along this axis.
            std::vector<double> c;
            for (std::size_t i = 0; i < alive.size(); ++i)
                if (alive[i]) c.push_back((*coord[a])[i]);
            std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
            const double med = c[c.size() / 2];
            std::size_t far = 0;
            double dist = -1;
            for (std::size_t i = 0; i < alive.size(); ++i)
                if (alive[i] && std::abs((*coord[a])[i] - med) > dist) { dist = std::abs((*coord[a])[i] - med); far = i; }
            std::ostringstream os;
            os.precision(6);
            os << where() << "grain " << id.v_[far] << " escaped: " << axis[a] << " = " << (*coord[a])[far] << " m, "
               << dist << " m from the median of the grains (at most 2^20 cells of " << cell << " m)";
            throw run_error(os.str(), id.v_[far], step_count, axis[a]);
        }
    }

    [[nodiscard]] std::string where() const {
        std::ostringstream os;
        os.precision(6);
        os << "DEM run stopped at step " << step_count << " (t = " << time << " s): ";
        return os.str();
    }

    // A grain with a non-finite position, or one that crossed the base plane outside the
    // open orifice (tunnelled in one step: v dt beyond a radius); only_moved: the step's
    // drift was checked (the crossing test needs the previous z = z - v dt).
    void stop_on_position(bool only_moved) const {
        const char* axis[3] = {"x", "y", "z"};
        for (std::size_t i = 0; i < size(); ++i) {
            const double p[3] = {x.v_[i], y.v_[i], z.v_[i]};
            for (int a = 0; a < 3; ++a)
                if (!std::isfinite(p[a])) {
                    std::ostringstream os;
                    os << where() << "grain " << id.v_[i] << " has position " << axis[a] << " = " << p[a]
                       << " m (not finite): the forces on it or its time step blew up (is dt below the safe limit?)";
                    throw run_error(os.str(), id.v_[i], step_count, axis[a]);
                }
        }
        if (!only_moved || !walls.base) return;
        const double ro2 = walls.orifice_radius * walls.orifice_radius;
        for (std::size_t i = 0; i < size(); ++i) {
            const double zold = z.v_[i] - dt * vz.v_[i];
            if ((zold > 0) != (z.v_[i] > 0) && (walls.plugged || x.v_[i] * x.v_[i] + y.v_[i] * y.v_[i] >= ro2)) {
                std::ostringstream os;
                os.precision(6);
                os << where() << "grain " << id.v_[i] << " went through " << (walls.plugged ? "the closed plug" : "the base")
                   << ": z.v_ from " << zold << " to " << z.v_[i] << " m at r = " << std::hypot(x.v_[i], y.v_[i])
                   << " m in one step (speed " << std::abs(vz.v_[i]) << " m/s; lower dt or the load)";
                throw run_error(os.str(), id.v_[i], step_count, "z");
            }
        }
    }

    // The worst contact of the last evaluation beyond max_overlap_fraction (pairs are
    // checked in the first evaluation after each rebuild and in every re-evaluation).
    void stop_on_overlap() const { stop_on_overlap(tally.worst_overlap); }
    void stop_on_overlap(const overlap_record& w) const {
        if (!(w.ratio > 0)) return;
        std::ostringstream os;
        os.precision(4);
        os << where() << "grain " << id.v_[w.grain] << " overlaps ";
        if (w.wall < 0) os << "grain " << id.v_[w.partner];
        else os << wall_name(w.wall);
        os << " by " << w.overlap << " m = " << w.ratio << (w.wall < 0 ? " (r_i + r_j)" : " (2 r_i)") << ", beyond "
           << max_overlap_fraction
           << ": the contact is too soft for the load or the impact (raise the Young modulus, lower the load "
              "or the time step)";
        throw run_error(os.str(), id.v_[w.grain], step_count, "overlap");
    }

    template <class V>
    static void permute(V& a, const std::vector<std::uint32_t>& old_of, std::size_t stride) {
        V out(old_of.size() * stride);
        for (std::size_t k = 0; k < old_of.size(); ++k)
            for (std::size_t c = 0; c < stride; ++c) out[k * stride + c] = a[old_of[k] * stride + c];
        a = std::move(out);
    }

    // The work of a force evaluation split over a team, at each rebuild (and on restore),
    // from saved state only (the list and the positions at the last rebuild, x0), so that a
    // restored run splits as the uninterrupted one did and sums in the same order.
    // Pairs: thread u owns rows [split_[u], split_[u + 1]); a row costs one unit, an entry
    // one, and an entry whose grains overlapped at the rebuild pair_contact_weight more (a
    // contact costs several distance tests; splitting by entries alone left the thread with
    // the dense bottom of a discharging column 20 % more pair work than the other).
    // Walls, the reduction and the kick: thread u owns grains [wall_split_[u],
    // wall_split_[u + 1]); a grain costs one unit, wall_contact_weight more if it was within
    // its radius and the skin of the side wall or the base plane at the rebuild.
    static constexpr std::size_t pair_contact_weight = 12, wall_contact_weight = 6;
    void make_split(int team) {
        const std::size_t n = size(), T = static_cast<std::size_t>(team);
        if (T == 1) { // one thread owns everything: no weights to compute
            split_ = {0, n};
            wall_split_ = {0, n};
            reach_ = {n};
            return;
        }
        std::vector<std::size_t> work(n + 1, 0); // cumulative
        for (std::size_t i = 0; i < n; ++i) {
            std::size_t w = 1 + (row_start.v_[i + 1] - row_start.v_[i]);
            for (std::uint32_t k = row_start.v_[i]; k < row_start.v_[i + 1]; ++k) {
                const std::size_t j = nbr.v_[k];
                const double dx = x0.v_[i] - x0.v_[j], dy = y0.v_[i] - y0.v_[j], dz = z0.v_[i] - z0.v_[j];
                const double c = radius.v_[i] + radius.v_[j];
                if (dx * dx + dy * dy + dz * dz < c * c) w += pair_contact_weight;
            }
            work[i + 1] = work[i] + w;
        }
        auto cut = [&](std::vector<std::size_t>& out) {
            out.assign(T + 1, n);
            out[0] = 0;
            std::size_t t = 1;
            for (std::size_t i = 0; i < n && t < T; ++i)
                while (t < T && work[i] >= work[n] * t / T) out[t++] = i;
        };
        cut(split_);
        // Thread u writes forces to grains [split_[u], reach_[u]) only: its rows and their
        // partners (a half list's partners follow the owner).
        reach_.assign(T, 0);
        for (std::size_t u = 0; u < T; ++u) {
            std::size_t top = split_[u + 1];
            for (std::uint32_t k = row_start.v_[split_[u]]; k < row_start.v_[split_[u + 1]]; ++k)
                top = std::max<std::size_t>(top, nbr.v_[k] + 1);
            reach_[u] = top;
        }
        for (std::size_t i = 0; i < n; ++i) {
            const double r = radius.v_[i], rxy2 = x0.v_[i] * x0.v_[i] + y0.v_[i] * y0.v_[i];
            const double inner = walls.silo_radius - r - skin;
            const bool near = (walls.side && (inner <= 0 || rxy2 > inner * inner)) || (walls.base && z0.v_[i] < r + skin);
            work[i + 1] = work[i] + 1 + (near ? wall_contact_weight : 0);
        }
        cut(wall_split_);
    }

    // Advance: add v_t dt to each history (a step's evaluation); else evaluate the stored
    // history and leave it as it is (refresh_forces()).
    // Check: record overlaps beyond max_overlap_fraction (the first evaluation after a
    // rebuild: the check costs the hot loop ~3 %, so it runs every ~35 steps, not every step).
    // Tally: book the dissipated power and the elastic energies (energy_tally).
    template <bool Advance, bool Check, bool Tally>
    void pair_forces(std::size_t lo, std::size_t hi, double* const F[6], step_tally& acc) {
        const hertz_factors law = hertz_factors::of(pp);
        const double kt_f = law.kt_f;
        double diss = 0, eel = 0, etl = 0;
        // Local restrict pointers: the force buffers alias none of the particle arrays,
        // which lets the compiler keep loads in registers across the stores.
        const double* __restrict X = x.v_.data(); const double* __restrict Yp = y.v_.data(); const double* __restrict Z = z.v_.data();
        const double* __restrict VX = vx.v_.data(); const double* __restrict VY = vy.v_.data(); const double* __restrict VZ = vz.v_.data();
        const double* __restrict WX = wx.v_.data(); const double* __restrict WY = wy.v_.data(); const double* __restrict WZ = wz.v_.data();
        const double* __restrict R = radius.v_.data(); const double* __restrict IM = inv_mass.v_.data();
        const std::uint32_t* __restrict RS = row_start.v_.data(); const std::uint32_t* __restrict NB = nbr.v_.data();
        double* __restrict SH = shear.v_.data();
        double* __restrict F0 = F[0]; double* __restrict F1 = F[1]; double* __restrict F2 = F[2];
        double* __restrict F3 = F[3]; double* __restrict F4 = F[4]; double* __restrict F5 = F[5];
        const double h = dt;
        const double olim = max_overlap_fraction;
        for (std::size_t i = lo; i < hi; ++i) {
            const double xi = X[i], yi = Yp[i], zi = Z[i], ri = R[i];
            for (std::uint32_t k = RS[i]; k < RS[i + 1]; ++k) {
                const std::size_t j = NB[k];
                const double dx = xi - X[j], dy = yi - Yp[j], dz = zi - Z[j];
                const double rs = ri + R[j];
                const double r2 = dx * dx + dy * dy + dz * dz;
                double* sh = &SH[3 * static_cast<std::size_t>(k)];
                if (r2 >= rs * rs) { // history dropped (written only when set: stores cost more than loads)
                    if (sh[0] != 0.0 || sh[1] != 0.0 || sh[2] != 0.0) {
                        if constexpr (!Tally) {
                            sh[0] = sh[1] = sh[2] = 0.0;
                            continue;
                        }
                        // its spring energy at last step's overlap is lost with it
                        const double r = std::sqrt(r2);
                        const double vn = ((VX[i] - VX[j]) * dx + (VY[i] - VY[j]) * dy + (VZ[i] - VZ[j]) * dz) / r;
                        const double delta_old = rs - r + vn * h;
                        if (delta_old > 0.0)
                            diss += 0.5 * kt_f * std::sqrt(ri * R[j] / rs * delta_old) * (sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2]) / h;
                        sh[0] = sh[1] = sh[2] = 0.0;
                    }
                    continue;
                }
                const double r = std::sqrt(r2), rinv = 1.0 / r;
                const double nx = dx * rinv, ny = dy * rinv, nz = dz * rinv;
                const double delta = rs - r;
                if constexpr (Check)
                    if (delta > olim * rs) acc.worst_overlap.keep_worse({delta / rs, delta, i, j, -1});
                const double reff = ri * R[j] / rs;
                const double meff = 1.0 / (IM[i] + IM[j]);
                const double vrx = VX[i] - VX[j], vry = VY[i] - VY[j], vrz = VZ[i] - VZ[j];
                const double vn = vrx * nx + vry * ny + vrz * nz;
                const double cri = ri - 0.5 * delta, crj = R[j] - 0.5 * delta;
                const double Wx = cri * WX[i] + crj * WX[j], Wy = cri * WY[i] + crj * WY[j],
                             Wz = cri * WZ[i] + crj * WZ[j];
                // v_t at the contact: v_r - vn n + n x W  (surface_model_default.h)
                const double vtx = vrx - vn * nx + (ny * Wz - nz * Wy);
                const double vty = vry - vn * ny + (nz * Wx - nx * Wz);
                const double vtz = vrz - vn * nz + (nx * Wy - ny * Wx);
                const contact_forces cf = hertz_history_law<Advance, Tally>(law, reff, meff, delta, nx, ny, nz, vn, vtx, vty, vtz, sh, h, diss);
                const double fn = cf.fn, ftx = cf.ft[0], fty = cf.ft[1], ftz = cf.ft[2];
                if constexpr (Tally) {
                    eel += 0.4 * cf.kn * delta * delta;
                    etl += 0.5 * cf.kt * cf.history2;
                }
                const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
                const double t1 = ny * ftz - nz * fty, t2 = nz * ftx - nx * ftz, t3 = nx * fty - ny * ftx;
                F0[i] += Fx; F1[i] += Fy; F2[i] += Fz;
                F0[j] -= Fx; F1[j] -= Fy; F2[j] -= Fz;
                F3[i] -= cri * t1; F4[i] -= cri * t2; F5[i] -= cri * t3;
                F3[j] -= crj * t1; F4[j] -= crj * t2; F5[j] -= crj * t3;
            }
        }
        acc.dissipation += diss;
        acc.elastic_normal += eel;
        acc.elastic_tangential += etl;
    }

    // One wall contact of grain i with normal n (from the wall to the grain), overlap
    // delta, wall velocity vw; returns the normal force magnitude.
    double wall_contact(const hertz_factors& wall_law, std::size_t i, int wall, const double n[3], double delta, const double vw[3],
                        double* hist, step_tally& acc, double out_force[3], bool advance) {
        const double ri = radius.v_[i];
        if (delta > max_overlap_fraction * 2 * ri) acc.worst_overlap.keep_worse({delta / (2 * ri), delta, i, i, wall});
        const double vr[3] = {vx.v_[i] - vw[0], vy.v_[i] - vw[1], vz.v_[i] - vw[2]};
        const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
        const double cr = ri - 0.5 * delta;
        const double W[3] = {cr * wx.v_[i], cr * wy.v_[i], cr * wz.v_[i]};
        const double vt[3] = {vr[0] - vn * n[0] + (n[1] * W[2] - n[2] * W[1]),
                              vr[1] - vn * n[1] + (n[2] * W[0] - n[0] * W[2]),
                              vr[2] - vn * n[2] + (n[0] * W[1] - n[1] * W[0])};
        const auto law = [&]<bool Advance, bool Tally>() {
            return hertz_history_law<Advance, Tally>(wall_law, ri, mass.v_[i], delta, n[0], n[1], n[2], vn, vt[0], vt[1], vt[2], hist, dt,
                                                     acc.dissipation);
        };
        const contact_forces res = energy_tally ? (advance ? law.template operator()<true, true>() : law.template operator()<false, true>())
                                                : (advance ? law.template operator()<true, false>() : law.template operator()<false, false>());
        if (energy_tally) {
            acc.elastic_normal += 0.4 * res.kn * delta * delta;
            acc.elastic_tangential += 0.5 * res.kt * res.history2;
        }
        for (int a = 0; a < 3; ++a) out_force[a] = res.fn * n[a] + res.ft[a];
        fx.v_[i] += out_force[0]; fy.v_[i] += out_force[1]; fz.v_[i] += out_force[2];
        const double t1 = n[1] * res.ft[2] - n[2] * res.ft[1], t2 = n[2] * res.ft[0] - n[0] * res.ft[2],
                     t3 = n[0] * res.ft[1] - n[1] * res.ft[0];
        tx.v_[i] -= cr * t1; ty.v_[i] -= cr * t2; tz.v_[i] -= cr * t3;
        return res.fn;
    }

    enum wall_kind : int { side_wall = 0, base_plane, rim_edge, piston_disc };
    static const char* wall_name(int w) {
        switch (w) {
            case side_wall: return "the side wall";
            case base_plane: return "the base (or plug)";
            case rim_edge: return "the orifice rim";
            case piston_disc: return "the piston";
            default: return "a grain";
        }
    }

    static void keep_new(std::vector<new_wall_history>& fresh, std::size_t i, int kind, const double h[3]) {
        if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) fresh.push_back({static_cast<std::uint32_t>(i), kind, {h[0], h[1], h[2]}});
    }
    // Gives every grain in the lists a row (if it has none) and stores its new histories.
    void store_new_wall_histories() {
        for (auto& list : wall_new_) {
            for (const auto& e : list) {
                std::uint32_t& r = wall_slot.v_[e.grain];
                if (r == no_wall_slot) {
                    r = static_cast<std::uint32_t>(wall_shear.v_.size() / wall_row);
                    wall_shear.v_.resize(wall_shear.v_.size() + wall_row, 0.0);
                }
                double* h = &wall_shear.v_[wall_row * r + 3 * static_cast<std::size_t>(e.kind)];
                h[0] = e.h[0]; h[1] = e.h[1]; h[2] = e.h[2];
            }
            list.clear();
        }
    }
    // At a rebuild (after the permutation): drops the rows whose nine values are all zero
    // and renumbers the others in grain order.
    void compact_wall_rows() {
        std::vector<double> out;
        std::uint32_t rows = 0;
        for (auto& r : wall_slot.v_) {
            if (r == no_wall_slot) continue;
            const double* h = &wall_shear.v_[wall_row * r];
            if (std::all_of(h, h + wall_row, [](double v) { return v == 0.0; })) {
                r = no_wall_slot;
                continue;
            }
            out.insert(out.end(), h, h + wall_row);
            r = rows++;
        }
        wall_shear.v_ = std::move(out);
    }

    void wall_forces(const hertz_factors& wall_law, std::size_t i, step_tally& acc, double* prof, std::size_t nbins, bool advance,
                     std::vector<new_wall_history>& fresh) {
        const double ri = radius.v_[i];
        const double zero[3] = {0, 0, 0};
        double f[3];
        auto clear = [](double* h) {
            if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) h[0] = h[1] = h[2] = 0.0;
        };
        // The grain's history row, or none: then every history is zero, and a contact
        // evaluates a zero history in `tmp` and keeps it (keep_new) if it loaded it.
        double* row = wall_slot.v_[i] == no_wall_slot ? nullptr : &wall_shear.v_[wall_row * wall_slot.v_[i]];
        const double r2xy = x.v_[i] * x.v_[i] + y.v_[i] * y.v_[i];
        const double inner = walls.silo_radius - ri;
        if (walls.side && inner > 0 && r2xy < inner * inner) {
            if (row) clear(row + 3 * side_history); // far from the wall: no square root
        } else if (walls.side) {
            const double rxy = std::sqrt(r2xy);
            const double delta = ri - (walls.silo_radius - rxy);
            double tmp[3] = {0, 0, 0};
            double* h = row ? row + 3 * side_history : tmp;
            if (delta > 0 && rxy > 0) {
                const double n[3] = {-x.v_[i] / rxy, -y.v_[i] / rxy, 0};
                const double fnm = wall_contact(wall_law, i, side_wall, n, delta, zero, h, acc, f, advance);
                if (!row) keep_new(fresh, i, side_history, tmp);
                acc.side_force += fnm;
                if (prof && z.v_[i] >= 0) {
                    const auto b = static_cast<std::size_t>(z.v_[i] / profile_dz);
                    if (b < nbins) prof[b] += fnm;
                }
            } else if (row) {
                h[0] = h[1] = h[2] = 0;
            }
        }
        if (walls.base && z.v_[i] >= ri) {
            if (row) clear(row + 3 * base_history); // above the base plane and its rim
        } else if (walls.base) {
            double tmp[3] = {0, 0, 0};
            double* h = row ? row + 3 * base_history : tmp;
            const double rxy = std::sqrt(x.v_[i] * x.v_[i] + y.v_[i] * y.v_[i]);
            bool touch = false;
            if (walls.plugged || rxy >= walls.orifice_radius) {
                // Plane (or plug): contact from above (or, outside the orifice, from below).
                const double dist = std::abs(z.v_[i]);
                if (dist < ri && (z.v_[i] > 0 || !walls.plugged) && rxy <= walls.silo_radius + ri) {
                    const double n[3] = {0, 0, z.v_[i] >= 0 ? 1.0 : -1.0};
                    wall_contact(wall_law, i, base_plane, n, ri - dist, zero, h, acc, f, advance);
                    acc.base_force += f[2];
                    touch = true;
                }
            } else if (rxy > 0) {
                // Rim edge: the circle r = R_o, z = 0.
                const double ex = x.v_[i] - walls.orifice_radius * x.v_[i] / rxy, ey = y.v_[i] - walls.orifice_radius * y.v_[i] / rxy;
                const double d2 = ex * ex + ey * ey + z.v_[i] * z.v_[i];
                if (d2 < ri * ri) {
                    const double d = std::sqrt(d2);
                    const double n[3] = {ex / d, ey / d, z.v_[i] / d};
                    wall_contact(wall_law, i, rim_edge, n, ri - d, zero, h, acc, f, advance);
                    acc.base_force += f[2];
                    touch = true;
                }
            }
            if (touch && !row) keep_new(fresh, i, base_history, tmp);
            if (!touch && row) h[0] = h[1] = h[2] = 0;
        }
        if (walls.piston) {
            double tmp[3] = {0, 0, 0};
            double* h = row ? row + 3 * piston_history : tmp;
            const double delta = ri - (piston_z - z.v_[i]);
            if (delta > 0) {
                const double n[3] = {0, 0, -1};
                const double vw[3] = {0, 0, piston_v};
                wall_contact(wall_law, i, piston_disc, n, delta, vw, h, acc, f, advance);
                if (!row) keep_new(fresh, i, piston_history, tmp);
                acc.piston_force -= f[2];
                acc.piston_power += f[2] * piston_v;
            } else if (row) {
                h[0] = h[1] = h[2] = 0;
            }
        }
    }
};

} // namespace grandis::dem
