#pragma once
// The contact law of the DEM kernel: LIGGGHTS' `pair_style gran model hertz tangential
// history` (with `limitForce on`), written from its documented equations and checked
// against LIGGGHTS-PUBLIC 3.8 src/normal_model_hertz.h, src/tangential_model_history.h,
// src/surface_model_default.h and src/global_properties.cpp (see docs/reports/dem_kernel.md for the
// line-by-line comparison). Closed forms for tests: Hertz contact time, peak overlap,
// Rayleigh time, the Verlet stability bound.

#include <algorithm>
#include <cmath>
#include <numbers>

namespace grandis::dem {

/// Elastic and frictional properties of one material (grain or wall).
struct material {
    double young_modulus{70e6}; ///< Y (Pa)
    double poisson_ratio{0.25}; ///< nu
};

/// Y* = 1 / ((1 - nu_i^2)/Y_i + (1 - nu_j^2)/Y_j)  (LIGGGHTS createYeff).
inline double effective_young(const material& a, const material& b) {
    return 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.young_modulus +
                  (1.0 - b.poisson_ratio * b.poisson_ratio) / b.young_modulus);
}

/// G* = 1 / (2 (2 - nu_i)(1 + nu_i)/Y_i + 2 (2 - nu_j)(1 + nu_j)/Y_j)  (LIGGGHTS createGeff).
inline double effective_shear(const material& a, const material& b) {
    return 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.young_modulus +
                  2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.young_modulus);
}

/// beta = ln e / sqrt(ln^2 e + pi^2)  (LIGGGHTS createBetaEff); 0 for e = 1.
inline double damping_beta(double restitution) {
    const double l = std::log(restitution);
    return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

/// The constants of one kind of contact (material pair), from which the per-contact
/// coefficients follow with R*, m* and delta.
struct contact_constants {
    double Y_eff{};    ///< Y* (Pa)
    double G_eff{};    ///< G* (Pa)
    double beta{};     ///< beta (<= 0)
    double friction{}; ///< mu (Coulomb)
    /// LIGGGHTS' `limitForce on`: clip an attractive (damping-dominated) normal force to 0.
    /// Off by default, as in LIGGGHTS: the damping law reproduces e only without the clip
    /// (with it, e = 0.5 becomes 0.550, see docs/dem.md).
    bool limit_force{false};
    /// LIGGGHTS' characteristicVelocity V (m/s): the impact speed whose Hertz peak overlap
    /// the Hooke law's linear spring reaches (hooke.hpp); the Hertz law does not read it.
    double characteristic_velocity{0};

    /// The constants of a contact between materials a and b: Y* and G* from both,
    /// beta from the restitution coefficient e in (0, 1], Coulomb friction mu >= 0,
    /// and (for the Hooke law) the characteristic velocity V.
    static contact_constants make(const material& a, const material& b, double restitution, double friction,
                                  bool limit_force = false, double characteristic_velocity = 0) {
        return {effective_young(a, b), effective_shear(a, b), damping_beta(restitution), friction, limit_force,
                characteristic_velocity};
    }
};

/// The coefficients of one Hertz contact at overlap delta (LIGGGHTS normal_model_hertz.h):
/// S_n = 2 Y* sqrt(R* delta), S_t = 8 G* sqrt(R* delta), k_n = 4/3 Y* sqrt(R* delta),
/// k_t = S_t, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*).
struct hertz_coefficients {
    /// \var kn
    /// k_n: normal stiffness, F_n = k_n delta (N/m)
    /// \var kt
    /// k_t: tangential stiffness, F_t = -k_t xi for the history xi (N/m)
    /// \var gamman
    /// gamma_n: normal damping coefficient (kg/s, >= 0; 0 for e = 1)
    /// \var gammat
    /// gamma_t: tangential damping coefficient (kg/s, >= 0; 0 for e = 1)
    double kn, kt, gamman, gammat;
};

/// sqrt(5/6), the factor of LIGGGHTS' damping coefficients gamma_n, gamma_t.
inline constexpr double sqrt_five_sixths = 0.91287092917527685576161630466800355658790782499663875;

/// The hertz/history law's factors for one pair of materials: with s = sqrt(R* delta),
/// k_n = kn_f s, k_t = kt_f s, gamma_n = gn_f sqrt(s m*), gamma_t = gt_f sqrt(s m*)
/// (LIGGGHTS normal_model_hertz.h: S_n = 2 Y* s, S_t = 8 G* s, k_n = 4/3 Y* s, k_t = S_t,
/// gamma = -2 sqrt(5/6) beta sqrt(S m*)). Computed once per loop, not per contact.
struct hertz_factors {
    double kn_f;        ///< 4/3 Y* (Pa)
    double kt_f;        ///< 8 G* (Pa)
    double gn_f;        ///< -2 sqrt(5/6) beta sqrt(2 Y*) (sqrt(Pa))
    double gt_f;        ///< -2 sqrt(5/6) beta sqrt(8 G*) (sqrt(Pa))
    double friction;    ///< mu (Coulomb)
    bool limit_force;   ///< LIGGGHTS' limitForce (contact_constants::limit_force)

    /// The factors of the constants c.
    static hertz_factors of(const contact_constants& c) {
        const double g = -2.0 * sqrt_five_sixths * c.beta;
        return {4.0 / 3.0 * c.Y_eff, 8.0 * c.G_eff, g * std::sqrt(2.0 * c.Y_eff), g * std::sqrt(8.0 * c.G_eff), c.friction,
                c.limit_force};
    }
};

/// k_n, k_t, gamma_n, gamma_t of a contact at overlap delta (m, > 0) with effective
/// radius r_eff = R* (m) and mass m_eff = m* (kg).
inline hertz_coefficients hertz(const contact_constants& c, double r_eff, double m_eff, double delta) {
    const hertz_factors f = hertz_factors::of(c);
    const double s = std::sqrt(r_eff * delta), sm = std::sqrt(s * m_eff);
    return {f.kn_f * s, f.kt_f * s, f.gn_f * sm, f.gt_f * sm};
}

/// Elastic (Hertz) energy of a normal contact: 8/15 Y* sqrt(R*) delta^(5/2) (J).
inline double hertz_elastic_energy(const contact_constants& c, double r_eff, double delta) {
    return 8.0 / 15.0 * c.Y_eff * std::sqrt(r_eff) * delta * delta * std::sqrt(delta);
}

/// Energy (J) the tangential spring gains when its stiffness changes from last step's
/// k_t(delta + v_n dt) to k_t(delta) under the stored history xi: (k_t - k_t,old) |xi|^2 / 2,
/// k_t proportional to sqrt(delta) (the Hertz-Mindlin stiffness of hertz()).
inline double history_stiffening_energy(double kt, double delta, double vn, double dt, const double xi[3]) {
    const double xi2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
    if (xi2 == 0.0) return 0.0;
    const double delta_old = delta + vn * dt;
    const double kt_old = delta_old > 0.0 ? kt * std::sqrt(delta_old / delta) : 0.0;
    return 0.5 * (kt - kt_old) * xi2;
}

/// Result of one contact evaluation: forces on "i" (the partner gets the opposite),
/// and the power dissipated in the contact (W), for the energy balance.
struct contact_result {
    double fn;          ///< normal force along n (< 0: attractive, only without limit_force)
    double ft[3];       ///< tangential force on i
    double dissipation; ///< power dissipated (normal damping + tangential damping or slip)
    /// \var kn
    /// k_n of hertz() at this overlap (N/m)
    double kn, kt;      ///< the stiffnesses used
};

/// A force evaluation that keeps the history (advance_history = false: the same state
/// evaluated again, as LIGGGHTS' setup with shearupdate = 0) meets histories that the
/// last update left exactly on the Coulomb limit. Within this relative margin of the limit
/// it counts the contact as sliding, so rounding of |F_t| cannot turn a sliding contact
/// into a sticking one (which would add the tangential damping force).
inline constexpr double coulomb_recheck_margin = 1.0 - 1e-9;

/// The forces of one contact from hertz_history_law.
struct contact_forces {
    double fn;        ///< normal force along n (N; < 0: attractive, only without limit_force)
    double ft[3];     ///< tangential force on i (N)
    double kn;        ///< k_n at this overlap (N/m)
    double kt;        ///< k_t at this overlap (N/m)
    double history2;  ///< |xi|^2 of the history after the evaluation (m^2; 0 when the law ran without Tally)
};

/// The tangential history spring with Coulomb's limit, shared by the contact laws
/// (LIGGGHTS tangential_model_history.h): kt, gt: k_t and gamma_t of the contact; r.fn: its
/// normal force (set); n, vt, shear, dt, Advance, Tally as hertz_history_law. Advance: add
/// vt dt to the history, project it on the tangent plane; F_t = -k_t xi, and if
/// k_t |xi| > mu |F_n|, F_t scaled to mu |F_n| and xi = -F_t / k_t (no damping), else
/// F_t -= gamma_t vt. Fills r.ft (and r.history2 with Tally); books gamma_t |vt|^2 and the
/// projected spring energy when sticking, the Coulomb force's power on the slip less the
/// spring's change when sliding.
template <bool Advance, bool Tally>
inline void coulomb_history(double kt, double gt, double friction, double nx, double ny, double nz, double vtx, double vty,
                            double vtz, double* shear, double dt, double& dissipation, contact_forces& r) {
    double* sh = shear;
    double s2_old = 0.0;
    if constexpr (Tally) s2_old = sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2];
    // The history used: in place when advancing, else a copy (the stored one stays).
    double kept[3];
    double rsht = 0.0;  // the part of the history the projection removes
    if constexpr (Advance) {
        sh[0] += vtx * dt;
        sh[1] += vty * dt;
        sh[2] += vtz * dt;
        rsht = sh[0] * nx + sh[1] * ny + sh[2] * nz;
        sh[0] -= rsht * nx;
        sh[1] -= rsht * ny;
        sh[2] -= rsht * nz;
    } else {
        kept[0] = sh[0];
        kept[1] = sh[1];
        kept[2] = sh[2];
        sh = kept;
    }
    const double slide = Advance ? 1.0 : coulomb_recheck_margin * coulomb_recheck_margin;
    const double s2 = sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2];
    r.ft[0] = -kt * sh[0];
    r.ft[1] = -kt * sh[1];
    r.ft[2] = -kt * sh[2];
    const double ffr = friction * std::abs(r.fn);
    const double fsh2 = kt * kt * s2;
    if (fsh2 > ffr * ffr * slide) {
        if (s2 != 0.0) {
            const double ratio = ffr / std::sqrt(fsh2);
            r.ft[0] *= ratio;
            r.ft[1] *= ratio;
            r.ft[2] *= ratio;
            sh[0] = -r.ft[0] / kt;
            sh[1] = -r.ft[1] / kt;
            sh[2] = -r.ft[2] / kt;
            // Sliding: the Coulomb force's power on the slip velocity less what went into
            // (or came out of) the spring: -F_t . v_t alone counts the onset of sliding
            // twice and is negative when the cap bites on an unloading spring.
            if constexpr (Tally)
                dissipation -= r.ft[0] * vtx + r.ft[1] * vty + r.ft[2] * vtz +
                               0.5 * kt * (sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2] - s2_old) / dt;
        } else {
            r.ft[0] = r.ft[1] = r.ft[2] = 0.0;
        }
    } else {
        r.ft[0] -= gt * vtx;
        r.ft[1] -= gt * vty;
        r.ft[2] -= gt * vtz;
        if constexpr (Tally)  // and the spring energy the projection removed
            dissipation += gt * (vtx * vtx + vty * vty + vtz * vtz) + 0.5 * kt * rsht * rsht / dt;
    }
    if constexpr (Tally) r.history2 = sh[0] * sh[0] + sh[1] * sh[1] + sh[2] * sh[2];
}

/// The hertz/history law, the kernel's default evaluator of the pair loop and wall loop
/// (HOOMD's evaluator pattern; contact_law.hpp). f: the factors of the two materials; r_eff = R*, m_eff = m*
/// (a wall: R* = the grain's radius, m* = its mass); delta: overlap (> 0); n = (nx, ny, nz):
/// unit normal pointing from the partner to i; vn: relative normal velocity (v_i - v_j).n
/// (negative when approaching); vt: relative tangential velocity at the contact point,
/// including rotation; shear: the contact's history xi (LIGGGHTS
/// tangential_model_history.h). Advance: add vt dt, project on the tangent plane, Coulomb
/// rescale with history reset, all in place; otherwise the force of the stored history,
/// left untouched (a re-evaluation within the same step, counting a history within
/// coulomb_recheck_margin of the Coulomb limit as sliding). `dissipation` (W) accumulates
/// the power taken from the relative motion beyond the elastic energy change: gamma_n vn^2
/// (or k_n delta vn lost to limitForce's clip), the energy the spring gains when k_t
/// changes with delta (booked with the losses), gamma_t |vt|^2 and the projected spring
/// energy when sticking, the Coulomb force's power on the slip less the spring's change
/// when sliding. Tally = false leaves `dissipation` untouched and history2 at 0 (forces and
/// histories are the same to the bit): a run that books no energy skips that arithmetic.
template <bool Advance, bool Tally = true>
inline contact_forces hertz_history_law(const hertz_factors& f, double r_eff, double m_eff, double delta, double nx, double ny,
                                        double nz, double vn, double vtx, double vty, double vtz, double* shear, double dt,
                                        double& dissipation) {
    const double s = std::sqrt(r_eff * delta);
    const double sm = std::sqrt(s * m_eff);
    const double kn = f.kn_f * s, kt = f.kt_f * s, gn = f.gn_f * sm, gt = f.gt_f * sm;
    const double fel = kn * delta;
    double fn = fel - gn * vn;
    if (f.limit_force && fn < 0.0) {
        if constexpr (Tally) dissipation += fel * vn;
        fn = 0.0;
    } else if constexpr (Tally) {
        dissipation += gn * vn * vn;
    }
    if constexpr (Tally) dissipation -= history_stiffening_energy(kt, delta, vn, dt, shear) / dt;
    contact_forces r{fn, {0.0, 0.0, 0.0}, kn, kt, 0.0};
    coulomb_history<Advance, Tally>(kt, gt, f.friction, nx, ny, nz, vtx, vty, vtz, shear, dt, dissipation, r);
    return r;
}

/// Evaluates the hertz/history law (hertz_history_law) for the constants c: n, vt and
/// shear as arrays; advance_history = false leaves the history untouched.
inline contact_result hertz_history(const contact_constants& c, double r_eff, double m_eff, double delta,
                                    const double n[3], double vn, const double vt[3], double shear[3],
                                    double dt, bool advance_history = true) {
    const hertz_factors f = hertz_factors::of(c);
    double diss = 0.0;
    const contact_forces k = advance_history
                                 ? hertz_history_law<true>(f, r_eff, m_eff, delta, n[0], n[1], n[2], vn, vt[0], vt[1], vt[2], shear, dt, diss)
                                 : hertz_history_law<false>(f, r_eff, m_eff, delta, n[0], n[1], n[2], vn, vt[0], vt[1], vt[2], shear, dt, diss);
    return {k.fn, {k.ft[0], k.ft[1], k.ft[2]}, diss, k.kn, k.kt};
}

// ---- closed forms ------------------------------------------------------------------------

/// Peak overlap of an undamped Hertz impact at relative speed v:
/// delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5).
inline double hertz_peak_overlap(double Y_eff, double r_eff, double m_eff, double v) {
    return std::pow(15.0 * m_eff * v * v / (16.0 * Y_eff * std::sqrt(r_eff)), 0.4);
}

/// Duration of an undamped Hertz impact: t_H = 2 (delta_max / v) int_0^1 dx/sqrt(1-x^(5/2))
/// = 2 (delta_max / v) (2/5) B(2/5, 1/2) = 2.9432 delta_max / v.
inline double hertz_contact_time(double Y_eff, double r_eff, double m_eff, double v) {
    const double integral = 0.4 * std::tgamma(0.4) * std::sqrt(std::numbers::pi) / std::tgamma(0.9);
    return 2.0 * integral * hertz_peak_overlap(Y_eff, r_eff, m_eff, v) / v;
}

/// Rayleigh time of a grain: pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = Y / (2 (1 + nu)),
/// the same estimate as LIGGGHTS' fix check/timestep/gran.
inline double rayleigh_time(double radius, double density, const material& m) {
    const double G = m.young_modulus / (2.0 * (1.0 + m.poisson_ratio));
    return std::numbers::pi * radius * std::sqrt(density / G) / (0.1631 * m.poisson_ratio + 0.8766);
}

/// Static overlap under a normal force F: F = k_n delta = 4/3 Y* sqrt(R*) delta^(3/2), so
/// delta = (3 F / (4 Y* sqrt(R*)))^(2/3).
inline double hertz_static_overlap(double Y_eff, double r_eff, double force) {
    return std::pow(3.0 * force / (4.0 * Y_eff * std::sqrt(r_eff)), 2.0 / 3.0);
}

/// Velocity-Verlet stability bound 2/omega of a contact at overlap delta: the linearised
/// stiffness dF/d delta = S_n = 2 Y* sqrt(R* delta) over m*.
inline double verlet_stability_bound_at_overlap(double Y_eff, double r_eff, double m_eff, double delta) {
    return 2.0 / std::sqrt(2.0 * Y_eff * std::sqrt(r_eff * delta) / m_eff);
}

/// Velocity-Verlet stability bound 2/omega for the stiffest moment of an impact at speed v
/// (at its peak overlap delta_max).
inline double verlet_stability_bound(double Y_eff, double r_eff, double m_eff, double v) {
    return verlet_stability_bound_at_overlap(Y_eff, r_eff, m_eff, hertz_peak_overlap(Y_eff, r_eff, m_eff, v));
}

} // namespace grandis::dem
