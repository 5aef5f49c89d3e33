#pragma once
// The DEM kernel: spheres in struct-of-arrays storage, velocity Verlet (LIGGGHTS' fix
// nve/sphere), linked cells + half Verlet lists with a skin, contact history carried
// across rebuilds and particle re-sorting, the silo's walls (cylinder, base with orifice
// and rim edge, plug, heavy piston moving along z), and OpenMP threads.
//
// This header holds particle_system (the grain data, the step, the rebuild and the force
// evaluation's parallel region) and includes its parts: threads.hpp (OpenMP teams),
// records.hpp (run_error, step_tally, ...), grain_array.hpp (the read-only views),
// contact_law.hpp (the law concept, the Hertz law), force_loop.hpp (the pair loop and a
// wall contact, templated on the law), walls.hpp (the walls and their histories) and
// neighbour_list.hpp (cells, the half list, the work split).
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
#include <numbers>
#include <numeric>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/dem/contact.hpp>
#include <grandis/dem/contact_law.hpp>
#include <grandis/dem/force_loop.hpp>
#include <grandis/dem/grain_array.hpp>
#include <grandis/dem/neighbour_list.hpp>
#include <grandis/dem/records.hpp>
#include <grandis/dem/threads.hpp>
#include <grandis/dem/walls.hpp>

namespace grandis::dem {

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
    /// The contact law of every contact, grain-grain and grain-wall (contact_law.hpp):
    /// LIGGGHTS' Hertz law (the default) or its Hooke law (which reads the constants'
    /// characteristic_velocity)
    contact_model law{contact_model::hertz};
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
    static constexpr std::uint32_t no_wall_slot = wall_history_rows::no_slot;
    /// Doubles per row of wall_shear: 3 wall kinds (side, base or rim, piston) times 3 components
    static constexpr std::size_t wall_row = wall_history_rows::row;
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
                const auto [lo, hi] = detail::chunk(n);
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
                part_out[static_cast<std::size_t>(detail::thread_id()) * 3] = eo;
                part_out[static_cast<std::size_t>(detail::thread_id()) * 3 + 1] = mo;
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
        cell_grid grid = cell_grid::around(alive, x.v_.data(), y.v_.data(), z.v_.data(), radius.v_.data(), skin);
        check_positions(alive, grid.lo, grid.hi, grid.cell);
        const std::size_t n_alive = n_old - static_cast<std::size_t>(std::count(alive.begin(), alive.end(), 0));
        grid.size_for(n_alive);
        const cell_order cells = sort_by_cell(grid, alive, x.v_.data(), y.v_.data(), z.v_.data());
        const std::vector<std::uint32_t>& old_of = cells.old_of;

        // Permute the particle arrays.
        for (auto* a : {&x.v_, &y.v_, &z.v_, &vx.v_, &vy.v_, &vz.v_, &wx.v_, &wy.v_, &wz.v_, &fx.v_, &fy.v_, &fz.v_, &tx.v_, &ty.v_, &tz.v_, &radius.v_, &mass.v_,
                        &inv_mass.v_, &inv_inertia.v_})
            permute(*a, old_of, 1);
        permute(id.v_, old_of, 1);
        permute(wall_slot.v_, old_of, 1);
        wall_history_rows::compact(wall_slot.v_, wall_shear.v_);
        x0.v_ = x.v_; y0.v_ = y.v_; z0.v_ = z.v_;

        half_list list = build_half_list(grid, cells, x.v_.data(), y.v_.data(), z.v_.data(), radius.v_.data(), skin, threads,
                                         row_start.v_, nbr.v_, shear.v_);
        row_start.v_ = std::move(list.row_start);
        nbr.v_ = std::move(list.nbr);
        shear.v_ = std::move(list.shear);
        dirty_ = false;
        split_ = {};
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
    void restored() { dirty_ = false; initialised_ = true; split_ = {}; dead_.clear(); }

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
    // The force evaluation with the run's contact law (`law`).
    template <bool Advance>
    void evaluate(double kick) {
        if (law == contact_model::hooke) evaluate_with<Advance, hooke_law>(kick);
        else evaluate_with<Advance, hertz_law>(kick);
    }

    // Gravity, the pair loop and the wall loop with the law Law (particle-particle from
    // pp, particle-wall from pw), the threads' sums in thread order, and the half kick.
    template <bool Advance, contact_law Law>
    void evaluate_with(double kick) {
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
            if (split_.pairs.size() != static_cast<std::size_t>(T) + 1)
                split_ = work_split::make(T, size(), row_start.v_.data(), nbr.v_.data(), x0.v_.data(), y0.v_.data(), z0.v_.data(),
                                          radius.v_.data(), walls, skin);
            buf_.resize(static_cast<std::size_t>(T - 1) * 6 * n);
            part.assign(static_cast<std::size_t>(T), step_tally{});
            wall_new_.resize(static_cast<std::size_t>(T));
            prof.assign(profiling ? static_cast<std::size_t>(T) * nbins : 0, 0.0);
        };
        prepare(T);
        const grain_pointers g{x.v_.data(), y.v_.data(), z.v_.data(), vx.v_.data(), vy.v_.data(), vz.v_.data(),
                               wx.v_.data(), wy.v_.data(), wz.v_.data(), radius.v_.data(), mass.v_.data(), inv_mass.v_.data(),
                               fx.v_.data(), fy.v_.data(), fz.v_.data(), tx.v_.data(), ty.v_.data(), tz.v_.data()};
        const pair_list_pointers list{row_start.v_.data(), nbr.v_.data(), shear.v_.data()};
        const wall_loop<Law> wall{Law::of(pw), g, wall_slot.v_.data(), wall_shear.v_.data(), walls, piston_z, piston_v,
                                  profile_dz, energy_tally, dt, max_overlap_fraction};
#pragma omp parallel num_threads(threads)
        {
            if (detail::team_size() != T) { // the same for the whole team
#pragma omp barrier
#pragma omp single
                prepare(detail::team_size());
            }
            const int t = detail::thread_id(), team = T; // T is final here: keep it in a register
            double* F[6];
            if (t == 0) {
                F[0] = fx.v_.data(); F[1] = fy.v_.data(); F[2] = fz.v_.data(); F[3] = tx.v_.data(); F[4] = ty.v_.data(); F[5] = tz.v_.data();
            } else {
                for (int c = 0; c < 6; ++c) F[c] = buf_.data() + (static_cast<std::size_t>(t - 1) * 6 + c) * n;
            }
            const std::size_t r0 = split_.pairs[static_cast<std::size_t>(t)], r1 = split_.pairs[static_cast<std::size_t>(t) + 1];
            // Only the range this thread's pairs reach is cleared (and summed below); the
            // grains beyond thread 0's reach are cleared after the barrier, by their owners.
            const std::size_t z0 = t == 0 ? 0 : r0, z1 = split_.reach[static_cast<std::size_t>(t)];
            for (int c = 0; c < 6; ++c) std::fill(F[c] + z0, F[c] + z1, 0.0);
            step_tally& acc = part[static_cast<std::size_t>(t)];
            if (energy_tally) {
                if (check_pairs) pair_forces<Law, Advance, true, true>(pp, g, list, r0, r1, F, dt, max_overlap_fraction, acc);
                else pair_forces<Law, Advance, false, true>(pp, g, list, r0, r1, F, dt, max_overlap_fraction, acc);
            } else {
                if (check_pairs) pair_forces<Law, Advance, true, false>(pp, g, list, r0, r1, F, dt, max_overlap_fraction, acc);
                else pair_forces<Law, Advance, false, false>(pp, g, list, r0, r1, F, dt, max_overlap_fraction, acc);
            }
#pragma omp barrier
            const std::size_t lo = split_.walls[static_cast<std::size_t>(t)], hi = split_.walls[static_cast<std::size_t>(t) + 1];
            {
                double* M[6] = {fx.v_.data(), fy.v_.data(), fz.v_.data(), tx.v_.data(), ty.v_.data(), tz.v_.data()};
                const std::size_t c0 = std::max(lo, split_.reach[0]);
                if (c0 < hi)
                    for (int c = 0; c < 6; ++c) std::fill(M[c] + c0, M[c] + hi, 0.0);
            }
            double* pf = profiling ? prof.data() + static_cast<std::size_t>(t) * nbins : nullptr;
            auto& fresh = wall_new_[static_cast<std::size_t>(t)];
            for (int u = 1; u < team; ++u) { // in thread order: the sums do not depend on timing
                const double* B = buf_.data() + static_cast<std::size_t>(u - 1) * 6 * n;
                const std::size_t b0 = std::max(lo, split_.pairs[static_cast<std::size_t>(u)]);
                const std::size_t b1 = std::min(hi, split_.reach[static_cast<std::size_t>(u)]);
                for (std::size_t i = b0; i < b1; ++i) {
                    fx.v_[i] += B[i]; fy.v_[i] += B[n + i]; fz.v_[i] += B[2 * n + i];
                    tx.v_[i] += B[3 * n + i]; ty.v_[i] += B[4 * n + i]; tz.v_[i] += B[5 * n + i];
                }
            }
            for (std::size_t i = lo; i < hi; ++i) {
                fx.v_[i] += mass.v_[i] * gravity[0]; fy.v_[i] += mass.v_[i] * gravity[1]; fz.v_[i] += mass.v_[i] * gravity[2];
                wall.grain(i, acc, pf, nbins, Advance, fresh);
                if (kick > 0) {
                    const double a = kick * inv_mass.v_[i], b = kick * inv_inertia.v_[i];
                    vx.v_[i] += a * fx.v_[i]; vy.v_[i] += a * fy.v_[i]; vz.v_[i] += a * fz.v_[i];
                    wx.v_[i] += b * tx.v_[i]; wy.v_[i] += b * ty.v_[i]; wz.v_[i] += b * tz.v_[i];
                }
            }
        }
        team_ = T;
        wall_history_rows::store(wall_new_, wall_slot.v_, wall_shear.v_);
        tally = {};
        for (const auto& p : part) tally.add(p);
        if (profiling)
            for (int t = 0; t < T; ++t)
                for (std::size_t b = 0; b < nbins; ++b) profile_force[b] += prof[static_cast<std::size_t>(t) * nbins + b];
        if (walls.piston) piston_f = tally.piston_force + walls.piston_mass * gravity[2];
    }

    std::vector<std::uint32_t> dead_;
    bool dirty_{true};
    bool initialised_{false};
    std::vector<double> buf_;
    work_split split_; ///< the team's share of the pairs, the walls, the reduction and the kick (made at need)
    std::vector<std::vector<wall_history_rows::fresh_history>> wall_new_; ///< per thread: wall histories of grains without a row
    int team_{1 << 30}; ///< the team of the last force evaluation (capped by `threads`)
    bool piston_fresh_{false}; ///< placed since the last step: at rest, never kicked
    bool check_pairs_{true};   ///< the next evaluation checks pair overlaps (set by rebuild())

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

};

} // namespace grandis::dem
