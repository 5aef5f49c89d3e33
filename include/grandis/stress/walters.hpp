#pragma once
// Walters' model of the stresses in a discharging silo (paper Sec. "Pressure from
// Walters model" and Appendix A), with Jenike's rule for the wall yield locus and the
// orifice correction beta of Ferreyra et al. All stresses in Pa; h is the depth below
// the piston (free surface), z the height of the whole column.

#include <cmath>
#include <cstdint>
#include <limits>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>

/// \namespace grandis::stress
/// Stresses in the silo column: Janssen's and Walters' models.
namespace grandis::stress {

namespace detail {
/// sec(delta) = sqrt(1 + tan^2) without overflow (tan^2 overflows beyond 1.3e154).
template <class T>
T sec_from_tan(const T& tan_delta) {
    using std::sqrt;
    if (tan_delta <= T(1)) return T(sqrt(T(1) + tan_delta * tan_delta));
    const T inv = T(T(1) / tan_delta);
    return T(tan_delta * sqrt(T(1) + inv * inv));
}
/// sin(delta) from tan(delta), finite for every finite tan(delta) > 0.
template <class T>
T sin_from_tan(const T& tan_delta) {
    using std::sqrt;
    if (tan_delta <= T(1)) return T(tan_delta / sqrt(T(1) + tan_delta * tan_delta));
    const T inv = T(T(1) / tan_delta);
    return T(T(1) / sqrt(T(1) + inv * inv));
}
}  // namespace detail

/// tan(phi) of the wall yield locus by Jenike's rule, Eq. (ec-jenike):
/// tan(phi) = mu_wall if sin(delta) >= mu_wall, else sin(delta).
template <class T>
T jenike_tan_phi(const T& tan_delta, const T& wall_friction) {
    const T sin_delta = detail::sin_from_tan(tan_delta);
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
/// The series is summed to the precision of T (math::sum_series); series_not_converged
/// if max_terms are not enough.
template <class T>
T walters_one_minus_y(const T& c, std::uintmax_t max_terms = math::series_max_terms) {
    if (c >= T(0.5)) return T(T(1) - walters_y(c));
    T a = math::ratio<T>(3, 8);  // a_2
    T cn = T(1);                 // c^{n-1}
    int n = 1;
    const T sum = math::sum_series<T>(
        "walters_one_minus_y", c,
        [&] {
            ++n;
            if (n > 2) a = T(a * (T(n - 1) - math::ratio<T>(3, 2)) / T(n));  // a_n = a_{n-1} (n - 5/2)/n
            cn = T(cn * c);
            return T(a * cn);
        },
        max_terms);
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
    const T& t = tan_delta;
    const T root = detail::sec_from_tan(t);
    const T sin_delta = detail::sin_from_tan(t);
    const T one_minus_sin = T(T(1) / (root * (root + t)));  // 1 - sin(delta), no cancellation
    // c = tan^2(phi)/tan^2(delta); below tan(delta) = 1e-150 squared after the division
    // (the squares underflow)
    const T ratio = T(tan_phi / t);
    const T c = t >= T(1e-150) ? T(tan_phi * tan_phi / (t * t)) : T(ratio * ratio);
    if (t <= T(1)) {
        const T cos2 = T(T(1) / (T(1) + t * t));
        // Eq. (eq-B)'s denominator 1 + sin^2 - 2 y sin = (1 - sin)^2 + 2 sin (1 - y): each part
        // positive, so no digits are lost when y -> 1 and sin(delta) -> 1.
        const T denominator = T(one_minus_sin * one_minus_sin + T(2) * sin_delta * walters_one_minus_y(c));
        return T(cos2 / denominator);  // Eq. (eq-B) / tan(phi)
    }
    // tan(delta) > 1: numerator and denominator times tan^2(delta), so that cos^2(delta) and
    // 1 - y(c) (both -> 0 as tan(delta) -> inf) are not formed: cos^2 tan^2 = sin^2, and
    // tan^2 (1 - y(c)) = tan^2(phi) (1 - y(c))/c, with (1 - y)/c -> 1/4 as c -> 0.
    const T t_one_minus_sin = T(t * one_minus_sin);
    const T one_minus_y_over_c = c < T(1e-100) ? T(T(1) / T(4) + c / T(24)) : T(walters_one_minus_y(c) / c);
    const T denominator = T(t_one_minus_sin * t_one_minus_sin + T(2) * sin_delta * tan_phi * tan_phi * one_minus_y_over_c);
    return T(sin_delta * sin_delta / denominator);  // Eq. (eq-B) / tan(phi)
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
/// rule and Eq. (eq-B). Requires tan(phi) >= 0 and B >= 0. A frictionless wall,
/// tan(phi) = 0, needs B = 0 (B = K_W tan(phi)); its redirection ratio K_W is Eq. (eq-B)'s
/// at tan(phi) = 0 for the scene's tan(delta), so that the closure of a scene with
/// wall_friction = 0 (flow::closure_from_scene) gives make_walters(s) again.
template <class T>
walters_model<T> make_walters(const scene<T>& s, const T& tan_phi, const T& B) {
    if (!(math::to_double(tan_phi) >= 0)) throw invalid_parameter("tan_phi", math::to_double(tan_phi), "[0, inf)");
    if (!(math::to_double(B) >= 0)) throw invalid_parameter("B", math::to_double(B), "[0, inf)");
    if (tan_phi == T(0)) {
        if (!(B == T(0)))
            throw invalid_parameter("B", math::to_double(B), "[0, 0] with tan_phi = 0 (B = K_W tan(phi): a frictionless wall carries no weight)");
        const T ratio = walters_stress_ratio(s.constants.tan_delta, tan_phi);
        return {bulk_density(s), s.silo.silo_diameter, s.gravity, tan_phi, B, ratio, s.constants.beta, piston_pressure(s)};
    }
    return {bulk_density(s), s.silo.silo_diameter, s.gravity, tan_phi, B, T(B / tan_phi), s.constants.beta, piston_pressure(s)};
}

namespace detail {
/// Beyond x = 4Bh/D_s = 1e10, e^-x < 10^-(4e9): nothing next to 1 in any precision
/// grandis uses. The column is saturated there and its factors are formed without x
/// (4Bh/D_s may overflow): h (1-e^-x)/x = D_s/(4B), h (x - 1 + e^-x)/x^2 = D_s/(4B) (1 - 1/x).
inline constexpr double saturated_x = 1e10;

template <class T>
T saturation_depth(const walters_model<T>& w) {
    return T(w.silo_diameter / (T(4) * w.B));  // D_s/(4B), Eq. (eq-asint-inf)
}
}  // namespace detail

/// sigma_zz at depth h below the piston, Eq. (eq-walters2):
/// g rho_b D_s/(4B) [1 - e^{-4Bh/D_s}] + beta P e^{-4Bh/D_s}, written as
/// g rho_b h (1-e^-x)/x + beta P e^-x (x = 4Bh/D_s) so that B -> 0 is hydrostatic.
template <class T>
T sigma_zz(const walters_model<T>& w, const T& depth) {
    using std::exp;
    if (!(depth >= T(0))) throw invalid_parameter("depth", math::to_double(depth), "[0, inf) m below the piston");
    const T x = T(4) * w.B * depth / w.silo_diameter;
    if (x > T(detail::saturated_x)) return T(w.gravity * w.bulk_density * detail::saturation_depth(w) + w.beta * w.piston_pressure * exp(-x));
    // h (1-e^-x)/x <= min(h, D_s/(4B)) is formed before the weight g rho_b multiplies it,
    // so that a column whose g rho_b h overflows still has its (saturated) stress
    return T(w.gravity * w.bulk_density * (depth * math::one_minus_exp_over_x(x)) + w.beta * w.piston_pressure * exp(-x));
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
    if (!(z >= T(0))) throw invalid_parameter("column_height", math::to_double(z), "[0, inf) m");
    const T x = T(4) * w.B * z / w.silo_diameter;
    if (x > T(detail::saturated_x))
        return T(w.stress_ratio * (w.gravity * w.bulk_density * (detail::saturation_depth(w) * (T(1) - T(1) / x)) +
                                   w.beta * w.piston_pressure / x));
    return T(w.stress_ratio * (w.gravity * w.bulk_density * (z * math::exp_remainder2_over_x2(x)) +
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
    /// e^{-4 B z / D_s}, the decay factor both share (1 at z = 0).
    T decay{1};
};

namespace detail {
/// column_stresses without the check of the height: for z slightly below 0 the analytic
/// continuation of the same formulas (a solver's trial step just past the empty silo).
template <class T>
column_stress<T> column_stresses_continued(const walters_model<T>& w, const T& column_height) {
    using std::abs;
    const T& z = column_height;
    const T x = T(4) * w.B * z / w.silo_diameter;
    const T weight = w.gravity * w.bulk_density;
    const T bp = w.beta * w.piston_pressure;
    if (x > T(detail::saturated_x)) {
        using std::exp;
        const T zs = detail::saturation_depth(w);
        const T e = exp(-x);
        return {T(weight * zs + bp * e), T(w.stress_ratio * (weight * (zs * (T(1) - T(1) / x)) + bp / x)), e};
    }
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
    // (x - 1 + e^-x)/x^2, divided by x twice: x^2 overflows for x > 1.3e154 (tall columns)
    const T g2 = abs(x) < T(0.25) ? math::exp_remainder2_over_x2(x) : T((em1 + x) / x / x);
    // z f and z g2 are bounded by D_s/(4B) (saturation): formed before the weight g rho_b,
    // whose product with z alone may overflow
    return {T(weight * (z * f) + bp * e), T(w.stress_ratio * (weight * (z * g2) + bp * f)), e};
}
}  // namespace detail

/// base_sigma_zz and mean_sigma_rr at column height z >= 0 (m) with one exponential.
template <class T>
column_stress<T> column_stresses(const walters_model<T>& w, const T& column_height) {
    if (!(column_height >= T(0))) throw invalid_parameter("column_height", math::to_double(column_height), "[0, inf) m");
    return detail::column_stresses_continued(w, column_height);
}

/// Walters' model as a stress model (core/components.hpp) of the work-energy balance:
/// Eqs. (eq-walters2) and (eq-walters3) with their derivatives in the column height z,
///   d sigma^0_zz/dz = e^{-x} (g rho_b - 4 B beta P / D_s),  d^2/dz^2 = -(4B/D_s) times that,
///   sigma_rr(base) = (B/tan phi) sigma^0_zz   (Eq. eq-waltersrr),
/// x = 4 B z / D_s; the column mean times z is the integral of sigma_rr, so its
/// derivatives are sigma_rr at the base and (B/tan phi) d sigma^0_zz/dz.
template <class T = double>
class walters_stress {
public:
    /// The scalar type.
    using value_type = T;
    /// From a Walters model (stress::make_walters, with Jenike's rule or a closure).
    explicit walters_stress(const walters_model<T>& w)
        : model_(w),
          k4_(T(T(4) * w.B / w.silo_diameter)),
          slope0_(T(w.gravity * w.bulk_density - T(T(4) * w.B / w.silo_diameter) * (w.beta * w.piston_pressure))) {}

    /// The stresses of a column of height z (m): Eqs. (eq-walters2), (eq-walters3) for z >= 0,
    /// their analytic continuation just below (a solver's trial step past the empty silo). A
    /// NaN height gives NaN stresses (a solver's failed trial step: its right-hand side then
    /// reports the state undefined); the checked entries are column_stresses and
    /// flow::quasi_static_model::head.
    [[nodiscard]] column_stress_state<T> column(const T& height) const {
        const auto cs = detail::column_stresses_continued(model_, height);
        column_stress_state<T> c;
        c.height = height;
        c.base_sigma_zz = cs.base_sigma_zz;
        c.base_sigma_zz_dz = T(cs.decay * slope0_);
        c.base_sigma_zz_dz2 = T(-k4_ * c.base_sigma_zz_dz);
        c.mean_sigma_rr = cs.mean_sigma_rr;
        c.base_sigma_rr = T(model_.stress_ratio * cs.base_sigma_zz);
        c.base_sigma_rr_dz = T(model_.stress_ratio * c.base_sigma_zz_dz);
        return c;
    }
    /// D_s / (4 B) (m): the height over which the stresses saturate; +inf for B = 0.
    [[nodiscard]] T decay_height() const {
        return k4_ > T(0) ? T(T(1) / k4_) : T(std::numeric_limits<double>::infinity());
    }
    /// The Walters model behind it.
    [[nodiscard]] const walters_model<T>& model() const { return model_; }

private:
    walters_model<T> model_;
    T k4_;
    T slope0_;
};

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
/// The column mean of sigma_rr for a tall column of height z > 0 (m): the saturated
/// form g D_s/(4 tan phi) [rho_b + (beta P/g - rho_b D_s/(4B))/z] (Pa; B > 0).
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
/// The column mean of sigma_rr as z -> 0: (B/tan phi) beta P (Pa).
template <class T>
T mean_sigma_rr_empty(const walters_model<T>& w) {
    return T(w.stress_ratio * w.beta * w.piston_pressure);
}

} // namespace grandis::stress
