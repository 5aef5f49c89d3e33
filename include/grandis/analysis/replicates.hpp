#pragma once
// grandis::analysis, replicates: what several seeds of one scene say together. A DEM
// point's own fit interval holds its fit's noise only; the scatter between seeds (other
// grains, other force networks) is larger, so a scene's value is the mean over its seeds
// with a Student-t interval for that mean, and a prediction interval for one more seed.
// Two sets of replicates (one scene under two materials, two codes) are compared by the
// ratio of their means with a Welch interval. A count of events among runs (clogs among
// seeds) gets Clopper and Pearson's exact binomial interval.
//
//   const auto s = grandis::analysis::summarize_replicates(q_end_of_each_seed);
//   s.mean, s.mean_lower, s.mean_upper            // 95 % interval of the scene's mean
//   s.prediction_lower, s.prediction_upper        // 95 % interval for a new seed
//   const auto r = grandis::analysis::welch_ratio(soft, stiff);   // mean(soft) / mean(stiff)

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>

#include <boost/math/distributions/students_t.hpp>
#include <boost/math/special_functions/beta.hpp>

#include <grandis/core/error.hpp>

namespace grandis::analysis {

/// The 97.5 % quantile of Student's t with `dof` degrees of freedom (dof > 0, not
/// necessarily an integer: Welch's), so that +- it holds 95 %.
inline double student_t_95_fractional(double dof) {
    if (!(dof > 0) || !std::isfinite(dof)) throw invalid_parameter("degrees_of_freedom", dof, "(0, inf)");
    const boost::math::students_t_distribution<double> t(dof);
    return boost::math::quantile(boost::math::complement(t, 0.025));
}

/// The seeds of one scene taken together (summarize_replicates). With one seed the
/// intervals are NaN: one replicate says nothing about the scatter.
struct replicate_summary {
    std::size_t count{0};          ///< n, the replicates
    double mean{0};                ///< their mean
    double standard_deviation{0};  ///< s, the sample standard deviation (n - 1 in the denominator)
    /// mean - t_{n-1} s / sqrt(n): the lower end of the 95 % interval of the scene's mean
    double mean_lower{std::numeric_limits<double>::quiet_NaN()};
    /// mean + t_{n-1} s / sqrt(n): the upper end of the 95 % interval of the scene's mean
    double mean_upper{std::numeric_limits<double>::quiet_NaN()};
    /// mean - t_{n-1} s sqrt(1 + 1/n): the lower end of the 95 % interval for one more
    /// replicate (a new seed)
    double prediction_lower{std::numeric_limits<double>::quiet_NaN()};
    /// mean + t_{n-1} s sqrt(1 + 1/n): the upper end of the 95 % interval for a new seed
    double prediction_upper{std::numeric_limits<double>::quiet_NaN()};
};

/// Mean, standard deviation, the 95 % interval of the mean and the 95 % prediction
/// interval of a new replicate, for normally distributed replicates. Bad input throws
/// invalid_parameter: no value, a non-finite value.
inline replicate_summary summarize_replicates(std::span<const double> values) {
    if (values.empty()) throw invalid_parameter("replicates", 0.0, "[1, inf) values");
    replicate_summary out;
    out.count = values.size();
    for (double v : values) {
        if (!std::isfinite(v)) throw invalid_parameter("replicate", v, "finite");
        out.mean += v / static_cast<double>(values.size());
    }
    if (values.size() < 2) return out;
    double ss = 0;
    for (double v : values) ss += (v - out.mean) * (v - out.mean);
    const double n = static_cast<double>(values.size());
    out.standard_deviation = std::sqrt(ss / (n - 1));
    const double t = student_t_95_fractional(n - 1);
    const double half_mean = t * out.standard_deviation / std::sqrt(n);
    const double half_new = t * out.standard_deviation * std::sqrt(1 + 1 / n);
    out.mean_lower = out.mean - half_mean;
    out.mean_upper = out.mean + half_mean;
    out.prediction_lower = out.mean - half_new;
    out.prediction_upper = out.mean + half_new;
    return out;
}

/// mean(a) / mean(b) with a 95 % interval (welch_ratio).
struct ratio_interval {
    double value{0};               ///< mean(a) / mean(b)
    double lower{0};               ///< lower end of the 95 % interval
    double upper{0};               ///< upper end of the 95 % interval
    double degrees_of_freedom{0};  ///< Welch-Satterthwaite's
};

/// The ratio of two replicate sets' means, mean(a) / mean(b), with a 95 % interval:
/// Welch's interval for ln mean(a) - ln mean(b), the variance of each log mean from the
/// delta method (s^2 / (n mean^2)) and the Welch-Satterthwaite degrees of freedom, so the
/// two sets may scatter differently. Each set needs at least 2 finite values with a
/// positive mean, and the two may not both be without scatter; bad input throws
/// invalid_parameter naming the set.
inline ratio_interval welch_ratio(std::span<const double> a, std::span<const double> b) {
    if (a.size() < 2) throw invalid_parameter("a.size()", static_cast<double>(a.size()), "[2, inf): replicates");
    if (b.size() < 2) throw invalid_parameter("b.size()", static_cast<double>(b.size()), "[2, inf): replicates");
    const auto sa = summarize_replicates(a), sb = summarize_replicates(b);
    if (!(sa.mean > 0)) throw invalid_parameter("mean(a)", sa.mean, "(0, inf)");
    if (!(sb.mean > 0)) throw invalid_parameter("mean(b)", sb.mean, "(0, inf)");
    const double na = static_cast<double>(sa.count), nb = static_cast<double>(sb.count);
    const double va = sa.standard_deviation * sa.standard_deviation / (na * sa.mean * sa.mean);
    const double vb = sb.standard_deviation * sb.standard_deviation / (nb * sb.mean * sb.mean);
    if (!(va + vb > 0)) throw invalid_parameter("scatter", 0.0, "(0, inf): the replicates of a and b are all equal");
    ratio_interval out;
    out.degrees_of_freedom = (va + vb) * (va + vb) / (va * va / (na - 1) + vb * vb / (nb - 1));
    const double half = student_t_95_fractional(out.degrees_of_freedom) * std::sqrt(va + vb);
    const double log_ratio = std::log(sa.mean / sb.mean);
    out.value = sa.mean / sb.mean;
    out.lower = std::exp(log_ratio - half);
    out.upper = std::exp(log_ratio + half);
    return out;
}

/// A fraction k / n with its exact 95 % interval (clopper_pearson).
struct proportion_interval {
    double value{0};             ///< k / n
    double lower{0};             ///< lower end of the 95 % interval
    double upper{0};             ///< upper end of the 95 % interval
};

/// k events in n trials: k / n and Clopper and Pearson's exact 95 % interval, the beta
/// quantiles B^-1(0.025; k, n - k + 1) and B^-1(0.975; k + 1, n - k) (0 and 1 at k = 0 and
/// k = n), which covers the true fraction in at least 95 % of repetitions. Bad input throws
/// invalid_parameter: n = 0, k > n.
inline proportion_interval clopper_pearson(std::size_t k, std::size_t n) {
    if (n == 0) throw invalid_parameter("trials", 0.0, "[1, inf)");
    if (k > n) throw invalid_parameter("events", static_cast<double>(k), "[0, trials]");
    const double kd = static_cast<double>(k), nd = static_cast<double>(n);
    proportion_interval out;
    out.value = kd / nd;
    out.lower = k == 0 ? 0.0 : boost::math::ibeta_inv(kd, nd - kd + 1, 0.025);
    out.upper = k == n ? 1.0 : boost::math::ibeta_inv(kd + 1, nd - kd, 0.975);
    return out;
}

} // namespace grandis::analysis
