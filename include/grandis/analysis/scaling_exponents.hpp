#pragma once
// Local scaling exponents d ln Q / d ln x of any flow law with respect to any scene
// parameter, by forward-mode automatic differentiation (Boost.Math autodiff) through the
// templated components: exact to rounding, no step size to choose.

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include <boost/math/differentiation/autodiff.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/parameters.hpp>

/// \namespace grandis::analysis
/// Scaling exponents d ln f / d ln x of the theory's results (automatic differentiation).
namespace grandis::analysis {

/// A first-order forward-mode autodiff number (value and one derivative).
using dual = boost::math::differentiation::autodiff_fvar<double, 1>;

/// d ln f / d ln x at x for a scalar function f templated on its argument.
template <class F>
double log_derivative(F&& f, double x) {
    const auto xv = boost::math::differentiation::make_fvar<double, 1>(x);
    const auto y = f(xv);
    return y.derivative(1) * x / y.derivative(0);
}

/// The scene quantity an exponent is taken with respect to (the others held fixed).
enum class scene_parameter {
    silo_diameter,                    ///< D_s, piston mass fixed (so P changes)
    silo_diameter_at_fixed_pressure,  ///< D_s, piston pressure P fixed
    orifice_diameter,                 ///< D_o
    effective_orifice_diameter,       ///< D_e = D_o - k d (varied through D_o)
    grain_diameter,                   ///< d
    material_density,                 ///< rho (and so rho_b, rho_o)
    bulk_density,                     ///< rho_b (varied through rho; same exponent)
    piston_mass,                      ///< M_p
    piston_pressure,                  ///< P = g M_p / A_s at fixed D_s (same as M_p)
};

/// The parameter's short name ("Ds", "Do", "rho_b", ...), as in the JSON and CSV output.
inline std::string_view name(scene_parameter p) {
    switch (p) {
        case scene_parameter::silo_diameter: return "Ds";
        case scene_parameter::silo_diameter_at_fixed_pressure: return "Ds_at_fixed_P";
        case scene_parameter::orifice_diameter: return "Do";
        case scene_parameter::effective_orifice_diameter: return "De";
        case scene_parameter::grain_diameter: return "d";
        case scene_parameter::material_density: return "rho";
        case scene_parameter::bulk_density: return "rho_b";
        case scene_parameter::piston_mass: return "Mp";
        case scene_parameter::piston_pressure: return "P";
    }
    return "?";
}

/// d ln law(scene) / d ln x, with x the chosen parameter. law is a callable templated on
/// the scene's scalar, returning a scalar: e.g.
///   [](const auto& s) { return grandis::flow::beverloo_rate(s); }
/// Throws model_breakdown where the law is zero (no log-derivative).
template <class Law>
double scaling_exponent(const scene<double>& s, scene_parameter p, Law&& law) {
    using boost::math::differentiation::make_fvar;
    scene<dual> sd = s.cast<dual>();
    double x = 0;  // the quantity the exponent refers to
    switch (p) {
        case scene_parameter::silo_diameter:
            sd.silo.silo_diameter = make_fvar<double, 1>(s.silo.silo_diameter);
            x = s.silo.silo_diameter;
            break;
        case scene_parameter::silo_diameter_at_fixed_pressure: {
            const double pressure = piston_pressure(s);
            sd.silo.silo_diameter = make_fvar<double, 1>(s.silo.silo_diameter);
            sd = with_piston_pressure(sd, dual(pressure));
            x = s.silo.silo_diameter;
            break;
        }
        case scene_parameter::orifice_diameter:
            sd.silo.orifice_diameter = make_fvar<double, 1>(s.silo.orifice_diameter);
            x = s.silo.orifice_diameter;
            break;
        case scene_parameter::effective_orifice_diameter:
            sd.silo.orifice_diameter = make_fvar<double, 1>(s.silo.orifice_diameter);
            x = effective_orifice_diameter(s);  // dD_e/dD_o = 1
            break;
        case scene_parameter::grain_diameter:
            sd.grains.diameter = make_fvar<double, 1>(s.grains.diameter);
            x = s.grains.diameter;
            break;
        case scene_parameter::material_density:
        case scene_parameter::bulk_density:  // rho_b = rho phi: same log-derivative
            sd.grains.material_density = make_fvar<double, 1>(s.grains.material_density);
            x = s.grains.material_density;
            break;
        case scene_parameter::piston_mass:
        case scene_parameter::piston_pressure:  // P proportional to M_p at fixed D_s
            sd.piston_mass = make_fvar<double, 1>(s.piston_mass);
            x = s.piston_mass;
            break;
    }
    const dual q = law(sd);
    const double value = q.derivative(0);  // a NaN value or derivative is refused below
    if (!(std::isfinite(value) && value != 0 && std::isfinite(q.derivative(1))))
        throw model_breakdown("scaling_exponent: the law is zero at this scene (d ln Q/d " + std::string(name(p)) +
                              " undefined: zero or non-finite)");
    return q.derivative(1) * x / value;
}

} // namespace grandis::analysis
