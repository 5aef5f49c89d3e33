#pragma once
// Validation of scenes. Every rule throws grandis::invalid_parameter naming the
// parameter (as the field is spelled in the API), its value and the valid range.
// Nothing is clamped: a scene is either valid or rejected.

#include <cmath>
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

} // namespace detail

/// A positive, finite mass in the silo (kg), e.g. the initial mass M0.
template <class T>
void validate_mass(std::string_view name, const T& mass) {
    detail::require_positive(name, math::to_double(mass), "kg");
}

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
    if (!(d0 < ds))
        throw invalid_parameter("orifice_diameter", d0,
                                "(k d, silo_diameter) = (" + detail::fmt(v(c.k) * d) + ", " + detail::fmt(ds) +
                                    ") m: the orifice must be smaller than the silo");
    const double de = d0 - v(c.k) * d;
    if (!(de > 0))
        throw invalid_parameter("orifice_diameter", d0,
                                "(k d, silo_diameter) = (" + detail::fmt(v(c.k) * d) + ", " + detail::fmt(ds) +
                                    ") m: no effective orifice D_o - k d > 0");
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
    // derived scales must be finite too.
    const double area = 0.7853981633974483 * ds * ds;
    if (!std::isfinite(area)) throw invalid_parameter("silo_diameter", ds, "values whose cross-section pi D_s^2/4 is finite");
    const double rho_b = v(s.grains.material_density) * phi;
    const double pressure = v(s.gravity) * v(s.piston_mass) / area;
    if (!std::isfinite(pressure)) throw invalid_parameter("piston_mass", v(s.piston_mass), "values whose pressure g M_p / A_s is finite");
    const double rate_scale = rho_b * std::sqrt(v(s.gravity)) * ds * ds * std::sqrt(ds);
    if (!std::isfinite(rate_scale) || !std::isfinite(rho_b * v(s.gravity) * ds))
        throw invalid_parameter("material_density", v(s.grains.material_density),
                                "values whose stress and flow-rate scales rho_b g D_s, rho_b sqrt(g) D_s^{5/2} are finite");
}

} // namespace grandis
