// Every validation rule throws invalid_parameter naming the parameter, its value and
// the valid range.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include <grandis/core/validation.hpp>

using grandis::scene;

namespace {

// Applies `mutate` to the reference scene and checks that validation names `parameter`.
void check_rejected(const std::function<void(scene<double>&)>& mutate, const std::string& parameter,
                    const std::string& range_fragment = "") {
    scene<double> s;
    mutate(s);
    try {
        grandis::validate(s);
        FAIL("accepted an invalid " << parameter);
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == parameter);
        const std::string what = e.what();
        CHECK(what.find(parameter) != std::string::npos);
        CHECK(what.find("valid range") != std::string::npos);
        if (!range_fragment.empty()) CHECK(what.find(range_fragment) != std::string::npos);
    }
}

const double not_a_number = std::numeric_limits<double>::quiet_NaN();
const double infinity = std::numeric_limits<double>::infinity();

}  // namespace

TEST_CASE("the reference scene is valid") {
    CHECK_NOTHROW(grandis::validate(scene<double>{}));
    scene<double> free;
    free.piston_mass = 0;  // free discharge is valid
    CHECK_NOTHROW(grandis::validate(free));
}

TEST_CASE("lengths must be positive and finite") {
    for (double bad : {0.0, -0.01, not_a_number, infinity}) {
        check_rejected([&](auto& s) { s.silo.silo_diameter = bad; }, "silo_diameter");
        check_rejected([&](auto& s) { s.silo.orifice_diameter = bad; }, "orifice_diameter");
        check_rejected([&](auto& s) { s.grains.diameter = bad; }, "grain_diameter");
    }
}

TEST_CASE("masses and densities must be positive (piston: non-negative) and finite") {
    for (double bad : {0.0, -1.0, not_a_number, infinity}) check_rejected([&](auto& s) { s.grains.material_density = bad; }, "material_density");
    for (double bad : {-1e-9, not_a_number, infinity}) check_rejected([&](auto& s) { s.piston_mass = bad; }, "piston_mass");
    for (double bad : {0.0, -1.0, not_a_number, infinity}) {
        CHECK_THROWS_WITH_AS(grandis::validate_mass("initial_mass", bad), doctest::Contains("initial_mass"),
                             grandis::invalid_parameter);
    }
    check_rejected([&](auto& s) { s.gravity = 0; }, "gravity");
}

TEST_CASE("the orifice must be smaller than the silo and larger than k d") {
    check_rejected([](auto& s) { s.silo.orifice_diameter = s.silo.silo_diameter; }, "orifice_diameter", "smaller than the silo");
    check_rejected([](auto& s) { s.silo.orifice_diameter = 0.05; }, "orifice_diameter", "smaller than the silo");
    // k d = 1.72 mm: an orifice of 1.72 mm or less has no effective orifice
    check_rejected([](auto& s) { s.silo.orifice_diameter = 0.00172; }, "orifice_diameter", "effective orifice");
    check_rejected([](auto& s) { s.silo.orifice_diameter = 0.0015; }, "orifice_diameter", "effective orifice");
    scene<double> ok;
    ok.silo.orifice_diameter = 0.00173;
    CHECK_NOTHROW(grandis::validate(ok));
}

TEST_CASE("packing fraction in (0, 0.74]") {
    for (double bad : {0.0, -0.1, 0.7401, 1.0}) check_rejected([&](auto& s) { s.grains.packing_fraction = bad; }, "packing_fraction", "(0, 0.74]");
    for (double bad : {not_a_number, infinity}) check_rejected([&](auto& s) { s.grains.packing_fraction = bad; }, "packing_fraction", "finite");
    scene<double> ok;
    ok.grains.packing_fraction = 0.74;
    CHECK_NOTHROW(grandis::validate(ok));
}

TEST_CASE("friction coefficients are non-negative") {
    check_rejected([](auto& s) { s.grains.friction = -0.1; }, "friction");
    check_rejected([](auto& s) { s.grains.wall_friction = -0.1; }, "wall_friction");
    check_rejected([](auto& s) { s.constants.mu_o = -0.1; }, "mu_o");
    check_rejected([](auto& s) { s.grains.friction = not_a_number; }, "friction");
    scene<double> ok;
    ok.grains.friction = 0;
    ok.grains.wall_friction = 0;
    CHECK_NOTHROW(grandis::validate(ok));
}

TEST_CASE("restitution in (0, 1] and Poisson ratio in (-1, 0.5)") {
    for (double bad : {0.0, -0.5, 1.0000001}) check_rejected([&](auto& s) { s.grains.restitution = bad; }, "restitution", "(0, 1]");
    for (double bad : {-1.0, 0.5, 0.7}) check_rejected([&](auto& s) { s.grains.poisson_ratio = bad; }, "poisson_ratio", "(-1, 0.5)");
    scene<double> ok;
    ok.grains.restitution = 1;
    ok.grains.poisson_ratio = -0.99;
    CHECK_NOTHROW(grandis::validate(ok));
}

TEST_CASE("NaN or infinity anywhere is rejected") {
    using M = std::function<void(scene<double>&, double)>;
    const std::pair<const char*, M> fields[] = {
        {"young_modulus", [](auto& s, double v) { s.grains.young_modulus = v; }},
        {"silo_diameter", [](auto& s, double v) { s.silo.silo_diameter = v; }},
        {"orifice_diameter", [](auto& s, double v) { s.silo.orifice_diameter = v; }},
        {"grain_diameter", [](auto& s, double v) { s.grains.diameter = v; }},
        {"material_density", [](auto& s, double v) { s.grains.material_density = v; }},
        {"packing_fraction", [](auto& s, double v) { s.grains.packing_fraction = v; }},
        {"friction", [](auto& s, double v) { s.grains.friction = v; }},
        {"wall_friction", [](auto& s, double v) { s.grains.wall_friction = v; }},
        {"poisson_ratio", [](auto& s, double v) { s.grains.poisson_ratio = v; }},
        {"restitution", [](auto& s, double v) { s.grains.restitution = v; }},
        {"piston_mass", [](auto& s, double v) { s.piston_mass = v; }},
        {"mu_o", [](auto& s, double v) { s.constants.mu_o = v; }},
        {"k", [](auto& s, double v) { s.constants.k = v; }},
        {"beta", [](auto& s, double v) { s.constants.beta = v; }},
        {"alpha", [](auto& s, double v) { s.constants.alpha = v; }},
        {"gamma", [](auto& s, double v) { s.constants.gamma = v; }},
        {"tan_delta", [](auto& s, double v) { s.constants.tan_delta = v; }},
        {"beverloo_C", [](auto& s, double v) { s.constants.beverloo_C = v; }},
        {"chi", [](auto& s, double v) { s.constants.chi = v; }},
        {"outlet_density_ratio", [](auto& s, double v) { s.constants.outlet_density_ratio = v; }},
        {"gravity", [](auto& s, double v) { s.gravity = v; }},
    };
    for (const auto& [name, set] : fields)
        for (double bad : {not_a_number, infinity, -infinity}) check_rejected([&](auto& s) { set(s, bad); }, name, "finite");
}

TEST_CASE("calibration constants: signs and ranges") {
    check_rejected([](auto& s) { s.grains.young_modulus = 0; }, "young_modulus", "(0, inf) Pa");
    check_rejected([](auto& s) { s.grains.young_modulus = -7e7; }, "young_modulus", "(0, inf) Pa");
    check_rejected([](auto& s) { s.constants.k = -0.1; }, "k", "[0, inf)");
    check_rejected([](auto& s) { s.constants.beta = -0.1; }, "beta", "[0, inf)");
    check_rejected([](auto& s) { s.constants.alpha = -1; }, "alpha", "[0, inf)");
    check_rejected([](auto& s) { s.constants.gamma = -1; }, "gamma", "[0, inf)");
    check_rejected([](auto& s) { s.constants.tan_delta = 0; }, "tan_delta", "(0, inf)");
    check_rejected([](auto& s) { s.constants.beverloo_C = 0; }, "beverloo_C", "(0, inf)");
    check_rejected([](auto& s) { s.constants.chi = -0.25; }, "chi", "(0, inf)");
    check_rejected([](auto& s) { s.constants.outlet_density_ratio = 0; }, "outlet_density_ratio", "(0, 1]");
    check_rejected([](auto& s) { s.constants.outlet_density_ratio = 1.5; }, "outlet_density_ratio", "(0, 1]");
    check_rejected([](auto& s) { s.gravity = -9.81; }, "gravity", "(0, inf) m/s^2");
}

TEST_CASE("inputs finite one by one but overflowing together are rejected") {
    check_rejected([](auto& s) { s.silo.silo_diameter = 1e308; s.silo.orifice_diameter = 1e307; }, "silo_diameter", "finite");
    check_rejected([](auto& s) { s.piston_mass = 1e308; s.silo.silo_diameter = 1e-3; s.silo.orifice_diameter = 5e-4; s.grains.diameter = 1e-5; }, "piston_mass", "finite");
}

TEST_CASE("a dimensionless range has no trailing unit") {
    scene<double> s;
    s.constants.k = -1;
    try {
        grandis::validate(s);
        FAIL("accepted k < 0");
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.valid_range() == "[0, inf)");
    }
}

TEST_CASE("the message carries the value") {
    scene<double> s;
    s.grains.packing_fraction = 0.8;
    CHECK_THROWS_WITH(grandis::validate(s), doctest::Contains("packing_fraction = 0.8"));
}
