#pragma once
// The local mu(I) rheology (GDR MiDi; Jop, Forterre and Pouliquen, Nature 441, 2006).
// The paper uses only its quasistatic limit mu_o = mu(I -> 0), treated as a fitted
// constant of the dissipation terms (model_constants::mu_o = 0.20); the full curve is here
// so that a user can check how far a flow is from quasistatic.

#include <cmath>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>

namespace grandis::rheology {

/// Parameters of mu(I) = mu_s + (mu_2 - mu_s) / (I_0 / I + 1). Defaults: glass beads,
/// Jop, Forterre & Pouliquen (2006).
template <class T = double>
struct jop_rheology {
    T mu_s{0.38};  ///< quasistatic friction mu(0)
    T mu_2{0.64};  ///< limiting friction mu(inf)
    T I_0{0.279};  ///< inertial number scale
};

/// The inertial number of a simple shear flow, I = gamma_dot d / sqrt(p / rho)
/// (shear rate in 1/s, grain diameter in m, confining pressure in Pa, material density).
template <class T>
T inertial_number(const T& shear_rate, const T& grain_diameter, const T& pressure, const T& material_density) {
    using std::sqrt;
    if (!(math::to_double(pressure) > 0))
        throw invalid_parameter("pressure", math::to_double(pressure), "(0, inf) Pa");
    return T(shear_rate * grain_diameter / sqrt(pressure / material_density));
}

/// The paper's plane-shear form I = v d sqrt(rho) / (L sqrt(sigma_zz)) (plates a gap L
/// apart moving at relative speed v); the same as inertial_number with shear rate v/L.
template <class T>
T inertial_number_plane_shear(const T& speed, const T& gap, const T& grain_diameter, const T& pressure,
                              const T& material_density) {
    return inertial_number(T(speed / gap), grain_diameter, pressure, material_density);
}

/// mu(I), the effective friction coefficient; written as mu_s + dmu I/(I_0 + I), which is
/// the same as the Jop form and finite at I = 0.
template <class T>
T friction(const jop_rheology<T>& r, const T& I) {
    if (!(math::to_double(I) >= 0)) throw invalid_parameter("inertial_number", math::to_double(I), "[0, inf)");
    return T(r.mu_s + (r.mu_2 - r.mu_s) * I / (r.I_0 + I));
}

/// The quasistatic limit mu_o = mu(I -> 0) = mu_s.
template <class T>
T quasistatic_friction(const jop_rheology<T>& r) { return r.mu_s; }

/// The paper's practical criterion for quasistatic flow (Sec. "Dissipated energy"): I < 0.01.
template <class T>
bool is_quasistatic(const T& I) { return math::to_double(I) < 0.01; }

} // namespace grandis::rheology
