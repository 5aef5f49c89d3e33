// The scene's parameter table (core/scene_parameters.hpp) against the scene it describes:
// it covers every field once (the scene holds nothing else), names, flags and keys are
// unique, validate() refuses a value outside each field's range naming the field and
// printing the table's range and accepts its closed ends, and the physical fields are the
// DEM checkpoint's, in its order (a restart compares them one by one).
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/scene_parameters.hpp>
#include <grandis/core/validation.hpp>

using namespace grandis;

// Every field of a scene is a double in the table: a field added to scene<double> without its
// table entry changes the size.
static_assert(sizeof(scene<double>) == scene_parameters.size() * sizeof(double));

TEST_CASE("the table covers every field of the scene once, with unique names, flags and keys") {
    scene<double> s;
    std::set<const double*> seen;
    std::size_t visits = 0;
    for_each_scene_parameter(s, [&](const scene_parameter& p, double& field) {
        CHECK(&p == &scene_parameters[visits]);  // in the table's order
        seen.insert(&field);
        ++visits;
    });
    CHECK(visits == scene_parameters.size());
    CHECK(seen.size() == scene_parameters.size());  // no field twice
    std::set<std::string_view> names, flags, keys;
    for (const auto& p : scene_parameters) {
        names.insert(p.name);
        flags.insert(p.flag);
        keys.insert(p.key);
        CHECK(find_scene_parameter(p.name) == &p);
        CHECK(p.use != 0);
        CHECK(!p.description.empty());
    }
    CHECK(names.size() == scene_parameters.size());
    CHECK(flags.size() == scene_parameters.size());
    CHECK(keys.size() == scene_parameters.size());
    CHECK(find_scene_parameter("colour") == nullptr);
}

TEST_CASE("validate() refuses a value outside each field's range, naming it with the table's range") {
    const scene<double> reference;
    validate(reference);
    for (const auto& p : scene_parameters) {
        CAPTURE(std::string(p.name));
        const double bad_low = p.lower_closed ? p.lower - 1 : p.lower;
        std::vector<double> bad{bad_low, std::nan(""), INFINITY};
        if (std::isfinite(p.upper)) bad.push_back(p.upper_closed ? p.upper + 0.5 : p.upper);
        for (double v : bad) {
            scene<double> s = reference;
            *scene_field(s, p.name) = v;
            CAPTURE(v);
            try {
                validate(s);
                FAIL("accepted");
            } catch (const invalid_parameter& e) {
                CHECK(e.parameter() == p.name);
                if (std::isfinite(v)) CHECK(e.valid_range() == p.range_text());
                else CHECK(e.valid_range() == "finite real numbers");
            }
        }
        // the closed ends belong to the range (where the rules between fields allow them)
        for (double end : {p.lower, p.upper}) {
            if (!std::isfinite(end) || !(end == p.lower ? p.lower_closed : p.upper_closed)) continue;
            scene<double> s = reference;
            *scene_field(s, p.name) = end;
            CHECK_NOTHROW(validate(s));
            CHECK(p.contains(end));
        }
    }
}

TEST_CASE("the range text of the table's kinds of range") {
    CHECK(find_scene_parameter("silo_diameter")->range_text() == "(0, inf) m");
    CHECK(find_scene_parameter("piston_mass")->range_text() == "[0, inf) kg");
    CHECK(find_scene_parameter("packing_fraction")->range_text() == "(0, 0.74]");
    CHECK(find_scene_parameter("poisson_ratio")->range_text() == "(-1, 0.5)");
    CHECK(find_scene_parameter("material_density")->key_with_unit() == "rho_kg_per_m3");
    CHECK(find_scene_parameter("beta")->description_text() == "orifice correction beta of Eq. (35) [eq-walters2]");
}

TEST_CASE("the physical fields are the DEM checkpoint's scene fields, in its order") {
    // the order dem/checkpoint.hpp writes them: a change would refuse restarts from older checkpoints
    const std::vector<std::string_view> checkpoint = {"silo_diameter", "orifice_diameter", "grain_diameter",
                                                      "material_density", "packing_fraction", "friction",
                                                      "wall_friction", "young_modulus", "poisson_ratio",
                                                      "restitution", "piston_mass", "gravity"};
    std::vector<std::string_view> physical_fields;
    for (const auto& p : scene_parameters)
        if (p.use & physical) physical_fields.push_back(p.name);
    CHECK(physical_fields == checkpoint);
}
