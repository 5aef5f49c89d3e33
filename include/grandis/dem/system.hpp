#pragma once
// The DEM kernel: spheres in struct-of-arrays storage, velocity Verlet (LIGGGHTS' fix
// nve/sphere), linked cells + half Verlet lists with a skin, contact history carried
// across rebuilds and particle re-sorting, the silo's walls (cylinder, base with orifice
// and rim edge, plug, heavy piston moving along z), and OpenMP threads.
//
// Determinism: for a fixed thread count every run is bit-identical. Pair forces of a
// thread go to its own buffers (thread 0: the main arrays), reduced in thread order;
// the work split depends only on the neighbour list and the thread count.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <grandis/core/error.hpp>
#include <grandis/dem/contact.hpp>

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

/// What one step's forces cost the grains, summed over the step (for the energy terms).
struct step_tally {
    double dissipation{0};     ///< power dissipated in all contacts (W)
    double base_force{0};      ///< downward force of the grains on base + plug (N)
    double side_force{0};      ///< radial force on the side wall (N)
    double piston_force{0};    ///< upward force of the grains on the piston (N)
    double piston_power{0};    ///< power of the piston on the grains (W)
    double elastic_normal{0};  ///< sum 8/15 Y* sqrt(R*) delta^(5/2) (J)
    double elastic_tangential{0}; ///< sum |F_t|^2 / (2 k_t) (J)
    void add(const step_tally& o) {
        dissipation += o.dissipation; base_force += o.base_force; side_force += o.side_force;
        piston_force += o.piston_force; piston_power += o.piston_power;
        elastic_normal += o.elastic_normal; elastic_tangential += o.elastic_tangential;
    }
};

/// A grain that left through z = removal_z.
struct removal_record {
    double time;
    double mass;
    std::uint32_t id;
};

/// The particle system and its integrator.
class particle_system {
public:
    // ---- particle data (struct of arrays; index order changes at every rebuild; read
    //      them, write through edit(), set_position(), set_velocity(), add()) ----
    std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
    std::vector<double> radius, mass, inv_mass, inv_inertia;
    std::vector<double> x0, y0, z0;                      ///< positions at the last rebuild
    std::vector<double> h_side, h_base, h_piston;        ///< wall shear histories, 3 per grain
    std::vector<std::uint32_t> id;

    // ---- global state ----
    double time{0};
    std::uint64_t step_count{0};
    double dt{5e-6};
    double gravity[3]{0, 0, -9.81};
    double skin{1e-4};
    int threads{1};
    wall_setup walls{};
    contact_constants pp{}, pw{};   ///< particle-particle and particle-wall constants
    double piston_z{0}, piston_v{0}, piston_f{0}; ///< piston state; piston_f: last total force
    std::uint32_t next_id{0};
    std::uint64_t rebuilds{0};

    // ---- neighbour list (CSR, half: owner index < partner index) ----
    std::vector<std::uint32_t> row_start{0}, nbr;
    std::vector<double> shear; ///< 3 per list entry, oriented with n from partner to owner

    // ---- tallies of the last step ----
    step_tally tally{};
    std::vector<removal_record> removed_log; ///< appended by step()
    double out_energy{0};     ///< kinetic energy carried across z = 0 during the last step (J)
    double out_mass{0};       ///< mass carried across z = 0 downwards, net, last step (kg)
    // Side-wall force profile: bins of height profile_dz from z = 0, accumulated by step().
    double profile_dz{0};
    std::vector<double> profile_force;

    [[nodiscard]] std::size_t size() const { return x.size(); }

    /// Adds a sphere; returns its id. Call rebuild() (or step()) afterwards.
    std::uint32_t add(double px, double py, double pz, double r, double density, double pvx = 0, double pvy = 0,
                      double pvz = 0) {
        const double m = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
        x.push_back(px); y.push_back(py); z.push_back(pz);
        vx.push_back(pvx); vy.push_back(pvy); vz.push_back(pvz);
        for (auto* a : {&wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz}) a->push_back(0.0);
        radius.push_back(r); mass.push_back(m); inv_mass.push_back(1.0 / m);
        inv_inertia.push_back(1.0 / (0.4 * m * r * r));
        x0.push_back(px); y0.push_back(py); z0.push_back(pz);
        for (auto* h : {&h_side, &h_base, &h_piston}) h->insert(h->end(), 3, 0.0);
        id.push_back(next_id);
        dirty_ = true;
        return next_id++;
    }

    /// Index of the grain with this id, or size() if it is gone.
    [[nodiscard]] std::size_t index_of(std::uint32_t which) const {
        const auto it = std::find(id.begin(), id.end(), which);
        return static_cast<std::size_t>(it - id.begin());
    }

    /// Removes the grains flagged in `dead` (by index) at the next rebuild.
    void mark_dead(std::size_t i) { dead_.push_back(static_cast<std::uint32_t>(i)); dirty_ = true; }

    /// Computes forces for the current state (needed once before the first step).
    void initialise() {
        rebuild();
        compute_forces();
        initialised_ = true;
    }

    /// One velocity-Verlet step (LIGGGHTS fix nve/sphere order: half kick, drift,
    /// forces, half kick).
    void step() {
        if (!initialised_ || dirty_) { rebuild(); compute_forces(); initialised_ = true; }
        const std::size_t n = size();
        const double h = 0.5 * dt;
        double maxd2 = 0;
        bool below = false;
        out_energy = 0;
        out_mass = 0;
        // Half kick and drift; detect crossings of z = 0 for W_out, and removals.
        {
            std::vector<double> part_out(static_cast<std::size_t>(threads) * 3, 0.0);
#pragma omp parallel num_threads(threads) reduction(max : maxd2) reduction(|| : below)
            {
                const auto [lo, hi] = chunk(n);
                double eo = 0, mo = 0;
                for (std::size_t i = lo; i < hi; ++i) {
                    const double a = h * inv_mass[i], b = h * inv_inertia[i];
                    vx[i] += a * fx[i]; vy[i] += a * fy[i]; vz[i] += a * fz[i];
                    wx[i] += b * tx[i]; wy[i] += b * ty[i]; wz[i] += b * tz[i];
                    const double zold = z[i];
                    x[i] += dt * vx[i]; y[i] += dt * vy[i]; z[i] += dt * vz[i];
                    if ((zold > 0) != (z[i] > 0)) {
                        const double ke = kinetic(i);
                        const double s = zold > 0 ? 1.0 : -1.0;
                        eo += s * ke;
                        mo += s * mass[i];
                    }
                    below = below || z[i] < walls.removal_z;
                    const double ddx = x[i] - x0[i], ddy = y[i] - y0[i], ddz = z[i] - z0[i];
                    maxd2 = std::max(maxd2, ddx * ddx + ddy * ddy + ddz * ddz);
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
        if (below)
            for (std::size_t i = 0; i < n; ++i)
                if (z[i] < walls.removal_z) {
                    removed_log.push_back({time, mass[i], id[i]});
                    mark_dead(i);
                }
        if (dirty_ || 4.0 * maxd2 > skin * skin) rebuild();
        compute_forces(h); // with the second half kick, in the same parallel region
        if (walls.piston) piston_v += h * piston_f / walls.piston_mass;
    }

    /// Translational + rotational kinetic energy of grain i (J).
    [[nodiscard]] double kinetic(std::size_t i) const {
        return 0.5 * mass[i] * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]) +
               0.2 * mass[i] * radius[i] * radius[i] * (wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i]);
    }

    /// Every pair (id_a < id_b) whose surfaces are closer than `cutoff`, from the cells
    /// (the test compares it with an O(N^2) search).
    [[nodiscard]] std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_within(double cutoff) {
        rebuild();
        std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
        for (std::size_t i = 0; i < size(); ++i)
            for (std::uint32_t k = row_start[i]; k < row_start[i + 1]; ++k) {
                const std::size_t j = nbr[k];
                const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
                const double c = radius[i] + radius[j] + cutoff;
                if (dx * dx + dy * dy + dz * dz < c * c)
                    out.emplace_back(std::min(id[i], id[j]), std::max(id[i], id[j]));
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
            const double p[3] = {x[i], y[i], z[i]};
            for (int a = 0; a < 3; ++a) { lo[a] = std::min(lo[a], p[a]); hi[a] = std::max(hi[a], p[a]); }
            rmax = std::max(rmax, radius[i]);
        }
        double cell = 2.0 * rmax + skin;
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
            const double p[3] = {x[i], y[i], z[i]};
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
        for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &mass,
                        &inv_mass, &inv_inertia})
            permute(*a, old_of, 1);
        for (auto* a : {&h_side, &h_base, &h_piston}) permute(*a, old_of, 3);
        permute(id, old_of, 1);
        x0 = x; y0 = y; z0 = z;

        // New half list: pairs (i < j) within 2 r_max + skin... per pair r_i + r_j + skin.
        std::vector<std::uint32_t> new_start(n + 1, 0);
        std::vector<std::vector<std::uint32_t>> rows_t(static_cast<std::size_t>(threads));
        std::vector<std::vector<std::uint32_t>> len_t(static_cast<std::size_t>(threads));
        std::vector<std::uint32_t> row_len(n, 0);
#pragma omp parallel num_threads(threads)
        {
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
                                const double ex = x[i] - x[j], ey = y[i] - y[j], ez = z[i] - z[j];
                                const double cut = radius[i] + radius[j] + skin;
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
            const auto& mine = rows_t[static_cast<std::size_t>(thread_id())];
            const auto [a0, a1] = chunk(n);
            if (a1 > a0) std::copy(mine.begin(), mine.end(), new_nbr.begin() + new_start[a0]);
            // History transfer: the old owner of a pair was the smaller old index.
            if (!nbr.empty())
                for (std::size_t a = a0; a < a1; ++a)
                    for (std::uint32_t k = new_start[a]; k < new_start[a + 1]; ++k) {
                        const std::uint32_t oa = old_of[a], ob = old_of[new_nbr[k]];
                        const std::uint32_t own = std::min(oa, ob), oth = std::max(oa, ob);
                        if (own + 1 >= row_start.size()) continue; // both grains are new
                        for (std::uint32_t q = row_start[own]; q < row_start[own + 1]; ++q)
                            if (nbr[q] == oth) {
                                const double s = (own == oa) ? 1.0 : -1.0;
                                for (int c = 0; c < 3; ++c) new_shear[3 * k + c] = s * shear[3 * q + c];
                                break;
                            }
                    }
        }
        row_start = std::move(new_start);
        nbr = std::move(new_nbr);
        shear = std::move(new_shear);
        dirty_ = false;
        split_.clear();
    }

    /// Forces and torques on every grain and on the piston for the current positions and
    /// (half-step) velocities; fills `tally`.
    /// kick > 0: also applies the half kick v += kick F/m (the second half of a step).
    void compute_forces(double kick = 0.0) {
        if (dirty_) rebuild();
        const std::size_t n = size();
        const int T = threads;
        if (split_.empty()) make_split();
        buf_.resize(static_cast<std::size_t>(T > 1 ? T - 1 : 0) * 6 * n);
        std::vector<step_tally> part(static_cast<std::size_t>(T));
        const bool profiling = profile_dz > 0;
        const std::size_t nbins = profile_force.size();
        std::vector<double> prof(profiling ? static_cast<std::size_t>(T) * nbins : 0, 0.0);
#pragma omp parallel num_threads(T)
        {
            const int t = thread_id();
            double* F[6];
            if (t == 0) {
                F[0] = fx.data(); F[1] = fy.data(); F[2] = fz.data(); F[3] = tx.data(); F[4] = ty.data(); F[5] = tz.data();
            } else {
                for (int c = 0; c < 6; ++c) F[c] = buf_.data() + (static_cast<std::size_t>(t - 1) * 6 + c) * n;
            }
            for (int c = 0; c < 6; ++c) std::fill(F[c], F[c] + n, 0.0);
            step_tally& acc = part[static_cast<std::size_t>(t)];
            pair_forces(split_[static_cast<std::size_t>(t)], split_[static_cast<std::size_t>(t) + 1], F, acc);
#pragma omp barrier
            const auto [lo, hi] = chunk(n);
            double* pf = profiling ? prof.data() + static_cast<std::size_t>(t) * nbins : nullptr;
            for (std::size_t i = lo; i < hi; ++i) {
                for (int u = 1; u < T; ++u) {
                    const double* B = buf_.data() + static_cast<std::size_t>(u - 1) * 6 * n;
                    fx[i] += B[i]; fy[i] += B[n + i]; fz[i] += B[2 * n + i];
                    tx[i] += B[3 * n + i]; ty[i] += B[4 * n + i]; tz[i] += B[5 * n + i];
                }
                fx[i] += mass[i] * gravity[0]; fy[i] += mass[i] * gravity[1]; fz[i] += mass[i] * gravity[2];
                wall_forces(i, acc, pf, nbins);
                if (kick > 0) {
                    const double a = kick * inv_mass[i], b = kick * inv_inertia[i];
                    vx[i] += a * fx[i]; vy[i] += a * fy[i]; vz[i] += a * fz[i];
                    wx[i] += b * tx[i]; wy[i] += b * ty[i]; wz[i] += b * tz[i];
                }
            }
        }
        tally = {};
        for (const auto& p : part) tally.add(p);
        if (profiling)
            for (int t = 0; t < T; ++t)
                for (std::size_t b = 0; b < nbins; ++b) profile_force[b] += prof[static_cast<std::size_t>(t) * nbins + b];
        if (walls.piston) piston_f = tally.piston_force + walls.piston_mass * gravity[2];
    }

    /// Sets the piston's position and velocity (placing it on the column).
    void place_piston(double zp, double mp, double rp) {
        walls.piston = true;
        walls.piston_mass = mp;
        walls.piston_radius = rp;
        piston_z = zp;
        piston_v = 0;
        piston_f = 0;
        for (auto& h : h_piston) h = 0;
        initialised_ = false;
    }

    /// After loading a checkpoint: the saved list and forces are valid as they are.
    void restored() { dirty_ = false; initialised_ = true; split_.clear(); dead_.clear(); }

    /// Forces must be recomputed (e.g. after a wall change).
    void invalidate() { initialised_ = false; }

    /// Changes grain data from outside the kernel: `f(*this)` may write any particle
    /// array (not their lengths); the cells and neighbour list are rebuilt and the forces
    /// recomputed before the next step. The public arrays are for reading: a direct write
    /// bypasses the rebuild.
    template <class F>
    void edit(F&& f) {
        const std::size_t n = size();
        f(*this);
        if (size() != n) throw std::logic_error("particle_system::edit changed the number of grains (use add or mark_dead)");
        dirty_ = true;
        initialised_ = false;
    }
    /// Moves grain i (through edit()).
    void set_position(std::size_t i, double px, double py, double pz) {
        edit([&](particle_system& s) { s.x.at(i) = px; s.y[i] = py; s.z[i] = pz; });
    }
    /// Sets the velocity and spin of grain i (through edit()).
    void set_velocity(std::size_t i, double pvx, double pvy, double pvz, double pwx = 0, double pwy = 0, double pwz = 0) {
        edit([&](particle_system& s) {
            s.vx.at(i) = pvx; s.vy[i] = pvy; s.vz[i] = pvz;
            s.wx[i] = pwx; s.wy[i] = pwy; s.wz[i] = pwz;
        });
    }
    [[nodiscard]] bool dirty() const { return dirty_; }

private:
    std::vector<std::uint32_t> dead_;
    bool dirty_{true};
    bool initialised_{false};
    std::vector<double> buf_;
    std::vector<std::size_t> split_;

    static int thread_id() {
#ifdef _OPENMP
        return omp_get_thread_num();
#else
        return 0;
#endif
    }
    [[nodiscard]] std::pair<std::size_t, std::size_t> chunk(std::size_t n) const {
        const auto t = static_cast<std::size_t>(thread_id()), T = static_cast<std::size_t>(threads);
        return {n * t / T, n * (t + 1) / T};
    }

    template <class V>
    static void permute(V& a, const std::vector<std::uint32_t>& old_of, std::size_t stride) {
        V out(old_of.size() * stride);
        for (std::size_t k = 0; k < old_of.size(); ++k)
            for (std::size_t c = 0; c < stride; ++c) out[k * stride + c] = a[old_of[k] * stride + c];
        a = std::move(out);
    }

    // Rows split so that each thread gets about the same number of list entries.
    void make_split() {
        const std::size_t n = size(), T = static_cast<std::size_t>(threads);
        split_.assign(T + 1, n);
        split_[0] = 0;
        const std::size_t total = row_start[n] + n; // entries plus one unit per row
        std::size_t t = 1;
        for (std::size_t i = 0; i < n && t < T; ++i)
            while (t < T && row_start[i] + i >= total * t / T) split_[t++] = i;
    }

    void pair_forces(std::size_t lo, std::size_t hi, double* const F[6], step_tally& acc) {
        const contact_constants& c = pp;
        const double gn_f = -2.0 * sqrt_five_sixths * c.beta * std::sqrt(2.0 * c.Y_eff);
        const double gt_f = -2.0 * sqrt_five_sixths * c.beta * std::sqrt(8.0 * c.G_eff);
        const double kn_f = 4.0 / 3.0 * c.Y_eff, kt_f = 8.0 * c.G_eff, mu = c.friction;
        const bool limit = c.limit_force;
        double diss = 0, eel = 0, etl = 0;
        // Local restrict pointers: the force buffers alias none of the particle arrays,
        // which lets the compiler keep loads in registers across the stores.
        const double* __restrict X = x.data(); const double* __restrict Yp = y.data(); const double* __restrict Z = z.data();
        const double* __restrict VX = vx.data(); const double* __restrict VY = vy.data(); const double* __restrict VZ = vz.data();
        const double* __restrict WX = wx.data(); const double* __restrict WY = wy.data(); const double* __restrict WZ = wz.data();
        const double* __restrict R = radius.data(); const double* __restrict IM = inv_mass.data();
        const std::uint32_t* __restrict RS = row_start.data(); const std::uint32_t* __restrict NB = nbr.data();
        double* __restrict SH = shear.data();
        double* __restrict F0 = F[0]; double* __restrict F1 = F[1]; double* __restrict F2 = F[2];
        double* __restrict F3 = F[3]; double* __restrict F4 = F[4]; double* __restrict F5 = F[5];
        const double h = dt;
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
                const double s = std::sqrt(reff * delta);
                const double sm = std::sqrt(s * meff);
                const double kn = kn_f * s, kt = kt_f * s, gn = gn_f * sm, gt = gt_f * sm;
                const double fel = kn * delta;
                double fn = fel - gn * vn;
                if (limit && fn < 0.0) { diss += fel * vn; fn = 0.0; } else diss += gn * vn * vn;
                diss -= history_stiffening_energy(kt, delta, vn, h, sh) / h; // as in hertz_history
                const double s2_old = sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2];
                sh[0] += vtx * h; sh[1] += vty * h; sh[2] += vtz * h;
                const double rsht = sh[0] * nx + sh[1] * ny + sh[2] * nz;
                sh[0] -= rsht * nx; sh[1] -= rsht * ny; sh[2] -= rsht * nz;
                const double s2 = sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2];
                double ftx = -kt * sh[0], fty = -kt * sh[1], ftz = -kt * sh[2];
                const double ffr = mu * std::abs(fn);
                const double fsh2 = kt * kt * s2;
                if (fsh2 > ffr * ffr) {
                    if (s2 != 0.0) {
                        const double ratio = ffr / std::sqrt(fsh2);
                        ftx *= ratio; fty *= ratio; ftz *= ratio;
                        sh[0] = -ftx / kt; sh[1] = -fty / kt; sh[2] = -ftz / kt;
                        diss -= ftx * vtx + fty * vty + ftz * vtz +
                                0.5 * kt * (sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2] - s2_old) / h; // as in hertz_history
                    } else {
                        ftx = fty = ftz = 0.0;
                    }
                } else {
                    ftx -= gt * vtx; fty -= gt * vty; ftz -= gt * vtz;
                    diss += gt * (vtx * vtx + vty * vty + vtz * vtz) + 0.5 * kt * rsht * rsht / h;
                }
                eel += 0.4 * kn * delta * delta;
                etl += 0.5 * kt * (sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2]);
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
    double wall_contact(std::size_t i, const double n[3], double delta, const double vw[3], double* hist,
                        step_tally& acc, double out_force[3]) {
        const double ri = radius[i];
        const double vr[3] = {vx[i] - vw[0], vy[i] - vw[1], vz[i] - vw[2]};
        const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
        const double cr = ri - 0.5 * delta;
        const double W[3] = {cr * wx[i], cr * wy[i], cr * wz[i]};
        const double vt[3] = {vr[0] - vn * n[0] + (n[1] * W[2] - n[2] * W[1]),
                              vr[1] - vn * n[1] + (n[2] * W[0] - n[0] * W[2]),
                              vr[2] - vn * n[2] + (n[0] * W[1] - n[1] * W[0])};
        const contact_result res = hertz_history(pw, ri, mass[i], delta, n, vn, vt, hist, dt);
        acc.dissipation += res.dissipation;
        acc.elastic_normal += 0.4 * res.kn * delta * delta;
        acc.elastic_tangential += 0.5 * res.kt * (hist[0] * hist[0] + hist[1] * hist[1] + hist[2] * hist[2]);
        for (int a = 0; a < 3; ++a) out_force[a] = res.fn * n[a] + res.ft[a];
        fx[i] += out_force[0]; fy[i] += out_force[1]; fz[i] += out_force[2];
        const double t1 = n[1] * res.ft[2] - n[2] * res.ft[1], t2 = n[2] * res.ft[0] - n[0] * res.ft[2],
                     t3 = n[0] * res.ft[1] - n[1] * res.ft[0];
        tx[i] -= cr * t1; ty[i] -= cr * t2; tz[i] -= cr * t3;
        return res.fn;
    }

    void wall_forces(std::size_t i, step_tally& acc, double* prof, std::size_t nbins) {
        const double ri = radius[i];
        const double zero[3] = {0, 0, 0};
        double f[3];
        auto clear = [](double* h) {
            if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) h[0] = h[1] = h[2] = 0.0;
        };
        const double r2xy = x[i] * x[i] + y[i] * y[i];
        const double inner = walls.silo_radius - ri;
        if (walls.side && inner > 0 && r2xy < inner * inner) {
            clear(&h_side[3 * i]); // far from the wall: no square root
        } else if (walls.side) {
            const double rxy = std::sqrt(r2xy);
            const double delta = ri - (walls.silo_radius - rxy);
            double* h = &h_side[3 * i];
            if (delta > 0 && rxy > 0) {
                const double n[3] = {-x[i] / rxy, -y[i] / rxy, 0};
                const double fnm = wall_contact(i, n, delta, zero, h, acc, f);
                acc.side_force += fnm;
                if (prof && z[i] >= 0) {
                    const auto b = static_cast<std::size_t>(z[i] / profile_dz);
                    if (b < nbins) prof[b] += fnm;
                }
            } else {
                h[0] = h[1] = h[2] = 0;
            }
        }
        if (walls.base && z[i] >= ri) {
            clear(&h_base[3 * i]); // above the base plane and its rim
        } else if (walls.base) {
            double* h = &h_base[3 * i];
            const double rxy = std::sqrt(x[i] * x[i] + y[i] * y[i]);
            bool touch = false;
            if (walls.plugged || rxy >= walls.orifice_radius) {
                // Plane (or plug): contact from above (or, outside the orifice, from below).
                const double dist = std::abs(z[i]);
                if (dist < ri && (z[i] > 0 || !walls.plugged) && rxy <= walls.silo_radius + ri) {
                    const double n[3] = {0, 0, z[i] >= 0 ? 1.0 : -1.0};
                    wall_contact(i, n, ri - dist, zero, h, acc, f);
                    acc.base_force += f[2];
                    touch = true;
                }
            } else if (rxy > 0) {
                // Rim edge: the circle r = R_o, z = 0.
                const double ex = x[i] - walls.orifice_radius * x[i] / rxy, ey = y[i] - walls.orifice_radius * y[i] / rxy;
                const double d2 = ex * ex + ey * ey + z[i] * z[i];
                if (d2 < ri * ri) {
                    const double d = std::sqrt(d2);
                    const double n[3] = {ex / d, ey / d, z[i] / d};
                    wall_contact(i, n, ri - d, zero, h, acc, f);
                    acc.base_force += f[2];
                    touch = true;
                }
            }
            if (!touch) h[0] = h[1] = h[2] = 0;
        }
        if (walls.piston) {
            double* h = &h_piston[3 * i];
            const double delta = ri - (piston_z - z[i]);
            if (delta > 0) {
                const double n[3] = {0, 0, -1};
                const double vw[3] = {0, 0, piston_v};
                wall_contact(i, n, delta, vw, h, acc, f);
                acc.piston_force -= f[2];
                acc.piston_power += f[2] * piston_v;
            } else {
                h[0] = h[1] = h[2] = 0;
            }
        }
    }
};

} // namespace grandis::dem
