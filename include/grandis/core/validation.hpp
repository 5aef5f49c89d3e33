#pragma once
// Validation of scenes. Every rule throws grandis::invalid_parameter naming the
// parameter (as the field is spelled in the API), its value and the valid range.
// Nothing is clamped: a scene is either valid or rejected.

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>
#include <vector>
#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/scene_parameters.hpp>

namespace grandis {

namespace detail {

inline void require_finite(std::string_view name, double v) {
    if (!std::isfinite(v)) throw invalid_parameter(name, v, "finite real numbers");
}

inline std::string with_unit(std::string range, std::string_view unit) {
    if (!unit.empty()) (range += ' ') += unit;
    return range;
}

inline void require_positive(std::string_view name, double v, std::string_view unit) {
    require_finite(name, v);
    if (!(v > 0)) throw invalid_parameter(name, v, with_unit("(0, inf)", unit));
}

inline void require_non_negative(std::string_view name, double v, std::string_view unit) {
    require_finite(name, v);
    if (!(v >= 0)) throw invalid_parameter(name, v, with_unit("[0, inf)", unit));
}

inline std::string fmt(double v) {
    std::ostringstream os;
    os.precision(6);
    os << v;
    return os.str();
}

/// One factor of a derived scale: value^power, with the value of the paper's reference
/// scene (scene<double>{}, M0 = 0.5 kg) to judge how far the input is from it.
struct scale_factor {
    std::string_view name;  ///< the parameter as spelled in the API (invalid_parameter)
    double value;
    double power;
    std::string_view unit;
};

/// The reference value of each parameter a scale can name (the paper's reference silo,
/// M0 = 0.5 kg); 1 for another name.
inline double reference_value(std::string_view name) {
    if (name == "initial_mass") return 0.5;
    double value = 1;
    const scene<double> r;
    for_each_scene_parameter(r, [&](const scene_parameter& p, double field) {
        if (p.name == name) value = field;
    });
    return value;
}

/// Requires lo <= constant prod value_i^power_i <= hi, evaluated in logarithms (it may
/// overflow where its factors do not). Otherwise throws invalid_parameter naming the factor
/// that contributes most to the excess (furthest, in decades times its power, from the
/// reference scene), with the range of that factor for which the scale fits, the other
/// factors as given: a finite bound, never the offending value's own side of it. Factors
/// equal to 0 make the scale 0: only its lower bound can fail.
inline void require_scale(std::string_view what, std::initializer_list<scale_factor> factors, double lo, double hi,
                          std::string_view scale_unit, double constant = 1) {
    double ln_scale = std::log(constant);
    for (const auto& f : factors) ln_scale += f.power * std::log(f.value);
    const bool too_big = ln_scale > std::log(hi), too_small = ln_scale < std::log(lo);
    if (!too_big && !too_small) return;
    const scale_factor* blamed = nullptr;
    double worst = -1;
    for (const auto& f : factors) {
        if (!(f.value > 0)) continue;
        // the factor's share of the excess, in e-folds: positive when it pushes the way the scale fails
        const double push = f.power * std::log(f.value / reference_value(f.name)) * (too_big ? 1 : -1);
        if (push > worst) { worst = push; blamed = &f; }
    }
    if (!blamed) blamed = factors.begin();
    const double rest = ln_scale - blamed->power * std::log(blamed->value);
    const double bound = std::exp(((too_big ? std::log(hi) : std::log(lo)) - rest) / blamed->power);
    const bool upper = (blamed->power > 0) == too_big;
    // a bound that is not a positive finite number: no value of this factor alone fits
    const bool alone = std::isfinite(bound) && bound > 0;
    std::string range = alone ? std::string(upper ? "at most " : "at least ") + fmt(bound) : std::string("none");
    if (alone && !blamed->unit.empty()) (range += ' ') += blamed->unit;
    range += " given the other parameters (";
    range += alone ? "beyond, " : "for every value of it, ";
    range += what;
    if (lo == 0 && hi >= 1e308) {
        range += " is not a finite number)";
    } else if (hi >= 1e308 || lo == 0) {
        range += hi >= 1e308 ? " is below " : " is above ";
        range += fmt(hi >= 1e308 ? lo : hi);
        if (!scale_unit.empty()) (range += ' ') += scale_unit;
        range += ")";
    } else {
        range += " is outside [" + fmt(lo) + ", " + fmt(hi) + "]";
        if (!scale_unit.empty()) (range += ' ') += scale_unit;
        range += ")";
    }
    throw invalid_parameter(blamed->name, blamed->value, range);
}

} // namespace detail

/// A positive, finite mass in the silo (kg), e.g. the initial mass M0.
template <class T>
void validate_mass(std::string_view name, const T& mass) {
    detail::require_positive(name, math::to_double(mass), "kg");
}

/// Tag of the constructors that skip validate() and validate_mass(): for a caller that
/// has checked the scene and the initial mass itself (dynamics::discharge_solver::solve
/// does, once per solve, and builds its systems with it), as std::adopt_lock says a mutex
/// is held. Passing an unchecked scene with it is undefined.
struct prevalidated_t {
    explicit prevalidated_t() = default;
};
/// The prevalidated_t tag.
inline constexpr prevalidated_t prevalidated{};

/// Checks every field of the scene; throws invalid_parameter on the first violation.
template <class T>
void validate(const scene<T>& s) {
    using detail::require_finite;
    const auto v = [](const T& x) { return math::to_double(x); };

    // Each field in its own range (core/scene_parameters.hpp), in the table's order.
    for_each_scene_parameter(s, [&](const scene_parameter& p, const T& field) {
        const double x = v(field);
        require_finite(p.name, x);
        if (!p.contains(x)) throw invalid_parameter(p.name, x, p.range_text());
    });
    const double ds = v(s.silo.silo_diameter), d0 = v(s.silo.orifice_diameter), d = v(s.grains.diameter);
    const double phi = v(s.grains.packing_fraction);
    const auto& c = s.constants;
    // The orifice lies in (k d, D_s). Where that interval is not empty the orifice is
    // named; where it is (k d >= D_s), no orifice fits: the silo is named if it is narrower
    // than the orifice, else the grains (or k, whichever is further from the reference).
    const double kd = v(c.k) * d;
    const bool orifice_fits = kd < ds;
    auto orifice_range = [&](const char* why) {
        std::string r = "(k d, silo_diameter) = (";
        r += detail::fmt(kd);
        r += ", ";
        r += detail::fmt(ds);
        r += ") m: ";
        r += why;
        return r;
    };
    if (!(d0 < ds)) {
        if (orifice_fits) throw invalid_parameter("orifice_diameter", d0, orifice_range("the orifice must be smaller than the silo"));
        std::string r = "(orifice_diameter, inf) = (";
        r += detail::fmt(d0);
        r += ", inf) m: the silo must be wider than the orifice";
        throw invalid_parameter("silo_diameter", ds, r);
    }
    const double de = d0 - kd;
    if (!(de > 0)) {
        if (orifice_fits) throw invalid_parameter("orifice_diameter", d0, orifice_range("no effective orifice D_o - k d > 0"));
        const double k = v(c.k);
        const bool blame_k = std::abs(std::log(k / detail::reference_value("k"))) >
                             std::abs(std::log(d / detail::reference_value("grain_diameter")));
        std::string r = blame_k ? "[0, orifice_diameter / grain_diameter) = [0, " : "(0, orifice_diameter / k) = (0, ";
        r += detail::fmt(blame_k ? d0 / d : d0 / k);
        r += blame_k ? ")" : ") m";
        r += ": no effective orifice D_o - k d > 0 (k d is not below the silo's diameter either)";
        if (blame_k) throw invalid_parameter("k", k, r);
        throw invalid_parameter("grain_diameter", d, r);
    }
    // Inputs finite one by one can still overflow together (D_s = 1e308 m): the model's
    // derived scales must be finite too. Each names the input furthest from the reference.
    using detail::require_scale;
    const double max = std::numeric_limits<double>::max();
    require_scale("D_s^2", {{"silo_diameter", ds, 2, "m"}}, 0, max, "m^2");
    const double rho = v(s.grains.material_density), g = v(s.gravity), mp = v(s.piston_mass);
    if (mp > 0)
        require_scale("the piston pressure g M_p / A_s",
                      {{"gravity", g, 1, "m/s^2"}, {"piston_mass", mp, 1, "kg"}, {"silo_diameter", ds, -2, "m"}}, 0,
                      max * 0.7853981633974483, "Pa");
    require_scale("the stress scale rho phi g D_s",
                  {{"material_density", rho, 1, "kg/m^3"}, {"packing_fraction", phi, 1, ""}, {"gravity", g, 1, "m/s^2"},
                   {"silo_diameter", ds, 1, "m"}},
                  0, max, "Pa");
    require_scale("the flow-rate scale rho phi sqrt(g) D_s^{5/2}",
                  {{"material_density", rho, 1, "kg/m^3"}, {"packing_fraction", phi, 1, ""}, {"gravity", g, 0.5, "m/s^2"},
                   {"silo_diameter", ds, 2.5, "m"}},
                  0, max, "kg/s");
}

/// validate(s) and validate_mass("initial_mass", initial_mass), then s itself: for a
/// constructor that checks its scene before it builds from it.
template <class T>
const scene<T>& checked_scene(const scene<T>& s, const T& initial_mass) {
    validate(s);
    validate_mass("initial_mass", initial_mass);
    return s;
}

/// The quantities a caller evaluates for a scene and an initial mass M0 (kg): returns the
/// name of the first that is not a finite number, or an empty string when all are.
using finiteness_check = std::function<std::string(const scene<double>&, double initial_mass)>;

/// The field of a scene named `name` (a scene_parameter's API name), or nullptr.
inline double* scene_field(scene<double>& s, std::string_view name) {
    double* out = nullptr;
    for_each_scene_parameter(s, [&](const scene_parameter& p, double& field) {
        if (p.name == name) out = &field;
    });
    return out;
}

/// An input require_finite_results can name: a parameter of the theory, or M0.
struct scene_input {
    std::string_view name;  ///< as spelled in the API (invalid_parameter)
    std::string_view unit;  ///< its SI unit, for the message ("" for a number)
    /// The input in a scene (or M0).
    [[nodiscard]] double& field(scene<double>& s, double& initial_mass) const {
        return name == "initial_mass" ? initial_mass : *scene_field(s, name);
    }
};

/// Every input require_finite_results can name: the theory's parameters
/// (core/scene_parameters.hpp) and M0, after the piston mass.
inline const std::vector<scene_input>& scene_inputs() {
    static const std::vector<scene_input> inputs = [] {
        std::vector<scene_input> v;
        for (const auto& p : scene_parameters) {
            if (!(p.use & used_by_theory)) continue;
            v.push_back({p.name, p.unit == "1" ? std::string_view() : p.unit});
            if (p.name == "piston_mass") v.push_back({"initial_mass", "kg"});
        }
        return v;
    }();
    return inputs;
}

/// Requires every quantity `check` evaluates to be a finite number. Each input is finite
/// on its own; together they can overflow or underflow (D_s^2, g M0 / A_s, 1/(B tan phi)).
/// Where a quantity is not finite, the input to blame is the one furthest (in decades)
/// from the paper's reference scene whose reference value alone makes every quantity
/// finite; its valid range, given the other inputs, is its value where the quantities stop
/// being finite, found by bisection in log space between the reference and the given
/// value (to 1e-6 relative). Throws invalid_parameter naming it, its value and that range.
/// Scenes that validate() rejects, or on which `check` throws, count as not finite inside
/// the search; at the given scene exceptions of `check` propagate unchanged.
inline void require_finite_results(const scene<double>& s, double initial_mass, const finiteness_check& check) {
    const std::string failed = check(s, initial_mass);
    if (failed.empty()) return;
    const auto passes = [&](const scene<double>& sc, double m) {
        try {
            validate(sc);
            validate_mass("initial_mass", m);
            return check(sc, m).empty();
        } catch (const std::exception&) {
            return false;
        }
    };
    std::vector<std::pair<double, const scene_input*>> order;  // decades from the reference
    for (const auto& in : scene_inputs()) {
        scene<double> sc = s;
        double m = initial_mass;
        const double v = in.field(sc, m);
        if (!(v > 0)) continue;  // zero (free discharge, no cone, ...) is not scaled
        order.emplace_back(std::abs(std::log10(v / detail::reference_value(in.name))), &in);
    }
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (const auto& [decades, in] : order) {
        scene<double> sc = s;
        double m = initial_mass;
        double& field = in->field(sc, m);
        const double value = field, reference = detail::reference_value(in->name);
        field = reference;
        if (!passes(sc, m)) continue;
        double good = std::log(reference), bad = std::log(value);
        for (int i = 0; i < 80 && std::abs(bad - good) > 1e-6; ++i) {
            const double mid = 0.5 * (good + bad);
            field = std::exp(mid);
            (passes(sc, m) ? good : bad) = mid;
        }
        std::string range = std::string(value > reference ? "at most " : "at least ") + detail::fmt(std::exp(good));
        if (!in->unit.empty()) (range += ' ') += in->unit;
        range += " given the other parameters (beyond, " + failed + " is not a finite number)";
        throw invalid_parameter(in->name, value, range);
    }
    const auto* in = order.empty() ? &scene_inputs().front() : order.front().second;
    scene<double> sc = s;
    double m = initial_mass;
    throw invalid_parameter(in->name, in->field(sc, m),
                            "values for which " + failed + " is a finite number (no single input at its reference value gives one)");
}

} // namespace grandis
