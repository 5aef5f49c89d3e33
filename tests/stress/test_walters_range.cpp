// Walters' stresses over the whole range of finite inputs: tan(delta) from 1e-308 to
// 1e308, columns up to z = 1e308 m, and a negative depth refused. References are
// independent forms: Eq. (eq-B) as printed, evaluated in 50 digits; the limits of B for
// tan(delta) -> 0 and -> infinity derived by hand (below); the tall-column limits of
// Eq. (eq-asint-inf).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <boost/multiprecision/cpp_bin_float.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/stress/walters.hpp>

namespace st = grandis::stress;
using mp50 = boost::multiprecision::cpp_bin_float_50;

namespace {

// Eq. (eq-B) as printed: tan(phi) cos^2(delta) / (1 + sin^2(delta) - 2 y sin(delta)),
// y = 2/(3c) [1 - (1-c)^{3/2}], c = tan^2(phi)/tan^2(delta), in 50 digits (well
// conditioned for the moderate arguments used with it).
mp50 walters_B_printed(const mp50& tan_delta, const mp50& tan_phi) {
    const mp50 delta = atan(tan_delta), sd = sin(delta), cd = cos(delta);
    const mp50 c = tan_phi * tan_phi / (tan_delta * tan_delta);
    const mp50 y = 2 / (3 * c) * (1 - pow(1 - c, mp50(1.5)));
    return tan_phi * cd * cd / (1 + sd * sd - 2 * y * sd);
}

}  // namespace

TEST_CASE("B for tan(delta) > 1 (the form scaled by tan^2 delta) agrees with Eq. (eq-B) as printed") {
    for (double td : {0.7, 1.0, 1.0000001, 1.5, 3.0, 10.0, 1e3}) {
        for (double frac : {1e-3, 0.1, 0.5, 0.9}) {
            const double tp = frac * std::min(td, 1.0);
            CAPTURE(td);
            CAPTURE(tp);
            CHECK(st::walters_B(td, tp) == rel(static_cast<double>(walters_B_printed(mp50(td), mp50(tp)))).epsilon(1e-13));
        }
    }
}

TEST_CASE("B at the ends of tan(delta): finite, with the limits of Eq. (eq-B)") {
    // tan(delta) -> inf: cos^2 ~ 1/t^2, 1 - y ~ c/4 = tan^2(phi)/(4 t^2), 1 + sin^2 - 2 y sin
    // -> 2 (1 - y) ~ tan^2(phi)/(2 t^2): B -> 2/tan(phi)
    for (double tp : {0.01, 0.2, 0.5, 1.0}) {
        for (double td : {1e8, 1e154, 1e200, 1e308}) {
            CAPTURE(td);
            CHECK(st::walters_B(td, tp) == rel(2 / tp).epsilon(1e-7));
        }
    }
    // tan(delta) -> 0 with tan(phi) = sin(delta) (Jenike's rule, mu_wall > sin delta):
    // c = cos^2(delta) -> 1, y -> 2/3, the denominator -> 1, cos^2 -> 1: B -> tan(delta)
    for (double td : {1e-100, 1e-155, 1e-200, 1e-308}) {
        CAPTURE(td);
        const double tp = st::jenike_tan_phi(td, 0.5);
        CHECK(tp == rel(td).epsilon(1e-15));
        CHECK(st::walters_B(td, tp) == rel(td).epsilon(1e-12));
    }
    // Jenike's rule at tan(delta) = 1e308: sin(delta) = 1, so tan(phi) = mu_wall (was 0: sqrt(1 + t^2) overflowed)
    CHECK(st::jenike_tan_phi(1e308, 0.5) == 0.5);
    CHECK(st::jenike_tan_phi(1e200, 2.0) == 1.0);
}

TEST_CASE("columns up to z = 1e308 m: the stresses are the tall-column limits of Eq. (eq-asint-inf)") {
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    for (double z : {1e3, 1e20, 1e153, 1e155, 1e200, 1e300, 1e308}) {
        CAPTURE(z);
        CHECK(st::base_sigma_zz(w, z) == rel(st::base_sigma_zz_tall(w)).epsilon(1e-14));
        CHECK(st::mean_sigma_rr(w, z) == rel(st::mean_sigma_rr_tall(w, z)).epsilon(1e-12));
        const auto both = st::column_stresses(w, z);
        CHECK(both.base_sigma_zz == rel(st::base_sigma_zz_tall(w)).epsilon(1e-14));
        CHECK(both.mean_sigma_rr == rel(st::mean_sigma_rr_tall(w, z)).epsilon(1e-12));
    }
    // a frictionless wall stays hydrostatic until g rho_b z overflows alone
    grandis::scene<double> f = s;
    f.grains.wall_friction = 0;
    const auto wf = st::make_walters(f);
    const double z = 1e300;
    CHECK(st::mean_sigma_rr(wf, z) == rel(wf.stress_ratio * (9.81 * 1500 * (z / 2) + 0.7 * grandis::piston_pressure(f))).epsilon(1e-14));
}

TEST_CASE("a negative depth or column height is refused by name, not evaluated") {
    grandis::scene<double> s;
    const auto w = st::make_walters(s);
    CHECK_THROWS_WITH_AS(st::sigma_zz(w, -0.1), doctest::Contains("depth"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(st::sigma_rr(w, -1e-300), doctest::Contains("depth"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(st::mean_sigma_rr(w, -1.0), doctest::Contains("column_height"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(st::column_stresses(w, -1.0), doctest::Contains("column_height"), grandis::invalid_parameter);
    CHECK_THROWS_AS(st::sigma_zz(w, std::numeric_limits<double>::quiet_NaN()), grandis::invalid_parameter);
    CHECK(st::sigma_zz(w, 0.0) == rel(0.7 * grandis::piston_pressure(s)).epsilon(1e-15));
}
