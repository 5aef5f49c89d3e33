// analysis/replicates.hpp: the intervals of a scene's seeds. Coverage is checked over
// seeded trials against binomial bounds (20000 trials: a 95 % interval covers in
// 95 % -+ 0.4 % at 3 standard errors), on normal replicates with means log-uniform
// 1e-4-1e2 (kg/s, g: the study's rates and masses), relative scatter 1-30 % and 2-8
// replicates, so that an interval that forgot the 1/n, the sqrt(1 + 1/n) or the Welch
// degrees of freedom fails.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include <grandis/analysis/replicates.hpp>

#include "relative.hpp"

namespace an = grandis::analysis;

TEST_CASE("replicates: Student's t quantiles match a printed table") {
    // Two-sided 95 % critical values (e.g. NIST/SEMATECH e-Handbook, Table 1.3.6.7.2).
    CHECK(an::student_t_95_fractional(1) == rel(12.706).epsilon(1e-4));
    CHECK(an::student_t_95_fractional(2) == rel(4.303).epsilon(1e-4));
    CHECK(an::student_t_95_fractional(5) == rel(2.571).epsilon(2e-4));
    CHECK(an::student_t_95_fractional(30) == rel(2.042).epsilon(2e-4));
    // between the integers it lies between their values
    CHECK(an::student_t_95_fractional(2.5) < an::student_t_95_fractional(2));
    CHECK(an::student_t_95_fractional(2.5) > an::student_t_95_fractional(3));
    CHECK_THROWS_AS(an::student_t_95_fractional(0), grandis::invalid_parameter);
}

TEST_CASE("replicates: the mean's and a new seed's 95 % intervals cover at 95 %") {
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> u(0, 1);
    const int trials = 20000;
    int cover_mean = 0, cover_new = 0;
    for (int k = 0; k < trials; ++k) {
        const double mu = std::pow(10.0, -4 + 6 * u(rng)), sigma = mu * (0.01 + 0.29 * u(rng));
        const int n = 2 + static_cast<int>(7 * u(rng));
        std::normal_distribution<double> draw(mu, sigma);
        std::vector<double> v(static_cast<std::size_t>(n));
        for (auto& x : v) x = draw(rng);
        const auto s = an::summarize_replicates(v);
        REQUIRE(s.count == v.size());
        cover_mean += s.mean_lower <= mu && mu <= s.mean_upper;
        const double next = draw(rng);
        cover_new += s.prediction_lower <= next && next <= s.prediction_upper;
    }
    CHECK(cover_mean > 0.946 * trials);
    CHECK(cover_mean < 0.954 * trials);
    CHECK(cover_new > 0.946 * trials);
    CHECK(cover_new < 0.954 * trials);
}

TEST_CASE("replicates: one value has no interval; an empty or non-finite set is refused") {
    const std::vector<double> one{3.0};
    const auto s = an::summarize_replicates(one);
    CHECK(s.mean == 3.0);
    CHECK(std::isnan(s.mean_lower));
    CHECK(std::isnan(s.prediction_upper));
    CHECK_THROWS_AS(an::summarize_replicates(std::vector<double>{}), grandis::invalid_parameter);
    CHECK_THROWS_AS(an::summarize_replicates(std::vector<double>{1.0, NAN}), grandis::invalid_parameter);
    // equal values: a zero-width interval at the value
    const auto same = an::summarize_replicates(std::vector<double>{2.0, 2.0, 2.0});
    CHECK(same.mean_lower == 2.0);
    CHECK(same.prediction_upper == 2.0);
}

TEST_CASE("replicates: the Welch ratio of means covers the true ratio at about 95 %") {
    // Unequal scatter and sizes (3-8 replicates each): the delta method on the log means is
    // approximate, so the band is wider (93-97 %) than for the exact intervals above.
    std::mt19937_64 rng(57);
    std::uniform_real_distribution<double> u(0, 1);
    const int trials = 20000;
    int cover = 0;
    for (int k = 0; k < trials; ++k) {
        const double mb = std::pow(10.0, -4 + 6 * u(rng)), ratio = 0.5 + 1.5 * u(rng), ma = ratio * mb;
        std::normal_distribution<double> da(ma, ma * (0.01 + 0.14 * u(rng))), db(mb, mb * (0.01 + 0.14 * u(rng)));
        std::vector<double> a(3 + static_cast<std::size_t>(6 * u(rng))), b(3 + static_cast<std::size_t>(6 * u(rng)));
        for (auto& x : a) x = da(rng);
        for (auto& x : b) x = db(rng);
        const auto r = an::welch_ratio(a, b);
        REQUIRE(r.lower < r.value);
        REQUIRE(r.value < r.upper);
        cover += r.lower <= ratio && ratio <= r.upper;
    }
    CHECK(cover > 0.93 * trials);
    CHECK(cover < 0.97 * trials);
    // equal sets give a ratio of 1 inside a symmetric (in log) interval
    const std::vector<double> x{1.0, 1.1, 0.9};
    const auto r = an::welch_ratio(x, x);
    CHECK(r.value == rel(1.0));
    CHECK(r.lower * r.upper == rel(1.0).epsilon(1e-12));
    CHECK_THROWS_AS(an::welch_ratio(std::vector<double>{1.0}, x), grandis::invalid_parameter);
    CHECK_THROWS_AS(an::welch_ratio(std::vector<double>{-1.0, -2.0}, x), grandis::invalid_parameter);
}

TEST_CASE("replicates: Clopper-Pearson intervals match a table and cover at least 95 %") {
    // Reference values computed elsewhere, by bisection on the exact binomial sums in Python
    // (the p where P(X >= k) = 0.025 and where P(X <= k) = 0.025), not from beta quantiles.
    const auto a = an::clopper_pearson(3, 9);
    CHECK(a.value == rel(1.0 / 3));
    CHECK(a.lower == rel(0.074855).epsilon(1e-4));
    CHECK(a.upper == rel(0.700705).epsilon(1e-4));
    const auto b = an::clopper_pearson(5, 10);
    CHECK(b.lower == rel(0.187086).epsilon(1e-4));
    CHECK(b.upper == rel(0.812914).epsilon(1e-4));
    const auto none = an::clopper_pearson(0, 10), all = an::clopper_pearson(10, 10);
    CHECK(none.lower == 0.0);
    CHECK(none.upper == rel(0.308497).epsilon(1e-4));  // 1 - 0.025^(1/10)
    CHECK(all.lower == rel(0.691503).epsilon(1e-4));
    CHECK(all.upper == 1.0);
    // coverage at least 95 % (it is exact, hence conservative) over seeded fractions and sizes
    std::mt19937_64 rng(91);
    std::uniform_real_distribution<double> u(0, 1);
    const int trials = 20000;
    int cover = 0;
    for (int t = 0; t < trials; ++t) {
        const double p = u(rng);
        const auto n = static_cast<std::size_t>(3 + 40 * u(rng));
        std::binomial_distribution<std::size_t> draw(n, p);
        const auto ci = an::clopper_pearson(draw(rng), n);
        cover += ci.lower <= p && p <= ci.upper;
    }
    CHECK(cover > 0.95 * trials);
    CHECK_THROWS_AS(an::clopper_pearson(0, 0), grandis::invalid_parameter);
    CHECK_THROWS_AS(an::clopper_pearson(4, 3), grandis::invalid_parameter);
}
