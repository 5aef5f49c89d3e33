#pragma once
// The state types every part of the theory shares: the kinematic state of the column, a
// value with its first two derivatives in the mass, and the stresses of a column of given
// height. They sit in core/ so that the stress models (stress/), the power terms
// (energy/, rheology/) and the balance assembled from them (energy/balance.hpp) depend
// on them and not on each other.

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

/// A quantity f(M) with its first two derivatives in the mass M: f, df/dM, d^2f/dM^2.
/// The balance's head H(M) is one; the dynamics need its slope (the right-hand side of
/// the regular quasi-static system) and its curvature (the Jacobian).
template <class T = double>
struct mass_jet {
    T value{0};      ///< f
    T slope{0};      ///< df/dM (units of f per kg)
    T curvature{0};  ///< d^2f/dM^2 (units of f per kg^2)

    /// The sum of two jets (the head of a balance is the sum of its terms' heads).
    friend mass_jet operator+(const mass_jet& a, const mass_jet& b) {
        return {T(a.value + b.value), T(a.slope + b.slope), T(a.curvature + b.curvature)};
    }
    /// The jet times a constant.
    friend mass_jet operator*(const T& k, const mass_jet& a) { return {T(k * a.value), T(k * a.slope), T(k * a.curvature)}; }
};

/// What a stress model gives at one column height z (m): the base stress sigma^0_zz(z) of
/// Eq. (diff) with its first two derivatives in z, the column mean \<sigma_rr\>(z), and the
/// wall stress sigma_rr at the base with its derivative in z. The last two are the first
/// and second derivatives of the integral of sigma_rr over the column, z \<sigma_rr\>.
/// All in Pa, Pa/m, Pa/m^2.
template <class T = double>
struct column_stress_state {
    T height{0};                  ///< z (m), the column height
    T base_sigma_zz{0};           ///< sigma^0_zz(z) (Pa): vertical stress on the base
    T base_sigma_zz_dz{0};        ///< d sigma^0_zz / dz (Pa/m)
    T base_sigma_zz_dz2{0};       ///< d^2 sigma^0_zz / dz^2 (Pa/m^2)
    T mean_sigma_rr{0};           ///< \<sigma_rr\>(z) (Pa): the wall stress averaged over the column
    T base_sigma_rr{0};           ///< sigma_rr at the base (Pa) = d(z \<sigma_rr\>)/dz
    T base_sigma_rr_dz{0};        ///< d sigma_rr(base) / dz (Pa/m)
};

/// The column at mass M: its mass, the mass per unit height rho_b A_s (kg/m), and the
/// stress model's state at the height z = M / (rho_b A_s). What a balance term reads.
template <class T = double>
struct column_point {
    T mass{0};             ///< M (kg)
    T mass_per_height{0};  ///< rho_b A_s (kg/m)
    column_stress_state<T> stress{};  ///< the stresses at z = M / (rho_b A_s)

    /// sigma^0_zz as a function of M (Pa, Pa/kg, Pa/kg^2).
    [[nodiscard]] mass_jet<T> base_sigma_zz() const {
        const T& a = mass_per_height;
        return {stress.base_sigma_zz, T(stress.base_sigma_zz_dz / a), T(stress.base_sigma_zz_dz2 / (a * a))};
    }
};

/// A quasi-static flow rate and the head under its square root, Eq. (diff).
template <class T = double>
struct rate_result {
    T flow_rate;   ///< Q (kg/s); 0 when arrested
    T head;        ///< H (m), the bracket of Eq. (diff)
    bool flowing;  ///< false when H <= 0: no real solution, the column arrests
};

} // namespace grandis
