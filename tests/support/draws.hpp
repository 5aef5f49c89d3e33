#pragma once
// Seeded draws for the property tests: a uniform and a log-uniform number in [lo, hi).
#include <cmath>
#include <random>

namespace grandis_test {

/// A number uniform in [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

/// A number whose logarithm is uniform in [ln lo, ln hi) (lo, hi > 0).
inline double log_uniform(std::mt19937_64& rng, double lo, double hi) { return std::exp(uniform(rng, std::log(lo), std::log(hi))); }

}  // namespace grandis_test
