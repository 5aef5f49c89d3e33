#pragma once
// Empirical flow laws: the paper's final-rate scaling (Eq. eq:scaling), the linear
// model of Peng et al. (2021) and the exponential form Q(M) the paper fits to DEM data
// (Fig. 2). Its fit, with intervals: analysis::fit_exponential_rate_lm (analysis/fits.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>

namespace grandis::flow {

/// A value with the validity range its source states.
template <class T = double>
struct empirical_result {
    T flow_rate;               ///< kg/s
    bool within_validity;      ///< both conditions below hold
    bool silo_narrow_enough;   ///< D_s < 10 D_o
    bool pressure_high_enough; ///< P > 10 g rho_b D_s
};

/// Q_end = chi sqrt(rho_b P) (D_o - k d)^3 / D_s, Eq. (eq:scaling) (kg/s); the paper
/// states it for D_s < 10 D_o and P > 10 g rho_b D_s, reported in the result.
template <class T>
empirical_result<T> final_rate_empirical(const scene<T>& s) {
    using std::sqrt;
    const T rb = bulk_density(s);
    const T p = piston_pressure(s);
    const T de = effective_orifice_diameter(s);
    const T ds = s.silo.silo_diameter;
    empirical_result<T> r{T(s.constants.chi * sqrt(rb * p) * de * de * de / ds), false, false, false};
    r.silo_narrow_enough = ds < T(10) * s.silo.orifice_diameter;
    r.pressure_high_enough = p > T(10) * s.gravity * rb * ds;
    r.within_validity = r.silo_narrow_enough && r.pressure_high_enough;
    return r;
}

/// Peng et al. (2021): Q = Q_free + a P, with a (kg/(s Pa)) fitted to their suspended-wall
/// silo; the paper (Fig. presion) finds it good at low P and wrong at high P. Q_free and P
/// must be finite and >= 0, a finite (a fitted slope may have either sign), and so must
/// the rate be finite; otherwise invalid_parameter names the argument.
template <class T>
T peng_linear_rate(const T& free_rate, const T& pressure_coefficient, const T& pressure) {
    const double q = math::to_double(free_rate), a = math::to_double(pressure_coefficient), p = math::to_double(pressure);
    if (!std::isfinite(q)) throw invalid_parameter("free_rate", q, "finite real numbers");
    if (!(q >= 0)) throw invalid_parameter("free_rate", q, "[0, inf) kg/s");
    if (!std::isfinite(a)) throw invalid_parameter("pressure_coefficient", a, "finite real numbers");
    if (!std::isfinite(p)) throw invalid_parameter("pressure", p, "finite real numbers");
    if (!(p >= 0)) throw invalid_parameter("pressure", p, "[0, inf) Pa");
    const T rate = T(free_rate + pressure_coefficient * pressure);
    if (!std::isfinite(math::to_double(rate))) {
        char bound[32];
        std::snprintf(bound, sizeof bound, "%.6g", std::numeric_limits<double>::max() / std::abs(a));
        std::string range = "at most ";
        range += bound;
        range += " Pa given the pressure coefficient (beyond, Q_free + a P is not a finite number)";
        throw invalid_parameter("pressure", p, range);
    }
    return rate;
}

/// Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini, the paper's fit form (Fig. 2).
template <class T = double>
struct exponential_rate {
    T initial_rate;  ///< Q_ini = Q(M -> inf) (kg/s)
    T final_rate;    ///< Q_end = Q(M -> 0) (kg/s)
    T decay_mass;    ///< M_decay (kg)

    /// Q(M) (kg/s) at the mass in the silo M (kg).
    [[nodiscard]] T operator()(const T& mass) const {
        using std::exp;
        return T((final_rate - initial_rate) * exp(-mass / decay_mass) + initial_rate);
    }
};

} // namespace grandis::flow
