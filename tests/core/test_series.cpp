// The series grandis sums term by term (core/math.hpp, stress/walters.hpp) are summed
// with boost::math::tools::sum_series to the precision of the scalar, and raise
// series_not_converged naming the function when their budget of terms is not enough,
// instead of returning a partial sum. Values are checked against independent forms:
// the direct closed forms evaluated in 50 digits (no cancellation at these arguments)
// and the large-x asymptote.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <boost/math/differentiation/autodiff.hpp>
#include <boost/multiprecision/cpp_bin_float.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/stress/walters.hpp>

namespace gm = grandis::math;
namespace st = grandis::stress;
using mp50 = boost::multiprecision::cpp_bin_float_50;

namespace {

double ulps(double value, const mp50& reference) {
    const double r = static_cast<double>(reference);
    return std::abs(value - r) / (std::numeric_limits<double>::epsilon() * std::abs(r));
}

template <class F>
void check_not_converged(F&& f, const std::string& function) {
    try {
        (void)f();
        FAIL("the series of " << function << " returned a partial sum");
    } catch (const grandis::series_not_converged& e) {
        CHECK(e.function() == function);
        CHECK(std::string(e.what()).find(function) != std::string::npos);
        CHECK(std::string(e.what()).find("did not converge") != std::string::npos);
    }
}

}  // namespace

TEST_CASE("a series that runs out of terms raises series_not_converged naming its function") {
    check_not_converged([] { return gm::exp_remainder2_over_x2(0.2, 3); }, "exp_remainder2_over_x2");
    check_not_converged([] { return gm::exp_remainder2_over_x2(mp50(0.1), 10); }, "exp_remainder2_over_x2");
    check_not_converged([] { return st::walters_one_minus_y(0.4, 5); }, "walters_one_minus_y");
    check_not_converged([] { return st::walters_one_minus_y(mp50(0.49), 100); }, "walters_one_minus_y");
    using ad = boost::math::differentiation::autodiff_v1::detail::fvar<double, 1>;
    const ad x = boost::math::differentiation::make_fvar<double, 1>(0.3);
    check_not_converged([&] { return gm::expm1(x, 4); }, "expm1");
    check_not_converged([&] { return gm::log1p(x, 4); }, "log1p");
    // no budget at all is refused, not summed with a wrapped-around counter
    check_not_converged([] { return gm::exp_remainder2_over_x2(0.1, 0); }, "exp_remainder2_over_x2");
}

TEST_CASE("with the default budget each series converges to working precision (double and 50 digits)") {
    for (double x : {1e-300, 1e-8, 1e-3, 0.05, 0.1, 0.2, 0.2499, -0.2499}) {
        // (x - 1 + e^-x)/x^2 directly in 50 digits: below x ~ 1e-3 the cancellation costs
        // the reference is the 3-term Taylor series instead)
        const mp50 X(x);
        const mp50 direct = std::abs(x) >= 1e-3 ? mp50((X - 1 + exp(-X)) / (X * X)) : mp50(mp50(1) / 2 - X / 6 + X * X / 24);
        CHECK(ulps(gm::exp_remainder2_over_x2(x), direct) <= 2);
        const mp50 series = gm::exp_remainder2_over_x2(X);
        CHECK(abs(series - direct) / direct < mp50(std::abs(x) >= 1e-3 ? 1e-40 : 1e-11));
    }
    for (double c : {1e-3, 0.05, 0.2, 0.4, 0.4999}) {
        const mp50 C(c);
        const mp50 direct = mp50(1) - mp50(2) / (3 * C) * (1 - pow(1 - C, mp50(3) / 2));  // 1 - y(c), Eq. (eq-B)
        CHECK(ulps(st::walters_one_minus_y(c), direct) <= 4);
        CHECK(abs(st::walters_one_minus_y(C) - direct) / direct < mp50(1e-40));
    }
    using ad = boost::math::differentiation::autodiff_v1::detail::fvar<double, 1>;
    for (double v : {-0.49, -0.1, 1e-9, 0.3, 0.49}) {
        const ad x = boost::math::differentiation::make_fvar<double, 1>(v);
        const ad e = gm::expm1(x), l = gm::log1p(x);
        CHECK(e.derivative(0) == rel(std::expm1(v)).epsilon(4e-16));
        CHECK(e.derivative(1) == rel(std::exp(v)).epsilon(4e-16));
        CHECK(l.derivative(0) == rel(std::log1p(v)).epsilon(1e-15));  // the alternating series rounds a few ulps
        CHECK(l.derivative(1) == rel(1 / (1 + v)).epsilon(4e-16));
    }
}

TEST_CASE("(x - 1 + e^-x)/x^2 stays right where x^2 overflows: about 1/x - 1/x^2") {
    for (double x : {1e10, 1e150, 1.5e154, 1e200, 1e308}) CHECK(gm::exp_remainder2_over_x2(x) == rel(1 / x).epsilon(1e-9));
}
