#pragma once
// Empirical flow laws: the paper's final-rate scaling (Eq. eq:scaling), the linear
// model of Peng et al. (2021) and the exponential form Q(M) the paper fits to DEM data
// (Fig. 2), with a least-squares fit of that form.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <boost/math/tools/minima.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>

namespace grandis::flow {

/// A value with the validity range its source states.
template <class T = double>
struct empirical_result {
    T flow_rate;               ///< kg/s
    bool within_validity;      ///< both conditions below hold
    bool silo_narrow_enough;   ///< D_s < 10 D_o
    bool pressure_high_enough; ///< P > 10 g rho_b D_s
};

/// Q_end = chi sqrt(rho_b P) (D_o - k d)^3 / D_s, Eq. (eq:scaling) (kg/s); the paper
/// states it for D_s < 10 D_o and P > 10 g rho_b D_s, reported in the result.
template <class T>
empirical_result<T> final_rate_empirical(const scene<T>& s) {
    using std::sqrt;
    const T rb = bulk_density(s);
    const T p = piston_pressure(s);
    const T de = effective_orifice_diameter(s);
    const T ds = s.silo.silo_diameter;
    empirical_result<T> r{T(s.constants.chi * sqrt(rb * p) * de * de * de / ds), false, false, false};
    r.silo_narrow_enough = ds < T(10) * s.silo.orifice_diameter;
    r.pressure_high_enough = p > T(10) * s.gravity * rb * ds;
    r.within_validity = r.silo_narrow_enough && r.pressure_high_enough;
    return r;
}

/// Peng et al. (2021): Q = Q_free + a P, with a (kg/(s Pa)) fitted to their suspended-wall
/// silo; the paper (Fig. presion) finds it good at low P and wrong at high P. Q_free and P
/// must be finite and >= 0, a finite (a fitted slope may have either sign), and so must
/// the rate be finite; otherwise invalid_parameter names the argument.
template <class T>
T peng_linear_rate(const T& free_rate, const T& pressure_coefficient, const T& pressure) {
    const double q = math::to_double(free_rate), a = math::to_double(pressure_coefficient), p = math::to_double(pressure);
    if (!std::isfinite(q)) throw invalid_parameter("free_rate", q, "finite real numbers");
    if (!(q >= 0)) throw invalid_parameter("free_rate", q, "[0, inf) kg/s");
    if (!std::isfinite(a)) throw invalid_parameter("pressure_coefficient", a, "finite real numbers");
    if (!std::isfinite(p)) throw invalid_parameter("pressure", p, "finite real numbers");
    if (!(p >= 0)) throw invalid_parameter("pressure", p, "[0, inf) Pa");
    const T rate = T(free_rate + pressure_coefficient * pressure);
    if (!std::isfinite(math::to_double(rate))) {
        char bound[32];
        std::snprintf(bound, sizeof bound, "%.6g", std::numeric_limits<double>::max() / std::abs(a));
        std::string range = "at most ";
        range += bound;
        range += " Pa given the pressure coefficient (beyond, Q_free + a P is not a finite number)";
        throw invalid_parameter("pressure", p, range);
    }
    return rate;
}

/// Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini, the paper's fit form (Fig. 2).
template <class T = double>
struct exponential_rate {
    T initial_rate;  ///< Q_ini = Q(M -> inf) (kg/s)
    T final_rate;    ///< Q_end = Q(M -> 0) (kg/s)
    T decay_mass;    ///< M_decay (kg)

    /// Q(M) (kg/s) at the mass in the silo M (kg).
    [[nodiscard]] T operator()(const T& mass) const {
        using std::exp;
        return T((final_rate - initial_rate) * exp(-mass / decay_mass) + initial_rate);
    }
};

/// Result of fitting the exponential form to samples.
struct exponential_fit {
    /// The fitted law Q(M).
    exponential_rate<double> law;
    double rms_residual;  ///< kg/s
    /// Number of (M, Q) samples fitted.
    std::size_t samples;
};

/// Least-squares fit of the exponential form to (M_i, Q_i). For a fixed M_decay the
/// problem is linear in (Q_end - Q_ini, Q_ini), so the fit is a 1-D minimisation over
/// ln M_decay (scan, then Brent) of the linear least-squares residual: no starting
/// guess, no local minimum of the linear part.
inline exponential_fit fit_exponential_rate(std::span<const double> mass, std::span<const double> rate) {
    if (mass.size() != rate.size())
        throw invalid_parameter("rate.size()", static_cast<double>(rate.size()), "equal to mass.size()");
    if (mass.size() < 4) throw invalid_parameter("samples", static_cast<double>(mass.size()), "[4, inf)");
    double mmin = std::numeric_limits<double>::infinity(), mmax = 0;
    for (std::size_t i = 0; i < mass.size(); ++i) {
        if (!std::isfinite(mass[i]) || mass[i] < 0) throw invalid_parameter("mass[i]", mass[i], "[0, inf) kg");
        if (!std::isfinite(rate[i])) throw invalid_parameter("rate[i]", rate[i], "finite kg/s");
        mmin = std::min(mmin, mass[i]);
        mmax = std::max(mmax, mass[i]);
    }
    const double span = mmax - mmin;
    if (!(span > 0)) throw invalid_parameter("mass range", span, "(0, inf) kg: samples at distinct masses");

    // For a fixed M_decay, q = a e + b with e = exp(-(M - mmin)/decay) (shifted for range)
    // is a straight line in e: solved by QR on centred data (core/least_squares.hpp).
    struct linear { double a, b, sse; };
    std::vector<double> e(mass.size());
    auto solve = [&](double decay) {
        for (std::size_t i = 0; i < mass.size(); ++i) e[i] = std::exp(-(mass[i] - mmin) / decay);
        const math::line_fit line = math::fit_line(e, rate);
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
        throw model_breakdown("fit_exponential_rate: the samples start at M = " + std::to_string(mmin) +
                              " kg, " + std::to_string(mmin / decay) + " decay masses from M = 0; Q_end = Q(0) overflows");
    exponential_fit out{{l.b, l.b + amp, decay}, std::sqrt(l.sse / static_cast<double>(mass.size())), mass.size()};
    return out;
}

} // namespace grandis::flow
