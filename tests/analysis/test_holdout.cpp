// analysis/holdout.hpp: the hold-out judging of a model against the DEM's seeds.
//
// Coverage is checked over seeded trials on log-normal replicates (medians log-uniform
// 1e-4-1e-1, the study's rates in kg/s; log scatter 2-30 %; 3-6 seeds a scene), against
// exact probabilities computed independently from Student's t distribution:
// - a new seed falls in the prediction interval of n others with probability 95 %
//   exactly (replicate_coverage);
// - the scene's true median falls in the prediction interval of its n seeds with
//   probability P(|T_{n-1}| < t_{n-1} sqrt(n + 1)) (prediction_coverage of a perfect model),
//   98.7 % at n = 3.
// 20000 trials a check: a fraction's standard error is at most 0.16 %, and the bands are 4 of them.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <boost/math/distributions/students_t.hpp>

#include <grandis/analysis/holdout.hpp>

#include "relative.hpp"

namespace an = grandis::analysis;

namespace {

struct synthetic {
    std::vector<an::replicate_scene> scenes;
    std::vector<double> medians;  // each scene's true median
    std::vector<double> sigmas;   // its log scatter
};

synthetic draw_scenes(std::mt19937_64& rng, int count, int seeds_lo, int seeds_hi) {
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> z(0, 1);
    synthetic out;
    for (int i = 0; i < count; ++i) {
        const double median = std::pow(10.0, -4 + 3 * u(rng)), sigma = 0.02 + 0.28 * u(rng);
        const int n = seeds_lo + static_cast<int>(u(rng) * (seeds_hi - seeds_lo + 1)) % (seeds_hi - seeds_lo + 1);
        an::replicate_scene s;
        s.name = "s";
        s.name += std::to_string(i);
        s.group = "g";
        s.group += std::to_string(i % 5);
        for (int k = 0; k < n; ++k) s.values.push_back(median * std::exp(sigma * z(rng)));
        out.scenes.push_back(s);
        out.medians.push_back(median);
        out.sigmas.push_back(sigma);
    }
    return out;
}

// P(|T_dof| < a), from Boost's t distribution
double t_within(double dof, double a) {
    const boost::math::students_t_distribution<double> t(dof);
    return 1 - 2 * boost::math::cdf(boost::math::complement(t, a));
}

}  // namespace

TEST_CASE("holdout: the prediction interval of two seeds, written out") {
    // n = 2: mean of the logs, s = |ln a - ln b| / sqrt 2, half-width t_1 s sqrt(3/2) with
    // t_1 = 12.7062047 (two-sided 95 %, NIST/SEMATECH e-Handbook Table 1.3.6.7.2)
    const double a = 3.1e-3, b = 3.7e-3;
    const double mid = 0.5 * (std::log(a) + std::log(b)), s = std::abs(std::log(a) - std::log(b)) / std::sqrt(2.0);
    const double half = 12.7062047 * s * std::sqrt(1.5);
    const double v[] = {a, b};
    const auto iv = an::replicate_prediction_interval(v);
    CHECK(iv.lower == rel(std::exp(mid - half)).epsilon(1e-7));
    CHECK(iv.upper == rel(std::exp(mid + half)).epsilon(1e-7));
    // a ratio scale: scaling the replicates scales the interval
    const double w[] = {1e3 * a, 1e3 * b};
    CHECK(an::replicate_prediction_interval(w).upper == rel(1e3 * iv.upper).epsilon(1e-12));
}

TEST_CASE("holdout: another seed falls in the others' interval 95 % of the time") {
    std::mt19937_64 rng(20261225);
    std::normal_distribution<double> z(0, 1);
    for (int n : {3, 4, 6}) {
        auto set = draw_scenes(rng, 20000 / n, n, n);
        const auto c = an::replicate_coverage(set.scenes);
        CHECK(c.total == static_cast<std::size_t>(n * (20000 / n)));
        CHECK(c.fraction.value == rel(0.95).epsilon(0.0068));
        CHECK(c.fraction.lower < c.fraction.value);
        CHECK(c.fraction.upper > c.fraction.value);
    }
    // scenes with two seeds do not count: one seed says nothing about the scatter
    const std::vector<an::replicate_scene> two{{"a", "g", {1.0, 1.1}}};
    CHECK(an::replicate_coverage(two).total == 0);
}

TEST_CASE("holdout: a perfect model reaches the exact coverage of the scene's median") {
    std::mt19937_64 rng(77);
    for (int n : {3, 5}) {
        auto set = draw_scenes(rng, 20000, n, n);
        const auto c = an::prediction_coverage(set.scenes, set.medians);
        const double exact = t_within(n - 1, an::student_t_95_fractional(n - 1) * std::sqrt(n + 1.0));
        CHECK(c.total == 20000);
        CHECK(c.fraction.value == rel(exact).epsilon(0.0068));
        // better than another seed: the bar replicate_coverage sets is reachable
        CHECK(exact > 0.95);
    }
    // a model 30 % high misses most scenes of 5 % scatter and few of 30 %
    std::mt19937_64 rng2(5);
    auto set = draw_scenes(rng2, 4000, 3, 3);
    std::vector<double> high;
    for (double m : set.medians) high.push_back(1.3 * m);
    std::size_t narrow = 0, narrow_in = 0, wide = 0, wide_in = 0;
    for (std::size_t i = 0; i < set.scenes.size(); ++i) {
        const bool in = an::replicate_prediction_interval(set.scenes[i].values).covers(high[i]);
        if (set.sigmas[i] < 0.05) narrow += 1, narrow_in += in;
        if (set.sigmas[i] > 0.25) wide += 1, wide_in += in;
    }
    CHECK(static_cast<double>(narrow_in) / narrow < 0.5);
    CHECK(static_cast<double>(wide_in) / wide > 0.9);
}

TEST_CASE("holdout: a prediction that is not a positive number is outside") {
    const std::vector<an::replicate_scene> s{{"a", "g", {1.0, 1.1, 0.9}}, {"b", "g", {2.0, 2.1, 1.9}}, {"c", "g", {1.0}}};
    const std::vector<double> q{std::nan(""), 0.0, 1.0};
    const auto c = an::prediction_coverage(s, q);
    CHECK(c.inside == 0);
    CHECK(c.total == 2);  // the one-seed scene does not count
    const std::vector<double> good{1.0, 2.0, 1.0};
    CHECK(an::prediction_coverage(s, good).inside == 2);
    CHECK_THROWS_AS(an::prediction_coverage(s, std::vector<double>{1.0}), grandis::invalid_parameter);
    CHECK_THROWS_AS(an::replicate_prediction_interval(std::vector<double>{1.0}), grandis::invalid_parameter);
    CHECK_THROWS_AS(an::replicate_prediction_interval(std::vector<double>{1.0, -1.0}), grandis::invalid_parameter);
}

TEST_CASE("holdout: leave one group out predicts each group from the others only") {
    // the model: the geometric mean of the training scenes' values; written out per group
    std::mt19937_64 rng(11);
    auto set = draw_scenes(rng, 23, 2, 4);
    std::set<std::string> seen_groups;
    auto fit = [&](const std::vector<std::size_t>& training) {
        double sum = 0;
        int n = 0;
        std::set<std::string> groups;
        for (std::size_t i : training) {
            groups.insert(set.scenes[i].group);
            for (double v : set.scenes[i].values) sum += std::log(v), ++n;
        }
        CHECK(groups.size() == 4);  // 5 groups, one held out
        for (const auto& g : {"g0", "g1", "g2", "g3", "g4"})
            if (!groups.count(g)) seen_groups.insert(g);
        return std::exp(sum / n);
    };
    auto predict = [](double constant, std::size_t) { return constant; };
    const auto q = an::leave_one_group_out(set.scenes, fit, predict);
    CHECK(seen_groups.size() == 5);  // every group held out once
    for (std::size_t i = 0; i < set.scenes.size(); ++i) {
        double sum = 0;
        int n = 0;
        for (const auto& s : set.scenes)
            if (s.group != set.scenes[i].group)
                for (double v : s.values) sum += std::log(v), ++n;
        CHECK(q[i] == rel(std::exp(sum / n)).epsilon(1e-12));
    }
    // leave one scene out: every other scene
    const auto one = an::leave_one_scene_out(
        set.scenes, [&](const std::vector<std::size_t>& training) { return training; },
        [&](const std::vector<std::size_t>& training, std::size_t i) {
            CHECK(training.size() == set.scenes.size() - 1);
            for (std::size_t j : training) CHECK(j != i);
            return static_cast<double>(i);
        });
    for (std::size_t i = 0; i < one.size(); ++i) CHECK(one[i] == static_cast<double>(i));
}

TEST_CASE("holdout: the RMS log residual of a constant factor is its logarithm") {
    const std::vector<double> m{1e-3, 2e-3, 5e-3};
    std::vector<double> p;
    for (double v : m) p.push_back(v * std::exp(-0.2));
    CHECK(an::rms_log_residual(p, m) == rel(0.2).epsilon(1e-12));
    // the squares average: +-0.3 gives 0.3, 0 and 0.4 give sqrt(0.08)
    const std::vector<double> mixed{m[0] * std::exp(0.0), m[1] * std::exp(0.4)};
    CHECK(an::rms_log_residual(mixed, std::vector<double>{m[0], m[1]}) == rel(std::sqrt(0.08)).epsilon(1e-12));
    CHECK(std::isnan(an::rms_log_residual(std::vector<double>{}, std::vector<double>{})));
    CHECK_THROWS_AS(an::rms_log_residual(std::vector<double>{0.0}, std::vector<double>{1.0}), grandis::invalid_parameter);
}
