// Rules on inputs that are finite one by one but overflow together: the error names the
// input furthest from the paper's reference scene and gives its valid range with the
// other inputs as they are (computed, then checked here against the closed form).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include <grandis/core/validation.hpp>

using grandis::scene;

namespace {

// The bound after "at most " / "at least " in a range text.
double bound_in(const std::string& range) {
    for (const char* key : {"at most ", "at least "}) {
        const auto pos = range.find(key);
        if (pos != std::string::npos) return std::strtod(range.c_str() + pos + std::string(key).size(), nullptr);
    }
    FAIL("no bound in '" << range << "'");
    return 0;
}

}  // namespace

TEST_CASE("g M_p / A_s overflowing names g when g is the extreme input, with g <= DBL_MAX A_s / M_p") {
    scene<double> s;
    s.gravity = 1e308;
    try {
        grandis::validate(s);
        FAIL("accepted g = 1e308");
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == "gravity");
        const double as = M_PI * 0.03 * 0.03 / 4;
        CHECK(bound_in(e.valid_range()) == rel(std::numeric_limits<double>::max() * as / 6).epsilon(1e-5));
        CHECK(e.valid_range().find("piston pressure") != std::string::npos);
    }
    // and M_p when M_p is
    scene<double> m;
    m.piston_mass = 1e306;
    m.gravity = 20;
    CHECK_THROWS_WITH_AS(grandis::validate(m), doctest::Contains("piston_mass"), grandis::invalid_parameter);
}

TEST_CASE("require_finite_results names the input whose reference value fixes the result, with the boundary") {
    // a quantity finite only for M0 g <= 1e10 (toy check): M0 = 1e12 is to blame, bound 1e10/g
    const auto check = [](const scene<double>& sc, double m0) { return m0 * sc.gravity <= 1e10 ? std::string() : std::string("M0 g"); };
    scene<double> s;
    CHECK_NOTHROW(grandis::require_finite_results(s, 0.5, check));
    try {
        grandis::require_finite_results(s, 1e12, check);
        FAIL("accepted M0 = 1e12");
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == "initial_mass");
        CHECK(e.value() == 1e12);
        CHECK(bound_in(e.valid_range()) == rel(1e10 / 9.81).epsilon(1e-5));
        CHECK(e.valid_range().find("M0 g is not a finite number") != std::string::npos);
    }
    // g = 1e30 is the input furthest from the reference (29 decades): it is named, with g <= 1e10/M0
    s.gravity = 1e30;
    try {
        grandis::require_finite_results(s, 1.0, check);
        FAIL("accepted g = 1e30");
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == "gravity");
        CHECK(bound_in(e.valid_range()) == rel(1e10).epsilon(1e-5));
        CHECK(e.valid_range().find("at most") != std::string::npos);
    }
}
