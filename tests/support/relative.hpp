#pragma once
// doctest::Approx compares |a - b| < eps (scale + max(|a|, |b|)) with scale = 1 by
// default, an absolute tolerance for SI values far below 1 (kg/s, m, W). Every test uses
// rel() instead: a purely relative comparison, |a - b| < eps max(|a|, |b|).
#include <doctest/doctest.h>

namespace grandis_test {
inline doctest::Approx rel(double value) { return doctest::Approx(value).scale(0); }
}  // namespace grandis_test

using grandis_test::rel;
