#pragma once
// Janssen's model of a static column: the wall carries part of the weight through
// friction, so the vertical stress saturates with depth. Used to check the base
// pressure of a filled (not discharging) silo, e.g. in the DEM kernel, and, as
// janssen_stress, a stress model of the work-energy balance (core/components.hpp) that
// replaces Walters' (energy::work_energy_balance::with_stress).

#include <cmath>
#include <limits>

#include <grandis/core/components.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/state.hpp>

namespace grandis::stress {

/// Inputs of Janssen's model. K is the redirection coefficient sigma_rr/sigma_zz and
/// wall_friction the (fully mobilised) wall friction coefficient.
template <class T = double>
struct janssen_parameters {
    T bulk_density;    ///< rho_b (kg/m^3)
    T silo_diameter;   ///< D_s (m)
    T K;               ///< sigma_rr / sigma_zz (dimensionless)
    T wall_friction;   ///< mu_w
    T gravity{9.81};   ///< g (m/s^2)
    T surcharge{0};    ///< pressure on the free surface (Pa)
};

/// Janssen length lambda = D_s / (4 K mu_w): the depth over which the stress saturates.
template <class T>
T janssen_length(const janssen_parameters<T>& p) {
    return p.silo_diameter / (T(4) * p.K * p.wall_friction);
}

/// Saturation stress sigma_inf = rho_b g lambda (Pa).
template <class T>
T janssen_saturation_stress(const janssen_parameters<T>& p) {
    return p.bulk_density * p.gravity * janssen_length(p);
}

/// Vertical stress at depth h below the free surface (Pa):
/// sigma_zz = rho_b g h (1 - e^{-h/lambda})/(h/lambda) + q e^{-h/lambda}.
/// Written with (1 - e^-x)/x so that K mu_w -> 0 gives hydrostatics without 0/0.
template <class T>
T janssen_vertical_stress(const janssen_parameters<T>& p, const T& depth) {
    using std::exp;
    const T x = T(4) * p.K * p.wall_friction * depth / p.silo_diameter;
    return p.bulk_density * p.gravity * depth * math::one_minus_exp_over_x(x) + p.surcharge * exp(-x);
}

/// Depth at which a static column of this kind reaches the given fraction of its
/// saturation stress (no surcharge): h = -lambda ln(1 - fraction).
template <class T>
T janssen_depth_for_fraction(const janssen_parameters<T>& p, const T& fraction) {
    return -janssen_length(p) * math::log1p(T(-fraction));
}

/// Janssen's column as a stress model (core/components.hpp): the column of height z (m)
/// with its free surface (carrying the surcharge q) at the top and the base at depth z,
///   sigma^0_zz(z) = janssen_vertical_stress(z),
///   d sigma^0_zz/dz = (g rho_b - k q) e^{-k z},  d^2/dz^2 = -k times that,  k = 4 K mu_w / D_s,
///   sigma_rr = K sigma_zz at every depth (Janssen's redirection), so the column mean is
///   \<sigma_rr\> = (K/z) int_0^z sigma_zz = K (g rho_b z (x - 1 + e^{-x})/x^2 + q (1 - e^{-x})/x),
///   x = k z, and its derivatives in z are K sigma^0_zz and K d sigma^0_zz/dz.
/// Walters' model (walters_stress) is this column with K mu_w = B, K = B / tan(phi) and
/// q = beta P; a researcher's K and mu_w (a measured wall friction, a Rankine K) give
/// the classic Janssen silo instead.
template <class T = double>
class janssen_stress {
public:
    /// The scalar type.
    using value_type = T;
    /// From Janssen's parameters (K >= 0, mu_w >= 0: K mu_w = 0 is the hydrostatic column).
    explicit janssen_stress(const janssen_parameters<T>& p)
        : p_(p), k_(T(T(4) * p.K * p.wall_friction / p.silo_diameter)),
          slope0_(T(p.gravity * p.bulk_density - T(T(4) * p.K * p.wall_friction / p.silo_diameter) * p.surcharge)) {}

    /// The stresses of a column of height z (m).
    [[nodiscard]] column_stress_state<T> column(const T& height) const {
        using std::exp;
        const T x = T(k_ * height);
        const T e = exp(-x);
        column_stress_state<T> c;
        c.height = height;
        c.base_sigma_zz = janssen_vertical_stress(p_, height);
        c.base_sigma_zz_dz = T(slope0_ * e);
        c.base_sigma_zz_dz2 = T(-k_ * c.base_sigma_zz_dz);
        // (x - 1 + e^-x)/x^2 -> 1/2 and (1 - e^-x)/x -> 1 at x = 0 (hydrostatics)
        const T weight = T(p_.gravity * p_.bulk_density);
        c.mean_sigma_rr = T(p_.K * (weight * (height * math::exp_remainder2_over_x2(x)) +
                                    p_.surcharge * math::one_minus_exp_over_x(x)));
        c.base_sigma_rr = T(p_.K * c.base_sigma_zz);
        c.base_sigma_rr_dz = T(p_.K * c.base_sigma_zz_dz);
        return c;
    }
    /// lambda = D_s / (4 K mu_w) (m), janssen_length; +inf for K mu_w = 0.
    [[nodiscard]] T decay_height() const {
        return k_ > T(0) ? T(T(1) / k_) : T(std::numeric_limits<double>::infinity());
    }
    /// The parameters.
    [[nodiscard]] const janssen_parameters<T>& parameters() const { return p_; }

private:
    janssen_parameters<T> p_;
    T k_;
    T slope0_;
};

} // namespace grandis::stress
