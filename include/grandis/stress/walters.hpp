#pragma once
// Walters' model of the stresses in a discharging silo (paper Sec. "Pressure from
// Walters model" and Appendix A), with Jenike's rule for the wall yield locus and the
// orifice correction beta of Ferreyra et al. All stresses in Pa; h is the depth below
// the piston (free surface), z the height of the whole column.

#include <cmath>
#include <limits>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>

namespace grandis::stress {

/// tan(phi) of the wall yield locus by Jenike's rule, Eq. (ec-jenike):
/// tan(phi) = mu_wall if sin(delta) >= mu_wall, else sin(delta).
template <class T>
T jenike_tan_phi(const T& tan_delta, const T& wall_friction) {
    using std::sqrt;
    const T sin_delta = tan_delta / sqrt(T(1) + tan_delta * tan_delta);
    return (sin_delta >= wall_friction) ? T(wall_friction) : T(sin_delta);
}

/// y(c) = 2/(3c) [1 - (1-c)^{3/2}] of Eq. (eq-B), for c in [0, 1].
/// 1 - (1-c)^{3/2} = -expm1(3/2 log1p(-c)) keeps full precision as c -> 0, where the
/// naive form loses every digit (c < 1e-16 gives y = 0 instead of 1); y(0) = 1.
template <class T>
T walters_y(const T& c) {
    if (c == T(0)) return T(1);
    const T one_minus_power = -math::expm1(T(math::ratio<T>(3, 2) * math::log1p(T(-c))));
    return T(T(2) * one_minus_power / (T(3) * c));
}

/// 1 - y(c) = (2/3) sum_{n>=2} a_n c^{n-1}, a_n the (all positive) coefficients of
/// (1-c)^{3/2} = sum a_n c^n beyond n = 1. Needed because Walters' denominator
/// 1 + sin^2 - 2 y sin cancels when y -> 1 and sin(delta) -> 1; the series has no
/// cancellation and is used for c < 1/2 (beyond, 1 - y is computed directly: y < 0.9).
template <class T>
T walters_one_minus_y(const T& c) {
    using std::abs;
    if (c >= T(0.5)) return T(T(1) - walters_y(c));
    T a = math::ratio<T>(3, 8);  // a_2
    T cn = T(1);                 // c^{n-1} for n = 2... times c below
    T sum = T(0);
    const T eps = std::numeric_limits<T>::epsilon();
    for (int n = 2; n < 2000; ++n) {
        cn = n == 2 ? c : T(cn * c);
        const T term = T(a * cn);
        sum += term;
        if (abs(term) <= eps * sum * T(0.01)) break;
        a = T(a * (T(n) - math::ratio<T>(3, 2)) / T(n + 1));  // a_{n+1} = a_n (n - 3/2)/(n + 1)
    }
    return T(T(2) * sum / T(3));
}

/// The textbook form of y(c), kept only to show (in tests) where it fails.
template <class T>
T walters_y_naive(const T& c) {
    using std::pow;
    return T(T(2) / (T(3) * c) * (T(1) - pow(T(1) - c, math::ratio<T>(3, 2))));
}

/// Walters' redirection ratio K_W = B / tan(phi) = sigma_rr / sigma_zz (Eqs. eq-B and
/// eq-waltersrr). Computed without dividing by tan(phi) so that a frictionless wall
/// (tan(phi) = 0) is finite. Requires 0 <= tan(phi) <= tan(delta).
template <class T>
T walters_stress_ratio(const T& tan_delta, const T& tan_phi) {
    using std::sqrt;
    if (!(math::to_double(tan_delta) > 0))
        throw invalid_parameter("tan_delta", math::to_double(tan_delta), "(0, inf)");
    if (!(tan_phi >= T(0) && tan_phi <= tan_delta))
        throw invalid_parameter("tan_phi", math::to_double(tan_phi),
                                "[0, tan_delta]: Walters' B is complex for tan(phi) > tan(delta)");
    const T t2 = tan_delta * tan_delta;
    const T root = sqrt(T(1) + t2);
    const T cos2 = T(1) / (T(1) + t2);
    const T sin_delta = tan_delta / root;
    const T one_minus_sin = T(T(1) / (root * (root + tan_delta)));  // 1 - sin(delta), no cancellation
    const T c = tan_phi * tan_phi / t2;
    // Eq. (eq-B)'s denominator 1 + sin^2 - 2 y sin = (1 - sin)^2 + 2 sin (1 - y): each part
    // positive, so no digits are lost when y -> 1 and sin(delta) -> 1.
    const T denominator = T(one_minus_sin * one_minus_sin + T(2) * sin_delta * walters_one_minus_y(c));
    return T(cos2 / denominator);  // Eq. (eq-B) / tan(phi)
}

/// Walters' B(delta, phi), Eq. (eq-B).
template <class T>
T walters_B(const T& tan_delta, const T& tan_phi) {
    return T(tan_phi * walters_stress_ratio(tan_delta, tan_phi));
}

/// Everything the Walters stresses need, gathered once per scene.
template <class T = double>
struct walters_model {
    T bulk_density;    ///< rho_b (kg/m^3)
    T silo_diameter;   ///< D_s (m)
    T gravity;         ///< g (m/s^2)
    T tan_phi;         ///< wall yield locus, Eq. (ec-jenike)
    T B;               ///< Eq. (eq-B)
    T stress_ratio;    ///< B / tan(phi), Eq. (eq-waltersrr)
    T beta;            ///< orifice correction, Eq. (eq-walters2); 1 gives Eq. (eq-walterszz)
    T piston_pressure; ///< P = g M_p / A_s (Pa)
};

/// Builds the Walters model of a scene (tan(phi) by Jenike's rule from tan(delta) and
/// the grains' wall friction).
template <class T>
walters_model<T> make_walters(const scene<T>& s) {
    const T tan_phi = jenike_tan_phi(s.constants.tan_delta, s.grains.wall_friction);
    const T ratio = walters_stress_ratio(s.constants.tan_delta, tan_phi);
    return {bulk_density(s), s.silo.silo_diameter, s.gravity, tan_phi, T(tan_phi * ratio), ratio,
            s.constants.beta, piston_pressure(s)};
}

/// The Walters model of a scene with the wall yield locus and B given directly (e.g.
/// measured, or the Hagen closure tan(phi) = mu_o, B = 1/4) instead of from Jenike's
/// rule and Eq. (eq-B). Requires tan(phi) > 0 and B >= 0.
template <class T>
walters_model<T> make_walters(const scene<T>& s, const T& tan_phi, const T& B) {
    if (!(math::to_double(tan_phi) > 0)) throw invalid_parameter("tan_phi", math::to_double(tan_phi), "(0, inf)");
    if (!(math::to_double(B) >= 0)) throw invalid_parameter("B", math::to_double(B), "[0, inf)");
    return {bulk_density(s), s.silo.silo_diameter, s.gravity, tan_phi, B, T(B / tan_phi), s.constants.beta, piston_pressure(s)};
}

/// sigma_zz at depth h below the piston, Eq. (eq-walters2):
/// g rho_b D_s/(4B) [1 - e^{-4Bh/D_s}] + beta P e^{-4Bh/D_s}, written as
/// g rho_b h (1-e^-x)/x + beta P e^-x (x = 4Bh/D_s) so that B -> 0 is hydrostatic.
template <class T>
T sigma_zz(const walters_model<T>& w, const T& depth) {
    using std::exp;
    const T x = T(4) * w.B * depth / w.silo_diameter;
    return T(w.gravity * w.bulk_density * depth * math::one_minus_exp_over_x(x) + w.beta * w.piston_pressure * exp(-x));
}

/// sigma_rr at depth h, Eq. (eq-waltersrr): (B / tan phi) sigma_zz.
template <class T>
T sigma_rr(const walters_model<T>& w, const T& depth) {
    return T(w.stress_ratio * sigma_zz(w, depth));
}

/// sigma_zz at the base of a column of height z (the sigma^0_zz of Eq. diff).
template <class T>
T base_sigma_zz(const walters_model<T>& w, const T& column_height) {
    return sigma_zz(w, column_height);
}

/// Column mean of sigma_rr over 0 <= h <= z, Eq. (eq-walters3):
/// (B/tan phi) [ g rho_b z (x - 1 + e^-x)/x^2 + beta P (1 - e^-x)/x ],  x = 4Bz/D_s.
/// Algebraically identical to the paper's form but free of its cancellations; exact at
/// z = 0 (beta P B/tan phi, Eq. eq-asint-0).
template <class T>
T mean_sigma_rr(const walters_model<T>& w, const T& column_height) {
    const T& z = column_height;
    const T x = T(4) * w.B * z / w.silo_diameter;
    return T(w.stress_ratio * (w.gravity * w.bulk_density * z * math::exp_remainder2_over_x2(x) +
                               w.beta * w.piston_pressure * math::one_minus_exp_over_x(x)));
}

/// Both stresses Eq. (diff) needs at one column height, sharing one exponential: the
/// base sigma^0_zz (eq-walters2 at h = z) and the column mean of sigma_rr (eq-walters3).
/// Identical to base_sigma_zz and mean_sigma_rr (to rounding), about twice as fast.
template <class T = double>
struct column_stress {
    /// sigma^0_zz at the base (Pa), Eq. (eq-walters2).
    T base_sigma_zz;
    /// The column mean of sigma_rr (Pa), Eq. (eq-walters3).
    T mean_sigma_rr;
};

template <class T>
column_stress<T> column_stresses(const walters_model<T>& w, const T& column_height) {
    using std::abs;
    const T& z = column_height;
    const T x = T(4) * w.B * z / w.silo_diameter;
    // one transcendental call: expm1 where e^-x ~ 1 (1 + expm1 is then exact enough),
    // exp where e^-x is small (e - 1 has no cancellation there, 1 + expm1 would)
    T e, em1;  // e^-x and e^-x - 1
    if (x < T(0.5)) {
        em1 = math::expm1(T(-x));
        e = T(T(1) + em1);
    } else {
        using std::exp;
        e = exp(-x);
        em1 = T(e - T(1));
    }
    const T f = x == T(0) ? T(1) : T(-em1 / x);                                     // (1 - e^-x)/x
    const T g2 = abs(x) < T(0.25) ? math::exp_remainder2_over_x2(x) : T((em1 + x) / (x * x));  // (x - 1 + e^-x)/x^2
    const T gz = w.gravity * w.bulk_density * z;
    const T bp = w.beta * w.piston_pressure;
    return {T(gz * f + bp * e), T(w.stress_ratio * (gz * g2 + bp * f))};
}

/// Eq. (eq-walters3) exactly as printed, kept only to show in tests where it fails
/// (0/0 at z = 0, cancellation for small z).
template <class T>
T mean_sigma_rr_naive(const walters_model<T>& w, const T& z) {
    using std::exp;
    const T ds = w.silo_diameter;
    return T(w.gravity * w.bulk_density * ds / (T(4) * w.tan_phi) +
             ds * (T(1) - exp(-T(4) * w.B * z / ds)) / (T(4) * z * w.tan_phi) *
                 (w.beta * w.piston_pressure - w.gravity * w.bulk_density * ds / (T(4) * w.B)));
}

/// Tall-column limits, Eq. (eq-asint-inf).
template <class T>
T base_sigma_zz_tall(const walters_model<T>& w) {
    if (!(math::to_double(w.B) > 0))
        throw invalid_parameter("B", math::to_double(w.B), "(0, inf): without wall friction the stress never saturates");
    return T(w.gravity * w.bulk_density * w.silo_diameter / (T(4) * w.B));
}
template <class T>
T mean_sigma_rr_tall(const walters_model<T>& w, const T& column_height) {
    if (!(math::to_double(w.B) > 0))
        throw invalid_parameter("B", math::to_double(w.B), "(0, inf): without wall friction the stress never saturates");
    // g D_s/(4 tan phi) [rho_b + (beta P/g - rho_b D_s/(4B))/z], written with B/tan(phi)
    // times D_s/(4B) so that it needs no division by tan(phi).
    const T ds = w.silo_diameter;
    return T(w.stress_ratio * ds / (T(4) * w.B) *
             (w.gravity * w.bulk_density + (w.beta * w.piston_pressure - w.gravity * w.bulk_density * ds / (T(4) * w.B)) / column_height));
}

/// Vanishing-column limits, Eq. (eq-asint-0).
template <class T>
T base_sigma_zz_empty(const walters_model<T>& w) {
    return T(w.beta * w.piston_pressure);
}
template <class T>
T mean_sigma_rr_empty(const walters_model<T>& w) {
    return T(w.stress_ratio * w.beta * w.piston_pressure);
}

} // namespace grandis::stress
