#pragma once
// The power terms of the work-energy balance, Eq. (energy-balance):
//   dK_in/dt = W_g + W_p - W_out - W_el - W_d
// for the grains inside the silo. Each term is a component of the balance
// (core/components.hpp: a head, a cubic rate coefficient or an inertia); the functions below
// evaluate one term's power at a state (M, its rate dM/dt < 0 while discharging, and its
// second derivative) from that component, so each formula is written once, in its term.
// Powers in W. The dissipation W_d is in rheology/dissipation.hpp; W_el is neglected by the
// model (the paper's Sec. "Elastic energy") and measured only in the DEM kernel.

#include <string_view>

#include <grandis/core/components.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>

namespace grandis::energy {

/// W_g, Eq. (wg): the column's weight. Head M / (rho_b A_s), the height of the column, so
/// W_g = g Q M / (rho_b A_s) = -dU_g/dt with U_g = g M^2 / (2 rho_b A_s).
template <class T = double>
struct gravity_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "gravity";
    /// M / (rho_b A_s) (m) and its derivatives in M.
    [[nodiscard]] mass_jet<T> head(const column_point<T>& c) const {
        return {T(c.mass / c.mass_per_height), T(T(1) / c.mass_per_height), T(0)};
    }
};

/// The quasi-static part of W_p, Eq. (wp): the piston's weight g M_p pushing the column
/// down at z' = dM/dt / (rho_b A_s). Head M_p / (rho_b A_s).
template <class T = double>
struct piston_weight_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "piston_weight";
    /// M_p (kg), the piston mass.
    T piston_mass{0};
    /// M_p / (rho_b A_s) (m), independent of M.
    [[nodiscard]] mass_jet<T> head(const column_point<T>& c) const { return {T(piston_mass / c.mass_per_height), T(0), T(0)}; }
};

/// The piston-acceleration part of W_p, Eq. (eq:wp1). Newton's law for the piston (height
/// z = M/(rho_b A_s), pushed up by the grains with N) gives M_p z'' = N - M_p g, so the force
/// it exerts on the grains is M_p (g + z''), not M_p (g - z'') as printed in the paper
/// (erratum 3): the power -M_p M' M'' / (rho_b A_s)^2, an inertia M_p / (rho_b A_s)^2.
template <class T = double>
struct piston_inertia_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "piston_inertia";
    /// M_p (kg), the piston mass.
    T piston_mass{0};
    /// M_p / (rho_b A_s)^2 (m^2/kg).
    [[nodiscard]] mass_jet<T> inertia(const column_point<T>& c) const {
        const T& a = c.mass_per_height;
        return {T(piston_mass / (a * a)), T(0), T(0)};
    }
};

/// W_out, Eq. (wout): the kinetic energy carried out by the grains leaving at
/// v_out = Q / (rho_o A_o) (A_o with the effective orifice), W_out = Q^3 / (2 (rho_o A_o)^2):
/// a cubic coefficient 1 / (2 (rho_o A_o)^2).
template <class T = double>
struct outflow_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "outflow";
    /// rho_o A_o (kg/m): the outlet density times the effective orifice area.
    T outlet_mass_per_length{1};
    /// 1 / (2 (rho_o A_o)^2) (m^2/kg^2).
    [[nodiscard]] T rate_cubed() const {
        return T(T(1) / (T(2) * outlet_mass_per_length * outlet_mass_per_length));
    }
};

/// Second term of Eq. (k-in), (M')^3 / (8 (rho_b A_s)^2): the kinetic energy lost with the
/// mass leaving the column, a cubic coefficient -1 / (8 (rho_b A_s)^2) (it feeds the flow).
/// Keeping it is the orifice-plate model (docs/reports/derivations.md).
template <class T = double>
struct column_kinetic_loss_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "column_kinetic_loss";
    /// rho_b A_s (kg/m).
    T mass_per_height{1};
    /// -1 / (8 (rho_b A_s)^2) (m^2/kg^2).
    [[nodiscard]] T rate_cubed() const { return T(T(-1) / (T(8) * mass_per_height * mass_per_height)); }
};

/// First term of Eq. (k-in), M M' M'' / (4 (rho_b A_s)^2): the column's acceleration with
/// v_cm = Q / (2 rho_b A_s) (Eqs. kinetic-cm2, q-vcm), an inertia M / (4 (rho_b A_s)^2).
template <class T = double>
struct column_acceleration_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "column_acceleration";
    /// M / (4 (rho_b A_s)^2) (m^2/kg) and its slope in M.
    [[nodiscard]] mass_jet<T> inertia(const column_point<T>& c) const {
        const T k = T(T(1) / (T(4) * c.mass_per_height * c.mass_per_height));
        return {T(c.mass * k), k, T(0)};
    }
};

/// W_g = -g M dM/dt / (rho_b A_s), Eq. (wg): minus the rate of U_g = g M^2 / (2 rho_b A_s).
template <class T>
T gravity_power(const scene<T>& s, const discharge_state<T>& x) {
    return term_power(gravity_term<T>{}, bare_point(s, x.mass), x, s.gravity);
}

/// Quasi-static part of the piston power, Eq. (wp): -g M_p dM/dt / (rho_b A_s).
template <class T>
T piston_power_quasistatic(const scene<T>& s, const discharge_state<T>& x) {
    return term_power(piston_weight_term<T>{s.piston_mass}, bare_point(s, x.mass), x, s.gravity);
}

/// Piston-acceleration part of W_p, -M_p M' M'' / (rho_b^2 A_s^2) (piston_inertia_term).
template <class T>
T piston_power_acceleration(const scene<T>& s, const discharge_state<T>& x) {
    return term_power(piston_inertia_term<T>{s.piston_mass}, bare_point(s, x.mass), x, s.gravity);
}

/// Full piston power, Eq. (eq:wp1) with the sign of its second term corrected.
template <class T>
T piston_power(const scene<T>& s, const discharge_state<T>& x) {
    return T(piston_power_quasistatic(s, x) + piston_power_acceleration(s, x));
}

/// W_out = -(dM/dt)^3 / (2 rho_o^2 A_o^2), Eq. (wout) (outflow_term; positive: it leaves).
template <class T>
T outflow_power(const scene<T>& s, const discharge_state<T>& x) {
    return T(-term_power(outflow_term<T>{T(outlet_density(s) * orifice_area(s))}, bare_point(s, x.mass), x, s.gravity));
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

/// First term of Eq. (k-in): M M' M'' / (4 rho_b^2 A_s^2), the column's acceleration
/// (column_acceleration_term; a rate of kinetic energy, so minus the term's power).
template <class T>
T kinetic_rate_acceleration(const scene<T>& s, const discharge_state<T>& x) {
    return T(-term_power(column_acceleration_term<T>{}, bare_point(s, x.mass), x, s.gravity));
}

/// Second term of Eq. (k-in): (M')^3 / (8 rho_b^2 A_s^2), kinetic energy lost with the
/// mass (column_kinetic_loss_term). Keeping only this term gives the orifice-plate
/// correction (docs/reports/derivations.md).
template <class T>
T kinetic_rate_mass_loss(const scene<T>& s, const discharge_state<T>& x) {
    const auto c = bare_point(s, x.mass);
    return T(-term_power(column_kinetic_loss_term<T>{c.mass_per_height}, c, x, s.gravity));
}

/// dK_in/dt of the centre of mass, Eq. (k-in), both terms.
template <class T>
T kinetic_rate(const scene<T>& s, const discharge_state<T>& x) {
    return T(kinetic_rate_acceleration(s, x) + kinetic_rate_mass_loss(s, x));
}

} // namespace grandis::energy
