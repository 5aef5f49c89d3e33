// grandis::uniform_unit / uniform_real: the portable map from an engine's 64 bits to a
// double. References: the C++ standard's check value of std::mt19937_64 (its 10000th
// draw from the default seed is 9981545732273789042, [rand.predef]); exact binary values
// for chosen bit patterns; and, under libstdc++, std::uniform_real_distribution itself,
// whose results every grandis trajectory computed before this function reproduced.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <grandis/core/random.hpp>

namespace {
// An engine that returns the bits it is given: the map's value at chosen patterns.
struct fixed_bits {
    using result_type = std::uint64_t;
    static constexpr result_type min() { return 0; }
    static constexpr result_type max() { return UINT64_MAX; }
    result_type bits;
    result_type operator()() { return bits; }
};
double unit_of(std::uint64_t bits) {
    fixed_bits e{bits};
    return grandis::uniform_unit(e);
}
} // namespace

TEST_CASE("random_engine is the standard's mt19937_64 (its check value)") {
    grandis::random_engine e; // default seed 5489
    e.discard(9999);
    CHECK(e() == 9981545732273789042ull);
}

TEST_CASE("uniform_unit at chosen bit patterns: exact binary values, never 1") {
    CHECK(unit_of(0) == 0.0);
    CHECK(unit_of(std::uint64_t{1} << 63) == 0.5);
    CHECK(unit_of(std::uint64_t{1} << 62) == 0.25);
    CHECK(unit_of(1) == 0x1p-64);
    // 2^64 - 2^10 lies halfway between 2^64 - 2^11 and 2^64 and rounds to even, 2^64:
    // u = 1 is replaced by the largest double below 1, as is UINT64_MAX.
    const double below_one = std::nextafter(1.0, 0.0);
    CHECK(unit_of(UINT64_MAX - 1023) == below_one);
    CHECK(unit_of(UINT64_MAX) == below_one);
    CHECK(unit_of(UINT64_MAX - 1024 - 1) == 1.0 - 0x1p-53); // rounds down to 2^64 - 2^11
}

TEST_CASE("uniform_real over 1e6 draws: inside [a, b), mean and variance of the uniform law") {
    grandis::random_engine e(12345);
    const double a = -1, b = 1;
    const int n = 1000000;
    double sum = 0, sum2 = 0;
    int outside = 0;
    for (int i = 0; i < n; ++i) {
        const double x = grandis::uniform_real(e, a, b);
        if (!(x >= a && x < b)) ++outside;
        sum += x;
        sum2 += x * x;
    }
    CHECK(outside == 0);
    const double mean = sum / n, var = sum2 / n - mean * mean;
    // uniform on [-1, 1): mean 0 (sd of the mean sqrt(1/3 / n) = 5.8e-4), variance 1/3
    // (sd of the sample variance sqrt(4/45 / n) = 3.0e-4): five standard deviations each
    CHECK(std::abs(mean) < 5 * std::sqrt(1.0 / 3 / n));
    CHECK(std::abs(var - 1.0 / 3) < 5 * std::sqrt(4.0 / 45 / n));
}

#ifdef __GLIBCXX__
TEST_CASE("under libstdc++, uniform_real equals std::uniform_real_distribution draw for draw") {
    for (const std::uint64_t seed : {1ull, 2ull, 3ull, 20260101ull}) {
        grandis::random_engine mine(seed), theirs(seed);
        std::uniform_real_distribution<double> u(-1, 1), w(0.25, 7.5);
        int differ = 0;
        for (int i = 0; i < 200000; ++i) {
            if (grandis::uniform_real(mine, -1.0, 1.0) != u(theirs)) ++differ;
            if (grandis::uniform_real(mine, 0.25, 7.5) != w(theirs)) ++differ;
        }
        CHECK(differ == 0);
    }
}
#endif
