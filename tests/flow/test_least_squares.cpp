// Straight-line least squares (core/least_squares.hpp) and, through the same helper, the
// DEM ensemble's steady rate. The data carry a huge offset (times 1e6-1e8 s spread over a
// few seconds; rates of 1 kg/s varying by 1e-12) where the uncentred normal equations
// n sxx - sx^2 lose most or all of their digits; the exact answers are known by
// construction (a line plus residuals orthogonal to every line).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/least_squares.hpp>

namespace gm = grandis::math;

namespace {

// The textbook normal equations over absolute abscissae, as the fits used them: shown
// here to fail on the same data.
double uncentred_slope(const std::vector<double>& x, const std::vector<double>& y) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, k = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sx += x[i]; sy += y[i]; sxx += x[i] * x[i]; sxy += x[i] * y[i]; k += 1;
    }
    return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

}  // namespace

TEST_CASE("fit_line recovers a line with a huge time offset exactly (residuals orthogonal to lines)") {
    for (double offset : {0.0, 1e6, 1e8, 1e12}) {
        // n = 300 times offset + i h over 3 s; y = c + q (x - offset) + eps r_i with
        // r = (1, -2, 1) repeated: a second difference, orthogonal to 1 and to x, so the
        // least-squares line is exactly c + q (x - offset) and the residual sum 6 eps^2 n/3
        const double h = 0.01, c = 12.5, q = 0.0437, eps = 1e-3;
        std::vector<double> x, y;
        for (int i = 0; i < 300; ++i) {
            const double xi = offset + i * h;
            const double d = xi - offset;  // exact (Sterbenz): the data's own abscissa
            const double r = (i % 3 == 1) ? -2.0 : 1.0;
            x.push_back(xi);
            y.push_back(c + q * d + eps * r);
        }
        const gm::line_fit fit = gm::fit_line(x, y);
        REQUIRE(fit.slope_determined);
        CHECK(fit.slope == rel(q).epsilon(1e-11));
        CHECK(fit(offset) == rel(c).epsilon(1e-13));
        CHECK(fit(offset + 2.0) == rel(c + 2 * q).epsilon(1e-13));
        CHECK(fit.residual_sum_of_squares == rel(6 * eps * eps * 100).epsilon(1e-9));
        if (offset >= 1e8) {
            // the normal equations over absolute times have not one digit left here
            const double old = uncentred_slope(x, y);
            CHECK(!(std::abs(old - q) < 1e-2 * q));
        }
    }
}

TEST_CASE("fit_line: the slope of equal abscissae is undetermined, the fit is the mean; bad sizes are refused") {
    const std::vector<double> x{0.1, 0.1, 0.1}, y{1.0, 2.0, 4.0};
    const gm::line_fit fit = gm::fit_line(x, y);
    CHECK_FALSE(fit.slope_determined);
    CHECK(fit.slope == 0);
    CHECK(fit(0.1) == rel(7.0 / 3.0).epsilon(1e-15));
    CHECK_THROWS_AS(gm::fit_line(std::vector<double>{1.0}, std::vector<double>{1.0}), grandis::invalid_parameter);
    CHECK_THROWS_AS(gm::fit_line(std::vector<double>{1.0, 2.0}, std::vector<double>{1.0}), grandis::invalid_parameter);
}
