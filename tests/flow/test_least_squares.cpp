// Straight-line least squares (core/least_squares.hpp) and the fits built on it: the
// exponential-rate fit (flow/empirical.hpp) and, through the same helper, the DEM
// ensemble's steady rate. The data carry a huge offset (times 1e6-1e8 s spread over a
// few seconds; rates of 1 kg/s varying by 1e-12) where the uncentred normal equations
// n sxx - sx^2 lose most or all of their digits; the exact answers are known by
// construction (a line plus residuals orthogonal to every line).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/flow/empirical.hpp>

namespace gm = grandis::math;
namespace fl = grandis::flow;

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

TEST_CASE("fit_exponential_rate keeps a 1e-12 relative variation of the rate on a 1 kg/s offset") {
    // Q(M) = Q_ini + (Q_end - Q_ini) e^{-M/M_decay}, Q_ini = 1 kg/s, Q_end - Q_ini = -1e-12 kg/s
    const fl::exponential_rate<double> truth{1.0, 1.0 - 1e-12, 0.3};
    std::vector<double> m, q;
    for (int i = 0; i <= 40; ++i) {
        m.push_back(0.05 * i);
        q.push_back(truth(m.back()));
    }
    const auto fit = fl::fit_exponential_rate(m, q);
    CHECK(fit.law.initial_rate == rel(1.0).epsilon(1e-15));
    // The data are rounded to 1.1e-16 kg/s, 1e-4 of the amplitude per sample; over 41
    // samples the centred fit gets amplitude and M_decay to 2e-5 and 3e-5. The uncentred
    // normal equations lost another factor 10: 2.4e-4 and 1.0e-3.
    CHECK(fit.law.final_rate - fit.law.initial_rate == rel(-1e-12).epsilon(1e-4));
    CHECK(fit.law.decay_mass == rel(0.3).epsilon(2e-4));
}

TEST_CASE("fit_exponential_rate returns promptly for masses spread over 1e307 kg") {
    const fl::exponential_rate<double> truth{2.0, 0.5, 3e306};
    std::vector<double> m, q;
    for (int i = 0; i <= 20; ++i) {
        m.push_back(5e306 * i);
        q.push_back(truth(m.back()));
    }
    const auto start = std::chrono::steady_clock::now();
    const auto fit = fl::fit_exponential_rate(m, q);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    CHECK(seconds < 5);
    CHECK(std::isfinite(fit.law.decay_mass));
    CHECK(fit.law.initial_rate == rel(2.0).epsilon(1e-6));
    CHECK(fit.law.final_rate == rel(0.5).epsilon(1e-6));
    CHECK(fit.law.decay_mass == rel(3e306).epsilon(1e-4));
    // and for masses that differ by one subnormal step
    const std::vector<double> tiny{0.0, 5e-324, 1e-323, 1.5e-323}, rates{1.0, 2.0, 3.0, 4.0};
    CHECK_NOTHROW((void)fl::fit_exponential_rate(tiny, rates));
}
