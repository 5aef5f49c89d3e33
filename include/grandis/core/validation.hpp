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

/// The reference value of each parameter a scale can name (the paper's reference silo).
inline double reference_value(std::string_view name) {
    const scene<double> r;
    if (name == "silo_diameter") return r.silo.silo_diameter;
    if (name == "orifice_diameter") return r.silo.orifice_diameter;
    if (name == "grain_diameter") return r.grains.diameter;
    if (name == "material_density") return r.grains.material_density;
    if (name == "packing_fraction") return r.grains.packing_fraction;
    if (name == "wall_friction") return r.grains.wall_friction;
    if (name == "piston_mass") return r.piston_mass;
    if (name == "initial_mass") return 0.5;
    if (name == "gravity") return r.gravity;
    if (name == "k") return r.constants.k;
    if (name == "beta") return r.constants.beta;
    if (name == "mu_o") return r.constants.mu_o;
    if (name == "alpha") return r.constants.alpha;
    if (name == "gamma") return r.constants.gamma;
    if (name == "tan_delta") return r.constants.tan_delta;
    if (name == "beverloo_C") return r.constants.beverloo_C;
    if (name == "chi") return r.constants.chi;
    if (name == "outlet_density_ratio") return r.constants.outlet_density_ratio;
    return 1;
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
    using detail::require_non_negative;
    using detail::require_positive;
    const auto v = [](const T& x) { return math::to_double(x); };

    const double ds = v(s.silo.silo_diameter), d0 = v(s.silo.orifice_diameter), d = v(s.grains.diameter);
    require_positive("silo_diameter", ds, "m");
    require_positive("orifice_diameter", d0, "m");
    require_positive("grain_diameter", d, "m");

    require_positive("material_density", v(s.grains.material_density), "kg/m^3");
    const double phi = v(s.grains.packing_fraction);
    require_finite("packing_fraction", phi);
    if (!(phi > 0 && phi <= 0.74)) throw invalid_parameter("packing_fraction", phi, "(0, 0.74]");

    require_non_negative("friction", v(s.grains.friction), "");
    require_non_negative("wall_friction", v(s.grains.wall_friction), "");
    require_positive("young_modulus", v(s.grains.young_modulus), "Pa");
    const double nu = v(s.grains.poisson_ratio);
    require_finite("poisson_ratio", nu);
    if (!(nu > -1 && nu < 0.5)) throw invalid_parameter("poisson_ratio", nu, "(-1, 0.5)");
    const double e = v(s.grains.restitution);
    require_finite("restitution", e);
    if (!(e > 0 && e <= 1)) throw invalid_parameter("restitution", e, "(0, 1]");

    require_non_negative("piston_mass", v(s.piston_mass), "kg");
    require_positive("gravity", v(s.gravity), "m/s^2");

    const auto& c = s.constants;
    require_non_negative("k", v(c.k), "");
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
    require_non_negative("beta", v(c.beta), "");
    require_non_negative("mu_o", v(c.mu_o), "");
    require_non_negative("alpha", v(c.alpha), "");
    require_non_negative("gamma", v(c.gamma), "");
    require_positive("tan_delta", v(c.tan_delta), "");
    require_positive("beverloo_C", v(c.beverloo_C), "");
    require_positive("chi", v(c.chi), "");
    const double ro = v(c.outlet_density_ratio);
    require_finite("outlet_density_ratio", ro);
    if (!(ro > 0 && ro <= 1)) throw invalid_parameter("outlet_density_ratio", ro, "(0, 1]");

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

/// The inputs require_finite_results can name: every positive parameter of a scene and M0.
struct scene_input {
    std::string_view name;  ///< as spelled in the API (invalid_parameter)
    std::string_view unit;  ///< its SI unit, for the message
    double& (*field)(scene<double>&, double& initial_mass);  ///< the input in a scene (or M0)
};

/// Every input require_finite_results can name, with its unit and where it sits in a scene.
inline const std::vector<scene_input>& scene_inputs() {
    using S = scene<double>;
    static const std::vector<scene_input> inputs = {
        {"silo_diameter", "m", [](S& s, double&) -> double& { return s.silo.silo_diameter; }},
        {"orifice_diameter", "m", [](S& s, double&) -> double& { return s.silo.orifice_diameter; }},
        {"grain_diameter", "m", [](S& s, double&) -> double& { return s.grains.diameter; }},
        {"material_density", "kg/m^3", [](S& s, double&) -> double& { return s.grains.material_density; }},
        {"packing_fraction", "", [](S& s, double&) -> double& { return s.grains.packing_fraction; }},
        {"wall_friction", "", [](S& s, double&) -> double& { return s.grains.wall_friction; }},
        {"piston_mass", "kg", [](S& s, double&) -> double& { return s.piston_mass; }},
        {"initial_mass", "kg", [](S&, double& m) -> double& { return m; }},
        {"gravity", "m/s^2", [](S& s, double&) -> double& { return s.gravity; }},
        {"k", "", [](S& s, double&) -> double& { return s.constants.k; }},
        {"beta", "", [](S& s, double&) -> double& { return s.constants.beta; }},
        {"mu_o", "", [](S& s, double&) -> double& { return s.constants.mu_o; }},
        {"alpha", "", [](S& s, double&) -> double& { return s.constants.alpha; }},
        {"gamma", "", [](S& s, double&) -> double& { return s.constants.gamma; }},
        {"tan_delta", "", [](S& s, double&) -> double& { return s.constants.tan_delta; }},
        {"beverloo_C", "", [](S& s, double&) -> double& { return s.constants.beverloo_C; }},
        {"chi", "", [](S& s, double&) -> double& { return s.constants.chi; }},
        {"outlet_density_ratio", "", [](S& s, double&) -> double& { return s.constants.outlet_density_ratio; }},
    };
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
