#pragma once
// The quasi-static flow rate of Eq. (diff): the work-energy balance with dK_in/dt = 0 and
// W_el = 0, solved for Q = -dM/dt:
//   Q(M) = rho_o A_o sqrt(2 g H(M)),
//   H(M) = (M + M_p)/(rho_b A_s)
//          - mu_o 2 pi R_s/(g rho_b A_s) [ <sigma_rr> M/(rho_b A_s) + alpha sigma^0_zz (R_s - R_o)
//                                           + gamma g M_p/(2 pi R_s) ].
// (rho_o A_o sqrt(2) sqrt(g) is the paper's (pi sqrt 2 / 4) rho_o sqrt(g) D_o^2 with D_e
// for D_o.) H is an effective head (m). Where H <= 0 the model has no real flow rate:
// the column arrests; the result says so instead of returning a NaN.

#include <cmath>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/stress/walters.hpp>

/// \namespace grandis::flow
/// Flow rates: Eq. (diff), its asymptotic limits, Beverloo's and Hagen's laws and the
/// empirical rate laws fitted to discharges.
namespace grandis::flow {

/// Q and the head under the square root of Eq. (diff).
template <class T = double>
struct rate_result {
    T flow_rate;   ///< Q (kg/s); 0 when arrested
    T head;        ///< H (m), the bracket of Eq. (diff)
    bool flowing;  ///< false when H <= 0: no real solution, the column arrests
};

/// Eq. (diff) with everything that does not depend on M computed once. Cheap to copy;
/// the dynamics evaluate it millions of times.
template <class T = double>
class quasi_static_model {
public:
    /// From a scene (Walters' model by Jenike's rule and Eq. (eq-B)).
    explicit quasi_static_model(const scene<T>& s) : quasi_static_model(s, stress::make_walters(s)) {}

    /// With a given Walters model (e.g. stress::make_walters(s, tan_phi, B)).
    quasi_static_model(const scene<T>& s, const stress::walters_model<T>& walters)
        : walters_(walters),
          rb_as_(bulk_density(s) * silo_area(s)),
          prefactor_(T(0)),
          piston_mass_(s.piston_mass) {
        using std::sqrt;
        prefactor_ = outlet_density(s) * orifice_area(s) * sqrt(T(2) * s.gravity);
        const T rs = s.silo.silo_diameter / T(2);
        const T ro = effective_orifice_diameter(s) / T(2);
        const T two_pi_rs = T(2) * math::pi<T>() * rs;
        friction_factor_ = s.constants.mu_o * two_pi_rs / (s.gravity * rb_as_);
        cone_factor_ = s.constants.alpha * (rs - ro);
        piston_term_ = s.constants.gamma * s.gravity * s.piston_mass / two_pi_rs;
    }

    /// H(M) (m). Defined for M >= 0; a negative or NaN mass throws invalid_parameter
    /// (a solver that steps past M = 0 must stop at the event, not evaluate beyond it).
    [[nodiscard]] T head(const T& mass) const {
        if (!(mass >= T(0))) throw invalid_parameter("mass", math::to_double(mass), "[0, inf) kg");
        const T z = mass / rb_as_;
        const auto stresses = stress::column_stresses(walters_, z);
        const T side = stresses.mean_sigma_rr * z;
        const T cone = cone_factor_ * stresses.base_sigma_zz;
        if (!std::isfinite(math::to_double(side))) {
            // <sigma_rr> z overflows for very tall columns (z > 1e154 on a frictionless wall):
            // the side-wall term mu_o 2 pi R_s <sigma_rr> z/(g rho_b A_s) as (factor <sigma_rr>) z,
            // which at worst overflows to -inf (arrested, rightly)
            return T(mass / rb_as_ + piston_mass_ / rb_as_ - T(friction_factor_ * stresses.mean_sigma_rr) * z -
                     friction_factor_ * (cone + piston_term_));
        }
        return T((mass + piston_mass_) / rb_as_ - friction_factor_ * (side + cone + piston_term_));
    }

    /// Q(M) (kg/s), Eq. (diff).
    [[nodiscard]] rate_result<T> rate(const T& mass) const {
        using std::sqrt;
        const T h = head(mass);
        if (h > T(0)) return {T(prefactor_ * sqrt(h)), h, true};
        return {T(0), h, false};
    }

    /// rho_o A_o sqrt(2 g) (kg/(s m^{1/2})): Q = prefactor sqrt(H).
    [[nodiscard]] const T& prefactor() const { return prefactor_; }
    /// The Walters model behind the stresses.
    [[nodiscard]] const stress::walters_model<T>& walters() const { return walters_; }
    /// rho_b A_s (kg/m): mass per unit column height.
    [[nodiscard]] const T& mass_per_height() const { return rb_as_; }

private:
    stress::walters_model<T> walters_;
    T rb_as_;
    T prefactor_;
    T piston_mass_;
    T friction_factor_{};
    T cone_factor_{};
    T piston_term_{};
};

/// The orifice-plate factor: keeping the second term of Eq. (k-in),
/// dK/dt = M'^3/(8 rho_b^2 A_s^2), in the balance of Eq. (diff) gives
///   Q = Q_diff / sqrt(1 - (rho_o A_o / (2 rho_b A_s))^2),
/// i.e. 1/sqrt(1 - (D_e/D_s)^4/16) for rho_o = rho_b/2. The paper prints
/// 1/sqrt(1 - (D_s/D_o)^4), imaginary for every silo (erratum; docs/theory.md).
template <class T>
T orifice_plate_factor(const scene<T>& s) {
    using std::sqrt;
    const T r = outlet_density(s) * orifice_area(s) / (T(2) * bulk_density(s) * silo_area(s));
    return T(T(1) / sqrt(T(1) - r * r));
}

/// Q(M) of Eq. (diff) for a scene (builds the model each call; use quasi_static_model in
/// loops).
template <class T>
rate_result<T> quasi_static_rate(const scene<T>& s, const T& mass) {
    return quasi_static_model<T>(s).rate(mass);
}

} // namespace grandis::flow
