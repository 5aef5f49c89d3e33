#pragma once
// The discharge models of grandis::dynamics, written as ODE systems ready for any solver.
//
//  * quasi-static (Eq. diff): dM/dt = -Q(M), Q = p sqrt(H(M)).
//  * orifice-plate: the same with the 1/2 Mdot^3 part of K_in (Eq. k-in) kept; this only
//    multiplies p by the factor of orifice_plate_factor() (derivation: docs/dynamics.md).
//  * inertial: the full balance, both terms of Eq. (k-in) and the piston-acceleration
//    term of Eq. (eq:wp1) (sign from Newton's law for the piston); second order in M,
//    state (M, Q):  dQ/dt = (rho_b A_s)^2 [g H(M) - c Q^2] / (M/4 + M_p).
//
// The quasi-static ODE has a 1/sqrt singularity in its Jacobian where H -> 0 (the end of a
// free discharge, an arrest), and its solution touches M = 0 tangentially, so an event on
// M has a double root. grandis integrates it as the regular pair (M, s), s = sqrt(H):
//   dM/dt = -p s,   ds/dt = -p H'(M)/2,
// whose right-hand side is smooth, and whose end (M = 0 or s = 0) is a simple root.
// Both states are scaled to O(1) (y = x / scale) so that one relative tolerance means the
// same thing for every component and for every solver.
// The state size N is a template parameter of every solver (discharge_system below): these
// models have N = 2; a model of one component, or one that carries extra fields, plugs into
// the same drivers.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <concepts>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <boost/math/tools/toms748_solve.hpp>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/flow/quasi_static.hpp>
#include <grandis/stress/walters.hpp>

/// \namespace grandis::dynamics
/// M(t) and Q(t) of a discharge: the models as ODE systems, their solvers and the
/// driver that picks a model (docs/dynamics.md).
namespace grandis::dynamics {

/// A solver could not integrate the model (unstable step, too much work, a trial state
/// outside the model's domain); the message says which and why.
class solver_failure : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Which model of the hierarchy.
enum class model { quasi_static, orifice_plate, inertial, automatic };
/// \var model::quasi_static
/// Eq. (diff): dM/dt = -p sqrt(H(M))
/// \var model::orifice_plate
/// Eq. (diff) with p times orifice_plate_factor() (the 1/2 Mdot^3 part of K_in kept)
/// \var model::inertial
/// the full energy balance, second order in M (inertial_system)
/// \var model::automatic
/// the solver picks the cheapest model within its rtol (dynamics/discharge.hpp)

/// How the inertial model starts: from rest (Q = 0) or on its own steady rate.
enum class start { rest, quasi_static };
/// \var start::rest
/// Q(0) = 0
/// \var start::quasi_static
/// Q(0) = the steady (orifice-plate) rate at M0, inertial_system::steady_rate()

/// How a discharge ended.
enum class outcome { emptied, arrested, unfinished };
/// \var outcome::emptied
/// M reached 0
/// \var outcome::arrested
/// the flow stopped with grains left (H = 0 at M > 0)
/// \var outcome::unfinished
/// still flowing at t_max

/// The model's name as the CLI and the JSON output spell it ("quasi-static", "auto", ...).
inline const char* to_string(model m) {
    switch (m) {
    case model::quasi_static: return "quasi-static";
    case model::orifice_plate: return "orifice-plate";
    case model::inertial: return "inertial";
    case model::automatic: return "auto";
    }
    return "?";
}
/// The outcome's name ("emptied", "arrested", "unfinished").
inline const char* to_string(outcome o) {
    switch (o) {
    case outcome::emptied: return "emptied";
    case outcome::arrested: return "arrested";
    case outcome::unfinished: return "unfinished";
    }
    return "?";
}

/// Orifice-plate factor 1/sqrt(1 - (rho_o A_o / (2 rho_b A_s))^2) (flow/quasi_static.hpp;
/// derivation in docs/dynamics.md): the orifice-plate model is Eq. (diff) times it.
using flow::orifice_plate_factor;

/// H(M) of Eq. (diff) with its first two derivatives in M, all from one exponential.
template <class T = double>
struct head_value {
    T head;         ///< H (m)
    T slope;        ///< dH/dM (m/kg)
    T curvature;    ///< d2H/dM2 (m/kg^2)
};

/// H(M) of any balance (energy::work_energy_balance: the paper's, one extended with plus(),
/// a final-stage variant or a researcher's own), with head_function's interface: what the
/// systems below and their solvers need of a head.
template <class Balance>
class balance_head {
public:
    /// The scalar type.
    using value_type = typename Balance::value_type;
    /// The head of the balance b (a copy is kept).
    explicit balance_head(Balance b) : balance_(std::move(b)) {}
    /// H, dH/dM and d2H/dM2 at the mass M (kg, >= 0) in the silo.
    [[nodiscard]] head_value<value_type> operator()(const value_type& mass) const {
        const auto j = balance_.head(mass);
        return {j.value, j.slope, j.curvature};
    }
    /// H(M) (m) alone; <= 0 where the column does not flow.
    [[nodiscard]] value_type head(const value_type& mass) const { return balance_.head(mass).value; }
    /// rho_b A_s (kg/m).
    [[nodiscard]] const value_type& mass_per_height() const { return balance_.mass_per_height(); }
    /// The mass over which the stress model's stresses bend (kg; +inf where they never saturate).
    [[nodiscard]] value_type decay_mass() const { return balance_.decay_mass(); }
    /// The balance whose head this is.
    [[nodiscard]] const Balance& balance() const { return balance_; }

private:
    Balance balance_;
};

/// The bracket H(M) of Eq. (diff) and its derivatives, precomputed per scene: the head of
/// the quasi-static balance (energy::quasi_static_balance), the sum of its terms' heads,
/// whose derivatives follow from the stress model's (for Walters' model:
/// d(z \<sigma_rr\>)/dz = sigma_rr(z), d sigma_zz/dz = e^{-x} (g rho_b - 4 B beta P / D_s)).
/// balance_head of that balance, built from a scene; its arrest has the exact search of
/// arrest_mass below, which rests on the convexity of the paper's H.
template <class T = double>
class head_function : public balance_head<energy::quasi_static_balance<T>> {
public:
    /// For a scene, with its Walters closure stress::make_walters(s).
    explicit head_function(const scene<T>& s) : head_function(s, stress::make_walters(s)) {}
    /// With an explicit Walters model (a closure: tan(phi) and B given, e.g. Hagen's).
    head_function(const scene<T>& s, const stress::walters_model<T>& walters)
        : balance_head<energy::quasi_static_balance<T>>(energy::make_quasi_static_balance(s, walters)) {}
};

/// Where a quasi-static discharge from M0 stops: the largest zero of H below M0 (an
/// arrest; H > 0 just above it), or 0 when H stays positive down to M = 0 (H(0) = 0 counts
/// as emptying, a free discharge, where H'(0) >= 0).
///
/// H''(M) = -f_f e^{-x} g' (K - alpha' k4) / a^2 (head_function::curvature) has one sign over
/// the whole column, so H is convex or concave in M: it has at most one interior minimum,
/// where H' = 0, and at most two zeros. The smallest H on [0, M0] is therefore at M = 0,
/// at M0 or at that root of H' (TOMS 748 on the monotone H'), and the arrest is the zero of
/// H between that minimum and M0 (TOMS 748): exact, however narrow the dip.
template <class T>
T arrest_mass(const head_function<T>& head, const T& initial_mass) {
    const auto top = head(initial_mass);
    if (!(top.head > T(0))) return initial_mass;
    const auto bottom = head(T(0));
    auto tol = boost::math::tools::eps_tolerance<T>(std::numeric_limits<T>::digits - 3);
    T m_min = T(0), h_min = bottom.head;
    if (bottom.slope < T(0) && top.slope > T(0)) {  // convex with its minimum inside
        std::uintmax_t iterations = 200;
        auto slope = [&head](const T& mm) { return head(mm).slope; };
        const auto r = boost::math::tools::toms748_solve(slope, T(0), initial_mass, tol, iterations);
        m_min = (r.first + r.second) / T(2);
        h_min = head.head(m_min);
    } else if (bottom.slope < T(0) && !(top.slope > T(0))) {  // H falls all the way to M0
        return T(0);  // H(M) > H(M0) > 0 below M0
    }
    if (h_min > T(0)) return T(0);
    if (h_min == T(0) && m_min == T(0)) return T(0);  // H(0) = 0 and H rises from there
    std::uintmax_t iterations = 200;
    auto f = [&head](const T& mm) { return head.head(mm); };
    // H(m_min) <= 0 < H(M0): the upper end of the bracket is where the flow is real.
    return boost::math::tools::toms748_solve(f, m_min, initial_mass, tol, iterations).second;
}

/// Where a discharge from M0 stops for any head (balance_head of any balance): the largest
/// zero of H below M0 (an arrest), or 0 when H stays positive down to M = 0. Nothing is
/// assumed of H's shape beyond smoothness. H and H' are sampled at 64 equal steps of M0 and
/// at M0 2^-j (j = 1 ... 40: the bottom, where a term may bend, down to 1e-12 M0); going
/// down from M0, the first sample with H <= 0, or the first interval in which H' turns from
/// positive (above) to negative (below) with H <= 0 at its minimum (TOMS 748 on H'),
/// brackets the zero, found by TOMS 748. A dip narrower than the samples' spacing whose
/// slopes do not change sign between two samples is not seen.
template <class Head>
    requires(!std::same_as<Head, head_function<typename Head::value_type>>)
typename Head::value_type arrest_mass(const Head& head, const typename Head::value_type& initial_mass) {
    using T = typename Head::value_type;
    const auto top = head(initial_mass);
    if (!(top.head > T(0))) return initial_mass;
    std::vector<T> nodes;
    for (int k = 64; k >= 0; --k) nodes.push_back(initial_mass * T(k) / T(64));
    for (int j = 1; j <= 40; ++j) nodes.push_back(T(std::ldexp(initial_mass, -j)));
    std::sort(nodes.begin(), nodes.end(), [](const T& x, const T& y) { return x > y; });
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    auto tol = boost::math::tools::eps_tolerance<T>(std::numeric_limits<T>::digits - 3);
    auto zero_of_head = [&](const T& lo, const T& hi) {  // H(lo) <= 0 < H(hi)
        std::uintmax_t iterations = 200;
        auto f = [&head](const T& mm) { return head.head(mm); };
        return boost::math::tools::toms748_solve(f, lo, hi, tol, iterations).second;
    };
    auto upper = top;
    for (std::size_t i = 1; i < nodes.size(); ++i) {
        const T hi = nodes[i - 1], lo = nodes[i];
        const auto here = head(lo);
        if (upper.slope > T(0) && here.slope < T(0)) {  // a minimum of H inside (lo, hi)
            std::uintmax_t iterations = 200;
            auto slope = [&head](const T& mm) { return head(mm).slope; };
            const auto r = boost::math::tools::toms748_solve(slope, lo, hi, tol, iterations);
            const T m_min = (r.first + r.second) / T(2);
            if (!(head.head(m_min) > T(0))) return zero_of_head(m_min, hi);
        }
        if (!(here.head > T(0))) {
            if (lo == T(0) && here.head == T(0) && !(here.slope < T(0))) return T(0);  // emptied: H(0) = 0
            return zero_of_head(lo, hi);
        }
        upper = here;
    }
    return T(0);
}

/// A scaled (dimensionless) state of N components: y0 = M / mass_scale() always; y1, where
/// N >= 2, carries the second event (the flow stops); further components ride along.
template <std::size_t N>
using state = std::array<double, N>;
/// The Jacobian of an N-component system, J[i][j] = d(dy_i/dt)/dy_j (scaled, 1/s).
template <std::size_t N>
using jacobian = std::array<std::array<double, N>, N>;
/// The two-component state of the library's own models.
using state2 = state<2>;
/// The Jacobian of a two-component system.
using jacobian2 = jacobian<2>;

/// Physical quantities at one state, for output.
struct physical_state {
    double mass;        ///< M (kg)
    double flow_rate;   ///< Q = -dM/dt (kg/s)
    double flow_rate_rate; ///< dQ/dt (kg/s^2) = -d2M/dt2
};

/// What every solver of grandis::dynamics needs of a discharge model: an ODE in a scaled
/// state y of S::state_size components (a template parameter of every solver: 1 for a
/// first-order model in M alone, 2 for the library's models, more for a model that carries
/// extra fields), its Jacobian, the start, the physical quantities of a state, and where it
/// ends. The events are y0 = stop_level() (the silo empties) and, for N >= 2,
/// y1 = flow_stop_level() (the column stops). Nothing here is physics: a system need not
/// know a scene, a stress or a balance.
///
/// Optional hints, used where a system has them (discharge_solver::run):
///  - `reference_rate(M)` (kg/s): the rate scale, for the time scale M0 / Q;
///  - `head()`, an object with `head(M)` (m) and `decay_mass()` (kg): the bracket H(M) of
///    Eq. (diff) whose zero is an arrest (a stop where it is clearly positive is reported
///    as an unstable step) and the mass where it bends (steps there are limited);
///  - `tail_time(y)` (s): a closed-form time after the emptied event (0 without it);
///  - `spectral_bound()` (1/s): the fastest mode, for the fixed RK4 step.
/// quasi_static_system, inertial_system and the systems of any balance satisfy it;
/// discharge_solver::run integrates any type that does.
template <class S>
concept discharge_system =
    requires { { S::state_size } -> std::convertible_to<std::size_t>; } && (S::state_size >= 1) &&
    requires(const S& sys, const state<S::state_size>& y, state<S::state_size>& dy, jacobian<S::state_size>& J,
             state<S::state_size>& y0) {
        { S::second_order } -> std::convertible_to<bool>;             // y1 is Q (true) or another field
        { sys.rhs(y, dy) } -> std::convertible_to<bool>;              // dy/dt; false where undefined
        sys.jacobian(y, J);                                           // d(dy/dt)/dy
        { sys.initial_state(y0) } -> std::convertible_to<bool>;       // false: no flow at M0
        { sys.physical(y) } -> std::same_as<physical_state>;          // M, Q, dQ/dt of a state
        { sys.mass_scale() } -> std::convertible_to<double>;          // M0 (kg): y0 = M / M0
        { sys.end_mass() } -> std::convertible_to<double>;            // 0, or the mass of the arrest (kg)
        { sys.stop_level() } -> std::convertible_to<double>;          // the emptied event on y0
    } &&
    (S::state_size == 1 || requires(const S& sys) {
        { sys.flow_stop_level() } -> std::convertible_to<double>;     // the event on y1
    });

namespace detail {
/// The optional hints of a discharge_system (see the concept), with their defaults.
template <class S>
concept has_head_hint = requires(const S& sys, double m) {
    { sys.head().head(m) } -> std::convertible_to<double>;
    { sys.head().decay_mass() } -> std::convertible_to<double>;
};
template <class S>
concept has_rate_hint = requires(const S& sys, double m) { { sys.reference_rate(m) } -> std::convertible_to<double>; };
/// tail_time(y) where the system has one, else 0.
template <class S>
double tail_time_of(const S& sys, const state<S::state_size>& y) {
    if constexpr (requires { { sys.tail_time(y) } -> std::convertible_to<double>; }) return sys.tail_time(y);
    else return 0.0;
}
}  // namespace detail

/// Quasi-static (or orifice-plate) discharge as the regular system (M, s), s = sqrt(H):
///   dM/dt = -p s,  ds/dt = -p H'(M)/2,   y = (M/M_ref, s/s_ref).
/// Events: y0 = 0 (emptied with Q_end = p s > 0), y1 = 0 (H = 0: arrested, or emptied
/// when M = 0 there too, as in a free discharge where H(0) = 0).
/// Head: head_function (the paper's balance of a scene; quasi_static_system) or
/// balance_head of any first-order balance (Q = p sqrt(H) with p = sqrt(g / c)).
template <class Head>
class basic_quasi_static_system {
public:
    /// The discharge of `s` from initial_mass M0 (kg, > 0); orifice_plate: the
    /// orifice-plate model instead of Eq. (diff). invalid_parameter on a bad scene or M0.
    basic_quasi_static_system(const scene<double>& s, double initial_mass, bool orifice_plate)
        requires std::same_as<Head, head_function<double>>
        : basic_quasi_static_system(s, stress::make_walters(s), initial_mass, orifice_plate) {}
    /// The same with an explicit Walters closure (e.g. Hagen's tan(phi) and B).
    basic_quasi_static_system(const scene<double>& s, const stress::walters_model<double>& walters, double initial_mass,
                              bool orifice_plate)
        requires std::same_as<Head, head_function<double>>
        : basic_quasi_static_system(checked_scene(s, initial_mass), walters, initial_mass, orifice_plate, prevalidated) {}
    /// The same for a scene and M0 the caller has validated (core/validation.hpp).
    basic_quasi_static_system(const scene<double>& s, const stress::walters_model<double>& walters, double initial_mass,
                              bool orifice_plate, prevalidated_t)
        requires std::same_as<Head, head_function<double>>
        : head_(s, walters), mass_ref_(initial_mass) {
        // Eq. (diff): sqrt(g / c) of the quasi-static or the orifice-plate balance
        prefactor_ = orifice_plate ? energy::make_orifice_plate_balance(s, walters).prefactor()
                                   : head_.balance().prefactor();
        set_up();
    }
    /// The discharge under any head from initial_mass M0 (kg, > 0), Q = prefactor sqrt(H)
    /// (prefactor in kg m^-1/2 s^-1, > 0: a balance's prefactor()). invalid_parameter on a
    /// bad M0 or prefactor.
    basic_quasi_static_system(Head head, double prefactor, double initial_mass)
        : head_(std::move(head)), mass_ref_(initial_mass), prefactor_(prefactor) {
        validate_mass("initial_mass", initial_mass);
        if (!(prefactor > 0) || !std::isfinite(prefactor))
            throw invalid_parameter("prefactor", prefactor, "(0, inf) kg m^-1/2 s^-1: Q = p sqrt(H)");
        set_up();
    }

    /// Two components, (M, sqrt(H)).
    static constexpr std::size_t state_size = 2;
    /// First order in M: the state is (M, sqrt(H)), not (M, Q).
    static constexpr bool second_order = false;

    /// Right-hand side in scaled variables; returns false where it is undefined.
    bool rhs(const state2& y, state2& dy) const {
        const double m = y[0] * mass_ref_;
        const auto h = head_(m);
        dy[0] = -prefactor_ * s_ref_ * y[1] / mass_ref_;
        dy[1] = -prefactor_ * h.slope / (2 * s_ref_);
        return std::isfinite(dy[1]);
    }
    /// The exact Jacobian of rhs() at y (scaled, 1/s).
    void jacobian(const state2& y, jacobian2& J) const {
        const auto h = head_(y[0] * mass_ref_);
        J[0][0] = 0;
        J[0][1] = -prefactor_ * s_ref_ / mass_ref_;
        J[1][0] = -prefactor_ * h.curvature * mass_ref_ / (2 * s_ref_);
        J[1][1] = 0;
    }
    /// Initial scaled state; flowing == false when H(M0) <= 0 (arrested at once).
    [[nodiscard]] bool initial_state(state2& y) const {
        y = {1.0, head_start_ > 0 ? std::sqrt(head_start_) / s_ref_ : 0.0};
        return head_start_ > 0;
    }
    /// M, Q = p s and dQ/dt = -p^2 H'(M)/2 at the scaled state y.
    [[nodiscard]] physical_state physical(const state2& y) const {
        const double m = y[0] * mass_ref_;
        const double s = y[1] * s_ref_;
        const auto h = head_(m);
        // dQ/dt = p ds/dt = -p^2 H'/2
        return {m, prefactor_ * s, -prefactor_ * prefactor_ * h.slope / 2};
    }
    /// Q(M) = p sqrt(H) (kg/s), 0 where H <= 0.
    [[nodiscard]] double flow_rate(double mass) const {
        const double h = head_.head(mass);
        return h > 0 ? prefactor_ * std::sqrt(h) : 0.0;
    }
    /// M_ref = M0 (kg): y0 = M / M_ref.
    [[nodiscard]] double mass_scale() const { return mass_ref_; }
    /// Bound of the Jacobian's spectral radius over the discharge (1/s): the eigenvalues
    /// are +-p sqrt(-H''(M)/2), and |H''| ~ e^{-4 B z / D_s} is largest at M = 0.
    [[nodiscard]] double spectral_bound() const {
        return prefactor_ * std::sqrt(std::abs(head_(0.0).curvature) / 2);
    }
    /// Where the model stops (kg): 0 if it empties, else the mass of the arrest.
    [[nodiscard]] double end_mass() const { return arrest_mass_; }
    /// The emptied event is y0 = stop_level(): M = 0 itself where M crosses 0 at a finite
    /// rate (a piston), else off (-1) and the end is posed on s (flow_stop_level()).
    [[nodiscard]] double stop_level() const { return mass_level_; }
    /// The event on y1: s = 0 (an arrest), or s = sqrt(H(0)) where that marks the end of
    /// an emptying discharge better than M = 0 does (a simple root either way).
    [[nodiscard]] double flow_stop_level() const { return flow_level_; }
    /// Time from the emptied event to M = 0 (s) and the shape of M there; none here.
    [[nodiscard]] double tail_time(const state2&) const { return 0.0; }
    /// p = rho_o A_o sqrt(2 g) (kg m^-1/2 s^-1), times orifice_plate_factor() for the orifice-plate model.
    [[nodiscard]] double prefactor() const { return prefactor_; }
    /// The quasi-static rate Q(M) (kg/s): the rate that sets the solvers' time scale.
    [[nodiscard]] double reference_rate(double mass) const { return flow_rate(mass); }
    /// The scene's H(M).
    [[nodiscard]] const Head& head() const { return head_; }

private:
    /// The scales, the arrest and the end event, from head_, mass_ref_ and prefactor_.
    void set_up() {
        const double h0 = head_.head(mass_ref_), he = head_.head(0.0);
        head_start_ = h0;
        s_ref_ = std::sqrt(std::max({h0, he, std::numeric_limits<double>::min()}));
        arrest_mass_ = h0 > 0 ? arrest_mass(head_, mass_ref_) : mass_ref_;
        if (h0 > 0 && arrest_mass_ == 0) {
            // The column empties, and on the exact solution M = 0 exactly where s^2 = H(0):
            // either event marks the end. Pose it on the component that crosses its level
            // faster (scaled), so that a state error delta moves the time by delta/rate.
            // Without a piston H(0) = 0: M touches 0 tangentially (M ~ tau^2, a double root
            // that an error delta moves by sqrt(delta)) while s crosses 0 at the finite
            // rate p H'(0)/2. With a light piston the M rate p sqrt(H(0)) is still small.
            const auto e = head_(0.0);
            const double s_end = std::sqrt(std::max(e.head, 0.0));
            const double rate_mass = s_end / mass_ref_, rate_root = e.slope / (2 * s_ref_);  // times p
            if (rate_root > rate_mass) {
                mass_level_ = -1;  // M = -M0 is never reached first: the M event is off
                flow_level_ = s_end / s_ref_;
            }
        }
    }

    Head head_;
    double mass_ref_;
    double prefactor_{};
    double head_start_{};
    double s_ref_{};
    double arrest_mass_{};
    double mass_level_{0};
    double flow_level_{0};
};

/// The inertial model, state (M, Q), y = (M/M_ref, Q/Q_ref):
///   dM/dt = -Q,  dQ/dt = a^2 [g H(M) - c Q^2] / (M/4 + M_p),
///   a = rho_b A_s, c = 1/(2 (rho_o A_o)^2) - 1/(8 a^2).
/// From Eq. (energy-balance) with Eq. (k-in) (both terms), Eq. (wg), Eq. (eq:wp1) with the
/// sign from Newton's law for the piston, Eq. (wout) and Eq. (wd), divided by Q
/// (docs/dynamics.md). Its steady rate is the orifice-plate rate sqrt(g H / c); it relaxes
/// to it at the rate 2 a^2 c Q / (M/4 + M_p) ~ (A_s/A_o)^2 Q / (M/4 + M_p).
/// Events: y0 = 0 (emptied), y1 = 0 decreasing (the column stops: arrested, or emptied
/// if M = 0 there, the end of a free discharge, where M ~ t^2 and Q ~ t).
/// Balance: the paper's inertial balance of a scene (inertial_system, with head_function)
/// or any balance with an inertia (a term with inertia(); extended with plus()): then
///   dQ/dt = [g H(M) - c Q^2] / mu(M),   mu the sum of the terms' inertias,
/// and the piston mass that sets the end is a^2 mu(0).
template <class Balance, class Head = balance_head<Balance>>
class basic_inertial_system {
public:
    /// The discharge of `s` from initial_mass M0 (kg, > 0), starting as `from` says.
    /// invalid_parameter on a bad scene or M0.
    basic_inertial_system(const scene<double>& s, double initial_mass, start from)
        requires(std::same_as<Head, head_function<double>> && std::same_as<Balance, energy::inertial_balance<double>>)
        : basic_inertial_system(s, stress::make_walters(s), initial_mass, from) {}
    /// The same with an explicit Walters closure (e.g. Hagen's tan(phi) and B).
    basic_inertial_system(const scene<double>& s, const stress::walters_model<double>& walters, double initial_mass,
                          start from)
        requires(std::same_as<Head, head_function<double>> && std::same_as<Balance, energy::inertial_balance<double>>)
        : basic_inertial_system(checked_scene(s, initial_mass), walters, initial_mass, from, prevalidated) {}
    /// The same for a scene and M0 the caller has validated (core/validation.hpp).
    basic_inertial_system(const scene<double>& s, const stress::walters_model<double>& walters, double initial_mass,
                          start from, prevalidated_t)
        requires(std::same_as<Head, head_function<double>> && std::same_as<Balance, energy::inertial_balance<double>>)
        : head_(s, walters), balance_(energy::make_inertial_balance(s, walters)), mass_ref_(initial_mass), from_(from) {
        mp_ = s.piston_mass;
        set_up();
    }
    /// The discharge under any balance with an inertia, from initial_mass M0 (kg, > 0),
    /// starting as `from` says. invalid_parameter on a bad M0, or where c <= 0 (no steady
    /// rate) or mu(0) < 0.
    basic_inertial_system(Balance b, double initial_mass, start from)
        requires(std::same_as<Head, balance_head<Balance>> && Balance::inertial)
        : head_(b), balance_(std::move(b)), mass_ref_(initial_mass), from_(from) {
        validate_mass("initial_mass", initial_mass);
        const double c = balance_.rate_cubed();
        if (!(c > 0) || !std::isfinite(c))
            throw invalid_parameter("rate_cubed", c, "(0, inf) m^2/kg^2: the balance's sum of c_i, g H = c Q^2 at steady flow");
        const double a = balance_.mass_per_height();
        const double mu0 = balance_.inertia(balance_.point(0.0)).value;
        if (!(mu0 >= 0) || !std::isfinite(mu0))
            throw invalid_parameter("inertia", mu0, "[0, inf) m^2/kg: the balance's inertia mu at M = 0");
        mp_ = a * a * mu0;
        // Without an inertia at the empty silo the end is singular (the factor 1/mu(M)); the
        // closed-form tail below takes the free discharge's M ~ tau^2, which needs H(0) = 0.
        const double h0 = balance_.head(0.0).value;
        if (!(mu0 > 0) && h0 > 1e-12 * balance_.head_magnitude(initial_mass)) {
            std::string range = "0 where mu(0) = 0: the end of an inertial balance without an inertia at M = 0 (no piston) "
                                "is solved for H(0) = 0 only; give it an inertia there (a piston) or use its first-order balance "
                                "(H(0) = ";
            range += grandis::detail::fmt(h0);
            range += " m)";
            throw invalid_parameter("head at M = 0", h0, range);
        }
        set_up();
    }

    /// Two components, (M, Q).
    static constexpr std::size_t state_size = 2;
    /// Second order in M: the state is (M, Q).
    static constexpr bool second_order = true;

    /// Right-hand side in scaled variables; false where it is undefined (M/4 + M_p <= 0,
    /// past the empty silo without a piston).
    bool rhs(const state2& y, state2& dy) const {
        const double m = y[0] * mass_ref_;
        const double q = y[1] * rate_ref_;
        dy[0] = -rate_ref_ * y[1] / mass_ref_;
        const auto c = balance_.point(m);
        const double mu = balance_.inertia(c).value;  // (M/4 + M_p) / a^2
        if (!(mu > 0)) { dy[1] = 0; return false; }  // past the empty silo without a piston
        const double h = balance_.head_at(c).value;
        dy[1] = (g_ * h - c_ * q * q) / (mu * rate_ref_);
        return std::isfinite(dy[1]);
    }
    /// The exact Jacobian of rhs() at y (scaled, 1/s).
    void jacobian(const state2& y, jacobian2& J) const {
        const double m = y[0] * mass_ref_;
        const double q = y[1] * rate_ref_;
        const auto c = balance_.point(m);
        const auto h = balance_.head_at(c);
        const auto mu = balance_.inertia(c);
        const double n = g_ * h.value - c_ * q * q;
        J[0][0] = 0;
        J[0][1] = -rate_ref_ / mass_ref_;
        // d/dM of (g H - c Q^2) / mu
        J[1][0] = (g_ * h.slope * mu.value - n * mu.slope) / (mu.value * mu.value) * mass_ref_ / rate_ref_;
        J[1][1] = -2 * c_ * q / mu.value;
    }
    /// Initial scaled state (M0, Q(0) of start); false when H(M0) <= 0 (no flow at all).
    [[nodiscard]] bool initial_state(state2& y) const {
        const double q = from_ == start::rest ? 0.0 : steady_rate(mass_ref_);
        y = {1.0, q / rate_ref_};
        return head_start_ > 0;
    }
    /// M, Q and dQ/dt (0 where rhs() is undefined) at the scaled state y.
    [[nodiscard]] physical_state physical(const state2& y) const {
        state2 dy{};
        const bool ok = rhs(y, dy);
        return {y[0] * mass_ref_, y[1] * rate_ref_, ok ? dy[1] * rate_ref_ : 0.0};
    }
    /// Without a piston the model is singular at M = 0 (the factor 1/(M/4)): its
    /// solution ends on the self-similar branch M = A tau^2, Q = 2 A tau (tau = t_e - t;
    /// A = g H'(0)/(4c - 1/(2a^2)), docs/reports/dynamics_numerics.md), to which it is attracted at the
    /// rate ~ 16 a^2 c / tau. The integration stops at M = stop_mass (a simple root,
    /// Q > 0) and the last tau = 2 M / Q is added in closed form, with a relative error
    /// O(stop_mass / M0) of that short tail. With a piston the end is regular and the
    /// event is M = 0. Set by the driver from the tolerance (scaled by M0).
    /// A piston lighter than fraction^2 M0 changes that tail by O(M_p / (fraction M0)),
    /// below the tolerance: it is treated as none (else the factor 1/(M/4 + M_p) makes
    /// the end as singular as without a piston, and no step size resolves it).
    void set_stop_mass_fraction(double fraction) {
        stop_level_ = mp_ > fraction * fraction * mass_ref_ ? 0.0 : fraction;
    }
    /// The emptied event is y0 = stop_level(): 0 with a piston, else the stop-mass fraction.
    [[nodiscard]] double stop_level() const { return stop_level_; }
    /// The event on y1 is Q = 0 (the column stops).
    [[nodiscard]] double flow_stop_level() const { return 0.0; }
    /// The closed-form time 2 M / Q (s) from the emptied event at y to M = 0 (0 with a piston).
    [[nodiscard]] double tail_time(const state2& y) const {
        if (!(stop_level_ > 0) || !(y[1] > 0)) return 0.0;
        return 2 * y[0] * mass_ref_ / (y[1] * rate_ref_);
    }

    /// The steady (orifice-plate) rate sqrt(g H / c) (kg/s), 0 where H <= 0.
    [[nodiscard]] double steady_rate(double mass) const {
        const double h = head_.head(mass);
        return h > 0 ? std::sqrt(g_ * h / c_) : 0.0;
    }
    /// Relaxation rate 2 a^2 c Q / (M/4 + M_p) (1/s) of Q towards the steady rate.
    [[nodiscard]] double relaxation_rate(double mass, double rate) const {
        return 2 * c_ * rate / balance_.inertia(balance_.point(mass)).value;
    }
    /// M_ref = M0 (kg): y0 = M / M_ref.
    [[nodiscard]] double mass_scale() const { return mass_ref_; }
    /// 0 if H > 0 down to M = 0 (the column can empty), else the largest zero of H (kg).
    [[nodiscard]] double end_mass() const { return arrest_mass_; }
    /// Q_ref (kg/s): y1 = Q / Q_ref, the larger steady rate at M0 or at M = 0.
    [[nodiscard]] double rate_scale() const { return rate_ref_; }
    /// c = 1/(2 (rho_o A_o)^2) - 1/(8 (rho_b A_s)^2) (m^2/kg^2; > 0 while rho_o A_o < 2 rho_b A_s).
    [[nodiscard]] double c() const { return c_; }
    /// a = rho_b A_s (kg/m).
    [[nodiscard]] double mass_per_height() const { return a_; }
    /// The steady rate (kg/s): the rate that sets the solvers' time scale.
    [[nodiscard]] double reference_rate(double mass) const { return steady_rate(mass); }
    /// The piston mass that sets the end (kg): the scene's M_p, or a^2 mu(0) of a balance.
    [[nodiscard]] double piston_mass() const { return mp_; }
    /// The scene's H(M).
    [[nodiscard]] const Head& head() const { return head_; }

private:
    /// The constants, the scales and the arrest, from balance_, head_ and mass_ref_.
    void set_up() {
        a_ = balance_.mass_per_height();
        c_ = balance_.rate_cubed();  // 1/(2 (rho_o A_o)^2) - 1/(8 a^2)
        g_ = balance_.gravity();
        const double q0 = steady_rate(mass_ref_), qe = steady_rate(0.0);
        rate_ref_ = std::max({q0, qe, std::numeric_limits<double>::min()});
        head_start_ = head_.head(mass_ref_);
        arrest_mass_ = head_start_ > 0 ? arrest_mass(head_, mass_ref_) : mass_ref_;
    }

    Head head_;
    Balance balance_;
    double mass_ref_;
    start from_;
    double a_{}, c_{}, g_{}, mp_{}, rate_ref_{}, head_start_{}, arrest_mass_{};
    double stop_level_{0};
};

/// The static head of a balance with rate-dependent terms, H(M, Q -> 0): what the column
/// has to start (or stop) with, in head_function's interface for arrest_mass and the
/// solvers' hints. Its curvature is a central difference of the analytic slope (step
/// 1e-4 of max(M, the decay mass)); nothing in the rate-dependent system's steps uses it.
template <class Balance>
class static_head {
public:
    /// The scalar type.
    using value_type = typename Balance::value_type;
    /// The static head of b (a copy is kept).
    explicit static_head(Balance b) : balance_(std::move(b)) {}
    /// H(M, 0), its slope and its curvature (m, m/kg, m/kg^2) at M (kg, >= 0).
    [[nodiscard]] head_value<value_type> operator()(const value_type& mass) const {
        const auto j = balance_.rate_head(mass, value_type(0));
        const value_type scale = std::max(mass, std::isfinite(balance_.decay_mass()) ? balance_.decay_mass() : mass);
        const value_type step = value_type(1e-4) * (scale > 0 ? scale : value_type(1e-6));
        const value_type lo = std::max(value_type(0), mass - step), hi = mass + step;
        const value_type curvature = (balance_.rate_head(hi, value_type(0)).slope - balance_.rate_head(lo, value_type(0)).slope) / (hi - lo);
        return {j.value, j.slope, curvature};
    }
    /// H(M, 0) (m) alone.
    [[nodiscard]] value_type head(const value_type& mass) const { return balance_.rate_head(mass, value_type(0)).value; }
    /// rho_b A_s (kg/m).
    [[nodiscard]] const value_type& mass_per_height() const { return balance_.mass_per_height(); }
    /// The mass over which the stress model's stresses bend (kg; +inf where they never saturate).
    [[nodiscard]] value_type decay_mass() const { return balance_.decay_mass(); }
    /// The balance.
    [[nodiscard]] const Balance& balance() const { return balance_; }

private:
    Balance balance_;
};

/// The quasi-static discharge of a balance with rate-dependent terms (Balance::rate_dependent,
/// first order), whose rate Q(M) is the root of g H(M, Q) = c Q^2
/// (work_energy_balance::flow_rate), as the regular system (M, Q), y = (M/M0, Q/Q_ref):
///   dM/dt = -Q,   dQ/dt = (dQ/dM) dM/dt = -g H_M Q / (2 c Q - g H_Q),
/// the derivative of the constraint along the flow (H_M, H_Q its slopes in M and Q), regular
/// where dQ/dM is not: at the end of a free discharge (Q ~ sqrt(M)) and at an arrest. A
/// rate-independent head gives dQ/dt = -g H_M / (2 c), the paper's (M, sqrt(H)) system in
/// other variables; a friction that grows with the rate (H_Q < 0) slows the approach to an
/// arrest to an exponential one, which never reaches Q = 0. Events: y0 = 0 where M crosses 0
/// at a finite rate (a piston); y1 = 1e-9 (Q = 1e-9 Q_ref: the flow has stopped) otherwise,
/// emptied where the static head H(M, 0) stays positive down to M = 0 and arrested at its
/// largest zero below M0 (arrest_mass) otherwise. The Jacobian is a central difference of
/// rhs (relative steps 1e-7).
template <class Balance>
    requires(Balance::rate_dependent && !Balance::inertial && std::same_as<typename Balance::value_type, double>)
class rate_dependent_system {
public:
    /// The discharge of b from initial_mass M0 (kg, > 0); invalid_parameter on a bad M0.
    rate_dependent_system(Balance b, double initial_mass) : head_(std::move(b)), mass_ref_(initial_mass) {
        validate_mass("initial_mass", initial_mass);
        const double q0 = flow_rate(mass_ref_), qe = flow_rate(0.0);
        rate_ref_ = std::max({q0, qe, std::numeric_limits<double>::min()});
        arrest_ = q0 > 0 ? arrest_mass(head_, mass_ref_) : mass_ref_;
        if (arrest_ == 0 && qe > 0) {
            mass_level_ = 0;  // a piston: M crosses 0 at the rate Q(0)
            flow_level_ = -1;
        }
    }
    /// Two components, (M, Q).
    static constexpr std::size_t state_size = 2;
    /// y1 is Q.
    static constexpr bool second_order = true;
    /// The flow counts as stopped below this fraction of Q_ref.
    static constexpr double stop_fraction = 1e-9;

    /// The scaled right-hand side; false where it is not finite.
    bool rhs(const state2& y, state2& dy) const {
        const double m = std::max(0.0, y[0]) * mass_ref_, q = std::max(0.0, y[1]) * rate_ref_;
        dy[0] = -q / mass_ref_;
        dy[1] = rate_of_rate(m, q) / rate_ref_;
        return std::isfinite(dy[1]);
    }
    /// d(dy/dt)/dy by central differences of rhs.
    void jacobian(const state2& y, jacobian2& J) const {
        for (std::size_t j = 0; j < 2; ++j) {
            const double h = 1e-7 * std::max(std::abs(y[j]), 1e-3);
            state2 up = y, down = y, fu{}, fd{};
            up[j] += h;
            down[j] -= h;
            (void)rhs(up, fu);
            (void)rhs(down, fd);
            for (std::size_t i = 0; i < 2; ++i) J[i][j] = (fu[i] - fd[i]) / (2 * h);
        }
    }
    /// y = (1, Q(M0)/Q_ref); false where Q(M0) = 0 (the static head does not start the column).
    [[nodiscard]] bool initial_state(state2& y) const {
        const double q0 = flow_rate(mass_ref_);
        y = {1.0, q0 / rate_ref_};
        return q0 > 0;
    }
    /// M, Q and dQ/dt at y.
    [[nodiscard]] physical_state physical(const state2& y) const {
        const double m = std::max(0.0, y[0]) * mass_ref_, q = std::max(0.0, y[1]) * rate_ref_;
        return {m, q, rate_of_rate(m, q)};
    }
    /// Q(M) (kg/s), the constraint's root.
    [[nodiscard]] double flow_rate(double mass) const { return balance().flow_rate(mass); }
    /// The rate that sets the solvers' time scale: Q(M).
    [[nodiscard]] double reference_rate(double mass) const { return flow_rate(mass); }
    /// M0 (kg).
    [[nodiscard]] double mass_scale() const { return mass_ref_; }
    /// 0 if the column empties, else the arrest M_a (kg).
    [[nodiscard]] double end_mass() const { return arrest_; }
    /// The event on y0: 0 with a piston (Q(0) > 0), else off (-1).
    [[nodiscard]] double stop_level() const { return mass_level_; }
    /// The event on y1: 1e-9 where the flow ends with Q = 0, else off (-1).
    [[nodiscard]] double flow_stop_level() const { return flow_level_; }
    /// No closed-form tail.
    [[nodiscard]] double tail_time(const state2&) const { return 0.0; }
    /// The static head H(M, 0).
    [[nodiscard]] const static_head<Balance>& head() const { return head_; }
    /// The balance.
    [[nodiscard]] const Balance& balance() const { return head_.balance(); }

private:
    /// dQ/dt = -g H_M Q / (2 c Q - g H_Q) at (M, Q); -g H_M / (2 c) at Q = 0 where H_Q = 0.
    double rate_of_rate(double mass, double rate) const {
        const auto& b = balance();
        const auto h = b.rate_head(mass, rate);
        const double g = b.gravity(), c = b.rate_cubed();
        if (rate > 0) return -g * h.slope * rate / (2 * c * rate - g * h.rate_slope);
        return h.rate_slope == 0 ? -g * h.slope / (2 * c) : 0.0;
    }

    static_head<Balance> head_;
    double mass_ref_;
    double rate_ref_{1};
    double arrest_{0};
    double mass_level_{-1};
    double flow_level_{stop_fraction};
};

/// The quasi-static (or orifice-plate) system of a scene: the paper's balance, Eq. (diff).
using quasi_static_system = basic_quasi_static_system<head_function<double>>;
/// The inertial system of a scene: the paper's full balance.
using inertial_system = basic_inertial_system<energy::inertial_balance<double>, head_function<double>>;

static_assert(discharge_system<quasi_static_system>);
static_assert(discharge_system<inertial_system>);
static_assert(discharge_system<basic_quasi_static_system<balance_head<energy::quasi_static_balance<double>>>>);
static_assert(discharge_system<basic_inertial_system<energy::inertial_balance<double>>>);
static_assert(discharge_system<rate_dependent_system<energy::mu_of_i_balance<double>>>);

} // namespace grandis::dynamics
