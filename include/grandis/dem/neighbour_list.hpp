#pragma once
// The neighbour list of the DEM kernel: the linked-cell grid over the live grains
// (cell_grid), the order of the grains by cell (cell_order, permute), the half Verlet list
// with its skin and the shear histories carried over from the previous list
// (build_half_list), and the split of a force evaluation's work over a team from the list
// (work_split). particle_system::rebuild() runs them in that order.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

#include <grandis/dem/threads.hpp>
#include <grandis/dem/walls.hpp>

namespace grandis::dem {

/// The cells of a rebuild: a grid of nc[0] x nc[1] x nc[2] cubes of side `cell` from `lo`.
struct cell_grid {
    double lo[3] = {1e300, 1e300, 1e300};    ///< lower corner of the live grains' bounding box (m)
    double hi[3] = {-1e300, -1e300, -1e300}; ///< upper corner (m)
    double rmax{0};                          ///< the largest live radius (m)
    double cell{0};                          ///< the cell's side (m)
    int nc[3] = {1, 1, 1};                   ///< cells along x, y, z
    std::size_t ncell{1};                    ///< nc[0] nc[1] nc[2]

    /// The bounding box and the largest radius of the grains with alive[i]; cell =
    /// 2 r_max + skin.
    static cell_grid around(const std::vector<char>& alive, const double* x, const double* y, const double* z,
                            const double* radius, double skin) {
        cell_grid g;
        for (std::size_t i = 0; i < alive.size(); ++i) {
            if (!alive[i]) continue;
            const double p[3] = {x[i], y[i], z[i]};
            for (int a = 0; a < 3; ++a) { g.lo[a] = std::min(g.lo[a], p[a]); g.hi[a] = std::max(g.hi[a], p[a]); }
            g.rmax = std::max(g.rmax, radius[i]);
        }
        g.cell = 2.0 * g.rmax + skin;
        return g;
    }
    /// Sizes the grid for n_alive grains (after the positions were checked to span at most
    /// 2^20 cells): a sparse configuration gets coarser cells, so the grid stays O(N).
    void size_for(std::size_t n_alive) {
        for (int grow = 0; rmax > 0 && grow < 200; ++grow) {
            for (int a = 0; a < 3; ++a)
                nc[a] = std::max(1, std::min(1 << 20, static_cast<int>((hi[a] - lo[a]) / cell) + 1));
            ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
            if (ncell <= 8 * n_alive + 64) break;
            cell *= 1.26; // sparse configuration: coarser cells keep the grid O(N)
        }
    }
    /// The cell (c[0], c[1], c[2]) of the point p.
    void cell_of(const double p[3], int c[3]) const {
        for (int a = 0; a < 3; ++a) c[a] = std::min(nc[a] - 1, static_cast<int>((p[a] - lo[a]) / cell));
    }
    /// The linear index of cell c.
    [[nodiscard]] std::size_t index(const int c[3]) const {
        return (static_cast<std::size_t>(c[2]) * nc[1] + c[1]) * nc[0] + c[0];
    }
};

/// The grains sorted by cell: old_of[k] is the old index of the grain at new index k;
/// the grains of cell c are new indices [start[c], start[c + 1]).
struct cell_order {
    std::vector<std::uint32_t> old_of; ///< old index of each new index (live grains only)
    std::vector<std::uint32_t> start;  ///< ncell + 1 cell starts
};

/// Sorts the live grains by cell (memory locality), keeping their order within a cell.
inline cell_order sort_by_cell(const cell_grid& grid, const std::vector<char>& alive, const double* x, const double* y,
                               const double* z) {
    const std::size_t n_old = alive.size();
    std::vector<std::uint32_t> cid(n_old), count(grid.ncell + 1, 0);
    for (std::size_t i = 0; i < n_old; ++i) {
        if (!alive[i]) continue;
        int c[3];
        const double p[3] = {x[i], y[i], z[i]};
        grid.cell_of(p, c);
        cid[i] = static_cast<std::uint32_t>(grid.index(c));
        ++count[cid[i] + 1];
    }
    std::partial_sum(count.begin(), count.end(), count.begin()); // cell starts
    std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
    const std::size_t n = count[grid.ncell];
    cell_order out{std::vector<std::uint32_t>(n), std::move(count)};
    for (std::size_t i = 0; i < n_old; ++i)
        if (alive[i]) out.old_of[fill[cid[i]]++] = static_cast<std::uint32_t>(i);
    return out;
}

/// Reorders a (vector-like) array of `stride` values per grain to the new order old_of.
template <class V>
void permute(V& a, const std::vector<std::uint32_t>& old_of, std::size_t stride) {
    V out(old_of.size() * stride);
    for (std::size_t k = 0; k < old_of.size(); ++k)
        for (std::size_t c = 0; c < stride; ++c) out[k * stride + c] = a[old_of[k] * stride + c];
    a = std::move(out);
}

/// A half neighbour list in CSR form with a shear history per entry.
struct half_list {
    std::vector<std::uint32_t> row_start; ///< n + 1 row starts
    std::vector<std::uint32_t> nbr;       ///< partners, each above its owner, sorted in a row
    std::vector<double> shear;            ///< 3 per entry
};

/// The half list of the grains (already in cell order, positions x, y, z, radii r):
/// pairs i < j with |x_i - x_j| < r_i + r_j + skin, from the 27 cells around i's, built
/// by `threads` threads (each its share of rows). Each entry's history is carried over
/// from the old list (old_start, old_nbr, old_shear; old_of maps new indices to old
/// ones): the old owner of a pair was the smaller old index, and the sign flips when the
/// pair's orientation did. A pair the old list did not hold starts from zero.
inline half_list build_half_list(const cell_grid& grid, const cell_order& cells, const double* x, const double* y,
                                 const double* z, const double* radius, double skin, int threads,
                                 const std::vector<std::uint32_t>& old_start, const std::vector<std::uint32_t>& old_nbr,
                                 const std::vector<double>& old_shear) {
    const std::size_t n = cells.old_of.size();
    const std::vector<std::uint32_t>& count = cells.start;
    const std::vector<std::uint32_t>& old_of = cells.old_of;
    const int* nc = grid.nc;
    // New half list: pairs (i < j) within 2 r_max + skin... per pair r_i + r_j + skin.
    std::vector<std::uint32_t> new_start(n + 1, 0);
    std::vector<std::vector<std::uint32_t>> rows_t(static_cast<std::size_t>(threads));
    std::vector<std::uint32_t> row_len(n, 0);
    int list_team = 1; // the team that built rows_t (the copy below follows its split)
#pragma omp parallel num_threads(threads)
    {
#pragma omp master
        list_team = detail::team_size();
        auto& mine = rows_t[static_cast<std::size_t>(detail::thread_id())];
        const auto [a0, a1] = detail::chunk(n);
        for (std::size_t i = a0; i < a1; ++i) {
            int c[3];
            const double p[3] = {x[i], y[i], z[i]};
            grid.cell_of(p, c);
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
        // Thread u of the first region listed rows [n u / U, n (u + 1) / U).
        const auto U = static_cast<std::size_t>(list_team);
        for (auto u = static_cast<std::size_t>(detail::thread_id()); u < U; u += static_cast<std::size_t>(detail::team_size()))
            std::copy(rows_t[u].begin(), rows_t[u].end(), new_nbr.begin() + new_start[n * u / U]);
        const auto [a0, a1] = detail::chunk(n);
        // History transfer: the old owner of a pair was the smaller old index.
        if (!old_nbr.empty())
            for (std::size_t a = a0; a < a1; ++a)
                for (std::uint32_t k = new_start[a]; k < new_start[a + 1]; ++k) {
                    const std::uint32_t oa = old_of[a], ob = old_of[new_nbr[k]];
                    const std::uint32_t own = std::min(oa, ob), oth = std::max(oa, ob);
                    if (own + 1 >= old_start.size()) continue; // both grains are new
                    for (std::uint32_t q = old_start[own]; q < old_start[own + 1]; ++q)
                        if (old_nbr[q] == oth) {
                            const double s = (own == oa) ? 1.0 : -1.0;
                            for (int c = 0; c < 3; ++c) new_shear[3 * k + c] = s * old_shear[3 * q + c];
                            break;
                        }
                }
    }
    return {std::move(new_start), std::move(new_nbr), std::move(new_shear)};
}

/// The work of a force evaluation split over a team, at each rebuild (and on restore),
/// from saved state only (the list and the positions at the last rebuild, x0), so that a
/// restored run splits as the uninterrupted one did and sums in the same order.
/// Pairs: thread u owns rows [pairs[u], pairs[u + 1]); a row costs one unit, an entry
/// one, and an entry whose grains overlapped at the rebuild pair_contact_weight more (a
/// contact costs several distance tests; splitting by entries alone left the thread with
/// the dense bottom of a discharging column 20 % more pair work than the other).
/// reach[u]: one past the last grain thread u's pairs write (its rows and their partners).
/// Walls, the reduction and the kick: thread u owns grains [walls[u], walls[u + 1]); a
/// grain costs one unit, wall_contact_weight more if it was within its radius and the skin
/// of the side wall or the base plane at the rebuild.
struct work_split {
    std::vector<std::size_t> pairs; ///< T + 1 row bounds of the pair loop
    std::vector<std::size_t> reach; ///< T ends of the grains each thread's pairs write
    std::vector<std::size_t> walls; ///< T + 1 grain bounds of the wall loop, reduction and kick

    static constexpr std::size_t pair_contact_weight = 12; ///< extra cost of an entry in contact
    static constexpr std::size_t wall_contact_weight = 6;  ///< extra cost of a grain near a wall

    /// The split of n grains' work over `team` threads.
    static work_split make(int team, std::size_t n, const std::uint32_t* row_start, const std::uint32_t* nbr, const double* x0,
                           const double* y0, const double* z0, const double* radius, const wall_setup& w, double skin) {
        work_split s;
        const std::size_t T = static_cast<std::size_t>(team);
        if (T == 1) { // one thread owns everything: no weights to compute
            s.pairs = {0, n};
            s.walls = {0, n};
            s.reach = {n};
            return s;
        }
        std::vector<std::size_t> work(n + 1, 0); // cumulative
        for (std::size_t i = 0; i < n; ++i) {
            std::size_t wk = 1 + (row_start[i + 1] - row_start[i]);
            for (std::uint32_t k = row_start[i]; k < row_start[i + 1]; ++k) {
                const std::size_t j = nbr[k];
                const double dx = x0[i] - x0[j], dy = y0[i] - y0[j], dz = z0[i] - z0[j];
                const double c = radius[i] + radius[j];
                if (dx * dx + dy * dy + dz * dz < c * c) wk += pair_contact_weight;
            }
            work[i + 1] = work[i] + wk;
        }
        auto cut = [&](std::vector<std::size_t>& out) {
            out.assign(T + 1, n);
            out[0] = 0;
            std::size_t t = 1;
            for (std::size_t i = 0; i < n && t < T; ++i)
                while (t < T && work[i] >= work[n] * t / T) out[t++] = i;
        };
        cut(s.pairs);
        // Thread u writes forces to grains [pairs[u], reach[u]) only: its rows and their
        // partners (a half list's partners follow the owner).
        s.reach.assign(T, 0);
        for (std::size_t u = 0; u < T; ++u) {
            std::size_t top = s.pairs[u + 1];
            for (std::uint32_t k = row_start[s.pairs[u]]; k < row_start[s.pairs[u + 1]]; ++k)
                top = std::max<std::size_t>(top, nbr[k] + 1);
            s.reach[u] = top;
        }
        for (std::size_t i = 0; i < n; ++i) {
            const double r = radius[i], rxy2 = x0[i] * x0[i] + y0[i] * y0[i];
            const double inner = w.silo_radius - r - skin;
            const bool near = (w.side && (inner <= 0 || rxy2 > inner * inner)) || (w.base && z0[i] < r + skin);
            work[i + 1] = work[i] + 1 + (near ? wall_contact_weight : 0);
        }
        cut(s.walls);
        return s;
    }
};

} // namespace grandis::dem
