#pragma once
// All terms of Eq. (energy-balance) at one state, and its residual.

#include <grandis/energy/power_terms.hpp>
#include <grandis/rheology/dissipation.hpp>

/// \namespace grandis::energy
/// The terms of Eq. (energy-balance) at one state and its residual.
namespace grandis::energy {

/// Every term of dK_in/dt = W_g + W_p - W_out - W_el - W_d at one state (W). The model
/// neglects W_el (elastic_power is 0 here; the DEM kernel measures it).
template <class T = double>
struct power_balance {
    T gravity;                ///< W_g, Eq. (wg)
    T piston;                 ///< W_p, Eq. (eq:wp1), sign-corrected
    T outflow;                ///< W_out, Eq. (wout)
    T elastic{0};             ///< W_el (neglected)
    T dissipation_side_wall;  ///< Eq. (eq:wd1)
    T dissipation_cone;       ///< Eq. (wd), cone term
    T dissipation_piston;     ///< Eq. (eq:wd3)
    T kinetic_rate;           ///< dK_in/dt, Eq. (k-in), both terms

    /// W_d, Eq. (wd): the sum of the three dissipation terms.
    [[nodiscard]] T dissipation() const { return dissipation_side_wall + dissipation_cone + dissipation_piston; }
    /// W_g + W_p - W_out - W_el - W_d - dK/dt: zero on a solution of the model.
    [[nodiscard]] T residual() const { return gravity + piston - outflow - elastic - dissipation() - kinetic_rate; }
};

/// All terms at one state with a given Walters model (e.g. stress::make_walters(s, tan_phi, B)).
template <class T>
power_balance<T> evaluate_balance(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    power_balance<T> b{};
    b.gravity = gravity_power(s, x);
    b.piston = piston_power(s, x);
    b.outflow = outflow_power(s, x);
    b.elastic = T(0);
    b.dissipation_side_wall = rheology::side_wall_dissipation(s, w, x);
    b.dissipation_cone = rheology::cone_dissipation(s, w, x);
    b.dissipation_piston = rheology::piston_dissipation(s, x);
    b.kinetic_rate = kinetic_rate(s, x);
    return b;
}

/// All terms with the Walters model of the scene (Jenike's rule).
template <class T>
power_balance<T> evaluate_balance(const scene<T>& s, const discharge_state<T>& x) {
    return evaluate_balance(s, stress::make_walters(s), x);
}

} // namespace grandis::energy
