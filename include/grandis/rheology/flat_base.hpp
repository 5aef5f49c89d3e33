#pragma once
// The final stage of a forced discharge as the stagnant cone gives way to a flat base:
// a dissipation zone whose size is set by the orifice (the base annulus A_s - A_o) rather
// than by the silo (the cone's width R_s - R_o). A balance term (core/components.hpp) that
// is added to the paper's balance; docs/theory.md, "The final stage: model variants".

#include <cmath>
#include <string_view>

#include <grandis/core/components.hpp>
#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>
#include <grandis/rheology/dissipation.hpp>
#include <grandis/stress/walters.hpp>

namespace grandis::rheology {

/// Shear on the flat base annulus, in the plate form of Eq. (eq:wd3): normal stress
/// sigma^0_zz on the area A_s - A_o, slip speed 2 alpha z' (the slip that makes the base
/// dissipate what the cone of Eq. (wd) does for a vanishing orifice),
///   W_base = mu_o 2 alpha sigma^0_zz (A_s - A_o) Q / (rho_b A_s),
/// a head -(1 + R_o/R_s) f alpha (R_s - R_o) sigma^0_zz: (1 + R_o/R_s) times the cone's head
/// -f alpha (R_s - R_o) sigma^0_zz (cone_friction_term). The variant replaces the cone by the
/// base where the column is shorter than a transition height ell, with a weight
/// lambda w(z), w = e^{-z/ell}: the cone's head times (1 - lambda w) + lambda w (1 + R_o/R_s),
/// so this term is the difference, a head -lambda e^{-z/ell} (R_o/R_s) f alpha (R_s - R_o) sigma^0_zz.
/// lambda = 0 is the paper's balance; lambda = 1 a flat base at M = 0 (where w = 1 for every
/// ell), for which the Hagen closure gives Q_end ~ D_e^3 / D_s (docs/theory.md).
template <class T = double>
struct flat_base_friction_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "flat_base_dissipation";
    /// lambda (R_o/R_s) f alpha (R_s - R_o) (m/Pa): the head per unit of base stress at z = 0.
    T head_per_stress{0};
    /// ell (m): the column height over which the cone gives way to the flat base.
    T transition_height{1};

    /// From a scene (the cone term's constants, R_o = D_e/2), lambda >= 0 and ell > 0 (m).
    flat_base_friction_term(const scene<T>& s, const T& strength, const T& transition)
        : head_per_stress(T(strength * (effective_orifice_diameter(s) / s.silo.silo_diameter) *
                            cone_friction_term<T>(s).head_per_stress)),
          transition_height(transition) {
        const double l = math::to_double(strength), h = math::to_double(transition);
        if (!(l >= 0 && std::isfinite(l))) throw invalid_parameter("strength", l, "[0, inf) (lambda; 1 is a flat base)");
        if (!(h > 0 && std::isfinite(h))) throw invalid_parameter("transition_height", h, "(0, inf) m");
    }

    /// -k e^{-z/ell} sigma^0_zz(M) (m), with its slope and curvature in M (z = M/(rho_b A_s)).
    [[nodiscard]] mass_jet<T> head(const column_point<T>& c) const {
        using std::exp;
        const mass_jet<T> s = c.base_sigma_zz();
        const T r = T(T(1) / (c.mass_per_height * transition_height));  // -dlog(w)/dM (1/kg)
        const T w = T(exp(-c.stress.height / transition_height));
        const T k = T(-head_per_stress * w);
        return {T(k * s.value), T(k * (s.slope - r * s.value)), T(k * (s.curvature - T(2) * r * s.slope + r * r * s.value))};
    }
};

/// The height of the stagnant cone of Eq. (wd)'s constant alpha, (R_s - R_o) / tan(omega)
/// (m), with omega = cone_angle_for_alpha(B, B/tan(phi), alpha) (Eq. eq:wcint and
/// Appendix A): the natural transition height of flat_base_friction_term. Raises
/// invalid_parameter where no cone angle gives alpha.
inline double stagnant_cone_height(const scene<double>& s, const stress::walters_model<double>& w) {
    const double omega = cone_angle_for_alpha(w.B, w.stress_ratio, s.constants.alpha);
    return (s.silo.silo_diameter - effective_orifice_diameter(s)) / 2 / std::tan(omega);
}

} // namespace grandis::rheology
