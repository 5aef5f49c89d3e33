#pragma once
// The scene's parameters, listed once: for each field of grandis::scene its API name (the
// name invalid_parameter reports and Python's keyword), its command-line flag, its JSON
// key, its unit, its own valid range and what it is. Validation (core/validation.hpp), the
// grandis program's flags and messages (apps/grandis), the DEM checkpoint's scene fields
// (dem/checkpoint.hpp), the study file's keys (study/study_file.hpp) and the Python
// module's Scene keywords are generated from this table; rules between fields (the orifice
// inside the silo, derived scales that overflow) stay in validate().

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>

#include <grandis/core/equations.hpp>
#include <grandis/core/parameters.hpp>

namespace grandis {

/// Which models read a parameter (a bit set).
enum parameter_use : unsigned {
    used_by_theory = 1u,  ///< the closed forms and the dynamics (grandis predict, discharge)
    used_by_dem = 2u,     ///< the DEM kernel (grandis dem, liggghts, study files)
    physical = 4u,        ///< a property of the silo, the grains or the piston (not a model constant)
};

/// One field of grandis::scene.
struct scene_parameter {
    std::string_view name;         ///< API name: invalid_parameter's parameter() and Python's keyword
    std::string_view flag;         ///< the grandis program's flag, without "--"
    std::string_view key;          ///< JSON key and study-file key
    std::string_view unit;         ///< SI unit; "1" for a number
    std::string_view unit_suffix;  ///< "_m", "_kg_per_m3", ... for keys that carry the unit ("" for a number)
    double lower;                  ///< the lower end of the field's own range
    bool lower_closed;             ///< whether the range holds its lower end ("[") or not ("(")
    double upper;                  ///< the upper end (infinity: none)
    bool upper_closed;             ///< whether the range holds its upper end ("]") or not (")")
    unsigned use;                  ///< parameter_use bits
    std::string_view description;  ///< what it is, with its symbol; equations as "Eq. (LABEL)"

    /// The description with each "Eq. (LABEL)" as the paper prints it ("Eq. (35) [eq-walters2]").
    [[nodiscard]] std::string description_text() const {
        std::string out;
        std::string_view rest = description;
        for (auto at = rest.find("Eq. ("); at != std::string_view::npos; at = rest.find("Eq. (")) {
            const auto close = rest.find(')', at);
            if (close == std::string_view::npos) break;
            out += rest.substr(0, at);
            out += equation_ref(rest.substr(at + 5, close - at - 5));
            rest.remove_prefix(close + 1);
        }
        out += rest;
        return out;
    }

    /// The range as it is printed in messages: "(0, inf) m", "(0, 0.74]", "[0, inf)".
    [[nodiscard]] std::string range_text() const {
        std::string r(1, lower_closed ? '[' : '(');
        r += number_text(lower);
        r += ", ";
        r += number_text(upper);
        r += upper_closed ? ']' : ')';
        if (unit != "1") {
            r += ' ';
            r += unit;
        }
        return r;
    }
    /// Whether v lies in the range (false for NaN).
    [[nodiscard]] bool contains(double v) const {
        return (lower_closed ? v >= lower : v > lower) && (upper_closed ? v <= upper : v < upper);
    }
    /// The key with its unit: "Ds_m", "rho_kg_per_m3", "nu".
    [[nodiscard]] std::string key_with_unit() const {
        std::string k(key);
        k += unit_suffix;
        return k;
    }

private:
    static std::string number_text(double v) {
        if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
        std::string t = std::to_string(v);  // the bounds are short decimals: 0, 0.74, -1, 0.5, 1
        t.erase(t.find_last_not_of('0') + 1);
        if (!t.empty() && t.back() == '.') t.pop_back();
        return t;
    }
};

// The table, one line per field of grandis::scene, in the order of the DEM checkpoint's
// scene fields (which a restart compares): X(name, member, flag, key, unit, unit_suffix,
// lower, lower_closed, upper, upper_closed, use, description).
// NOLINTBEGIN
#define GRANDIS_SCENE_PARAMETERS(X)                                                                                     \
    X(silo_diameter, silo.silo_diameter, "Ds", "Ds", "m", "_m", 0, false, inf, false, all, "silo diameter D_s")          \
    X(orifice_diameter, silo.orifice_diameter, "Do", "Do", "m", "_m", 0, false, inf, false, all, "orifice diameter D_o")  \
    X(grain_diameter, grains.diameter, "d", "d", "m", "_m", 0, false, inf, false, all, "mean grain diameter d")           \
    X(material_density, grains.material_density, "rho", "rho", "kg/m^3", "_kg_per_m3", 0, false, inf, false, all,        \
      "grain material density rho")                                                                                     \
    X(packing_fraction, grains.packing_fraction, "packing-fraction", "packing_fraction", "1", "", 0, false, 0.74, true,  \
      theory_physical, "packing fraction phi (rho_b = rho phi)")                                                        \
    X(friction, grains.friction, "mu", "mu", "1", "", 0, true, inf, false, dem_physical,                                 \
      "particle-particle Coulomb friction mu")                                                                          \
    X(wall_friction, grains.wall_friction, "mu-wall", "mu_wall", "1", "", 0, true, inf, false, all,                      \
      "particle-wall Coulomb friction mu_wall (side wall, base, piston; tan(phi) by Jenike's rule)")                    \
    X(young_modulus, grains.young_modulus, "Y", "Y", "Pa", "_Pa", 0, false, inf, false, dem_physical, "Young modulus Y")   \
    X(poisson_ratio, grains.poisson_ratio, "nu", "nu", "1", "", -1, false, 0.5, false, dem_physical, "Poisson ratio nu")   \
    X(restitution, grains.restitution, "e", "e", "1", "", 0, false, 1, true, dem_physical, "restitution coefficient e")    \
    X(piston_mass, piston_mass, "Mp", "Mp", "kg", "_kg", 0, true, inf, false, all, "piston mass M_p (0: free discharge)")  \
    X(gravity, gravity, "g", "g", "m/s^2", "_m_per_s2", 0, false, inf, false, all, "gravity g")                          \
    X(k, constants.k, "k", "k", "1", "", 0, true, inf, false, theory, "Beverloo constant k (D_e = D_o - k d)")           \
    X(beta, constants.beta, "beta", "beta", "1", "", 0, true, inf, false, theory,                                        \
      "orifice correction beta of Eq. (eq-walters2)")                                                              \
    X(mu_o, constants.mu_o, "mu-o", "mu_o", "1", "", 0, true, inf, false, theory, "quasistatic effective friction mu_o") \
    X(alpha, constants.alpha, "alpha", "alpha", "1", "", 0, true, inf, false, theory,                                    \
      "stagnant-cone constant alpha (the convention of Eq. (wd))")                                                 \
    X(gamma, constants.gamma, "gamma", "gamma", "1", "", 0, true, inf, false, theory,                                    \
      "piston slip factor gamma of Eq. (eq:wd3)")                                                                  \
    X(tan_delta, constants.tan_delta, "tan-delta", "tan_delta", "1", "", 0, false, inf, false, theory,                   \
      "tan(delta), internal friction of the Walters model")                                                             \
    X(beverloo_C, constants.beverloo_C, "C", "C", "1", "", 0, false, inf, false, theory, "Beverloo constant C")           \
    X(chi, constants.chi, "chi", "chi", "1", "", 0, false, inf, false, theory,                                           \
      "prefactor chi of the empirical final rate, Eq. (eq:scaling)")                                               \
    X(outlet_density_ratio, constants.outlet_density_ratio, "outlet-density-ratio", "outlet_density_ratio", "1", "", 0,  \
      false, 1, true, theory, "rho_o / rho_b, the bulk density at the orifice over that in the silo")
// NOLINTEND

namespace detail {
inline constexpr double inf = std::numeric_limits<double>::infinity();
inline constexpr unsigned theory = used_by_theory;
inline constexpr unsigned all = used_by_theory | used_by_dem | physical;
inline constexpr unsigned theory_physical = used_by_theory | physical;
inline constexpr unsigned dem_physical = used_by_dem | physical;
#define GRANDIS_SCENE_PARAMETER_ENTRY(name, member, flag, key, unit, suffix, lo, lo_c, hi, hi_c, use, text) \
    scene_parameter{#name, flag, key, unit, suffix, lo, lo_c, hi, hi_c, use, text},
inline constexpr std::array scene_parameter_table{GRANDIS_SCENE_PARAMETERS(GRANDIS_SCENE_PARAMETER_ENTRY)};
#undef GRANDIS_SCENE_PARAMETER_ENTRY
}  // namespace detail

/// Every field of grandis::scene, in the table's order.
inline constexpr const auto& scene_parameters = detail::scene_parameter_table;

/// The parameter of an API name ("silo_diameter"), or nullptr.
[[nodiscard]] inline const scene_parameter* find_scene_parameter(std::string_view name) {
    for (const auto& p : scene_parameters)
        if (p.name == name) return &p;
    return nullptr;
}

/// Calls f(parameter, field) for every field of s (a scene<T>, const or not), in the
/// table's order: the one place that ties a table entry to its member.
template <class Scene, class F>
void for_each_scene_parameter(Scene& s, F&& f) {
    std::size_t i = 0;
#define GRANDIS_SCENE_PARAMETER_VISIT(name, member, ...) f(scene_parameters[i++], s.member);
    GRANDIS_SCENE_PARAMETERS(GRANDIS_SCENE_PARAMETER_VISIT)
#undef GRANDIS_SCENE_PARAMETER_VISIT
}

}  // namespace grandis
