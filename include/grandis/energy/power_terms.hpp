#pragma once
// The power terms of the work-energy balance, Eq. (energy-balance):
//   dK_in/dt = W_g + W_p - W_out - W_el - W_d
// for the grains inside the silo, as functions of the mass M, its rate dM/dt (< 0 while
// discharging) and its second derivative. Powers in W. The dissipation W_d is in
// rheology/dissipation.hpp; W_el is neglected by the model (the paper's Sec. "Elastic
// energy") and measured only in the DEM kernel.

#include <grandis/core/parameters.hpp>

namespace grandis {

/// The kinematic state of the column: M (kg), dM/dt (kg/s), d^2M/dt^2 (kg/s^2).
template <class T = double>
struct discharge_state {
    /// M (kg), the mass in the silo
    T mass;
    T mass_rate;          ///< dM/dt; negative while the silo empties (Q = -dM/dt)
    /// d^2M/dt^2 (kg/s^2)
    T mass_acceleration{0};
};

namespace energy {

/// W_g = -g M dM/dt / (rho_b A_s), Eq. (wg): minus the rate of U_g = g M^2 / (2 rho_b A_s).
template <class T>
T gravity_power(const scene<T>& s, const discharge_state<T>& x) {
    return T(-s.gravity * x.mass * x.mass_rate / (bulk_density(s) * silo_area(s)));
}

/// Quasi-static part of the piston power, Eq. (wp): -g M_p dM/dt / (rho_b A_s).
template <class T>
T piston_power_quasistatic(const scene<T>& s, const discharge_state<T>& x) {
    return T(-s.gravity * s.piston_mass * x.mass_rate / (bulk_density(s) * silo_area(s)));
}

/// Piston-acceleration part of W_p. Newton's law for the piston (height z = M/(rho_b A_s),
/// pushed up by the grains with N) gives M_p z'' = N - M_p g, so the force it exerts on the
/// grains is M_p (g + z''), not M_p (g - z'') as printed in the paper (erratum 3), and
/// W_p = -M_p (g + z'') z' has the term  -M_p M' M'' / (rho_b^2 A_s^2).
template <class T>
T piston_power_acceleration(const scene<T>& s, const discharge_state<T>& x) {
    const T rb_as = bulk_density(s) * silo_area(s);
    return T(-s.piston_mass * x.mass_rate * x.mass_acceleration / (rb_as * rb_as));
}

/// Full piston power, Eq. (eq:wp1) with the sign of its second term corrected.
template <class T>
T piston_power(const scene<T>& s, const discharge_state<T>& x) {
    return T(piston_power_quasistatic(s, x) + piston_power_acceleration(s, x));
}

/// W_out = -(dM/dt)^3 / (2 rho_o^2 A_o^2), Eq. (wout): the kinetic energy carried out by
/// grains leaving at v_out = -(dM/dt)/(rho_o A_o) (A_o with the effective orifice).
template <class T>
T outflow_power(const scene<T>& s, const discharge_state<T>& x) {
    const T ro_ao = outlet_density(s) * orifice_area(s);
    return T(-x.mass_rate * x.mass_rate * x.mass_rate / (T(2) * ro_ao * ro_ao));
}

/// Exit speed v_out = -(dM/dt) / (rho_o A_o) (m/s); the paper's Eq. (bernoulli) writes
/// dM/dt / (rho_o^2 A_o^2), an erratum (wrong units and sign).
template <class T>
T outflow_speed(const scene<T>& s, const discharge_state<T>& x) {
    return T(-x.mass_rate / (outlet_density(s) * orifice_area(s)));
}

/// Centre-of-mass kinetic energy K_cm = M v_cm^2 / 2 with v_cm = -dM/dt / (2 rho_b A_s),
/// Eqs. (kinetic-cm2) and (q-vcm).
template <class T>
T kinetic_energy(const scene<T>& s, const discharge_state<T>& x) {
    const T rb_as = bulk_density(s) * silo_area(s);
    return T(x.mass * x.mass_rate * x.mass_rate / (T(8) * rb_as * rb_as));
}

/// First term of Eq. (k-in): M M' M'' / (4 rho_b^2 A_s^2), the column's acceleration.
template <class T>
T kinetic_rate_acceleration(const scene<T>& s, const discharge_state<T>& x) {
    const T rb_as = bulk_density(s) * silo_area(s);
    return T(x.mass * x.mass_rate * x.mass_acceleration / (T(4) * rb_as * rb_as));
}

/// Second term of Eq. (k-in): (M')^3 / (8 rho_b^2 A_s^2), kinetic energy lost with the
/// mass. Keeping only this term gives the orifice-plate correction (docs/theory.md).
template <class T>
T kinetic_rate_mass_loss(const scene<T>& s, const discharge_state<T>& x) {
    const T rb_as = bulk_density(s) * silo_area(s);
    return T(x.mass_rate * x.mass_rate * x.mass_rate / (T(8) * rb_as * rb_as));
}

/// dK_in/dt of the centre of mass, Eq. (k-in), both terms.
template <class T>
T kinetic_rate(const scene<T>& s, const discharge_state<T>& x) {
    return T(kinetic_rate_acceleration(s, x) + kinetic_rate_mass_loss(s, x));
}

} // namespace energy
} // namespace grandis
