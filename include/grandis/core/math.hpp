#pragma once
// Scalar helpers that work for double, Boost.Multiprecision numbers and Boost.Math
// autodiff variables alike, so that every component can be templated on the scalar.

#include <cmath>
#include <cstdint>
#include <string_view>
#include <limits>
#include <type_traits>
#include <utility>

#include <boost/math/constants/constants.hpp>
#include <boost/math/tools/series.hpp>

#include <grandis/core/error.hpp>

/// \namespace grandis::math
/// Scalar helpers for double, Boost.Multiprecision and autodiff alike, and least squares.
namespace grandis::math {

/// Converts to double for messages and flags; works for any scalar grandis supports.
template <class T>
double to_double(const T& x) {
    if constexpr (std::is_arithmetic_v<T>) {
        return static_cast<double>(x);
    } else if constexpr (requires { static_cast<double>(x); }) {
        return static_cast<double>(x);
    } else {
        return static_cast<double>(x.derivative(0)); // autodiff fvar: its value
    }
}

/// pi in the precision of T (a literal double would cap a multiprecision reference at
/// 16 digits). For autodiff variables, a constant of the underlying value type: acos(-1)
/// would carry an infinite derivative and turn every derivative into NaN.
template <class T>
T pi() {
    if constexpr (requires(const T& x) { x.derivative(0); }) {
        using value_type = std::decay_t<decltype(std::declval<const T&>().derivative(0))>;
        return T(pi<value_type>());
    } else {
        return boost::math::constants::pi<T>();
    }
}

/// Ratio of two integers in the precision of T (exact for multiprecision).
template <class T>
T ratio(int num, int den) {
    return T(num) / T(den);
}

/// Default budget of terms for the series below: every scalar grandis supports (double,
/// 50-digit multiprecision, autodiff variables of either) converges in far fewer (a 50-digit
/// walters_one_minus_y at c -> 1/2, the slowest, needs about 180).
inline constexpr std::uintmax_t series_max_terms = 1000;

/// The term generator boost::math::tools::sum_series expects (it reads result_type).
template <class T, class Next>
struct series_terms {
    using result_type = T;                    ///< the scalar of the terms
    Next* next;                               ///< the generator of the next term
    T operator()() { return T((*next)()); }   ///< the next term
};

/// Sums the series whose terms next() returns, starting from init, with
/// boost::math::tools::sum_series until a term falls below eps(T)/100 of the sum; throws
/// series_not_converged naming `function` (and its argument) if max_terms terms do not
/// reach that. max_terms >= 1.
template <class T, class Next>
T sum_series(std::string_view function, const T& argument, Next next, std::uintmax_t max_terms, const T& init = T(0)) {
    series_terms<T, Next> g{&next};
    if (max_terms < 1) throw series_not_converged(function, to_double(argument), max_terms);
    const T factor = T(std::numeric_limits<T>::epsilon() * T(0.01));
    std::uintmax_t used = max_terms;
    const T sum = boost::math::tools::sum_series(g, factor, used, init);
    if (used >= max_terms) throw series_not_converged(function, to_double(argument), max_terms);
    return sum;
}

namespace detail {
// Kept out of grandis::math so that the unqualified calls below cannot find
// grandis::math::expm1 itself; ADL finds boost::multiprecision's overloads. Autodiff
// variables have no expm1/log1p: below |x| = 1/2 their Taylor series is summed in T, so
// value and derivatives keep full precision (exp(x) - 1 would lose both near 0).
template <class T>
T expm1_impl(const T& x, std::uintmax_t max_terms) {
    if constexpr (requires { x.derivative(0); }) {
        using std::abs;
        using std::exp;
        if (abs(x) < T(0.5)) {
            // sum_{n>=1} x^n/n!
            T term = x;
            int n = 1;
            return math::sum_series<T>("expm1", x, [&] { term = T(term * x / T(++n)); return term; }, max_terms, x);
        }
        return T(exp(x) - T(1));
    } else {
        (void)max_terms;
        using std::expm1;
        return T(expm1(x));
    }
}
template <class T>
T log1p_impl(const T& x, std::uintmax_t max_terms) {
    if constexpr (requires { x.derivative(0); }) {
        using std::abs;
        using std::log;
        if (abs(x) < T(0.5)) {
            // sum_{n>=1} -(-x)^n/n
            T power = x;
            int n = 1;
            return math::sum_series<T>("log1p", x, [&] { power = T(-power * x); return T(power / T(++n)); }, max_terms, x);
        }
        return T(log(T(1) + x));
    } else {
        (void)max_terms;
        using std::log1p;
        return T(log1p(x));
    }
}
} // namespace detail

/// e^x - 1 without cancellation, for double, Boost.Multiprecision and autodiff variables.
/// max_terms bounds the series summed for autodiff variables (series_not_converged beyond).
template <class T>
T expm1(const T& x, std::uintmax_t max_terms = series_max_terms) { return detail::expm1_impl(x, max_terms); }

/// log(1 + x) without cancellation, on the same terms as expm1.
template <class T>
T log1p(const T& x, std::uintmax_t max_terms = series_max_terms) { return detail::log1p_impl(x, max_terms); }

/// (1 - e^-x)/x, continuous at x = 0 where it equals 1.
/// Written with expm1 so that it keeps full precision for x down to the smallest
/// normal numbers; the naive form loses every digit below x ~ 1e-16.
template <class T>
T one_minus_exp_over_x(const T& x) {
    if (x == T(0)) return T(1);
    return T(-expm1(T(-x)) / x);
}

/// (x - 1 + e^-x)/x^2, continuous at 0 where it equals 1/2. This is the factor by which
/// the column mean of the self-weight part of the Walters stress differs from
/// hydrostatics; the direct form cancels catastrophically for small x, so below
/// x = 0.25 a Taylor series is used (alternating, terms x^n/(n+2)!, summed to the
/// precision of T; series_not_converged if max_terms are not enough). Beyond, the direct
/// form divides by x twice, so that it stays finite (about 1/x) where x^2 overflows.
template <class T>
T exp_remainder2_over_x2(const T& x, std::uintmax_t max_terms = series_max_terms) {
    using std::abs;
    if (abs(x) < T(0.25)) {
        // sum_{n>=0} (-x)^n / (n+2)!
        T term = T(1) / T(2);  // n = 0
        int n = 0;
        return sum_series<T>("exp_remainder2_over_x2", x, [&] { ++n; term = T(-term * x / T(n + 2)); return term; },
                             max_terms, term);
    }
    return T((expm1(T(-x)) + x) / x / x);
}

} // namespace grandis::math
