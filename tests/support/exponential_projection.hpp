#pragma once
// The reference for analysis::fit_exponential_rate_lm (the library's one fit of the paper's
// Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini): variable projection, an independent
// method. For a fixed M_decay the problem is linear in (Q_end - Q_ini, Q_ini), solved
// exactly by QR on centred data; the residual is then minimised over ln M_decay alone by a
// scan and Brent's method: no starting guess, no local minimum of the linear part. The LM
// fit's optimum must equal this one (tests/analysis/test_fits.cpp).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <boost/math/tools/minima.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/flow/empirical.hpp>

namespace grandis_test {

/// Result of fitting the exponential form to samples.
struct exponential_fit {
    /// The fitted law Q(M).
    grandis::flow::exponential_rate<double> law;
    double rms_residual;  ///< kg/s
    /// Number of (M, Q) samples fitted.
    std::size_t samples;
};

/// Least-squares fit of the exponential form to (M_i, Q_i). For a fixed M_decay the
/// problem is linear in (Q_end - Q_ini, Q_ini), so the fit is a 1-D minimisation over
/// ln M_decay (scan, then Brent) of the linear least-squares residual: no starting
/// guess, no local minimum of the linear part.
inline exponential_fit fit_exponential_projection(std::span<const double> mass, std::span<const double> rate) {
    if (mass.size() != rate.size())
        throw grandis::invalid_parameter("rate.size()", static_cast<double>(rate.size()), "equal to mass.size()");
    if (mass.size() < 4) throw grandis::invalid_parameter("samples", static_cast<double>(mass.size()), "[4, inf)");
    double mmin = std::numeric_limits<double>::infinity(), mmax = 0;
    for (std::size_t i = 0; i < mass.size(); ++i) {
        if (!std::isfinite(mass[i]) || mass[i] < 0) throw grandis::invalid_parameter("mass[i]", mass[i], "[0, inf) kg");
        if (!std::isfinite(rate[i])) throw grandis::invalid_parameter("rate[i]", rate[i], "finite kg/s");
        mmin = std::min(mmin, mass[i]);
        mmax = std::max(mmax, mass[i]);
    }
    const double span = mmax - mmin;
    if (!(span > 0)) throw grandis::invalid_parameter("mass range", span, "(0, inf) kg: samples at distinct masses");

    // For a fixed M_decay, q = a e + b with e = exp(-(M - mmin)/decay) (shifted for range)
    // is a straight line in e: solved by QR on centred data (core/least_squares.hpp).
    struct linear { double a, b, sse; };
    std::vector<double> e(mass.size());
    auto solve = [&](double decay) {
        for (std::size_t i = 0; i < mass.size(); ++i) e[i] = std::exp(-(mass[i] - mmin) / decay);
        const grandis::math::line_fit line = grandis::math::fit_line(e, rate);
        // a decay far beyond the range makes every e = 1: a = 0 and b the mean
        return linear{line.slope, line.intercept(), line.residual_sum_of_squares};
    };
    // ln M_decay over [ln(1e-3 span), ln(1e2 span)], formed in logarithms (span * 1e2
    // overflows for masses spread over 1e307 kg) and kept where exp(-(M - mmin)/M_decay)
    // is defined: DBL_MIN <= M_decay <= DBL_MAX.
    const double ln_span = std::log(span);
    const double lo = std::max(ln_span + std::log(1e-3), std::log(std::numeric_limits<double>::min()));
    const double hi = std::max(lo, std::min(ln_span + std::log(1e2), std::log(std::numeric_limits<double>::max())));
    const auto decay_of = [](double ln_decay) { return std::min(std::exp(ln_decay), std::numeric_limits<double>::max()); };
    int best = 0;
    const int n_scan = 60;
    double best_sse = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= n_scan; ++i) {
        const double sse = solve(decay_of(lo + (hi - lo) * i / n_scan)).sse;
        if (sse < best_sse) { best_sse = sse; best = i; }
    }
    const double a = lo + (hi - lo) * std::max(0, best - 1) / n_scan;
    const double b = lo + (hi - lo) * std::min(n_scan, best + 1) / n_scan;
    auto [x, f] = boost::math::tools::brent_find_minima([&](double t) { return solve(decay_of(t)).sse; }, a, b, 40);
    (void)f;
    const double decay = decay_of(x);
    const linear l = solve(decay);
    // undo the shift: a e^{-(M - mmin)/decay} = a e^{mmin/decay} e^{-M/decay}. Samples far
    // from M = 0 (mmin >> M_decay) make the extrapolated Q_end meaningless: refuse it.
    const double amp = l.a * std::exp(mmin / decay);
    if (!std::isfinite(amp) || !std::isfinite(l.b + amp))
        throw grandis::model_breakdown("fit_exponential_projection: the samples start at M = " + std::to_string(mmin) +
                              " kg, " + std::to_string(mmin / decay) + " decay masses from M = 0; Q_end = Q(0) overflows");
    exponential_fit out{{l.b, l.b + amp, decay}, std::sqrt(l.sse / static_cast<double>(mass.size())), mass.size()};
    return out;
}

}  // namespace grandis_test
