#pragma once
// Janssen's model of a static column: the wall carries part of the weight through
// friction, so the vertical stress saturates with depth. Used to check the base
// pressure of a filled (not discharging) silo, e.g. in the DEM kernel.

#include <cmath>

#include <grandis/core/math.hpp>

namespace grandis::stress {

/// Inputs of Janssen's model. K is the redirection coefficient sigma_rr/sigma_zz and
/// wall_friction the (fully mobilised) wall friction coefficient.
template <class T = double>
struct janssen_parameters {
    T bulk_density;    ///< rho_b (kg/m^3)
    T silo_diameter;   ///< D_s (m)
    T K;               ///< sigma_rr / sigma_zz (dimensionless)
    T wall_friction;   ///< mu_w
    T gravity{9.81};   ///< g (m/s^2)
    T surcharge{0};    ///< pressure on the free surface (Pa)
};

/// Janssen length lambda = D_s / (4 K mu_w): the depth over which the stress saturates.
template <class T>
T janssen_length(const janssen_parameters<T>& p) {
    return p.silo_diameter / (T(4) * p.K * p.wall_friction);
}

/// Saturation stress sigma_inf = rho_b g lambda (Pa).
template <class T>
T janssen_saturation_stress(const janssen_parameters<T>& p) {
    return p.bulk_density * p.gravity * janssen_length(p);
}

/// Vertical stress at depth h below the free surface (Pa):
/// sigma_zz = rho_b g h (1 - e^{-h/lambda})/(h/lambda) + q e^{-h/lambda}.
/// Written with (1 - e^-x)/x so that K mu_w -> 0 gives hydrostatics without 0/0.
template <class T>
T janssen_vertical_stress(const janssen_parameters<T>& p, const T& depth) {
    using std::exp;
    const T x = T(4) * p.K * p.wall_friction * depth / p.silo_diameter;
    return p.bulk_density * p.gravity * depth * math::one_minus_exp_over_x(x) + p.surcharge * exp(-x);
}

/// Depth at which a static column of this kind reaches the given fraction of its
/// saturation stress (no surcharge): h = -lambda ln(1 - fraction).
template <class T>
T janssen_depth_for_fraction(const janssen_parameters<T>& p, const T& fraction) {
    return -janssen_length(p) * math::log1p(T(-fraction));
}

} // namespace grandis::stress
