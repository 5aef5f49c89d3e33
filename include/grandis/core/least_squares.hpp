#pragma once
// Straight-line least squares y = a + b x, solved by Householder QR (Eigen) on centred
// data. The textbook normal equations n sxx - sx^2 cancel catastrophically when the
// abscissae carry a large offset (times of 1e6 s spread over a few seconds lose about
// 2 log10(offset/spread) digits, everything at 1e8 s); centring first removes the offset
// exactly, and QR avoids squaring the condition number. Used by the exponential-rate fit
// (flow/empirical.hpp) and the DEM ensemble's steady rate (dem/silo.hpp).

#include <cstddef>
#include <span>

#include <Eigen/Dense>

#include <grandis/core/error.hpp>

namespace grandis::math {

/// y ~ mean_y + slope (x - mean_x), the centre kept as x_origin + mean_dx (x_origin = x_0:
/// a huge offset stays exact in x - x_origin, which its sum with mean_dx would round).
/// Where every x is the same the slope is undetermined: slope_determined is false,
/// slope 0 and the fit the mean of y.
struct line_fit {
    double slope;                    ///< dy/dx
    double x_origin;                 ///< x_0, the shift of the abscissae
    double mean_dx;                  ///< mean of x_i - x_0
    double mean_y;                   ///< the fit's value at the centre (the mean of y)
    double residual_sum_of_squares;  ///< sum (y_i - fit(x_i))^2
    std::size_t samples;             ///< how many points were fitted
    bool slope_determined;           ///< false where every x is the same

    /// The centre of the abscissae (rounded to double).
    [[nodiscard]] double mean_x() const { return x_origin + mean_dx; }
    /// The fitted line at x, evaluated about the centre (no cancellation of the offset).
    [[nodiscard]] double operator()(double x) const { return mean_y + slope * ((x - x_origin) - mean_dx); }
    /// a = y(0), the intercept of y = a + b x (loses digits where |mean_x| >> the spread).
    [[nodiscard]] double intercept() const { return (*this)(0.0); }
};

/// Least-squares line through (x_i, y_i), i < n, n >= 2 (invalid_parameter otherwise).
/// The abscissae are shifted by x_0 (exact for values within a factor 2 of each other)
/// and centred; the slope is the QR solution of (x - mean_x) b = y - mean_y.
inline line_fit fit_line(std::span<const double> x, std::span<const double> y) {
    if (x.size() != y.size()) throw invalid_parameter("y.size()", static_cast<double>(y.size()), "equal to x.size()");
    if (x.size() < 2) throw invalid_parameter("samples", static_cast<double>(x.size()), "[2, inf)");
    const auto n = static_cast<Eigen::Index>(x.size());
    const Eigen::Map<const Eigen::VectorXd> xs(x.data(), n), ys(y.data(), n);
    const double x0 = x[0], y0 = y[0];
    Eigen::VectorXd dx = xs.array() - x0, dy = ys.array() - y0;
    const double mx = dx.mean(), my = dy.mean();
    dx.array() -= mx;
    dy.array() -= my;
    line_fit fit{0, x0, mx, y0 + my, 0, x.size(), false};
    if (dx.squaredNorm() > 0) {
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(dx);
        fit.slope = qr.solve(dy)(0);
        fit.slope_determined = true;
    }
    fit.residual_sum_of_squares = (dy - fit.slope * dx).squaredNorm();
    return fit;
}

}  // namespace grandis::math
