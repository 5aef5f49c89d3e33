#pragma once
// The work-energy balance of Eq. (energy-balance), assembled from components
// (core/components.hpp): a stress model and a list of balance terms. From it, and only from
// it, the library takes the head H(M) of Eq. (diff) with its derivatives, the quasi-static
// flow rate Q(M), the inertial right-hand side, the orifice-plate factor and the power terms
// of a state. A researcher adds a term (a new dissipation, a base friction) or swaps the
// stress model by building a balance with other components; nothing else changes.
//
//   auto b = energy::make_quasi_static_balance(scene);             // the paper's Eq. (diff)
//   auto q = b.flow_rate(0.3);                                     // Q(M) (kg/s)
//   auto b2 = b.plus(my_base_friction{...});                       // one more term
//   auto b3 = b.without<rheology::cone_friction_term<double>>();   // one term less

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>

#include <boost/math/tools/roots.hpp>

#include <grandis/core/components.hpp>
#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>
#include <grandis/energy/power_terms.hpp>
#include <grandis/rheology/dissipation.hpp>
#include <grandis/rheology/mu_of_i.hpp>
#include <grandis/stress/walters.hpp>

/// \namespace grandis::energy
/// The terms of Eq. (energy-balance) at one state and its residual.
namespace grandis::energy {

/// The balance of a stress model and terms: sum_i P_i = 0 with
/// P_i = g Q h_i(M) - c_i Q^3 - mu_i(M) Q dQ/dt (core/components.hpp).
template <stress_model Stress, class... Terms>
    requires(balance_term<Terms, typename Stress::value_type> && ...)
class work_energy_balance {
public:
    /// The scalar type.
    using value_type = typename Stress::value_type;
    /// Shorthand for value_type.
    using T = value_type;
    /// The number of terms.
    static constexpr std::size_t term_count = sizeof...(Terms);
    /// True when some term has an inertia: the balance is then second order in M.
    static constexpr bool inertial = (has_inertia<Terms, T> || ...);
    /// True when some term's head depends on the flow rate (has_rate_head): Q(M) is then the
    /// root of g H(M, Q) = c Q^2, and H has no meaning without a rate (rate_head).
    static constexpr bool rate_dependent = (has_rate_head<Terms, T> || ...);

    /// From rho_b A_s (kg/m), g (m/s^2), the stress model and the terms.
    work_energy_balance(const T& mass_per_height, const T& gravity, Stress stress, Terms... terms)
        : a_(mass_per_height), g_(gravity), stress_(std::move(stress)), terms_(std::move(terms)...) {
        c_ = T(0);
        std::apply([&](const auto&... t) { ((c_ = T(c_ + rate_cubed_of(t))), ...); }, terms_);
    }

    /// The column at mass M (kg): the stress model's state at z = M / (rho_b A_s).
    [[nodiscard]] column_point<T> point(const T& mass) const { return column_at(stress_, a_, mass); }

    /// H(M) of Eq. (diff) (m) with its slope and curvature in M: the sum of the terms' heads
    /// (a balance without rate-dependent terms; otherwise rate_head).
    [[nodiscard]] mass_jet<T> head(const T& mass) const
        requires(!rate_dependent)
    {
        return head_at(point(mass));
    }
    /// H(M, Q) (m) with its slopes in M and in Q: every term's head at the flow rate Q (kg/s),
    /// for any balance (a rate-independent head has no slope in Q).
    [[nodiscard]] rate_jet<T> rate_head(const T& mass, const T& rate) const { return rate_head_at(point(mass), rate); }
    /// H(M, Q) at a column point, summed as head_at sums.
    [[nodiscard]] rate_jet<T> rate_head_at(const column_point<T>& c, const T& rate) const {
        using std::abs;
        rate_jet<T> h{};
        T carry = T(0);
        auto add = [&](const T& value, const T& slope, const T& rate_slope) {
            const T sum = T(h.value + value);
            carry = abs(h.value) >= abs(value) ? T(carry + ((h.value - sum) + value)) : T(carry + ((value - sum) + h.value));
            h.value = sum;
            h.slope = T(h.slope + slope);
            h.rate_slope = T(h.rate_slope + rate_slope);
        };
        std::apply(
            [&](const auto&... t) {
                (
                    [&](const auto& term) {
                        using Term = std::decay_t<decltype(term)>;
                        if constexpr (has_rate_head<Term, T>) {
                            const rate_jet<T> j = term.head(c, rate);
                            add(j.value, j.slope, j.rate_slope);
                        } else if constexpr (has_head<Term, T>) {
                            const mass_jet<T> j = term.head(c);
                            add(j.value, j.slope, T(0));
                        }
                    }(t),
                    ...);
            },
            terms_);
        h.value = T(h.value + carry);
        return h;
    }
    /// H at a column point. The heads nearly cancel where the column is about to arrest or a
    /// heavy piston's weight meets its friction (H << M_p / (rho_b A_s)): their values are
    /// summed with Neumaier's compensation, so that H carries the terms' own rounding only.
    [[nodiscard]] mass_jet<T> head_at(const column_point<T>& c) const
        requires(!rate_dependent)
    {
        using std::abs;
        mass_jet<T> h{};
        T carry = T(0);
        auto add = [&](const mass_jet<T>& j) {
            const T sum = T(h.value + j.value);
            carry = abs(h.value) >= abs(j.value) ? T(carry + ((h.value - sum) + j.value))
                                                 : T(carry + ((j.value - sum) + h.value));
            h.value = sum;
            h.slope = T(h.slope + j.slope);
            h.curvature = T(h.curvature + j.curvature);
        };
        std::apply([&](const auto&... t) { (add(head_of(t, c)), ...); }, terms_);
        h.value = T(h.value + carry);
        return h;
    }
    /// The sum of the magnitudes of the terms' heads at M (m): H's condition number is this
    /// over |H|, and H's rounding error about a unit roundoff times this sum.
    [[nodiscard]] T head_magnitude(const T& mass) const
        requires(!rate_dependent)
    {
        using std::abs;
        const auto c = point(mass);
        T m = T(0);
        std::apply([&](const auto&... t) { ((m = T(m + abs(head_of(t, c).value))), ...); }, terms_);
        return m;
    }
    /// c = sum of the terms' cubic coefficients (m^2/kg^2): g H = c Q^2 where dQ/dt = 0.
    [[nodiscard]] const T& rate_cubed() const { return c_; }
    /// mu(M) = sum of the terms' inertias (m^2/kg) with its slope in M; 0 without inertia.
    [[nodiscard]] mass_jet<T> inertia(const column_point<T>& c) const {
        mass_jet<T> m{};
        std::apply([&](const auto&... t) { ((m = m + inertia_of(t, c)), ...); }, terms_);
        return m;
    }
    /// sqrt(g / c) (kg/(s m^{1/2})): the quasi-static Q = prefactor sqrt(H). For the paper's
    /// quasi-static balance rho_o A_o sqrt(2 g), Eq. (diff).
    [[nodiscard]] T prefactor() const {
        using std::sqrt;
        return T(sqrt(g_ / c_));
    }
    /// The quasi-static flow rate sqrt(g H(M) / c) (kg/s), 0 where H <= 0 (no real rate).
    /// With rate-dependent terms, the root Q > 0 of F(Q) = g H(M, Q) - c Q^2 (TOMS 748 to a
    /// few units of rounding), 0 where F(0) <= 0 (the column does not start: its static head
    /// is not positive); where F has no sign change up to 2^200 times the rate of the static
    /// head (a head growing with Q as fast as c Q^2), model_breakdown says so.
    [[nodiscard]] T flow_rate(const T& mass) const {
        using std::sqrt;
        if constexpr (rate_dependent) {
            const auto c = point(mass);
            auto f = [&](const T& q) { return T(g_ * rate_head_at(c, q).value - c_ * q * q); };
            const T f0 = f(T(0));
            if (!(f0 > T(0))) return T(0);
            T hi = T(prefactor() * sqrt(T(f0 / g_)));  // the rate of the static head
            T f_hi = f(hi);
            for (int k = 0; !(f_hi < T(0)); ++k) {
                if (f_hi == T(0)) return hi;
                if (k == 200 || !(f_hi == f_hi))
                    throw model_breakdown("no quasi-static flow rate: g H(M, Q) - c Q^2 stays positive up to Q = " +
                                          std::to_string(math::to_double(hi)) + " kg/s at M = " +
                                          std::to_string(math::to_double(mass)) + " kg (the rate-dependent head grows as fast as c Q^2)");
                hi = T(2 * hi);
                f_hi = f(hi);
            }
            std::uintmax_t iterations = 200;
            const auto r = boost::math::tools::toms748_solve(f, T(0), hi, f0, f_hi,
                                                             boost::math::tools::eps_tolerance<T>(std::numeric_limits<T>::digits - 3),
                                                             iterations);
            return T((r.first + r.second) / T(2));
        } else {
            const T h = head(mass).value;
            return h > T(0) ? T(prefactor() * sqrt(h)) : T(0);
        }
    }
    /// dQ/dM of the quasi-static rate (s^-1), where it flows: p H'/(2 sqrt H); with
    /// rate-dependent terms, by implicit differentiation of g H(M, Q) = c Q^2,
    /// g H_M / (2 c Q - g H_Q). 0 where Q = 0.
    [[nodiscard]] T flow_rate_slope(const T& mass) const {
        using std::sqrt;
        const T q = flow_rate(mass);
        if (!(q > T(0))) return T(0);
        const rate_jet<T> h = rate_head(mass, q);
        return T(g_ * h.slope / (T(2) * c_ * q - g_ * h.rate_slope));
    }

    /// Each term's power P_i (W, core/components.hpp) at a state, in the order of the terms.
    [[nodiscard]] std::array<T, term_count> powers(const discharge_state<T>& x) const {
        const auto c = point(x.mass);
        return std::apply([&](const auto&... t) { return std::array<T, term_count>{term_power(t, c, x, g_)...}; },
                          terms_);
    }
    /// The power P (W) of the term of type Term at a state.
    template <class Term>
    [[nodiscard]] T power_of(const discharge_state<T>& x) const {
        return term_power(term<Term>(), point(x.mass), x, g_);
    }
    /// The terms' names, in order.
    static constexpr std::array<std::string_view, term_count> names() { return {Terms::name...}; }
    /// sum_i P_i (W): zero on a solution of the balance.
    [[nodiscard]] T residual(const discharge_state<T>& x) const {
        T r = T(0);
        for (const T& p : powers(x)) r = T(r + p);
        return r;
    }

    /// The term of type Term (the first, if there are several).
    template <class Term>
    [[nodiscard]] const Term& term() const { return std::get<Term>(terms_); }
    /// True when the balance has a term of type Term.
    template <class Term>
    static constexpr bool has() { return (std::is_same_v<Term, Terms> || ...); }
    /// The same balance with one more term.
    template <class Term>
        requires balance_term<Term, T>
    [[nodiscard]] work_energy_balance<Stress, Terms..., Term> plus(Term extra) const {
        return std::apply(
            [&](const auto&... t) { return work_energy_balance<Stress, Terms..., Term>(a_, g_, stress_, t..., std::move(extra)); },
            terms_);
    }
    /// The same balance without the terms of type Term.
    template <class Term>
    [[nodiscard]] auto without() const {
        return without_impl<Term>(std::tuple<>{}, std::integral_constant<std::size_t, 0>{});
    }
    /// The same terms with another stress model.
    template <stress_model Other>
    [[nodiscard]] work_energy_balance<Other, Terms...> with_stress(Other other) const {
        return std::apply([&](const auto&... t) { return work_energy_balance<Other, Terms...>(a_, g_, std::move(other), t...); },
                          terms_);
    }

    /// The stress model.
    [[nodiscard]] const Stress& stress() const { return stress_; }
    /// rho_b A_s (kg/m).
    [[nodiscard]] const T& mass_per_height() const { return a_; }
    /// g (m/s^2).
    [[nodiscard]] const T& gravity() const { return g_; }
    /// The mass over which the stresses (and so H) bend, rho_b A_s times the stress model's
    /// decay height (kg; +inf where they never saturate): H is linear in M far above it.
    [[nodiscard]] T decay_mass() const {
        const T zh = stress_.decay_height();
        if (!(zh < T(std::numeric_limits<double>::max()))) return T(std::numeric_limits<double>::infinity());
        return T(a_ * zh);
    }

private:
    template <class Term>
    static T rate_cubed_of(const Term& t) {
        if constexpr (has_rate_cubed<Term, T>) return T(t.rate_cubed());
        else return T(0);
    }
    template <class Term>
    static mass_jet<T> head_of(const Term& t, const column_point<T>& c) {
        if constexpr (has_head<Term, T>) return t.head(c);
        else return {};
    }
    template <class Term>
    static mass_jet<T> inertia_of(const Term& t, const column_point<T>& c) {
        if constexpr (has_inertia<Term, T>) return t.inertia(c);
        else return {};
    }
    template <class Drop, class Kept, std::size_t I>
    auto without_impl(Kept kept, std::integral_constant<std::size_t, I>) const {
        if constexpr (I == term_count) {
            return std::apply(
                [&](const auto&... t) {
                    return work_energy_balance<Stress, std::decay_t<decltype(t)>...>(a_, g_, stress_, t...);
                },
                kept);
        } else {
            using Ti = std::tuple_element_t<I, std::tuple<Terms...>>;
            if constexpr (std::is_same_v<Ti, Drop>)
                return without_impl<Drop>(kept, std::integral_constant<std::size_t, I + 1>{});
            else
                return without_impl<Drop>(std::tuple_cat(kept, std::tuple<Ti>(std::get<I>(terms_))),
                                          std::integral_constant<std::size_t, I + 1>{});
        }
    }

    T a_;
    T g_;
    Stress stress_;
    std::tuple<Terms...> terms_;
    T c_{};
};

/// The terms of Eq. (diff), the quasi-static balance: gravity, the piston's weight, the three
/// dissipation terms of Eq. (wd) and the energy carried out, Eq. (wout).
template <class T>
using quasi_static_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_friction_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>>;

/// The quasi-static balance with the kinetic energy lost with the mass, Eq. (k-in) second
/// term: the orifice-plate model.
template <class T>
using orifice_plate_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_friction_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>, column_kinetic_loss_term<T>>;

/// The full balance of Eq. (energy-balance) (W_el neglected): both terms of Eq. (k-in) and
/// the piston's inertia of Eq. (eq:wp1). Second order in M: the inertial model.
template <class T>
using inertial_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_friction_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>, column_kinetic_loss_term<T>,
                        column_acceleration_term<T>, piston_inertia_term<T>>;

/// The balance of Eq. (diff) for a scene under a Walters model (e.g. stress::make_walters(s,
/// tan_phi, B) for a closure).
template <class T>
quasi_static_balance<T> make_quasi_static_balance(const scene<T>& s, const stress::walters_model<T>& w) {
    return quasi_static_balance<T>(T(bulk_density(s) * silo_area(s)), s.gravity, stress::walters_stress<T>(w),
                                   gravity_term<T>{}, piston_weight_term<T>{s.piston_mass},
                                   rheology::side_wall_friction_term<T>(s), rheology::cone_friction_term<T>(s),
                                   rheology::piston_friction_term<T>(s),
                                   outflow_term<T>{T(outlet_density(s) * orifice_area(s))});
}
/// The balance of Eq. (diff) with the Walters model of the scene (Jenike's rule).
template <class T>
quasi_static_balance<T> make_quasi_static_balance(const scene<T>& s) {
    return make_quasi_static_balance(s, stress::make_walters(s));
}
/// The orifice-plate balance of a scene under a Walters model.
template <class T>
orifice_plate_balance<T> make_orifice_plate_balance(const scene<T>& s, const stress::walters_model<T>& w) {
    return make_quasi_static_balance(s, w).plus(column_kinetic_loss_term<T>{T(bulk_density(s) * silo_area(s))});
}
/// The full (inertial) balance of a scene under a Walters model.
template <class T>
inertial_balance<T> make_inertial_balance(const scene<T>& s, const stress::walters_model<T>& w) {
    return make_orifice_plate_balance(s, w).plus(column_acceleration_term<T>{}).plus(piston_inertia_term<T>{s.piston_mass});
}
/// The full balance with the Walters model of the scene (Jenike's rule).
template <class T>
inertial_balance<T> make_inertial_balance(const scene<T>& s) {
    return make_inertial_balance(s, stress::make_walters(s));
}

/// The quasi-static balance with the side wall's friction following mu(I)
/// (rheology::side_wall_mu_of_i_term) instead of the constant mu_o: rate-dependent.
template <class T>
using mu_of_i_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_mu_of_i_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>>;

/// The balance of Eq. (diff) under a Walters model with the side wall's friction mu(I) of the
/// rheology r over a shear band band_width wide (m); r.mu_s = r.mu_2 = mu_o gives Eq. (diff).
template <class T>
mu_of_i_balance<T> make_mu_of_i_balance(const scene<T>& s, const stress::walters_model<T>& w, const rheology::jop_rheology<T>& r,
                                        const T& band_width) {
    return mu_of_i_balance<T>(T(bulk_density(s) * silo_area(s)), s.gravity, stress::walters_stress<T>(w), gravity_term<T>{},
                              piston_weight_term<T>{s.piston_mass}, rheology::side_wall_mu_of_i_term<T>(s, r, band_width),
                              rheology::cone_friction_term<T>(s), rheology::piston_friction_term<T>(s),
                              outflow_term<T>{T(outlet_density(s) * orifice_area(s))});
}

/// Every term of dK_in/dt = W_g + W_p - W_out - W_el - W_d at one state (W), in the paper's
/// grouping. The model neglects W_el (elastic is 0 here; the DEM kernel measures it).
template <class T = double>
struct power_balance {
    T gravity;                ///< W_g, Eq. (wg)
    T piston;                 ///< W_p, Eq. (eq:wp1), sign-corrected
    T outflow;                ///< W_out, Eq. (wout)
    T elastic{0};             ///< W_el (neglected)
    T dissipation_side_wall;  ///< Eq. (eq:wd1)
    T dissipation_cone;       ///< Eq. (wd), cone term
    T dissipation_piston;     ///< Eq. (eq:wd3)
    T kinetic_rate;           ///< dK_in/dt, Eq. (k-in), both terms

    /// W_d, Eq. (wd): the sum of the three dissipation terms.
    [[nodiscard]] T dissipation() const { return dissipation_side_wall + dissipation_cone + dissipation_piston; }
    /// W_g + W_p - W_out - W_el - W_d - dK/dt: zero on a solution of the model.
    [[nodiscard]] T residual() const { return gravity + piston - outflow - elastic - dissipation() - kinetic_rate; }
};

/// All terms at one state with a given Walters model (e.g. stress::make_walters(s, tan_phi, B)),
/// from the full balance's term powers.
template <class T>
power_balance<T> evaluate_balance(const scene<T>& s, const stress::walters_model<T>& w, const discharge_state<T>& x) {
    const auto full = make_inertial_balance(s, w);
    power_balance<T> b{};
    b.gravity = full.template power_of<gravity_term<T>>(x);
    b.piston = T(full.template power_of<piston_weight_term<T>>(x) + full.template power_of<piston_inertia_term<T>>(x));
    b.outflow = T(-full.template power_of<outflow_term<T>>(x));
    b.elastic = T(0);
    b.dissipation_side_wall = T(-full.template power_of<rheology::side_wall_friction_term<T>>(x));
    b.dissipation_cone = T(-full.template power_of<rheology::cone_friction_term<T>>(x));
    b.dissipation_piston = T(-full.template power_of<rheology::piston_friction_term<T>>(x));
    b.kinetic_rate = T(-(full.template power_of<column_kinetic_loss_term<T>>(x) +
                         full.template power_of<column_acceleration_term<T>>(x)));
    return b;
}

/// All terms with the Walters model of the scene (Jenike's rule).
template <class T>
power_balance<T> evaluate_balance(const scene<T>& s, const discharge_state<T>& x) {
    return evaluate_balance(s, stress::make_walters(s), x);
}

} // namespace grandis::energy
