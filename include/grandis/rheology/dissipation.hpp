#pragma once
// Dissipated power W_d of the work-energy balance, from the quasistatic mu(I) rheology
// (paper Sec. "Dissipated energy"): shear along the side wall, along the stagnant cone
// and under the piston. Powers in W, positive while discharging (dM/dt < 0).

#include <cmath>
#include <cstdint>
#include <string>

#include <boost/math/tools/toms748_solve.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/energy/power_terms.hpp>
#include <grandis/stress/walters.hpp>

/// \namespace grandis::rheology
/// mu(I) rheology and the dissipation terms of the energy balance.
namespace grandis::rheology {

/// Side wall, Eq. (eq:wd1): mu_o \<sigma_rr\> (pi D_s 2 z_cm) (2 v_cm)
///   = -mu_o \<sigma_rr\> 2 pi R_s (M / rho_b A_s) (dM/dt / rho_b A_s).
template <class T>
T side_wall_dissipation(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    const T rb_as = bulk_density(s) * silo_area(s);
    const T z = x.mass / rb_as;
    return T(-s.constants.mu_o * stress::mean_sigma_rr(w, z) * math::pi<T>() * s.silo.silo_diameter * z * x.mass_rate /
             rb_as);
}

/// Side wall with the Walters model of the scene (Jenike's rule).
template <class T>
T side_wall_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return side_wall_dissipation(s, stress::make_walters(s), x);
}

/// Stagnant cone in the convention of Eq. (wd):
///   -mu_o alpha sigma^0_zz 2 pi R_s (R_s - R_o) dM/dt / (rho_b A_s),
/// with R_o = D_e/2. Eq. (eq:wd2) prints the same term without the 2 pi; grandis's alpha
/// (default 2.5, the value that gives Hagen) is the one of Eq. (wd); alpha of Eq. (eq:wd2)
/// is 2 pi times it. The cone integral Eq. (eq:wcint) gives
///   alpha_wd = a sin(omega) / (2 (1 - cos(omega))), with sigma_o = a mu_o sigma^0_zz.
template <class T>
T cone_dissipation(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    const T rb_as = bulk_density(s) * silo_area(s);
    const T z = x.mass / rb_as;
    const T rs = s.silo.silo_diameter / T(2);
    const T ro = effective_orifice_diameter(s) / T(2);
    return T(-s.constants.mu_o * s.constants.alpha * stress::base_sigma_zz(w, z) * T(2) * math::pi<T>() * rs * (rs - ro) *
             x.mass_rate / rb_as);
}

/// Cone with the Walters model of the scene (Jenike's rule).
template <class T>
T cone_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return cone_dissipation(s, stress::make_walters(s), x);
}

/// The cone constant of Eq. (eq:wd2)'s own convention, alpha_wd2 = 2 pi alpha_wd.
template <class T>
T cone_alpha_eq_wd2(const T& alpha_wd) { return T(T(2) * math::pi<T>() * alpha_wd); }

/// The bracket of Eq. (eq:shear-stress-cone), sigma_o = mu_o sigma^0_zz a(omega):
///   a = (B/tan phi) cos^2(omega) - 2 B sin(omega) cos(omega) + sin^2(omega),
/// the normal stress on a cone surface at angle omega to the axis, from Walters'
/// sigma_rr = (B/tan phi) sigma_zz and sigma_rz = B sigma_zz (Appendix A).
template <class T>
T cone_normal_stress_factor(const T& B, const T& stress_ratio, const T& cone_angle) {
    using std::cos;
    using std::sin;
    const T c = cos(cone_angle), sn = sin(cone_angle);
    return T(stress_ratio * c * c - T(2) * B * sn * c + sn * sn);
}

/// alpha (convention of Eq. wd) implied by a stagnant cone of half-angle omega (rad):
/// the cone integral Eq. (eq:wcint) with Eqs. (eq:vrr), (eq:srt) and sigma_o from
/// Eq. (eq:shear-stress-cone) gives alpha_wd2 = a pi sin(omega)/(1 - cos(omega)), so
///   alpha_wd = a sin(omega) / (2 (1 - cos(omega))).
/// The paper calibrates alpha instead (2.5, by the Hagen condition); this tells which
/// cone angle that value corresponds to. Requires 0 < omega < pi/2.
template <class T>
T cone_alpha(const T& B, const T& stress_ratio, const T& cone_angle) {
    using std::cos;
    using std::sin;
    const double om = math::to_double(cone_angle);
    if (!(om > 0 && om < 1.5707963267948966)) throw invalid_parameter("cone_angle", om, "(0, pi/2) rad");
    return T(cone_normal_stress_factor(B, stress_ratio, cone_angle) * sin(cone_angle) / (T(2) * (T(1) - cos(cone_angle))));
}

/// The stagnant-cone half-angle omega (rad) at which cone_alpha equals alpha: inverts the
/// geometric relation by bracketing root finding (TOMS 748). alpha(omega) falls from
/// infinity at omega -> 0; alpha values it does not reach in (0.01, pi/2 - 0.01) are refused.
inline double cone_angle_for_alpha(double B, double stress_ratio, double alpha) {
    const double lo = 0.01, hi = 1.5607963267948966;
    auto f = [&](double om) { return cone_alpha(B, stress_ratio, om) - alpha; };
    const double flo = f(lo), fhi = f(hi);
    if (!(flo > 0 && fhi < 0))
        throw invalid_parameter("alpha", alpha,
                                "(" + std::to_string(fhi + alpha) + ", " + std::to_string(flo + alpha) + "): no cone angle in (0.01, pi/2 - 0.01) rad");
    std::uintmax_t iterations = 100;
    auto [a, b] = boost::math::tools::toms748_solve(f, lo, hi, flo, fhi, boost::math::tools::eps_tolerance<double>(50), iterations);
    return 0.5 * (a + b);
}

/// Piston, Eq. (eq:wd3): -mu_o gamma g M_p dM/dt / (rho_b A_s) (pressure g M_p/A_s on the
/// area A_s, slip speed gamma 2 v_cm).
template <class T>
T piston_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return T(-s.constants.mu_o * s.constants.gamma * s.gravity * s.piston_mass * x.mass_rate /
             (bulk_density(s) * silo_area(s)));
}

/// W_d, Eq. (wd): the sum of the three, with a given Walters model (any closure).
template <class T>
T total_dissipation(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    return T(side_wall_dissipation(s, w, x) + cone_dissipation(s, w, x) + piston_dissipation(s, x));
}

/// W_d with the Walters model of the scene (Jenike's rule).
template <class T>
T total_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return total_dissipation(s, stress::make_walters(s), x);
}

} // namespace grandis::rheology
