#pragma once
// OpenMP teams of the DEM kernel: fixing the team size for a run (fixed_openmp_team), the
// team a region would start (openmp_team), and inside a region the thread's index, the
// team's size and its share of n items (detail::thread_id, team_size, chunk). Without
// OpenMP every region is one thread.

#include <cstddef>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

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

namespace detail {

/// This thread's index in the team running the current region (0 outside any region).
inline int thread_id() {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}

/// The size of the team running the current region (1 outside any region).
inline int team_size() {
#ifdef _OPENMP
    return omp_get_num_threads();
#else
    return 1;
#endif
}

/// This thread's share [lo, hi) of n items, split over the team that actually runs.
[[nodiscard]] inline std::pair<std::size_t, std::size_t> chunk(std::size_t n) {
    const auto t = static_cast<std::size_t>(thread_id()), T = static_cast<std::size_t>(team_size());
    return {n * t / T, n * (t + 1) / T};
}

} // namespace detail
} // namespace grandis::dem
