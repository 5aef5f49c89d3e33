#pragma once
// The limiting flow rates of the work-energy theory: the tall-column rate Q_ini
// (Eq. eq-q-asint-inf) and the final rate Q_end (Eqs. eq-q-inf and eq-q-0), obtained by
// putting the asymptotic stresses (Eqs. eq-asint-inf, eq-asint-0) into Eq. (diff).
// D_e = D_o - k d replaces D_o throughout (prefactor D_o^2, the cone's R_o, D_o/D_s).

#include <cmath>
#include <limits>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/flow/quasi_static.hpp>
#include <grandis/stress/walters.hpp>

namespace grandis::flow {

/// The constants that close Eq. (diff): the wall yield locus and Walters' B, and the
/// dissipation constants. From a scene they follow from Jenike's rule and Eq. (eq-B);
/// a user may set tan_phi and B directly (e.g. measured), as the Hagen relations do.
template <class T = double>
struct closure {
    /// tan(phi), the wall yield locus of Walters' model (Jenike's rule: sin(delta)).
    T tan_phi;
    /// Walters' B, Eq. (eq-B).
    T B;
    /// mu_o, the quasistatic friction of the mu(I) dissipation terms.
    T mu_o;
    T alpha;  ///< convention of Eq. (wd)
    /// beta, the orifice correction of Eq. (eq-walters2).
    T beta;
    /// gamma, the piston slip factor of Eq. (eq:wd3).
    T gamma;
};

/// The closure a scene implies: tan(phi) and B of stress::make_walters(s), the
/// dissipation constants of s.constants.
template <class T>
closure<T> closure_from_scene(const scene<T>& s) {
    const auto w = stress::make_walters(s);
    return {w.tan_phi, w.B, s.constants.mu_o, s.constants.alpha, s.constants.beta, s.constants.gamma};
}

/// The closure that makes Q_ini Hagen's rate exactly: mu_o = tan(phi) = 1/(2 alpha),
/// B = 1/4, gamma = (1 - beta)/mu_o (paper, after Eq. eq-q-asint-inf).
template <class T>
closure<T> hagen_closure(const T& mu_o, const T& beta) {
    const double m = math::to_double(mu_o), b = math::to_double(beta);
    // alpha = 1/(2 mu_o) and gamma <= 1/mu_o must be finite numbers: mu_o >= 1/DBL_MAX = 5.6e-309
    if (!(m >= 1 / std::numeric_limits<double>::max() && std::isfinite(m)))
        throw invalid_parameter("mu_o", m, "[5.6e-309, inf) with the Hagen closure: it sets alpha = 1/(2 mu_o), gamma = (1 - beta)/mu_o");
    if (!(b >= 0 && b <= 1))
        throw invalid_parameter("beta", b, "[0, 1] with the Hagen closure: its piston slip factor gamma = (1 - beta)/mu_o must be >= 0");
    return {mu_o, T(1) / T(4), mu_o, T(T(1) / (T(2) * mu_o)), beta, T((T(1) - beta) / mu_o)};
}

/// The scene with the closure's dissipation constants, and Eq. (diff) under that closure:
/// the quasi-static model with tan(phi), B, mu_o, alpha, beta, gamma taken from c.
template <class T>
scene<T> with_closure(scene<T> s, const closure<T>& c) {
    s.constants.mu_o = c.mu_o;
    s.constants.alpha = c.alpha;
    s.constants.beta = c.beta;
    s.constants.gamma = c.gamma;
    return s;
}

/// Eq. (diff) for scene s under closure c.
template <class T>
quasi_static_model<T> make_quasi_static_model(const scene<T>& s, const closure<T>& c) {
    const scene<T> sc = with_closure(s, c);
    return quasi_static_model<T>(sc, stress::make_walters(sc, c.tan_phi, c.B));
}

/// Q_ini at mass M in the silo, Eq. (eq-q-asint-inf) (kg/s):
///   (pi sqrt2/4) rho_o sqrt(g) D_e^2 [ z (1 - mu_o/tan phi) + M_p/(rho_b A_s) (1 - mu_o beta/tan phi - mu_o gamma)
///      + mu_o D_s/B (1/(4 tan phi) - alpha/2) + mu_o alpha D_e/(2B) ]^{1/2},  z = M/(rho_b A_s).
/// head is the bracket; flowing is false where it is not positive.
namespace detail {
template <class T>
void require_tall_column_closure(const closure<T>& c) {
    if (!(math::to_double(c.tan_phi) > 0))
        throw invalid_parameter("tan_phi", math::to_double(c.tan_phi),
                                "(0, inf): a frictionless wall has no tall-column limit (the stress never saturates)");
    if (!(math::to_double(c.B) > 0)) throw invalid_parameter("B", math::to_double(c.B), "(0, inf)");
}
}  // namespace detail

/// Q_ini of Eq. (eq-q-asint-inf) (the formula above) at mass M >= 0 (kg) under closure c
/// (tan(phi) > 0, B > 0).
template <class T>
rate_result<T> initial_rate(const scene<T>& s, const T& mass, const closure<T>& c) {
    using std::sqrt;
    if (!std::isfinite(math::to_double(mass))) throw invalid_parameter("mass", math::to_double(mass), "finite real numbers");
    if (!(mass >= T(0))) throw invalid_parameter("mass", math::to_double(mass), "[0, inf) kg");
    detail::require_tall_column_closure(c);
    const T rb_as = bulk_density(s) * silo_area(s);
    const T de = effective_orifice_diameter(s);
    const T ds = s.silo.silo_diameter;
    const T head = mass / rb_as * (T(1) - c.mu_o / c.tan_phi) +
                   s.piston_mass / rb_as * (T(1) - c.mu_o * c.beta / c.tan_phi - c.mu_o * c.gamma) +
                   c.mu_o * ds / c.B * (T(1) / (T(4) * c.tan_phi) - c.alpha / T(2)) + c.mu_o * c.alpha * de / (T(2) * c.B);
    if (!(head > T(0))) return {T(0), head, false};
    const T q = math::pi<T>() * sqrt(T(2)) / T(4) * outlet_density(s) * sqrt(s.gravity) * de * de * sqrt(head);
    return {q, head, true};
}

/// Q_ini under the scene's own closure (closure_from_scene()).
template <class T>
rate_result<T> initial_rate(const scene<T>& s, const T& mass) {
    return initial_rate(s, mass, closure_from_scene(s));
}

/// Q_end, Eq. (eq-q-inf), general form (kg/s):
///   (pi sqrt2/4) rho_o sqrt(g M_p/(rho_b A_s)) D_e^2 [1 - 2 mu_o alpha beta (1 - D_e/D_s) - mu_o gamma]^{1/2}.
/// head is M_p/(rho_b A_s) times the bracket, the H(0) of Eq. (diff).
template <class T>
rate_result<T> final_rate(const scene<T>& s, const closure<T>& c) {
    using std::sqrt;
    const T rb_as = bulk_density(s) * silo_area(s);
    const T de = effective_orifice_diameter(s);
    const T bracket = T(1) - T(2) * c.mu_o * c.alpha * c.beta + T(2) * c.mu_o * c.alpha * c.beta * de / s.silo.silo_diameter -
                      c.mu_o * c.gamma;
    const T head = s.piston_mass / rb_as * bracket;
    if (!(head > T(0))) return {T(0), head, false};
    const T q = math::pi<T>() * sqrt(T(2)) / T(4) * outlet_density(s) * sqrt(s.gravity * head) * de * de;
    return {q, head, true};
}

/// Q_end under the scene's own closure (closure_from_scene()).
template <class T>
rate_result<T> final_rate(const scene<T>& s) {
    return final_rate(s, closure_from_scene(s));
}

/// Q_end, reduced form Eq. (eq-q-0): (pi/8) sqrt(2 rho_b P) D_e^2 (beta D_e/D_s)^{1/2} (kg/s),
/// valid under rho_o = rho_b/2, mu_o alpha = 1/2 and mu_o gamma = 1 - beta. P = g M_p/A_s.
template <class T>
T final_rate_reduced(const T& bulk_density, const T& piston_pressure, const T& effective_orifice_diameter,
                     const T& silo_diameter, const T& beta) {
    using std::sqrt;
    const T& de = effective_orifice_diameter;
    return T(math::pi<T>() / T(8) * sqrt(T(2) * bulk_density * piston_pressure) * de * de *
             sqrt(beta * de / silo_diameter));
}

/// Eq. (eq-q-0) with the scene's rho_b, P, D_e, D_s and beta (kg/s).
template <class T>
T final_rate_reduced(const scene<T>& s) {
    return final_rate_reduced(bulk_density(s), piston_pressure(s), effective_orifice_diameter(s), s.silo.silo_diameter,
                              s.constants.beta);
}

} // namespace grandis::flow
