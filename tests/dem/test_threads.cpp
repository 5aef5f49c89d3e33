// The work split follows the team OpenMP starts, not the configured thread count. Run
// under OMP_THREAD_LIMIT=1 (tests/dem/CMakeLists.txt sets it) a system with threads = 2
// gets a team of one; nested inside a parallel region (max_active_levels 1) the same.
// Either way every grain is integrated, the trajectory equals the one of threads = 1
// bit for bit, and particle_system::team() reports the one thread that ran. Scenes:
// tests/dem/scenes.hpp (seeded, ranges listed there).
#include <doctest/doctest.h>

#include <cstdlib>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "scenes.hpp"

using namespace grandis::dem;

namespace {

struct state {
    std::vector<double> x, y, z, vz, wx;
    std::size_t moved{0};
    int team{0}; ///< particle_system::team(): the threads that ran the last step
};

state run(std::uint64_t seed, int threads, int steps) {
    particle_system s = grandis_test::random_box(seed, threads);
    std::vector<double> z0(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) z0[s.id[i]] = s.z[i];
    for (int k = 0; k < steps; ++k) s.step();
    state out;
    out.team = s.team();
    const std::size_t n = s.size();
    out.x.resize(n); out.y.resize(n); out.z.resize(n); out.vz.resize(n); out.wx.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto g = s.id[i];
        out.x[g] = s.x[i]; out.y[g] = s.y[i]; out.z[g] = s.z[i]; out.vz[g] = s.vz[i]; out.wx[g] = s.wx[i];
        out.moved += s.z[i] != z0[g];
    }
    return out;
}

void same(const state& a, const state& b) {
    CHECK(a.x == b.x);
    CHECK(a.y == b.y);
    CHECK(a.z == b.z);
    CHECK(a.vz == b.vz);
    CHECK(a.wx == b.wx);
}

}  // namespace

TEST_CASE("threads = 2 on a team of one (OMP_THREAD_LIMIT=1) moves every grain and equals threads = 1") {
#ifdef _OPENMP
    const char* limit = std::getenv("OMP_THREAD_LIMIT");
    REQUIRE(limit != nullptr); // registered with OMP_THREAD_LIMIT=1
    REQUIRE(omp_get_thread_limit() == 1);
#endif
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        const state one = run(seed, 1, 1500), two = run(seed, 2, 1500), four = run(seed, 4, 1500);
        INFO("seed " << seed << ": " << one.z.size() << " grains");
        CHECK(two.moved == two.z.size());
        CHECK(four.moved == four.z.size());
        CHECK(two.team == 1); // the team that ran, not the 2 asked for
        CHECK(four.team == 1);
        CHECK(grandis::dem::openmp_team(4) == 1);
        same(one, two);
        same(one, four);
    }
}

TEST_CASE("nested: threads = 2 inside a parallel region equals threads = 1") {
#ifdef _OPENMP
    omp_set_max_active_levels(1);
    for (std::uint64_t seed = 5; seed <= 6; ++seed) {
        state inner[2];
        int outer = 0;
#pragma omp parallel num_threads(2)
        {
            // Each outer thread runs a system; the inner regions get teams of one.
#pragma omp master
            outer = omp_get_num_threads();
            inner[omp_get_thread_num()] = run(seed, 2, 1500);
        }
        const state one = run(seed, 1, 1500);
        INFO("seed " << seed << ", outer team " << outer);
        if (std::getenv("OMP_THREAD_LIMIT") == nullptr) CHECK(outer == 2);
        for (int t = 0; t < outer; ++t) {
            CHECK(inner[t].moved == inner[t].z.size());
            CHECK(inner[t].team == 1);
            same(one, inner[t]);
        }
    }
#else
    MESSAGE("built without OpenMP: every region has a team of one (covered by the case above)");
#endif
}
