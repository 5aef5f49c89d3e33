#pragma once
// Scalar helpers that work for double, Boost.Multiprecision numbers and Boost.Math
// autodiff variables alike, so that every component can be templated on the scalar.

#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include <boost/math/constants/constants.hpp>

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

namespace detail {
// Kept out of grandis::math so that the unqualified calls below cannot find
// grandis::math::expm1 itself; ADL finds boost::multiprecision's overloads. Autodiff
// variables have no expm1/log1p: below |x| = 1/2 their Taylor series is summed in T, so
// value and derivatives keep full precision (exp(x) - 1 would lose both near 0).
template <class T>
T expm1_impl(const T& x) {
    if constexpr (requires { x.derivative(0); }) {
        using std::abs;
        using std::exp;
        if (abs(x) < T(0.5)) {
            T term = x, sum = x;
            for (int n = 2; n < 60; ++n) {
                term = T(term * x / T(n));
                sum += term;
                if (abs(term) <= std::numeric_limits<T>::epsilon() * abs(sum) * T(0.01)) break;
            }
            return sum;
        }
        return T(exp(x) - T(1));
    } else {
        using std::expm1;
        return T(expm1(x));
    }
}
template <class T>
T log1p_impl(const T& x) {
    if constexpr (requires { x.derivative(0); }) {
        using std::abs;
        using std::log;
        if (abs(x) < T(0.5)) {
            T power = x, sum = x;
            for (int n = 2; n < 200; ++n) {
                power = T(-power * x);
                const T term = T(power / T(n));
                sum += term;
                if (abs(term) <= std::numeric_limits<T>::epsilon() * abs(sum) * T(0.01)) break;
            }
            return sum;
        }
        return T(log(T(1) + x));
    } else {
        using std::log1p;
        return T(log1p(x));
    }
}
} // namespace detail

/// e^x - 1 without cancellation, for double, Boost.Multiprecision and autodiff variables.
template <class T>
T expm1(const T& x) { return detail::expm1_impl(x); }

/// log(1 + x) without cancellation, on the same terms as expm1.
template <class T>
T log1p(const T& x) { return detail::log1p_impl(x); }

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
/// x = 0.25 a Taylor series is used (alternating, terms x^n/(n+2)!; enough terms for
/// the precision of T).
template <class T>
T exp_remainder2_over_x2(const T& x) {
    using std::abs;
    if (abs(x) < T(0.25)) {
        // sum_{n>=0} (-x)^n / (n+2)!
        T term = T(1) / T(2);  // n = 0
        T sum = term;
        const T eps = std::numeric_limits<T>::epsilon();
        for (int n = 1; n < 200; ++n) {
            term = T(-term * x / T(n + 2));
            sum += term;
            if (abs(term) <= eps * abs(sum) * T(0.01)) break;
        }
        return sum;
    }
    return T((expm1(T(-x)) + x) / (x * x));
}

} // namespace grandis::math
