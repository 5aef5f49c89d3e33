#pragma once
// Dissipated power W_d of the work-energy balance, from the quasistatic mu(I) rheology
// (paper Sec. "Dissipated energy"): shear along the side wall, along the stagnant cone
// and under the piston. Powers in W, positive while discharging (dM/dt < 0).

#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/energy/power_terms.hpp>
#include <grandis/stress/walters.hpp>

namespace grandis::rheology {

/// Side wall, Eq. (eq:wd1): mu_o <sigma_rr> (pi D_s 2 z_cm) (2 v_cm)
///   = -mu_o <sigma_rr> 2 pi R_s (M / rho_b A_s) (dM/dt / rho_b A_s).
template <class T>
T side_wall_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    const auto w = stress::make_walters(s);
    const T rb_as = bulk_density(s) * silo_area(s);
    const T z = x.mass / rb_as;
    return T(-s.constants.mu_o * stress::mean_sigma_rr(w, z) * math::pi<T>() * s.silo.silo_diameter * z * x.mass_rate /
             rb_as);
}

/// Stagnant cone in the convention of Eq. (wd):
///   -mu_o alpha sigma^0_zz 2 pi R_s (R_s - R_o) dM/dt / (rho_b A_s),
/// with R_o = D_e/2. Eq. (eq:wd2) prints the same term without the 2 pi; grandis's alpha
/// (default 2.5, the value that gives Hagen) is the one of Eq. (wd); alpha of Eq. (eq:wd2)
/// is 2 pi times it. The cone integral Eq. (eq:wcint) gives
///   alpha_wd = a sin(omega) / (2 (1 - cos(omega))), with sigma_o = a mu_o sigma^0_zz.
template <class T>
T cone_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    const auto w = stress::make_walters(s);
    const T rb_as = bulk_density(s) * silo_area(s);
    const T z = x.mass / rb_as;
    const T rs = s.silo.silo_diameter / T(2);
    const T ro = effective_orifice_diameter(s) / T(2);
    return T(-s.constants.mu_o * s.constants.alpha * stress::base_sigma_zz(w, z) * T(2) * math::pi<T>() * rs * (rs - ro) *
             x.mass_rate / rb_as);
}

/// The cone constant of Eq. (eq:wd2)'s own convention, alpha_wd2 = 2 pi alpha_wd.
template <class T>
T cone_alpha_eq_wd2(const T& alpha_wd) { return T(T(2) * math::pi<T>() * alpha_wd); }

/// Piston, Eq. (eq:wd3): -mu_o gamma g M_p dM/dt / (rho_b A_s) (pressure g M_p/A_s on the
/// area A_s, slip speed gamma 2 v_cm).
template <class T>
T piston_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return T(-s.constants.mu_o * s.constants.gamma * s.gravity * s.piston_mass * x.mass_rate /
             (bulk_density(s) * silo_area(s)));
}

/// W_d, Eq. (wd): the sum of the three.
template <class T>
T total_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return T(side_wall_dissipation(s, x) + cone_dissipation(s, x) + piston_dissipation(s, x));
}

} // namespace grandis::rheology
