#pragma once
// Statistical fits of the validation study (docs/fits.md):
//   * the paper's exponential Q(M) (Fig. 2 of arXiv:2509.04368), by Levenberg-Marquardt;
//   * a power law y = A x^b in log-log, optionally weighted;
//   * Beverloo's C and k together (nonlinear in k);
//   * the prefactor chi of Eq. (eq:scaling);
//   * the flow rate Q(M) of a discharge log by a least-squares slope over a window.
// Each model is evaluated by the library's own function (flow::exponential_rate,
// flow::beverloo_rate, flow::final_rate_empirical); the Jacobians are the exact
// derivatives of those functions by forward-mode automatic differentiation (Eigen's
// AutoDiffScalar), so no formula is typed twice.
//
// Every fit reports an outcome: converged, not_identifiable (with the reason) or
// too_few_points. Estimates exist only for a converged fit. Intervals are 95 %, Student t
// with n - p degrees of freedom, from the covariance s^2 (J^T W J)^-1 at the optimum,
// s^2 = sum w_i r_i^2 / (n - p): per-point standard deviations act as relative weights
// (a common factor in them changes nothing), the scale comes from the residuals.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>
#include <boost/math/distributions/students_t.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/empirical.hpp>

namespace grandis::analysis {

/// What a fit ended with. Only `converged` comes with estimates.
enum class fit_outcome {
    converged,         ///< the optimum was found and every parameter is identified
    not_identifiable,  ///< the data do not determine the parameters (the reason says which rule)
    too_few_points,    ///< fewer points than the fit needs for one residual degree of freedom
};

/// "converged", "not_identifiable", "too_few_points".
inline std::string_view name(fit_outcome o) {
    switch (o) {
        case fit_outcome::converged: return "converged";
        case fit_outcome::not_identifiable: return "not_identifiable";
        case fit_outcome::too_few_points: return "too_few_points";
    }
    return "?";
}

/// A fitted parameter with its standard error and 95 % interval [lower, upper].
struct fitted_parameter {
    double value;           ///< the estimate
    double standard_error;  ///< sqrt of the covariance's diagonal (delta method for a prefactor fitted by its log)
    double lower;           ///< 2.5 % end of the interval
    double upper;           ///< 97.5 % end of the interval

    /// Whether x lies in [lower, upper].
    [[nodiscard]] bool covers(double x) const { return lower <= x && x <= upper; }
};

/// What every fit reports besides its estimates.
struct fit_status {
    fit_outcome outcome{fit_outcome::too_few_points};  ///< see fit_outcome
    std::string reason;                 ///< empty when converged; otherwise every rule that failed, with numbers
    std::size_t samples{0};             ///< points fitted
    std::size_t degrees_of_freedom{0};  ///< samples - parameters (0 when too few)
    double residual_standard_deviation{0};  ///< s = sqrt(sum w r^2 / dof), in the fitted quantity's units (or of ln y)

    /// outcome == converged.
    [[nodiscard]] bool converged() const { return outcome == fit_outcome::converged; }
};

/// The two-sided 95 % quantile of Student's t with dof degrees of freedom (dof >= 1).
inline double student_t_95(std::size_t dof) {
    if (dof < 1) throw invalid_parameter("degrees_of_freedom", static_cast<double>(dof), "[1, inf)");
    const boost::math::students_t_distribution<double> t(static_cast<double>(dof));
    return boost::math::quantile(boost::math::complement(t, 0.025));
}

namespace detail {

inline void require_same_size(std::size_t n, std::size_t m, const char* name, const char* other) {
    if (n != m) throw invalid_parameter(std::string(name) + ".size()", static_cast<double>(m), std::string("equal to ") + other + ".size()");
}

inline void require_finite(std::span<const double> v, const char* name, const char* range) {
    for (double x : v)
        if (!std::isfinite(x)) throw invalid_parameter(std::string(name) + "[i]", x, range);
}

inline void require_positive(std::span<const double> v, const char* name, const char* range) {
    for (double x : v)
        if (!(std::isfinite(x) && x > 0)) throw invalid_parameter(std::string(name) + "[i]", x, range);
}

/// Standard deviations: empty (unweighted) or one positive finite value per point.
inline void require_sigmas(std::span<const double> sd, std::size_t n, const char* name) {
    if (sd.empty()) return;
    require_same_size(n, sd.size(), name, "the data");
    require_positive(sd, name, "(0, inf): a positive finite standard deviation per point");
}

template <int P>
using autodiff = Eigen::AutoDiffScalar<Eigen::Matrix<double, P, 1>>;
template <int P>
using vector = Eigen::Matrix<double, P, 1>;
template <int P>
using jacobian = Eigen::Matrix<double, Eigen::Dynamic, P>;

/// Weighted residuals r_i = residual(p, i) and their exact Jacobian by autodiff; false
/// where the model is undefined at p (a non-finite value or derivative).
template <int P, class Residual>
bool evaluate(const Residual& residual, std::size_t n, const vector<P>& p, Eigen::VectorXd& r, jacobian<P>& J) {
    Eigen::Matrix<autodiff<P>, P, 1> pa;
    for (int j = 0; j < P; ++j) pa(j) = autodiff<P>(p(j), P, j);
    r.resize(static_cast<Eigen::Index>(n));
    J.resize(static_cast<Eigen::Index>(n), P);
    for (std::size_t i = 0; i < n; ++i) {
        const autodiff<P> v = residual(pa, i);
        if (!std::isfinite(v.value()) || !v.derivatives().allFinite()) return false;
        r(static_cast<Eigen::Index>(i)) = v.value();
        J.row(static_cast<Eigen::Index>(i)) = v.derivatives().transpose();
    }
    return true;
}

template <int P>
struct lm_result {
    vector<P> p;
    double rss{std::numeric_limits<double>::infinity()};
    bool converged{false};
    int iterations{0};
    std::string note;  ///< why it stopped without converging
};

/// Levenberg-Marquardt (Marquardt's diagonal scaling) on the weighted residuals: each step
/// solves [J; sqrt(lambda) D] delta = [-r; 0] by column-pivoting QR (no normal equations),
/// D^2 = diag(J^T J). lambda shrinks 10x after an accepted step and grows 10x after a
/// rejected one (or one where the model is undefined). Converged when a step changes the
/// residual sum by less than 1e-14 of itself, changes every scaled parameter by less than
/// 1e-12 of the parameters' scaled norm, or when no step can decrease it (lambda > 1e16:
/// the minimum to rounding).
template <int P, class Residual>
lm_result<P> levenberg_marquardt(const Residual& residual, std::size_t n, vector<P> p0, int max_iterations = 500) {
    lm_result<P> out;
    out.p = p0;
    Eigen::VectorXd r, r_trial;
    jacobian<P> J, J_trial;
    if (!evaluate<P>(residual, n, out.p, r, J)) {
        out.note = "the model is undefined at the starting values";
        return out;
    }
    out.rss = r.squaredNorm();
    double lambda = 1e-3;
    const auto rows = static_cast<Eigen::Index>(n);
    Eigen::MatrixXd A(rows + P, P);
    Eigen::VectorXd b(rows + P);
    for (int it = 0; it < max_iterations; ++it) {
        out.iterations = it + 1;
        if (out.rss == 0) {
            out.converged = true;
            return out;
        }
        vector<P> d2 = J.colwise().squaredNorm().transpose();
        const double d2max = d2.maxCoeff();
        for (int j = 0; j < P; ++j) d2(j) = std::max(d2(j), d2max > 0 ? 1e-12 * d2max : 1.0);
        bool accepted = false;
        while (!accepted) {
            A.topRows(rows) = J;
            A.bottomRows(P) = (lambda * d2).cwiseSqrt().asDiagonal();
            b.head(rows) = -r;
            b.tail(P).setZero();
            const vector<P> delta = A.colPivHouseholderQr().solve(b);
            const vector<P> trial = out.p + delta;
            if (delta.allFinite() && evaluate<P>(residual, n, trial, r_trial, J_trial) && r_trial.squaredNorm() < out.rss) {
                const double rss_trial = r_trial.squaredNorm();
                const double scaled_step = (d2.cwiseSqrt().cwiseProduct(delta)).norm();
                const double scaled_p = (d2.cwiseSqrt().cwiseProduct(out.p)).norm();
                const bool small = out.rss - rss_trial <= 1e-14 * out.rss || scaled_step <= 1e-12 * scaled_p;
                out.p = trial;
                out.rss = rss_trial;
                r.swap(r_trial);
                J.swap(J_trial);
                lambda = std::max(lambda / 10, 1e-15);
                accepted = true;
                if (small) {
                    out.converged = true;
                    return out;
                }
            } else {
                lambda *= 10;
                if (lambda > 1e16) {
                    out.converged = true;  // no decrease possible: a minimum to rounding
                    return out;
                }
            }
        }
    }
    out.note = "no convergence within " + std::to_string(max_iterations) + " Levenberg-Marquardt iterations";
    return out;
}

/// Covariance s^2 (J^T J)^-1 from the weighted Jacobian J. Singular (empty) where
/// J diag(scale) has rank < P, columns dependent or negligible to 1e-10 of the largest:
/// scale_j is the parameter's typical size, so that column j times scale_j is the change
/// of the residuals for a change of the parameter by its own size (a flat Q(M) leaves
/// M_decay's column at rounding level). The inverse itself is taken with the columns
/// scaled to unit norm (the parameters' units differ by orders of magnitude).
template <int P>
std::optional<Eigen::Matrix<double, P, P>> covariance(const jacobian<P>& J, double s2, const vector<P>& scale) {
    const jacobian<P> sensitivity = J * scale.asDiagonal();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> rank_qr(sensitivity);
    rank_qr.setThreshold(1e-10);
    if (!sensitivity.allFinite() || rank_qr.rank() < P) return std::nullopt;
    vector<P> norms = J.colwise().norm().transpose();
    for (int j = 0; j < P; ++j)
        if (!(norms(j) > 0) || !std::isfinite(norms(j))) return std::nullopt;
    const jacobian<P> Js = J * norms.cwiseInverse().asDiagonal();
    const Eigen::Matrix<double, P, P> JtJ = Js.transpose() * Js;
    const Eigen::Matrix<double, P, P> inv = JtJ.inverse();
    return Eigen::Matrix<double, P, P>(s2 * norms.cwiseInverse().asDiagonal() * inv * norms.cwiseInverse().asDiagonal());
}

inline fitted_parameter symmetric(double value, double se, double t) { return {value, se, value - t * se, value + t * se}; }

/// A prefactor fitted by its logarithm: A = exp(ln A), se = A se(ln A) (delta method),
/// interval exp(ln A +- t se(ln A)) (exact where ln A's interval is).
inline fitted_parameter from_log(double log_value, double log_se, double t) {
    const double a = std::exp(log_value);
    return {a, a * log_se, std::exp(log_value - t * log_se), std::exp(log_value + t * log_se)};
}

/// Points of a log-log fit: ln x, ln y and the square roots of the relative weights
/// (y_sd empty: 1; else y / sd, sd taken to ln y as sd / y to first order).
struct log_log_points {
    Eigen::VectorXd ln_x, ln_y, sqrt_w;
};
/// The points of a power law's fit, checked: the sizes agree, x and y positive and finite,
/// sd positive where given (invalid_parameter otherwise).
inline log_log_points log_log(std::span<const double> x, std::span<const double> y, std::span<const double> y_sd) {
    require_same_size(x.size(), y.size(), "y", "x");
    require_positive(x, "x", "(0, inf): a power law is fitted in log-log");
    require_positive(y, "y", "(0, inf): a power law is fitted in log-log");
    require_sigmas(y_sd, x.size(), "y_sd");
    const auto n = static_cast<Eigen::Index>(x.size());
    log_log_points p{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
    for (Eigen::Index k = 0; k < n; ++k) {
        const auto i = static_cast<std::size_t>(k);
        p.ln_x(k) = std::log(x[i]);
        p.ln_y(k) = std::log(y[i]);
        p.sqrt_w(k) = y_sd.empty() ? 1.0 : y[i] / y_sd[i];
    }
    return p;
}

/// Weighted linear least squares y ~ X c (weights w = 1/sd^2, relative): coefficients,
/// covariance s^2 (X^T W X)^-1 and s; empty covariance where X W^1/2 has rank < columns.
struct linear_solution {
    Eigen::VectorXd coefficients;
    std::optional<Eigen::MatrixXd> covariance;
    double s;  ///< sqrt(sum w r^2 / (n - p))
};

inline linear_solution weighted_linear(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& sqrt_w) {
    const Eigen::MatrixXd Xw = sqrt_w.asDiagonal() * X;
    const Eigen::VectorXd yw = sqrt_w.cwiseProduct(y);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Xw);
    qr.setThreshold(1e-12);
    linear_solution out{Eigen::VectorXd::Zero(X.cols()), std::nullopt, 0};
    if (qr.rank() < X.cols()) return out;
    out.coefficients = qr.solve(yw);
    const auto dof = static_cast<double>(X.rows() - X.cols());
    out.s = dof > 0 ? std::sqrt((yw - Xw * out.coefficients).squaredNorm() / dof) : 0.0;
    const Eigen::MatrixXd XtX = Xw.transpose() * Xw;
    out.covariance = out.s * out.s * XtX.inverse();
    return out;
}

inline std::string format(double v) {
    std::ostringstream os;
    os.precision(6);
    os << v;
    return os.str();
}

inline void add_reason(std::string& reason, const std::string& why) {
    if (!reason.empty()) reason += "; ";
    reason += why;
}

}  // namespace detail

// ---------------------------------------------------------------------------------------
// The paper's exponential Q(M)

/// The three estimates of the exponential form (only for a converged fit).
struct exponential_estimates {
    fitted_parameter initial_rate;  ///< Q_ini = Q(M -> inf) (kg/s)
    fitted_parameter final_rate;    ///< Q_end = Q(M = 0) (kg/s)
    fitted_parameter decay_mass;    ///< M_decay (kg)

    /// The fitted law Q(M).
    [[nodiscard]] flow::exponential_rate<double> law() const {
        return {initial_rate.value, final_rate.value, decay_mass.value};
    }
};

/// Result of fit_exponential_rate_lm.
struct exponential_rate_fit : fit_status {
    std::optional<exponential_estimates> estimates;  ///< present only when converged
    flow::exponential_rate<double> start{};          ///< the starting values (documented at the function)
    flow::exponential_rate<double> last_iterate{};   ///< where the iteration stopped: a diagnostic, not an estimate
    double mass_min{0};                              ///< smallest fitted M (kg)
    double mass_max{0};                              ///< largest fitted M (kg)
    int iterations{0};                               ///< Levenberg-Marquardt iterations of the retained start
};

/// Fits Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini, the paper's form (Fig. 2;
/// flow::exponential_rate), to (M_i, Q_i) by Levenberg-Marquardt in (Q_ini, Q_end,
/// ln M_decay), the residuals (Q_i - Q(M_i))/sd_i (sd empty: unweighted).
///
/// Starting values: Q_ini from the mean Q of the highest-M fifth of the points (at least
/// two), Q_end from the mean Q of the lowest-M fifth, M_decay from the slope s of a
/// straight-line fit of ln|Q - Q_ini| against M over the points on the side of Q_end
/// (M_decay = -1/s, kept within [spacing, range]; range/3 where s >= 0 or fewer than
/// two such points). Three more starts, M_decay = range/10, range/3 and range with Q_ini,
/// Q_end the linear least-squares solution at that M_decay, guard against a poor first
/// guess; the start whose optimum has the smallest residual sum is kept.
///
/// Standard errors from the Jacobian in (Q_ini, Q_end, M_decay) at the optimum,
/// covariance s^2 (J^T J)^-1 with s^2 = RSS/(n - 3); 95 % intervals value +- t s.e.,
/// Student t with n - 3 degrees of freedom.
///
/// Outcome not_identifiable (the reason lists every rule that fails): no convergence;
/// J^T J singular (e.g. a flat Q: M_decay has no effect); M_decay > the fitted mass
/// range M_max - M_min (the decay runs off to the range's edge or beyond: the plateau
/// Q_ini is an extrapolation); M_decay < the mean spacing of the masses (the decay is
/// not resolved); Q_ini < 0 or Q_end < 0; a relative standard error above 1 for any of the three; an
/// amplitude Q_end - Q_ini within its own 95 % interval of 0 (no decay resolved).
/// too_few_points below 4 points. Bad input (sizes differ, a non-finite value, M < 0, a
/// non-positive sd) throws invalid_parameter.
inline exponential_rate_fit fit_exponential_rate_lm(std::span<const double> mass, std::span<const double> rate,
                                                    std::span<const double> rate_sd = {}) {
    detail::require_same_size(mass.size(), rate.size(), "rate", "mass");
    for (double m : mass)
        if (!(std::isfinite(m) && m >= 0)) throw invalid_parameter("mass[i]", m, "[0, inf) kg");
    detail::require_finite(rate, "rate", "finite kg/s");
    detail::require_sigmas(rate_sd, mass.size(), "rate_sd");
    exponential_rate_fit out;
    const std::size_t n = mass.size();
    out.samples = n;
    if (n < 4) {
        out.outcome = fit_outcome::too_few_points;
        out.reason = std::to_string(n) + " points: the exponential form has 3 parameters and needs at least 4";
        return out;
    }
    out.degrees_of_freedom = n - 3;
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return mass[a] < mass[b]; });
    out.mass_min = mass[order.front()];
    out.mass_max = mass[order.back()];
    const double range = out.mass_max - out.mass_min;
    if (!(range > 0)) {
        out.outcome = fit_outcome::not_identifiable;
        out.reason = "every point has the same mass: no decay can be seen";
        return out;
    }
    const double spacing = range / static_cast<double>(n - 1);
    std::vector<double> w(n, 1.0);
    if (!rate_sd.empty())
        for (std::size_t i = 0; i < n; ++i) w[i] = 1 / rate_sd[i];

    // residuals in (Q_ini, Q_end, ln M_decay) and in (Q_ini, Q_end, M_decay)
    auto residual_log = [&](const auto& p, std::size_t i) {
        using S = std::decay_t<decltype(p(0))>;
        using std::exp;
        const flow::exponential_rate<S> law{p(0), p(1), S(exp(p(2)))};
        return S((rate[i] - law(S(mass[i]))) * w[i]);
    };
    auto residual = [&](const auto& p, std::size_t i) {
        using S = std::decay_t<decltype(p(0))>;
        const flow::exponential_rate<S> law{p(0), p(1), p(2)};
        return S((rate[i] - law(S(mass[i]))) * w[i]);
    };

    // starting values
    const std::size_t tail = std::max<std::size_t>(2, n / 5);
    double q_hi = 0, q_lo = 0;
    for (std::size_t j = 0; j < tail; ++j) {
        q_lo += rate[order[j]];
        q_hi += rate[order[n - 1 - j]];
    }
    q_hi /= static_cast<double>(tail);
    q_lo /= static_cast<double>(tail);
    double decay0 = range / 3;
    {
        const double sign = q_lo >= q_hi ? 1.0 : -1.0;
        std::vector<double> ms, ls;
        for (std::size_t i = 0; i < n; ++i) {
            const double dq = sign * (rate[i] - q_hi);
            if (dq > 0) {
                ms.push_back(mass[i]);
                ls.push_back(std::log(dq));
            }
        }
        if (ms.size() >= 2) {
            const math::line_fit line = math::fit_line(ms, ls);
            if (line.slope_determined && line.slope < 0) decay0 = std::clamp(-1 / line.slope, spacing, range);
        }
    }
    out.start = {q_hi, q_lo, decay0};
    std::vector<detail::vector<3>> starts{detail::vector<3>(q_hi, q_lo, std::log(decay0))};
    std::vector<double> e(n), qw(n);
    for (double frac : {0.1, 1.0 / 3.0, 1.0}) {
        const double decay = frac * range;
        for (std::size_t i = 0; i < n; ++i) e[i] = std::exp(-mass[i] / decay);
        Eigen::MatrixXd X(static_cast<Eigen::Index>(n), 2);
        Eigen::VectorXd y(static_cast<Eigen::Index>(n)), sw(static_cast<Eigen::Index>(n));
        for (std::size_t i = 0; i < n; ++i) {
            const auto k = static_cast<Eigen::Index>(i);
            X(k, 0) = 1 - e[i];  // Q = Q_ini (1 - e) + Q_end e
            X(k, 1) = e[i];
            y(k) = rate[i];
            sw(k) = w[i];
        }
        const auto lin = detail::weighted_linear(X, y, sw);
        if (lin.covariance) starts.emplace_back(lin.coefficients(0), lin.coefficients(1), std::log(decay));
    }
    detail::lm_result<3> best;
    for (const auto& p0 : starts) {
        auto r = detail::levenberg_marquardt<3>(residual_log, n, p0);
        if (r.converged && (!best.converged || r.rss < best.rss)) best = r;
        else if (!best.converged && r.rss < best.rss) best = r;
    }
    const detail::vector<3> p(best.p(0), best.p(1), std::exp(best.p(2)));
    out.last_iterate = {p(0), p(1), p(2)};
    out.iterations = best.iterations;
    out.residual_standard_deviation = std::sqrt(best.rss / static_cast<double>(n - 3));
    std::string why;
    if (!best.converged) detail::add_reason(why, best.note);
    Eigen::VectorXd r;
    detail::jacobian<3> J;
    std::optional<Eigen::Matrix3d> cov;
    double q_scale = 0;
    for (double q : rate) q_scale = std::max(q_scale, std::abs(q));
    if (detail::evaluate<3>(residual, n, p, r, J))
        cov = detail::covariance<3>(J, best.rss / static_cast<double>(n - 3), detail::vector<3>(q_scale, q_scale, p(2)));
    if (!cov) detail::add_reason(why, "J^T J is singular at the optimum (e.g. a flat Q(M): M_decay has no effect)");
    if (p(2) > range)
        detail::add_reason(why, "M_decay = " + detail::format(p(2)) + " kg exceeds the fitted mass range " + detail::format(range) +
                                    " kg (the plateau Q_ini is an extrapolation)");
    if (p(2) < spacing)
        detail::add_reason(why, "M_decay = " + detail::format(p(2)) + " kg is below the mean mass spacing " + detail::format(spacing) + " kg");
    if (p(0) < 0) detail::add_reason(why, "Q_ini = " + detail::format(p(0)) + " kg/s < 0");
    if (p(1) < 0) detail::add_reason(why, "Q_end = " + detail::format(p(1)) + " kg/s < 0 (e.g. a flow that stops: a clog)");
    if (cov) {
        const char* names[3] = {"Q_ini", "Q_end", "M_decay"};
        for (int j = 0; j < 3; ++j) {
            const double rel = std::sqrt((*cov)(j, j)) / std::abs(p(j));
            if (!(rel <= 1)) detail::add_reason(why, std::string("the relative standard error of ") + names[j] + " is " + detail::format(rel) + " > 1");
        }
        // the decay itself: Q_end - Q_ini must differ from 0 at the 95 % level
        const double amp_se = std::sqrt(std::max(0.0, (*cov)(0, 0) + (*cov)(1, 1) - 2 * (*cov)(0, 1)));
        if (!(std::abs(p(1) - p(0)) > student_t_95(n - 3) * amp_se))
            detail::add_reason(why, "the amplitude Q_end - Q_ini = " + detail::format(p(1) - p(0)) + " kg/s is within its 95 % interval of 0 (+-" +
                                        detail::format(student_t_95(n - 3) * amp_se) + "): no decay is resolved");
    }
    if (!why.empty()) {
        out.outcome = fit_outcome::not_identifiable;
        out.reason = why;
        return out;
    }
    const double t = student_t_95(n - 3);
    out.outcome = fit_outcome::converged;
    out.estimates = exponential_estimates{detail::symmetric(p(0), std::sqrt((*cov)(0, 0)), t),
                                          detail::symmetric(p(1), std::sqrt((*cov)(1, 1)), t),
                                          detail::symmetric(p(2), std::sqrt((*cov)(2, 2)), t)};
    return out;
}

// ---------------------------------------------------------------------------------------
// Power law

/// b and A of y = A x^b (only for a converged fit).
struct power_law_estimates {
    fitted_parameter exponent;   ///< b, interval b +- t s.e.
    fitted_parameter prefactor;  ///< A, interval exp(ln A +- t s.e.(ln A)), s.e. A s.e.(ln A)
};

/// Result of fit_power_law and fit_power_law_replicates.
struct power_law_fit : fit_status {
    std::optional<power_law_estimates> estimates;  ///< present only when converged
};

/// y = A x^b as the straight line ln y = ln A + b ln x (weighted least squares by QR).
/// y_sd empty: unweighted; otherwise per-point standard deviations of y, taken to ln y
/// as sd_i / y_i (first order) and used as relative weights 1/sd_ln^2. Covariance
/// s^2 (X^T W X)^-1, s^2 the weighted residual sum over n - 2; 95 % intervals Student t,
/// n - 2 degrees of freedom (exact for Gaussian scatter of ln y with the given relative
/// sizes). too_few_points below 3 points; not_identifiable where every x is the same.
/// x <= 0, y <= 0, a non-finite value, sizes that differ or a non-positive sd throw
/// invalid_parameter.
inline power_law_fit fit_power_law(std::span<const double> x, std::span<const double> y, std::span<const double> y_sd = {}) {
    const auto d = detail::log_log(x, y, y_sd);
    power_law_fit out;
    const std::size_t n = x.size();
    out.samples = n;
    if (n < 3) {
        out.outcome = fit_outcome::too_few_points;
        out.reason = std::to_string(n) + " points: a power law has 2 parameters and needs at least 3";
        return out;
    }
    out.degrees_of_freedom = n - 2;
    Eigen::MatrixXd X(d.ln_x.size(), 2);
    X.col(0).setOnes();
    X.col(1) = d.ln_x;
    const auto lin = detail::weighted_linear(X, d.ln_y, d.sqrt_w);
    if (!lin.covariance) {
        out.outcome = fit_outcome::not_identifiable;
        out.reason = "every x is the same: the exponent is undetermined";
        return out;
    }
    out.residual_standard_deviation = lin.s;
    const double t = student_t_95(n - 2);
    out.outcome = fit_outcome::converged;
    out.estimates = power_law_estimates{detail::symmetric(lin.coefficients(1), std::sqrt((*lin.covariance)(1, 1)), t),
                                        detail::from_log(lin.coefficients(0), std::sqrt((*lin.covariance)(0, 0)), t)};
    return out;
}

/// A power law tested against curvature (power_law_curvature).
struct curvature_test : fit_status {
    /// c of ln y = a + b ln x + c (ln x)^2, interval c +- t s.e. (n - 3 degrees of
    /// freedom); present where the quadratic fit is determined.
    std::optional<fitted_parameter> curvature;
    /// Two-sided p-value of c = 0 (Student t, n - 3 degrees of freedom): small where one
    /// power law does not describe the points. NaN where curvature is absent.
    double p_value{std::numeric_limits<double>::quiet_NaN()};
};

/// Whether y = A x^b holds over the points, or ln y bends in ln x: the weighted least
/// squares of ln y = a + b ln x + c (ln x)^2 (weights as fit_power_law's), and the t test
/// of c = 0 (two-sided). Equivalent to the F test of the quadratic against the straight
/// line: t^2 = (RSS_line - RSS_quadratic) / (RSS_quadratic / (n - 3)). too_few_points
/// below 4 points; not_identifiable with fewer than 3 distinct x. Bad values as
/// fit_power_law.
inline curvature_test power_law_curvature(std::span<const double> x, std::span<const double> y,
                                          std::span<const double> y_sd = {}) {
    const auto d = detail::log_log(x, y, y_sd);
    curvature_test out;
    const std::size_t n = x.size();
    out.samples = n;
    if (n < 4) {
        out.outcome = fit_outcome::too_few_points;
        out.reason = std::to_string(n) + " points: a curvature test fits 3 parameters and needs at least 4";
        return out;
    }
    out.degrees_of_freedom = n - 3;
    // ln x centred on its mean: the same c, better conditioned columns
    const Eigen::VectorXd lx = d.ln_x.array() - d.ln_x.mean();
    Eigen::MatrixXd X(lx.size(), 3);
    X.col(0).setOnes();
    X.col(1) = lx;
    X.col(2) = lx.array().square();
    const auto lin = detail::weighted_linear(X, d.ln_y, d.sqrt_w);
    if (!lin.covariance) {
        out.outcome = fit_outcome::not_identifiable;
        out.reason = "fewer than 3 distinct x: a curvature is undetermined";
        return out;
    }
    out.residual_standard_deviation = lin.s;
    const double se = std::sqrt((*lin.covariance)(2, 2));
    out.outcome = fit_outcome::converged;
    out.curvature = detail::symmetric(lin.coefficients(2), se, student_t_95(n - 3));
    const boost::math::students_t_distribution<double> t(static_cast<double>(n - 3));
    const double tc = std::abs(lin.coefficients(2)) / se;
    out.p_value = se > 0 ? 2 * boost::math::cdf(boost::math::complement(t, tc)) : (lin.coefficients(2) == 0 ? 1.0 : 0.0);
    return out;
}

/// y = A x^b from replicates: the points with the same x form a group (e.g. seeds of one
/// scene); each group is one point at its mean of ln y, weighted by n_g / s_g^2 with s_g
/// the group's sample standard deviation of ln y; then fit_power_law's straight line
/// (t with groups - 2 degrees of freedom). Every group needs at least 2 points and a
/// non-zero scatter (invalid_parameter "replicates" otherwise); too_few_points below 3
/// groups. Bad values as fit_power_law.
inline power_law_fit fit_power_law_replicates(std::span<const double> x, std::span<const double> y) {
    detail::require_same_size(x.size(), y.size(), "y", "x");
    detail::require_positive(x, "x", "(0, inf): a power law is fitted in log-log");
    detail::require_positive(y, "y", "(0, inf): a power law is fitted in log-log");
    std::vector<std::size_t> order(x.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
    std::vector<double> gx, gy, gsd;
    for (std::size_t i = 0; i < order.size();) {
        std::size_t j = i;
        double sum = 0;
        while (j < order.size() && x[order[j]] == x[order[i]]) sum += std::log(y[order[j++]]);
        const auto m = static_cast<double>(j - i);
        if (j - i < 2) throw invalid_parameter("replicates", m, "[2, inf) points per x (a group's scatter needs two)");
        const double mean = sum / m;
        double ss = 0;
        for (std::size_t k = i; k < j; ++k) ss += (std::log(y[order[k]]) - mean) * (std::log(y[order[k]]) - mean);
        const double sd_mean = std::sqrt(ss / (m - 1) / m);  // standard error of the group's mean of ln y
        if (!(sd_mean > 0)) throw invalid_parameter("replicates", 0.0, "a non-zero scatter of y within every group");
        gx.push_back(x[order[i]]);
        gy.push_back(std::exp(mean));
        gsd.push_back(sd_mean * std::exp(mean));  // fit_power_law divides by y again: sd of ln y
        i = j;
    }
    return fit_power_law(gx, gy, gsd);
}

// ---------------------------------------------------------------------------------------
// Beverloo

/// Beverloo's C and k (only for a converged fit).
struct beverloo_estimates {
    fitted_parameter C;  ///< interval exp(ln C +- t s.e.(ln C))
    fitted_parameter k;  ///< interval k +- t s.e.
};

/// Result of fit_beverloo.
struct beverloo_fit : fit_status {
    std::optional<beverloo_estimates> estimates;  ///< present only when converged
    double start_C{0};                            ///< starting C (from the Q^{2/5} line)
    double start_k{0};                            ///< starting k
    int iterations{0};                            ///< Levenberg-Marquardt iterations
};

/// C and k of Beverloo's W = C rho_b sqrt(g) (D_o - k d)^{5/2} (flow::beverloo_rate)
/// together, from the rates W_i at orifices D_o,i (common rho_b, g, d): Levenberg-Marquardt
/// on the log residuals ln W_i - ln W(D_o,i) (relative scatter; W_sd empty: unweighted,
/// else per-point sd of W, taken to ln W as sd/W and used as relative weights) in
/// (ln C, k). Start: the straight line W^{2/5} = (C rho_b sqrt g)^{2/5} (D_o - k d),
/// whose slope and intercept give C and k. 95 % intervals Student t, n - 2 degrees of
/// freedom. Outcomes: too_few_points below 3 points; not_identifiable with fewer than 2
/// distinct orifices, no convergence, a singular J^T J or a relative standard error of C
/// above 1 (k may be near 0, so its relative error is not a rule). The iteration keeps
/// D_o - k d > 0 at every orifice (where not, the model is undefined and the step is
/// refused). Bad input (sizes, non-finite or non-positive D_o, W, rho_b, g, d) throws.
inline beverloo_fit fit_beverloo(std::span<const double> orifice_diameter, std::span<const double> flow_rate, double bulk_density,
                                 double gravity, double grain_diameter, std::span<const double> flow_rate_sd = {}) {
    detail::require_same_size(orifice_diameter.size(), flow_rate.size(), "flow_rate", "orifice_diameter");
    detail::require_positive(orifice_diameter, "orifice_diameter", "(0, inf) m");
    detail::require_positive(flow_rate, "flow_rate", "(0, inf) kg/s");
    detail::require_sigmas(flow_rate_sd, flow_rate.size(), "flow_rate_sd");
    if (!(std::isfinite(bulk_density) && bulk_density > 0)) throw invalid_parameter("bulk_density", bulk_density, "(0, inf) kg/m^3");
    if (!(std::isfinite(gravity) && gravity > 0)) throw invalid_parameter("gravity", gravity, "(0, inf) m/s^2");
    if (!(std::isfinite(grain_diameter) && grain_diameter > 0)) throw invalid_parameter("grain_diameter", grain_diameter, "(0, inf) m");
    beverloo_fit out;
    const std::size_t n = flow_rate.size();
    out.samples = n;
    if (n < 3) {
        out.outcome = fit_outcome::too_few_points;
        out.reason = std::to_string(n) + " points: Beverloo's C and k need at least 3";
        return out;
    }
    out.degrees_of_freedom = n - 2;
    const auto [dmin, dmax] = std::minmax_element(orifice_diameter.begin(), orifice_diameter.end());
    if (*dmin == *dmax) {
        out.outcome = fit_outcome::not_identifiable;
        out.reason = "every point has the same orifice: C and k cannot be told apart";
        return out;
    }
    std::vector<double> w(n, 1.0);
    if (!flow_rate_sd.empty())
        for (std::size_t i = 0; i < n; ++i) w[i] = flow_rate[i] / flow_rate_sd[i];
    // the start: W^{2/5} linear in D_o (beverloo_rate with C = 1, k = 0, D_o = 1 is rho_b sqrt g)
    std::vector<double> w25(n);
    for (std::size_t i = 0; i < n; ++i) w25[i] = std::pow(flow_rate[i], 0.4);
    const math::line_fit line = math::fit_line(orifice_diameter, w25);
    const double unit = flow::beverloo_rate(1.0, bulk_density, gravity, 1.0, 0.0, grain_diameter);
    double c0 = line.slope > 0 ? std::pow(line.slope, 2.5) / unit : 0.58;
    double k0 = line.slope > 0 ? -line.intercept() / (line.slope * grain_diameter) : 0.0;
    k0 = std::min(k0, 0.9 * *dmin / grain_diameter);  // inside the model's domain
    if (!(c0 > 0) || !std::isfinite(c0)) c0 = 0.58;
    out.start_C = c0;
    out.start_k = k0;
    auto residual_log = [&](const auto& p, std::size_t i) {
        using S = std::decay_t<decltype(p(0))>;
        using std::exp;
        using std::log;
        const S q = flow::beverloo_rate<S>(S(exp(p(0))), S(bulk_density), S(gravity), S(orifice_diameter[i]), p(1), S(grain_diameter));
        return S((std::log(flow_rate[i]) - log(q)) * w[i]);
    };
    const auto lm = detail::levenberg_marquardt<2>(residual_log, n, detail::vector<2>(std::log(c0), k0));
    out.iterations = lm.iterations;
    out.residual_standard_deviation = std::sqrt(lm.rss / static_cast<double>(n - 2));
    std::string why;
    if (!lm.converged) detail::add_reason(why, lm.note);
    Eigen::VectorXd r;
    detail::jacobian<2> J;
    std::optional<Eigen::Matrix2d> cov;
    if (detail::evaluate<2>(residual_log, n, lm.p, r, J))
        cov = detail::covariance<2>(J, lm.rss / static_cast<double>(n - 2), detail::vector<2>(1.0, 1.0));  // ln C and k: order 1
    if (!cov) detail::add_reason(why, "J^T J is singular at the optimum");
    if (cov && !(std::sqrt((*cov)(0, 0)) <= 1))  // se(ln C) = relative se of C
        detail::add_reason(why, "the relative standard error of C is " + detail::format(std::sqrt((*cov)(0, 0))) + " > 1");
    if (!why.empty()) {
        out.outcome = fit_outcome::not_identifiable;
        out.reason = why;
        return out;
    }
    const double t = student_t_95(n - 2);
    out.outcome = fit_outcome::converged;
    out.estimates = beverloo_estimates{detail::from_log(lm.p(0), std::sqrt((*cov)(0, 0)), t),
                                       detail::symmetric(lm.p(1), std::sqrt((*cov)(1, 1)), t)};
    return out;
}

// ---------------------------------------------------------------------------------------
// chi of Eq. (eq:scaling)

/// Result of fit_chi.
struct chi_fit : fit_status {
    std::optional<fitted_parameter> chi;  ///< present only when converged; interval exp(ln chi +- t s.e.(ln chi))
    std::size_t outside_validity{0};      ///< scenes outside the paper's stated range (D_s < 10 D_o, P > 10 g rho_b D_s)
    /// 95 % prediction interval of Q_end / f for one new scene, where f is Eq. (eq:scaling)
    /// with chi = 1: exp(m +- t s sqrt(1 + 1/n)), m and s the unweighted mean and sample
    /// standard deviation of ln(Q_end,i / f_i), t Student's with n - 1 degrees of freedom
    /// (the scatter between scenes and seeds is in s; weights would hide it). value: exp(m).
    /// Present only when converged with at least 3 scenes.
    std::optional<fitted_parameter> prediction;
};

/// chi of Eq. (eq:scaling), Q_end = chi sqrt(rho_b P) (D_o - k d)^3 / D_s, from measured
/// final rates Q_end,i of scenes s_i: the law is flow::final_rate_empirical with chi = 1,
/// f_i, and ln chi the weighted mean of ln(Q_end,i / f_i) (relative scatter; sd empty:
/// unweighted, else per-point sd of Q_end as relative weights (Q/sd)^2). 95 % interval
/// Student t with n - 1 degrees of freedom. too_few_points below 2 scenes. Scenes outside
/// the stated validity are fitted and counted in outside_validity. Bad input (sizes,
/// non-positive or non-finite Q_end, a scene whose law is not positive) throws.
inline chi_fit fit_chi(std::span<const scene<double>> scenes, std::span<const double> final_rate,
                       std::span<const double> final_rate_sd = {}) {
    detail::require_same_size(scenes.size(), final_rate.size(), "final_rate", "scenes");
    detail::require_positive(final_rate, "final_rate", "(0, inf) kg/s");
    detail::require_sigmas(final_rate_sd, final_rate.size(), "final_rate_sd");
    chi_fit out;
    const std::size_t n = scenes.size();
    out.samples = n;
    const auto rows = static_cast<Eigen::Index>(n);
    Eigen::MatrixXd X = Eigen::MatrixXd::Ones(rows, 1);
    Eigen::VectorXd u(rows), sw(rows);
    for (std::size_t i = 0; i < n; ++i) {
        scene<double> s = scenes[i];
        s.constants.chi = 1;
        const auto f = flow::final_rate_empirical(s);  // Eq. (eq:scaling) with chi = 1
        if (!(std::isfinite(f.flow_rate) && f.flow_rate > 0))
            throw invalid_parameter("scenes[i] (Eq. eq:scaling with chi = 1)", f.flow_rate, "(0, inf) kg/s: D_o > k d and P > 0");
        if (!f.within_validity) ++out.outside_validity;
        const auto k = static_cast<Eigen::Index>(i);
        u(k) = std::log(final_rate[i] / f.flow_rate);
        sw(k) = final_rate_sd.empty() ? 1.0 : final_rate[i] / final_rate_sd[i];
    }
    if (n < 2) {
        out.outcome = fit_outcome::too_few_points;
        out.reason = std::to_string(n) + " scenes: chi and its interval need at least 2";
        return out;
    }
    out.degrees_of_freedom = n - 1;
    const auto lin = detail::weighted_linear(X, u, sw);
    out.residual_standard_deviation = lin.s;
    out.outcome = fit_outcome::converged;
    out.chi = detail::from_log(lin.coefficients(0), std::sqrt((*lin.covariance)(0, 0)), student_t_95(n - 1));
    if (n >= 3) {
        const double m = u.mean();
        const double sd = std::sqrt((u.array() - m).square().sum() / static_cast<double>(n - 1));
        const double half = student_t_95(n - 1) * sd * std::sqrt(1 + 1.0 / static_cast<double>(n));
        out.prediction = fitted_parameter{std::exp(m), std::exp(m) * sd, std::exp(m - half), std::exp(m + half)};
    }
    return out;
}

// ---------------------------------------------------------------------------------------
// Q(M) from a discharge log

/// One window of windowed_flow_rate.
struct windowed_rate {
    double time;            ///< mean time of the window's samples (s)
    double mass;            ///< mean mass in the silo over the window (kg): the M of Q(M)
    double flow_rate;       ///< least-squares slope of the discharged mass against time (kg/s)
    double standard_error;  ///< of the slope, from the window's residuals: sqrt(RSS/(m - 2) / sum (t - mean t)^2)
    std::size_t samples;    ///< m, the samples in the window
};

/// Q against M from a discharge log (t_i, discharged mass m_i, mass in the silo M_i):
/// windows of the samples with t_start <= t < t_start + window - dt_med / 2 (dt_med: the
/// median sample interval), the first starting at the first sample and each next one at
/// the first sample at or after t_start + stride - dt_med / 2. On a log sampled every dt,
/// with times jittered by less than dt / 4 (a DEM samples at the first step past each
/// sample time), every window then holds exactly round(window / dt) samples (ties round
/// down), and disjoint windows tile the log (stride 0: = window, disjoint windows whose
/// rates are independent; a shorter stride overlaps them, and neighbouring rates are then
/// correlated, which a fit of Q(M) with independent errors does not allow for). A window
/// that the log's end cuts short (its samples span less than window minus the largest
/// sample interval) is dropped.
///
/// Noise: for white noise of standard deviation sigma on the mass and m samples spaced
/// dt, the slope's standard error is sigma sqrt(12 / (m (m^2 - 1))) / dt, i.e.
/// ~ sqrt(12) sigma dt^{1/2} window^{-3/2}: doubling the window divides it by 2^{3/2}.
/// A longer window averages Q over the mass Q window that leaves meanwhile: the slope of
/// a quadratic m(t) is exactly the rate at the window's mean time, so curvature of Q(t)
/// enters only at third order.
///
/// Bad input throws invalid_parameter: sizes that differ, a non-finite value, times not
/// strictly increasing, window not in (2 x the largest sample interval, t_last - t_first
/// + the largest interval]
/// (every window then has at least 3 samples, one residual degree of freedom), stride < 0.
inline std::vector<windowed_rate> windowed_flow_rate(std::span<const double> time, std::span<const double> discharged_mass,
                                                     std::span<const double> mass_in_silo, double window, double stride = 0) {
    detail::require_same_size(time.size(), discharged_mass.size(), "discharged_mass", "time");
    detail::require_same_size(time.size(), mass_in_silo.size(), "mass_in_silo", "time");
    detail::require_finite(time, "time", "finite s");
    detail::require_finite(discharged_mass, "discharged_mass", "finite kg");
    detail::require_finite(mass_in_silo, "mass_in_silo", "finite kg");
    const std::size_t n = time.size();
    if (n < 3) throw invalid_parameter("samples", static_cast<double>(n), "[3, inf): a window needs 3 samples");
    double max_dt = 0, min_dt = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < n; ++i) {
        const double dt = time[i] - time[i - 1];
        if (!(dt > 0)) throw invalid_parameter("time[i] - time[i-1]", dt, "(0, inf) s: strictly increasing times");
        max_dt = std::max(max_dt, dt);
        min_dt = std::min(min_dt, dt);
    }
    const double duration = time[n - 1] - time[0];
    if (!(std::isfinite(window) && window > 2 * max_dt && window <= duration + max_dt)) {
        std::ostringstream range;
        range.precision(6);
        range << "(" << 2 * max_dt << ", " << duration + max_dt
              << "] s: more than 2 sample intervals, at most the log's duration plus one interval";
        throw invalid_parameter("window", window, range.str());
    }
    if (!(std::isfinite(stride) && stride >= 0)) throw invalid_parameter("stride", stride, "[0, inf) s (0: the window)");
    if (stride == 0) stride = window;
    std::vector<double> intervals(n - 1);
    for (std::size_t i = 1; i < n; ++i) intervals[i - 1] = time[i] - time[i - 1];
    std::nth_element(intervals.begin(), intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2), intervals.end());
    const double eps = 0.5 * intervals[intervals.size() / 2];
    std::vector<windowed_rate> out;
    std::vector<double> ts, ms;
    for (std::size_t i = 0; i < n;) {
        const double t0 = time[i];
        std::size_t j = i;
        while (j < n && time[j] < t0 + window - eps) ++j;
        // cut short by the log's end: the window's last sample (due near t0 + window - dt_med) is missing
        if (time[j - 1] - t0 < window - max_dt - eps || (j == n && time[j - 1] - t0 < window - 3 * eps)) break;
        ts.assign(time.begin() + static_cast<std::ptrdiff_t>(i), time.begin() + static_cast<std::ptrdiff_t>(j));
        ms.assign(discharged_mass.begin() + static_cast<std::ptrdiff_t>(i), discharged_mass.begin() + static_cast<std::ptrdiff_t>(j));
        const math::line_fit line = math::fit_line(ts, ms);
        const std::size_t m = j - i;
        double sxx = 0, mean_mass = 0;
        for (std::size_t k = i; k < j; ++k) {
            const double dx = (time[k] - line.x_origin) - line.mean_dx;
            sxx += dx * dx;
            mean_mass += mass_in_silo[k];
        }
        const double se = std::sqrt(line.residual_sum_of_squares / static_cast<double>(m - 2) / sxx);
        out.push_back({line.mean_x(), mean_mass / static_cast<double>(m), line.slope, se, m});
        std::size_t next = i + 1;
        while (next < n && time[next] < t0 + stride - eps) ++next;
        i = next;
    }
    return out;
}

// ---------------------------------------------------------------------------------------
// The exponential fit of a discharge log

/// The exponential fit (fit_exponential_rate_lm) of rates that carry shot noise: grains
/// leave one at a time, so a window's rate has a variance proportional to Q. For
/// independent (Poisson) departures of grains of mass m_grain, a window of length w holds
/// N = Q w / m_grain of them, and Var(Q_window) = m_grain Q / w. A first,
/// unweighted fit gives Q(M); the second weights each rate by sd_i = sqrt(Q(M_i) / Q_mean),
/// Q_mean the mean of Q(M_i) over the points: relative weights (the scale comes from the
/// residuals, as in any fit here) normalised so that residual_standard_deviation is in
/// kg/s, the noise of a window at the mean rate. Unweighted, the fit pools the quiet
/// plateau's residuals with those of the faster end, and Q_end's 95 % interval is too
/// short (docs/reports/fits.md gives the coverage on synthetic shot-noise logs).
/// Where the first fit does not converge it is returned (its outcome and reason).
inline exponential_rate_fit fit_exponential_rate_shot_noise(std::span<const double> mass, std::span<const double> rate) {
    exponential_rate_fit first = fit_exponential_rate_lm(mass, rate);
    if (!first.estimates) return first;
    const auto law = first.estimates->law();
    const double floor = 1e-6 * std::max(first.estimates->initial_rate.value, first.estimates->final_rate.value);
    std::vector<double> q;
    q.reserve(mass.size());
    double mean = 0;
    for (double m : mass) {
        q.push_back(std::max(law(m), floor));
        mean += q.back() / static_cast<double>(mass.size());
    }
    for (double& v : q) v = std::sqrt(v / mean);
    return fit_exponential_rate_lm(mass, rate, q);
}

namespace detail {
/// The largest interval between consecutive sample times (s).
inline double largest_interval(std::span<const double> time) {
    double max_dt = 0;
    for (std::size_t i = 1; i < time.size(); ++i) max_dt = std::max(max_dt, time[i] - time[i - 1]);
    return max_dt;
}
}  // namespace detail

/// The window for a discharge log of these sample times: `window`, shortened where needed
/// so that at least min_windows disjoint windows fit in the log (duration / min_windows),
/// but never below 3 sample intervals (windowed_flow_rate needs more than 2) and never
/// longer than `window`. A fast
/// discharge then still gives the three-parameter fit enough rates; min_windows 0 keeps
/// `window`. Bad input throws invalid_parameter: window not positive and finite,
/// min_windows negative, fewer than 2 times.
inline double discharge_window(std::span<const double> time, double window, int min_windows) {
    if (!(std::isfinite(window) && window > 0)) throw invalid_parameter("window", window, "(0, inf) s");
    if (min_windows < 0) throw invalid_parameter("min_windows", min_windows, "[0, inf) (0: the window as given)");
    if (time.size() < 2) throw invalid_parameter("samples", static_cast<double>(time.size()), "[2, inf)");
    if (min_windows == 0) return window;
    const double fit_all = (time.back() - time.front()) / min_windows;
    return fit_all < window ? std::min(window, std::max(fit_all, 3 * detail::largest_interval(time))) : window;
}

/// The windows for fit_discharge_log: `window`, then (1 - spread) window and (1 + spread)
/// window where windowed_flow_rate accepts them on these sample times (more than two
/// sample intervals, at most the log's duration plus one); spread 0 gives `window` alone.
/// Bad input throws invalid_parameter: spread not in [0, 1), fewer than 2 times.
inline std::vector<double> spread_windows(std::span<const double> time, double window, double spread) {
    if (!(std::isfinite(spread) && spread >= 0 && spread < 1)) throw invalid_parameter("window_spread", spread, "[0, 1)");
    if (time.size() < 2) throw invalid_parameter("samples", static_cast<double>(time.size()), "[2, inf)");
    std::vector<double> out{window};
    if (spread == 0) return out;
    const double max_dt = detail::largest_interval(time);
    for (double f : {1 - spread, 1 + spread})
        if (f * window > 2 * max_dt && f * window <= time.back() - time.front() + max_dt) out.push_back(f * window);
    return out;
}

/// Result of fit_discharge_log.
struct discharge_log_fit {
    std::vector<double> windows;                    ///< the windows (s), the nominal one first
    std::vector<std::vector<windowed_rate>> rates;  ///< Q(M) at each window (all of them, also below mass_min)
    std::vector<exponential_rate_fit> fits;         ///< the shot-noise fit at each window, of the rates with M >= mass_min
    std::size_t converged{0};                       ///< how many of the fits converged
    /// (max - min) / 2 of Q_ini over the converged fits (kg/s); 0 unless the nominal fit
    /// and at least one other converged
    double initial_rate_half_range{0};
    double final_rate_half_range{0};                ///< the same for Q_end (kg/s)
    double decay_mass_half_range{0};                ///< the same for M_decay (kg)

    /// The fit at the nominal (first) window: the estimate.
    [[nodiscard]] const exponential_rate_fit& nominal() const { return fits.front(); }
    /// Q(M) at the nominal window.
    [[nodiscard]] const std::vector<windowed_rate>& nominal_rates() const { return rates.front(); }
};

/// Q_ini, Q_end and M_decay of a discharge log (t_i, discharged mass m_i, mass in the
/// silo M_i): Q(M) from windowed_flow_rate at each of `windows` (the stride scales with
/// the window; 0: disjoint windows), the shot-noise fit of the rates whose mean mass is at
/// least mass_min. The first window is the nominal one, whose fit is the estimate; the
/// others measure how much the choice of window moves it: half of max - min over the
/// windows whose fits converge, given only where the nominal fit converged. That spread
/// holds the bias of averaging Q over a window (on an exact exponential log it is about
/// 0.8 of the nominal window's bias: the bias grows as the window squared) and, on a noisy
/// log, a fresh draw of the noise, since each window cuts the log into different samples
/// (docs/reports/validation_study.md, "The rate window", compares it with the intervals).
///
/// Bad input throws invalid_parameter: windows empty, mass_min negative or not finite,
/// and whatever windowed_flow_rate or fit_exponential_rate_lm reject.
inline discharge_log_fit fit_discharge_log(std::span<const double> time, std::span<const double> discharged_mass,
                                           std::span<const double> mass_in_silo, std::span<const double> windows,
                                           double mass_min = 0, double stride = 0) {
    if (windows.empty()) throw invalid_parameter("windows", 0.0, "at least one window");
    if (!(std::isfinite(mass_min) && mass_min >= 0)) throw invalid_parameter("mass_min", mass_min, "[0, inf) kg");
    discharge_log_fit out;
    out.windows.assign(windows.begin(), windows.end());
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
        lo[k] = std::numeric_limits<double>::infinity();
        hi[k] = -lo[k];
    }
    for (double w : windows) {
        out.rates.push_back(windowed_flow_rate(time, discharged_mass, mass_in_silo, w, stride * w / windows[0]));
        std::vector<double> fm, fq;
        for (const auto& r : out.rates.back())
            if (r.mass >= mass_min) {
                fm.push_back(r.mass);
                fq.push_back(r.flow_rate);
            }
        out.fits.push_back(fit_exponential_rate_shot_noise(fm, fq));
        if (const auto& e = out.fits.back().estimates) {
            ++out.converged;
            const double v[3] = {e->initial_rate.value, e->final_rate.value, e->decay_mass.value};
            for (int k = 0; k < 3; ++k) {
                lo[k] = std::min(lo[k], v[k]);
                hi[k] = std::max(hi[k], v[k]);
            }
        }
    }
    if (out.converged >= 2 && out.nominal().estimates) {
        out.initial_rate_half_range = (hi[0] - lo[0]) / 2;
        out.final_rate_half_range = (hi[1] - lo[1]) / 2;
        out.decay_mass_half_range = (hi[2] - lo[2]) / 2;
    }
    return out;
}

}  // namespace grandis::analysis
