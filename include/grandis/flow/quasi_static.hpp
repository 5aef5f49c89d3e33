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
#include <grandis/energy/balance.hpp>
#include <grandis/stress/walters.hpp>

/// \namespace grandis::flow
/// Flow rates: Eq. (diff), its asymptotic limits, Beverloo's and Hagen's laws and the
/// empirical rate laws fitted to discharges.
namespace grandis::flow {

/// Q and the head under the square root of Eq. (diff) (core/state.hpp).
using grandis::rate_result;

/// Eq. (diff): Q(M) of the quasi-static balance (energy::quasi_static_balance), with
/// everything that does not depend on M computed once. Cheap to copy; the dynamics
/// evaluate it millions of times.
template <class T = double>
class quasi_static_model {
public:
    /// From a scene (Walters' model by Jenike's rule and Eq. (eq-B)).
    explicit quasi_static_model(const scene<T>& s) : quasi_static_model(s, stress::make_walters(s)) {}

    /// With a given Walters model (e.g. stress::make_walters(s, tan_phi, B)).
    quasi_static_model(const scene<T>& s, const stress::walters_model<T>& walters)
        : balance_(energy::make_quasi_static_balance(s, walters)), prefactor_(balance_.prefactor()) {}

    /// H(M) (m). Defined for M >= 0; a negative or NaN mass throws invalid_parameter
    /// (a solver that steps past M = 0 must stop at the event, not evaluate beyond it).
    [[nodiscard]] T head(const T& mass) const {
        if (!std::isfinite(math::to_double(mass))) throw invalid_parameter("mass", math::to_double(mass), "finite real numbers");
        if (!(mass >= T(0))) throw invalid_parameter("mass", math::to_double(mass), "[0, inf) kg");
        return balance_.head(mass).value;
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
    [[nodiscard]] const stress::walters_model<T>& walters() const { return balance_.stress().model(); }
    /// rho_b A_s (kg/m): mass per unit column height.
    [[nodiscard]] const T& mass_per_height() const { return balance_.mass_per_height(); }
    /// The balance it is built from.
    [[nodiscard]] const energy::quasi_static_balance<T>& balance() const { return balance_; }

private:
    energy::quasi_static_balance<T> balance_;
    T prefactor_;
};

/// The orifice-plate factor: keeping the second term of Eq. (k-in),
/// dK/dt = M'^3/(8 rho_b^2 A_s^2), in the balance of Eq. (diff) gives
///   Q = Q_diff / sqrt(1 - (rho_o A_o / (2 rho_b A_s))^2),
/// i.e. 1/sqrt(1 - (D_e/D_s)^4/16) for rho_o = rho_b/2. The paper prints
/// 1/sqrt(1 - (D_s/D_o)^4), imaginary for every silo (erratum; docs/theory.md).
/// From the balance: the ratio of the cubic coefficients, sqrt(c_out / (c_out + c_K)), with
/// c_K / c_out = -(rho_o A_o / (2 rho_b A_s))^2 formed without the cancellation of the sum.
template <class T>
T orifice_plate_factor(const scene<T>& s) {
    using std::sqrt;
    const T rb_as = T(bulk_density(s) * silo_area(s));
    const energy::outflow_term<T> out{T(outlet_density(s) * orifice_area(s))};
    const energy::column_kinetic_loss_term<T> loss{rb_as};
    const T r2 = T(-loss.rate_cubed() / out.rate_cubed());  // (rho_o A_o / (2 rho_b A_s))^2
    return T(T(1) / sqrt(T(1) - r2));
}

/// Q(M) of Eq. (diff) for a scene (builds the model each call; use quasi_static_model in
/// loops).
template <class T>
rate_result<T> quasi_static_rate(const scene<T>& s, const T& mass) {
    return quasi_static_model<T>(s).rate(mass);
}

} // namespace grandis::flow
