// Contact histories advance once per step. A force evaluation between steps (after
// invalidate(), add(), place_piston()) re-evaluates the same state without adding v_t dt
// to the shear histories (pairs and walls), so an invalidate() without any change leaves
// the trajectory as it was, to rounding. Scenes: tests/dem/scenes.hpp (seeded; 60-240
// grains, e 0.3-0.95, mu 0.1-1, Y 2e7-2e8 Pa), up to 3000 steps of falling, impacts and settling.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "relative.hpp"
#include "scenes.hpp"

using namespace grandis::dem;

namespace {

// Largest |a - b| over grains (matched by id) of a per-grain array (stride values per
// grain), over the largest |b|.
double worst_relative(const particle_system& a, const particle_system& b, const grain_array<double> particle_system::*field,
                      std::size_t stride = 1) {
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
        const std::size_t j = a.index_of(b.id[i]);
        REQUIRE(j < a.size());
        for (std::size_t c = 0; c < stride; ++c) {
            worst = std::max(worst, std::abs((a.*field)[stride * j + c] - (b.*field)[stride * i + c]));
            scale = std::max(scale, std::abs((b.*field)[stride * i + c]));
        }
    }
    return scale > 0 ? worst / scale : worst;
}

// The same for the histories of one wall kind (particle_system::wall_history).
double worst_wall_relative(const particle_system& a, const particle_system& b, int kind) {
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
        const std::size_t j = a.index_of(b.id[i]);
        REQUIRE(j < a.size());
        const auto ha = a.wall_history(j, kind), hb = b.wall_history(i, kind);
        for (std::size_t c = 0; c < 3; ++c) {
            worst = std::max(worst, std::abs(ha[c] - hb[c]));
            scale = std::max(scale, std::abs(hb[c]));
        }
    }
    return scale > 0 ? worst / scale : worst;
}

// Every list entry's shear history of `a` against the same pair's in `b` (by ids).
double worst_shear(const particle_system& a, const particle_system& b) {
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        for (std::uint32_t k = a.row_start[i]; k < a.row_start[i + 1]; ++k) {
            const std::size_t bi = b.index_of(a.id[i]), bj = b.index_of(a.id[a.nbr[k]]);
            const std::size_t own = std::min(bi, bj), oth = std::max(bi, bj);
            const double sign = own == bi ? 1.0 : -1.0;
            for (std::uint32_t q = b.row_start[own]; q < b.row_start[own + 1]; ++q)
                if (b.nbr[q] == oth)
                    for (int c = 0; c < 3; ++c) {
                        worst = std::max(worst, std::abs(a.shear[3 * k + c] - sign * b.shear[3 * q + c]));
                        scale = std::max(scale, std::abs(b.shear[3 * q + c]));
                    }
        }
    return scale > 0 ? worst / scale : worst;
}

std::size_t loaded_contacts(const particle_system& s) {
    std::size_t k = 0;
    for (std::size_t q = 0; q < s.shear.size(); q += 3) k += s.shear[q] != 0 || s.shear[q + 1] != 0 || s.shear[q + 2] != 0;
    return k;
}

}  // namespace

TEST_CASE("a re-evaluation keeps every shear history and reproduces the step's forces") {
    // Which contacts are loaded after 3000 steps is chaotic (a change at the last bit of
    // the wall arithmetic turned seed 16's 6 into 2): every scene must have some, and the
    // six together many, for the comparison to mean something.
    std::size_t loaded_total = 0;
    for (std::uint64_t seed = 11; seed <= 16; ++seed) {
        particle_system s = grandis_test::random_box(seed, 1);
        for (int k = 0; k < 3000; ++k) s.step();
        REQUIRE(loaded_contacts(s) > 0);
        loaded_total += loaded_contacts(s);
        particle_system r = s;
        r.refresh_forces();
        INFO("seed " << seed << ", " << loaded_contacts(s) << " loaded contacts");
        CHECK(r.shear == s.shear);   // untouched, bit for bit
        CHECK(r.wall_shear == s.wall_shear);
        CHECK(r.wall_slot == s.wall_slot);
        // The forces of the same state (the half kick taken back and applied again).
        CHECK(worst_relative(r, s, &particle_system::fz) < 1e-9);
        CHECK(worst_relative(r, s, &particle_system::fx) < 1e-9);
        CHECK(worst_relative(r, s, &particle_system::tx) < 1e-9);
        CHECK(worst_relative(r, s, &particle_system::vz) < 1e-12);
    }
    CHECK(loaded_total > 100);
}

TEST_CASE("invalidate() without a change leaves the trajectory and the histories unchanged") {
    // Granular collisions are chaotic: a one-ulp change grows to 1e-3 m within ~2500
    // steps here, so each invalidate() is compared over the 20 steps after it, at 6 points
    // of each trajectory, against the same steps without it.
    for (std::uint64_t seed = 21; seed <= 26; ++seed) {
        particle_system a = grandis_test::random_box(seed, 1);
        for (int point = 0; point < 6; ++point) {
            for (int k = 0; k < 500; ++k) a.step();
            particle_system b = a, c = a;
            b.invalidate(); // forces re-evaluated at the start of the next step
            for (int k = 0; k < 20; ++k) { b.step(); c.step(); }
            INFO("seed " << seed << ", step " << c.step_count << ", " << loaded_contacts(c) << " loaded contacts");
            CHECK(worst_shear(b, c) < 1e-9);
            CHECK(worst_wall_relative(b, c, particle_system::base_history) < 1e-9);
            CHECK(worst_wall_relative(b, c, particle_system::side_history) < 1e-9);
            CHECK(worst_relative(b, c, &particle_system::z) < 1e-12);
            CHECK(worst_relative(b, c, &particle_system::vz) < 1e-9);
            CHECK(worst_relative(b, c, &particle_system::wx) < 1e-9);
        }
        REQUIRE(loaded_contacts(a) > 5);
    }
}
