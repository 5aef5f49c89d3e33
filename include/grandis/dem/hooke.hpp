#pragma once
// The kernel's second contact law: LIGGGHTS' `pair_style gran model hooke tangential
// history` (tangential_damping on, the default), written from the equations of
// LIGGGHTS-PUBLIC 3.8 src/normal_model_hooke.h, src/tangential_model_history.h and
// src/global_properties.cpp (characteristicVelocity), no code copied. With the
// characteristic velocity V (LIGGGHTS' global property characteristicVelocity):
//   k_n = 16/15 sqrt(R*) Y* (15 m* V^2 / (16 sqrt(R*) Y*))^(1/5),   k_t = k_n,
//   gamma_n = sqrt(4 m* k_n ln^2 e / (ln^2 e + pi^2)) = -2 beta sqrt(m* k_n),   gamma_t = gamma_n,
// F_n = k_n delta - gamma_n v_n, and the Coulomb-limited history spring of contact.hpp.
// k_n is the secant stiffness of a Hertz impact at speed V (the linear spring whose
// undamped impact at V reaches Hertz's peak overlap), constant over a contact: the
// restitution coefficient is e at every impact speed and the contact time
// pi / sqrt(k_n / m* - gamma_n^2 / (4 m*^2)) does not depend on it.

#include <cmath>
#include <numbers>

#include <grandis/dem/contact.hpp>

namespace grandis::dem {

/// The hooke/history law's factors for one pair of materials: with q = sqrt(R*),
/// k_n = kn_f q (vq m* / q)^(1/5), k_t = k_n, gamma_n = gamma_t = g sqrt(m* k_n).
/// Computed once per loop, not per contact.
struct hooke_factors {
    double kn_f;        ///< 16/15 Y* (Pa)
    double vq;          ///< 15 V^2 / (16 Y*) (m^2 s^-2 Pa^-1)
    double g;           ///< -2 beta (>= 0; 0 for e = 1)
    double friction;    ///< mu (Coulomb)
    bool limit_force;   ///< LIGGGHTS' limitForce (contact_constants::limit_force)

    /// The factors of the constants c (c.characteristic_velocity > 0).
    static hooke_factors of(const contact_constants& c) {
        const double V = c.characteristic_velocity;
        return {16.0 / 15.0 * c.Y_eff, 15.0 * V * V / (16.0 * c.Y_eff), -2.0 * c.beta, c.friction, c.limit_force};
    }
    /// k_n (N/m) of a contact with R* = r_eff, m* = m_eff.
    [[nodiscard]] double kn(double r_eff, double m_eff) const {
        const double q = std::sqrt(r_eff);
        return kn_f * q * std::pow(vq * m_eff / q, 0.2);
    }
};

/// k_n, k_t, gamma_n, gamma_t of a Hooke contact with R* = r_eff (m) and m* = m_eff (kg),
/// whatever the overlap.
inline hertz_coefficients hooke(const contact_constants& c, double r_eff, double m_eff) {
    const hooke_factors f = hooke_factors::of(c);
    const double kn = f.kn(r_eff, m_eff), gn = f.g * std::sqrt(m_eff * kn);
    return {kn, kn, gn, gn};
}

/// Elastic energy of a Hooke normal contact: k_n delta^2 / 2 (J).
inline double hooke_elastic_energy(double kn, double delta) { return 0.5 * kn * delta * delta; }

/// The hooke/history law with hertz_history_law's arguments and conventions (contact.hpp);
/// the dissipated power books gamma_n vn^2 (or k_n delta vn lost to limitForce's clip) and
/// the tangential terms of coulomb_history (k_t does not change with delta: no
/// stiffening term).
template <bool Advance, bool Tally = true>
inline contact_forces hooke_history_law(const hooke_factors& f, double r_eff, double m_eff, double delta, double nx, double ny,
                                        double nz, double vn, double vtx, double vty, double vtz, double* shear, double dt,
                                        double& dissipation) {
    const double kn = f.kn(r_eff, m_eff), kt = kn;
    const double gn = f.g * std::sqrt(m_eff * kn), gt = gn;
    const double fel = kn * delta;
    double fn = fel - gn * vn;
    if (f.limit_force && fn < 0.0) {
        if constexpr (Tally) dissipation += fel * vn;
        fn = 0.0;
    } else if constexpr (Tally) {
        dissipation += gn * vn * vn;
    }
    contact_forces r{fn, {0.0, 0.0, 0.0}, kn, kt, 0.0};
    coulomb_history<Advance, Tally>(kt, gt, f.friction, nx, ny, nz, vtx, vty, vtz, shear, dt, dissipation, r);
    return r;
}

/// Evaluates the hooke/history law for the constants c (as hertz_history()).
inline contact_result hooke_history(const contact_constants& c, double r_eff, double m_eff, double delta, const double n[3],
                                    double vn, const double vt[3], double shear[3], double dt, bool advance_history = true) {
    const hooke_factors f = hooke_factors::of(c);
    double diss = 0.0;
    const contact_forces k = advance_history
                                 ? hooke_history_law<true>(f, r_eff, m_eff, delta, n[0], n[1], n[2], vn, vt[0], vt[1], vt[2], shear, dt, diss)
                                 : hooke_history_law<false>(f, r_eff, m_eff, delta, n[0], n[1], n[2], vn, vt[0], vt[1], vt[2], shear, dt, diss);
    return {k.fn, {k.ft[0], k.ft[1], k.ft[2]}, diss, k.kn, k.kt};
}

/// Velocity-Verlet stability bound 2/omega of a Hooke contact, omega^2 = k_n / m*.
inline double hooke_verlet_bound(double kn, double m_eff) { return 2.0 / std::sqrt(kn / m_eff); }

} // namespace grandis::dem
