#pragma once
// grandis::analysis, hold-outs: a model judged by what it predicts on scenes its fit never
// saw, against the scatter between the DEM's own seeds.
//
// A scene carries its replicates (one positive value per seed, e.g. Q_end) and the group it
// belongs to (a sweep: the pressures, the orifices, ...). A model is a fit (the scenes it
// may use -> its constants) and a prediction (constants, scene -> value):
//
//   const auto q = analysis::leave_one_group_out(scenes, fit, predict);   // q[i]: scene i, its group held out
//   const auto c = analysis::prediction_coverage(scenes, q);              // how many q[i] a new seed could be
//   const auto bar = analysis::replicate_coverage(scenes);                // how often the DEM's own seeds are
//
// Both coverages use the same interval: the 95 % prediction interval for one more seed of a
// scene, mean +- t_{n-1} s sqrt(1 + 1/n) of the logarithms of its replicates (a ratio
// scale: the values are positive and their scatter grows with them). replicate_coverage
// holds each seed against the interval of the scene's other seeds, so it is the fraction
// a perfect model's replicates reach (95 % in expectation for normal log values); a model
// whose predictions fall inside their scenes' intervals at least as often predicts as well
// as another seed of the DEM would.

#include <cmath>
#include <cstddef>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <grandis/analysis/replicates.hpp>
#include <grandis/core/error.hpp>

namespace grandis::analysis {

/// One scene's replicates and the group (sweep) it belongs to.
struct replicate_scene {
    std::string name;            ///< the scene, e.g. "g12 40 kPa"
    std::string group;           ///< its sweep, e.g. "pressure"; the reference point a group of its own
    std::vector<double> values;  ///< one positive, finite value per seed
};

/// k of n inside, with the fraction's exact 95 % interval (clopper_pearson).
struct coverage {
    std::size_t inside{0};          ///< k
    std::size_t total{0};           ///< n
    proportion_interval fraction{};  ///< k / n and its 95 % interval (all zero where n = 0)
};

/// An interval [lower, upper] of positive values (replicate_prediction_interval).
struct log_interval {
    double lower{0};  ///< lower end, in the values' unit
    double upper{0};  ///< upper end, in the values' unit
    /// Whether v lies in [lower, upper].
    bool covers(double v) const { return v >= lower && v <= upper; }
};

/// The 95 % prediction interval for one more seed of a scene with these replicates, on the
/// log scale: exp(mean ln v -+ t_{n-1} s_ln sqrt(1 + 1/n)). Needs at least 2 positive,
/// finite values; otherwise invalid_parameter names them.

inline log_interval replicate_prediction_interval(std::span<const double> values) {
    if (values.size() < 2) throw invalid_parameter("replicates", static_cast<double>(values.size()), "[2, inf) values");
    std::vector<double> logs;
    logs.reserve(values.size());
    for (double v : values) {
        if (!(std::isfinite(v) && v > 0)) throw invalid_parameter("replicate", v, "(0, inf), finite");
        logs.push_back(std::log(v));
    }
    const auto s = summarize_replicates(logs);
    return {std::exp(s.prediction_lower), std::exp(s.prediction_upper)};
}

namespace detail {
inline coverage make_coverage(std::size_t inside, std::size_t total) {
    coverage c;
    c.inside = inside;
    c.total = total;
    if (total > 0) c.fraction = clopper_pearson(inside, total);
    return c;
}
}  // namespace detail

/// The DEM's own bar: each seed of every scene with at least 3 seeds, held against the
/// prediction interval of that scene's other seeds (replicate_prediction_interval).
/// Scenes with fewer seeds do not count.
inline coverage replicate_coverage(std::span<const replicate_scene> scenes) {
    std::size_t inside = 0, total = 0;
    for (const auto& s : scenes) {
        if (s.values.size() < 3) continue;
        for (std::size_t i = 0; i < s.values.size(); ++i) {
            std::vector<double> others;
            for (std::size_t j = 0; j < s.values.size(); ++j)
                if (j != i) others.push_back(s.values[j]);
            inside += replicate_prediction_interval(others).covers(s.values[i]);
            ++total;
        }
    }
    return detail::make_coverage(inside, total);
}

/// How many predictions fall inside their scene's prediction interval for a new seed
/// (predicted[i] for scenes[i]; scenes with fewer than 2 seeds do not count). A prediction
/// that is not a positive finite number (an arrested flow, a model that broke down) counts
/// as outside. Sizes that differ throw invalid_parameter.
inline coverage prediction_coverage(std::span<const replicate_scene> scenes, std::span<const double> predicted) {
    if (predicted.size() != scenes.size())
        throw invalid_parameter("predicted.size()", static_cast<double>(predicted.size()),
                                "the number of scenes (" + std::to_string(scenes.size()) + ")");
    std::size_t inside = 0, total = 0;
    for (std::size_t i = 0; i < scenes.size(); ++i) {
        if (scenes[i].values.size() < 2) continue;
        const double q = predicted[i];
        inside += std::isfinite(q) && q > 0 && replicate_prediction_interval(scenes[i].values).covers(q);
        ++total;
    }
    return detail::make_coverage(inside, total);
}

/// The root-mean-square of ln(predicted / measured) over pairs (a model against one seed's
/// curve, or one seed against another's). A pair that is not positive and finite on both
/// sides throws invalid_parameter; no pairs give NaN.
inline double rms_log_residual(std::span<const double> predicted, std::span<const double> measured) {
    if (predicted.size() != measured.size())
        throw invalid_parameter("predicted.size()", static_cast<double>(predicted.size()),
                                "measured.size() (" + std::to_string(measured.size()) + ")");
    if (predicted.empty()) return std::nan("");
    double sum = 0;
    for (std::size_t i = 0; i < predicted.size(); ++i) {
        if (!(std::isfinite(predicted[i]) && predicted[i] > 0)) throw invalid_parameter("predicted", predicted[i], "(0, inf)");
        if (!(std::isfinite(measured[i]) && measured[i] > 0)) throw invalid_parameter("measured", measured[i], "(0, inf)");
        const double r = std::log(predicted[i] / measured[i]);
        sum += r * r;
    }
    return std::sqrt(sum / static_cast<double>(predicted.size()));
}

/// Cross-validation by groups: for each group in turn, `fit(training)` with the indices of
/// the scenes of every other group gives the constants, and `predict(constants, i)` the
/// value of each scene i of the held-out group. Returns one prediction per scene, each
/// from a fit that did not see its group. `fit` receives a std::vector<std::size_t> and may
/// return anything `predict` accepts (a model without constants ignores it).
template <class Fit, class Predict>
std::vector<double> leave_one_group_out(std::span<const replicate_scene> scenes, Fit&& fit, Predict&& predict) {
    std::map<std::string, std::vector<std::size_t>> groups;
    for (std::size_t i = 0; i < scenes.size(); ++i) groups[scenes[i].group].push_back(i);
    std::vector<double> out(scenes.size(), std::nan(""));
    for (const auto& [group, held] : groups) {
        std::vector<std::size_t> training;
        for (std::size_t i = 0; i < scenes.size(); ++i)
            if (scenes[i].group != group) training.push_back(i);
        const auto constants = fit(training);
        for (std::size_t i : held) out[i] = predict(constants, i);
    }
    return out;
}

/// Leave one scene out: leave_one_group_out with every scene a group of its own.
template <class Fit, class Predict>
std::vector<double> leave_one_scene_out(std::span<const replicate_scene> scenes, Fit&& fit, Predict&& predict) {
    std::vector<replicate_scene> own(scenes.begin(), scenes.end());
    for (std::size_t i = 0; i < own.size(); ++i) own[i].group = std::to_string(i);
    return leave_one_group_out(std::span<const replicate_scene>(own), fit, predict);
}

}  // namespace grandis::analysis
