#pragma once
// Dissipated power W_d of the work-energy balance, from the quasistatic mu(I) rheology
// (paper Sec. "Dissipated energy"): shear along the side wall, along the stagnant cone
// and under the piston. Powers in W, positive while discharging (dM/dt < 0).

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include <boost/math/tools/toms748_solve.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/components.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>
#include <grandis/stress/walters.hpp>

/// \namespace grandis::rheology
/// mu(I) rheology and the dissipation terms of the energy balance.
namespace grandis::rheology {

/// Shear along the side wall, Eq. (eq:wd1), as a balance term:
///   W_d,wall = mu_o \<sigma_rr\> (pi D_s 2 z_cm) (2 v_cm) = mu_o \<sigma_rr\> 2 pi R_s z Q / (rho_b A_s),
/// a head -f \<sigma_rr\> z with f = mu_o 2 pi R_s / (g rho_b A_s) (the side-wall term of
/// Eq. diff). z \<sigma_rr\> is the integral of sigma_rr over the column, so the head's slope
/// and curvature come from sigma_rr at the base and its derivative.
template <class T = double>
struct side_wall_friction_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "side_wall_dissipation";
    /// f = mu_o 2 pi R_s / (g rho_b A_s) (1/Pa): head per unit of z \<sigma_rr\> (Pa m).
    T friction_factor{0};
    /// From a scene: mu_o, R_s, g and rho_b A_s.
    explicit side_wall_friction_term(const scene<T>& s)
        : friction_factor(T(s.constants.mu_o * T(2) * math::pi<T>() * (s.silo.silo_diameter / T(2)) /
                            (s.gravity * bulk_density(s) * silo_area(s)))) {}
    /// -f z \<sigma_rr\> (m), formed as (f \<sigma_rr\>) z so that a frictionless wall stays 0 on
    /// a column too tall for z \<sigma_rr\> (which then overflows to an arrest, rightly).
    [[nodiscard]] mass_jet<T> head(const column_point<T>& c) const {
        const T& a = c.mass_per_height;
        return {T(-T(friction_factor * c.stress.mean_sigma_rr) * c.stress.height),
                T(-friction_factor * c.stress.base_sigma_rr / a), T(-friction_factor * c.stress.base_sigma_rr_dz / (a * a))};
    }
};

/// Shear along the stagnant cone in the convention of Eq. (wd), as a balance term:
///   W_d,cone = mu_o alpha sigma^0_zz 2 pi R_s (R_s - R_o) Q / (rho_b A_s),
/// with R_o = D_e/2: a head -f alpha (R_s - R_o) sigma^0_zz. Eq. (eq:wd2) prints the same
/// term without the 2 pi; grandis's alpha (default 2.5, the value that gives Hagen) is the
/// one of Eq. (wd); alpha of Eq. (eq:wd2) is 2 pi times it. The cone integral Eq. (eq:wcint)
/// gives alpha_wd = a sin(omega) / (2 (1 - cos(omega))), with sigma_o = a mu_o sigma^0_zz.
template <class T = double>
struct cone_friction_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "cone_dissipation";
    /// f alpha (R_s - R_o) (m/Pa): the head per unit of base stress.
    T head_per_stress{0};
    /// From a scene: mu_o, alpha, R_s, R_o = D_e/2, g and rho_b A_s.
    explicit cone_friction_term(const scene<T>& s)
        : head_per_stress(T(side_wall_friction_term<T>(s).friction_factor * s.constants.alpha *
                            (s.silo.silo_diameter / T(2) - effective_orifice_diameter(s) / T(2)))) {}
    /// -f alpha (R_s - R_o) sigma^0_zz(M) (m).
    [[nodiscard]] mass_jet<T> head(const column_point<T>& c) const { return T(-head_per_stress) * c.base_sigma_zz(); }
};

/// Shear under the piston, Eq. (eq:wd3), as a balance term: pressure g M_p / A_s on the area
/// A_s, slip speed gamma 2 v_cm, W_d,piston = mu_o gamma g M_p Q / (rho_b A_s): a head
/// -mu_o gamma M_p / (rho_b A_s), the same for every M.
template <class T = double>
struct piston_friction_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "piston_dissipation";
    /// mu_o gamma M_p / (rho_b A_s) (m).
    T head_loss{0};
    /// From a scene: f gamma g M_p / (2 pi R_s) with f of the side wall, which is
    /// mu_o gamma M_p / (rho_b A_s) (formed so, with the fewest roundings: it nearly cancels
    /// the piston's weight M_p / (rho_b A_s) in H).
    explicit piston_friction_term(const scene<T>& s)
        : head_loss(T(s.constants.mu_o * s.constants.gamma * s.piston_mass / (bulk_density(s) * silo_area(s)))) {}
    /// -mu_o gamma M_p / (rho_b A_s) (m).
    [[nodiscard]] mass_jet<T> head(const column_point<T>&) const { return {T(-head_loss), T(0), T(0)}; }
};

/// The column point at state x under a Walters model (stresses at z = M / (rho_b A_s)).
template <class T>
column_point<T> walters_point(const scene<T>& s, const stress::walters_model<T>& w, const T& mass) {
    return column_at(stress::walters_stress<T>(w), T(bulk_density(s) * silo_area(s)), mass);
}

/// W_d of the side wall, Eq. (eq:wd1) (side_wall_friction_term; positive while discharging).
template <class T>
T side_wall_dissipation(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    return T(-term_power(side_wall_friction_term<T>(s), walters_point(s, w, x.mass), x, s.gravity));
}

/// Side wall with the Walters model of the scene (Jenike's rule).
template <class T>
T side_wall_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return side_wall_dissipation(s, stress::make_walters(s), x);
}

/// W_d of the stagnant cone, Eq. (wd) (cone_friction_term; positive while discharging).
template <class T>
T cone_dissipation(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    return T(-term_power(cone_friction_term<T>(s), walters_point(s, w, x.mass), x, s.gravity));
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

/// W_d under the piston, Eq. (eq:wd3) (piston_friction_term; positive while discharging).
template <class T>
T piston_dissipation(const scene<T>& s, const discharge_state<T>& x) {
    return T(-term_power(piston_friction_term<T>(s), bare_point(s, x.mass), x, s.gravity));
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
