#pragma once
// The two kinds of component the work-energy balance is assembled from (energy/balance.hpp),
// as C++20 concepts.
//
// A stress model gives the stresses of a column of height z (column_stress_state): Walters'
// model with Jenike's rule (stress/walters.hpp) is one; any type with the same two members
// is another.
//
// A balance term is one power of Eq. (energy-balance), with every term moved to one side,
//   sum_i P_i = 0,   P_i = g Q h_i(M) - c_i Q^3 - mu_i(M) Q dQ/dt,   Q = -dM/dt,
// written by the three coefficients a term may have:
//   head h_i(M) (m)        its quasi-static power per unit of discharge rate, divided by g:
//                          the specific work per unit of discharged mass over g. The head of
//                          Eq. (diff) is the sum of the terms' heads;
//   rate_cubed c_i (m^2/kg^2)  a power cubic in Q (the kinetic energy carried out, or lost
//                          with the mass);
//   inertia mu_i(M) (m^2/kg)   a power proportional to Q dQ/dt (the column's and the piston's
//                          acceleration).
// A term has any of the three (at least one) and a name. The balance then gives
//   the quasi-static rate Q(M) = sqrt(g H(M) / c) with H = sum h_i, c = sum c_i,
//   and, with inertia, dQ/dt = (g H - c Q^2) / mu(M), mu = sum mu_i.
// A head may also depend on the rate, h_i(M, Q) (a friction coefficient mu(I) of the shear
// rate): the quasi-static rate is then the root of g H(M, Q) = c Q^2.

#include <concepts>
#include <string_view>

#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>

namespace grandis {

/// A stress model: value_type, the stresses at a column height z (m), and the height over
/// which they approach saturation (m; +inf where they never do, e.g. a frictionless wall).
template <class S>
concept stress_model = requires(const S& s, const typename S::value_type& z) {
    typename S::value_type;
    { s.column(z) } -> std::same_as<column_stress_state<typename S::value_type>>;
    { s.decay_height() } -> std::convertible_to<typename S::value_type>;
};

/// A term with a head h(M) (m): quasi-static power g Q h.
template <class Term, class T>
concept has_head = requires(const Term& t, const column_point<T>& c) {
    { t.head(c) } -> std::same_as<mass_jet<T>>;
};

/// A term with a power cubic in the flow rate, -c Q^3 (c in m^2/kg^2, independent of M).
template <class Term, class T>
concept has_rate_cubed = requires(const Term& t) {
    { t.rate_cubed() } -> std::convertible_to<T>;
};

/// A term with a power -mu(M) Q dQ/dt (mu in m^2/kg; the jet's value and slope are used).
template <class Term, class T>
concept has_inertia = requires(const Term& t, const column_point<T>& c) {
    { t.inertia(c) } -> std::same_as<mass_jet<T>>;
};

/// A head that depends on the flow rate Q as well as on M (has_rate_head): its value
/// h(M, Q) (m) and its slopes in M at fixed Q and in Q at fixed M.
template <class T = double>
struct rate_jet {
    T value{0};       ///< h (m)
    T slope{0};       ///< dh/dM at fixed Q (m/kg)
    T rate_slope{0};  ///< dh/dQ at fixed M (m s/kg)
};

/// A term whose head depends on the flow rate: a quasi-static power g Q h(M, Q) (m), such as
/// a friction coefficient that depends on the shear rate, mu(I) (rheology/mu_of_i.hpp). A
/// balance with one has no closed-form rate: its quasi-static Q(M) solves g H(M, Q) = c Q^2.
template <class Term, class T>
concept has_rate_head = requires(const Term& t, const column_point<T>& c, const T& q) {
    { t.head(c, q) } -> std::same_as<rate_jet<T>>;
};

/// One power of the work-energy balance: a name and at least one of the coefficients (a
/// head h(M) or h(M, Q), a cubic coefficient, an inertia).
template <class Term, class T>
concept balance_term = requires {
    { Term::name } -> std::convertible_to<std::string_view>;
} && (has_head<Term, T> || has_rate_head<Term, T> || has_rate_cubed<Term, T> || has_inertia<Term, T>);

/// The power P = g Q h - c Q^3 - mu Q dQ/dt (W) of one term at a state (h = h(M, Q) for a
/// rate-dependent head) (Q = -dM/dt,
/// dQ/dt = -d^2M/dt^2), with the sign it has on the driving side of the balance: positive
/// where it feeds the flow (gravity, the piston's weight), negative where it takes from it
/// (dissipation, the energy carried out, the column's acceleration).
template <class T, class Term>
    requires balance_term<Term, T>
T term_power(const Term& term, const column_point<T>& c, const discharge_state<T>& x, const T& gravity) {
    const T q = T(-x.mass_rate);
    T p = T(0);
    if constexpr (has_head<Term, T>) p = T(p + gravity * q * term.head(c).value);
    if constexpr (has_rate_head<Term, T>) p = T(p + gravity * q * term.head(c, q).value);
    if constexpr (has_rate_cubed<Term, T>) p = T(p - T(term.rate_cubed()) * q * q * q);
    if constexpr (has_inertia<Term, T>) p = T(p - term.inertia(c).value * q * T(-x.mass_acceleration));
    return p;
}

/// The column point at mass M >= 0 (kg) of a column with mass_per_height rho_b A_s (kg/m)
/// under a stress model: what every balance term reads.
template <stress_model S>
column_point<typename S::value_type> column_at(const S& stress, const typename S::value_type& mass_per_height,
                                               const typename S::value_type& mass) {
    using T = typename S::value_type;
    return {mass, mass_per_height, stress.column(T(mass / mass_per_height))};
}

/// The column point of a scene at mass M where a term needs no stresses (kg/m from the scene).
template <class T>
column_point<T> bare_point(const scene<T>& s, const T& mass) {
    column_point<T> c;
    c.mass = mass;
    c.mass_per_height = T(bulk_density(s) * silo_area(s));
    return c;
}

} // namespace grandis
