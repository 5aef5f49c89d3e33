#pragma once
// Time integration of the systems of models.hpp by CVODE (Adams, BDF), Boost.Odeint's
// dopri5 (adaptive, dense output) and a fixed-step classical RK4, all with the same
// events: the first zero of y0 (the silo empties) or, for a state of two components or
// more, of y1 (the column stops, or, with M = 0 there, a free discharge ends), located on
// each solver's own interpolant, never by stepping past it. Every driver is generic over
// the state size N = System::state_size. A solver that cannot finish says why
// (solver_failure).

#include <algorithm>
#include <array>
#include <cstddef>
#include <utility>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/numeric/odeint/integrate/integrate_adaptive.hpp>
#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include <Eigen/Eigenvalues>

#include <grandis/dynamics/cvode.hpp>
#include <grandis/dynamics/models.hpp>

namespace grandis::dynamics {

/// How to integrate: tolerances on the scaled state, a time limit and the output grid.
struct integration_settings {
    /// Relative tolerance handed to the integrator.
    double rtol{1e-8};
    /// Absolute tolerance of the O(1) scaled state. Proportional to rtol: the same
    /// fraction of the problem's own scale at every tolerance.
    double atol{1e-8};
    /// Time limit (s): the integration ends unfinished there.
    double t_max{std::numeric_limits<double>::infinity()};
    double time_scale{1};          ///< rough duration (s): a bound for the first output time
    double rk4_step{0};            ///< RK4 step (s)
    /// A stop on y1 = 0 with y0 <= this counts as emptied. The driver sets +inf where H > 0
    /// down to M = 0 (y1 can only vanish together with M: a free discharge) and -1 where
    /// H has a zero with grains left (the stop is an arrest).
    double emptied_mass{-1};
    std::vector<double> grid{};    ///< output times (s), ascending
    /// Below y0 = knee_level (CVODE): steps of at most knee_step (s). H bends only within a
    /// few decay masses of the bottom; a step from far above can jump over that end (an
    /// arrest taken for emptied, a wrong time) without its error test seeing it.
    double knee_level{-1};
    double knee_step{0};  ///< the largest step below knee_level (s; 0: none)
};

/// What an integration of an N-component system produced (scaled states).
template <std::size_t N = 2>
struct trajectory {
    /// How the integration ended.
    outcome end{outcome::unfinished};
    int event{-1};  ///< 0: y0 reached its stop level, 1: y1 vanished, -1: none (t_max)
    /// Time of the end (s).
    double end_time{0};
    /// The state at the end.
    state<N> end_state{};
    /// Right-hand-side evaluations.
    long rhs_evaluations{0};
    /// Integrator steps.
    long steps{0};
    std::vector<state<N>> grid_states{};  ///< at settings.grid times up to end_time
};

/// The level of the event on y1 (System::flow_stop_level()), or -inf for a one-component
/// system, which has no y1 and no such event.
template <discharge_system System>
double flow_stop_level(const System& sys) {
    if constexpr (System::state_size >= 2) return sys.flow_stop_level();
    else return -std::numeric_limits<double>::infinity();
}

namespace detail {

/// Classifies a stop on y1 = 0: emptied if there is (next to) no mass left.
template <std::size_t N>
outcome classify_stop(const state<N>& y, int which, double emptied_mass) {
    if (which == 0) return outcome::emptied;
    return y[0] <= emptied_mass ? outcome::emptied : outcome::arrested;
}

/// First decreasing crossing of y0's level, or of y1's where N >= 2, between two states
/// (the index, 2 for both, or -1).
template <std::size_t N>
int crossing(const state<N>& a, const state<N>& b, double level0, double level1) {
    const bool c0 = a[0] > level0 && b[0] <= level0;
    bool c1 = false;
    if constexpr (N >= 2) c1 = a[1] > level1 && b[1] <= level1;
    else (void)level1;
    if (c0 && c1) return 2;  // both: the caller refines each and takes the first
    return c0 ? 0 : (c1 ? 1 : -1);
}

/// Bisection for the zero of component i of an interpolant on [t0, t1].
template <std::size_t N, class Interp>
double refine_root(Interp&& at, double t0, double t1, int i, double level) {
    state<N> y{};
    for (int it = 0; it < 200 && t1 - t0 > 4 * std::numeric_limits<double>::epsilon() * std::abs(t1); ++it) {
        const double tm = 0.5 * (t0 + t1);
        at(tm, y);
        if (y[static_cast<std::size_t>(i)] > level) t0 = tm; else t1 = tm;
    }
    return t1;
}

/// The first event inside one accepted step [t0, t1] of an explicit driver, on its
/// interpolant `at` (ya, yb: the states at t0 and t1): the index (0: y0, 1: y1) and the
/// time, or {-1, t1}. The step is scanned on its end points and event_samples interior
/// points, not on its end points alone: a long step can cross a level and cross back
/// (past the end of a quasi-static discharge M keeps falling while s > 0 and rises again
/// once s < 0, so a step from M > 0 to M > 0 can hold the whole end). Within the first
/// sub-interval that crosses, a component that is at or below its level at the event
/// found crossed too (it went down and back within it): the earlier crossing is taken.
inline constexpr int event_samples = 8;
template <std::size_t N, class Interp>
std::pair<int, double> first_event(Interp&& at, const state<N>& ya, const state<N>& yb, double t0, double t1,
                                   double level0, double level1) {
    auto level = [&](std::size_t i) { return i == 0 ? level0 : level1; };
    constexpr std::size_t watched = N >= 2 ? 2 : 1;
    state<N> prev = ya;
    double tp = t0;
    for (int j = 1; j <= event_samples + 1; ++j) {
        state<N> cur{};
        const double tc = j == event_samples + 1 ? t1 : t0 + (t1 - t0) * j / (event_samples + 1);
        if (j == event_samples + 1) cur = yb; else at(tc, cur);
        if (crossing<N>(prev, cur, level0, level1) >= 0) {
            int which = -1;
            double best = tc;
            for (std::size_t i = 0; i < watched; ++i) {  // the components that cross the sub-interval
                if (!(prev[i] > level(i) && cur[i] <= level(i))) continue;
                const double t = refine_root<N>(at, tp, tc, static_cast<int>(i), level(i));
                if (which < 0 || t < best) { best = t; which = static_cast<int>(i); }
            }
            for (std::size_t i = 0; i < watched; ++i) {  // one that dipped below and back within it
                if (static_cast<int>(i) == which || !(prev[i] > level(i)) || !(cur[i] > level(i))) continue;
                state<N> yi{};
                at(best, yi);
                if (!(yi[i] <= level(i))) continue;
                best = refine_root<N>(at, tp, best, static_cast<int>(i), level(i));
                which = static_cast<int>(i);
            }
            return {which, best};
        }
        prev = cur;
        tp = tc;
    }
    return {-1, t1};
}

/// End of one accepted step of an explicit driver, on its interpolant `at`: emits the grid
/// points up to min(t_end, t_max), then stops at an event inside the step (crossed, at
/// t_end) or at the time limit (step_end >= t_max). Returns true when the run is over.
template <std::size_t N, class Interp>
bool finish_step(Interp&& at, double t_end, double step_end, bool crossed, int which, const integration_settings& st,
                 std::size_t& next, trajectory<N>& tr) {
    const double limit = std::min(t_end, st.t_max);
    while (next < st.grid.size() && st.grid[next] <= limit) {
        state<N> g{};
        at(st.grid[next], g);
        tr.grid_states.push_back(g);
        ++next;
    }
    if (crossed && t_end <= st.t_max) {
        state<N> ye{};
        at(t_end, ye);
        tr.event = which;
        tr.end = classify_stop<N>(ye, which, st.emptied_mass);
        tr.end_time = t_end;
        tr.end_state = ye;
        return true;
    }
    if (step_end >= st.t_max) {
        at(st.t_max, tr.end_state);
        tr.end = outcome::unfinished;
        tr.end_time = st.t_max;
        return true;
    }
    return false;
}

/// Largest modulus of the eigenvalues of an N x N matrix (closed forms for N <= 2, Eigen's
/// real Schur decomposition beyond).
template <std::size_t N>
double spectral_radius(const jacobian<N>& J) {
    if constexpr (N == 1) {
        return std::abs(J[0][0]);
    } else if constexpr (N == 2) {
        const double tr = J[0][0] + J[1][1], det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
        const double disc = tr * tr / 4 - det;
        if (disc >= 0) return std::max(std::abs(tr / 2 + std::sqrt(disc)), std::abs(tr / 2 - std::sqrt(disc)));
        return std::sqrt(det);  // complex pair: |lambda|^2 = det
    } else {
        constexpr int n = static_cast<int>(N);
        Eigen::Matrix<double, n, n> m;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) m(i, j) = J[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
        if (!m.allFinite()) return std::numeric_limits<double>::infinity();
        return Eigen::EigenSolver<Eigen::Matrix<double, n, n>>(m, false).eigenvalues().cwiseAbs().maxCoeff();
    }
}

/// The root functions CVODE watches for an N-component system: y0's stop level, y1's
/// where N >= 2, and the knee (always last).
template <std::size_t N>
inline constexpr int cvode_roots = N >= 2 ? 3 : 2;

/// What CVODE's callbacks see: the system and the knee level.
template <class System>
struct cvode_problem {
    const System* sys;
    double knee_level;
};

template <class System>
struct cvode_thunks {
    static constexpr std::size_t N = System::state_size;
    static const System& system(void* d) { return *static_cast<const cvode_problem<System>*>(d)->sys; }
    static state<N> load(const double* y) {
        state<N> yy{};
        std::copy(y, y + N, yy.begin());
        return yy;
    }
    static int rhs(void* d, double, const double* y, double* dy) {
        state<N> dd{};
        const bool ok = system(d).rhs(load(y), dd);
        std::copy(dd.begin(), dd.end(), dy);
        return ok ? cvode::success : cvode::recoverable;
    }
    static int jacobian(void* d, double, const double* y, double* J) {
        dynamics::jacobian<N> j{};
        system(d).jacobian(load(y), j);
        for (std::size_t c = 0; c < N; ++c)
            for (std::size_t r = 0; r < N; ++r) J[r + N * c] = j[r][c];  // column-major
        return cvode::success;
    }
    static int roots(void* d, double, const double* y, double* g) {
        g[0] = y[0] - system(d).stop_level();
        if constexpr (N >= 2) g[1] = y[1] - system(d).flow_stop_level();
        g[cvode_roots<N> - 1] = y[0] - static_cast<const cvode_problem<System>*>(d)->knee_level;
        return cvode::success;
    }
};

} // namespace detail

/// The number of root functions of the CVODE integrator that integrate_cvode needs for an
/// N-component model: `cvode::integrator cv(N, method, cvode_root_count<N>)`.
template <std::size_t N>
inline constexpr int cvode_root_count = detail::cvode_roots<N>;

/// Integrates with CVODE (the integrator must have n = System::state_size equations and
/// cvode_root_count<n> roots; it is re-used). discharge_solver::run fills the settings
/// (time scale, tolerances, the knee of H) and keeps one integrator per method and state
/// size: call this directly only with settings of your own.
template <discharge_system System>
trajectory<System::state_size> integrate_cvode(cvode::integrator& cv, const System& sys, const integration_settings& st) {
    constexpr std::size_t N = System::state_size;
    trajectory<N> tr;
    state<N> y{};
    (void)sys.initial_state(y);
    detail::cvode_problem<System> problem{&sys, st.knee_level};
    cv.bind({&problem, &detail::cvode_thunks<System>::rhs, &detail::cvode_thunks<System>::jacobian,
             &detail::cvode_thunks<System>::roots});
    cv.reinit(0.0, y.data());
    state<N> atol{};
    atol.fill(st.atol);
    cv.set_tolerances(st.rtol, atol.data());
    cv.set_root_directions(std::vector<int>(detail::cvode_roots<N>, -1));
    cv.set_max_step(y[0] <= st.knee_level ? st.knee_step : 0.0);
    const bool bounded = std::isfinite(st.t_max);
    // Always set: CVodeReInit keeps the stop time of an earlier solve on this integrator.
    cv.set_stop_time(bounded ? st.t_max : std::numeric_limits<double>::max());
    std::size_t next = 0;
    double horizon = st.time_scale;
    for (;;) {
        double t_out;
        const bool to_grid = next < st.grid.size() && st.grid[next] <= st.t_max;
        if (to_grid) {
            t_out = st.grid[next];
        } else {
            // Towards t_max by doubling horizons: CVODE sizes its first step from t_out.
            t_out = bounded ? std::min(st.t_max, horizon) : horizon;
            horizon *= 2;
        }
        state<N> yn{};
        if (t_out <= cv.time()) {  // a grid time at the start
            tr.grid_states.push_back(y);
            ++next;
            continue;
        }
        const auto stop = cv.advance(t_out, yn.data());
        if (stop == cvode::integrator::stop::root) {
            const auto found = cv.roots_found();
            const bool on_y1 = N >= 2 && found[1] != 0;
            if (found[0] == 0 && !on_y1) {
                // The knee: CVODE's step has already gone on past it (perhaps past the end),
                // so restart there, with steps that resolve the bottom. Reinit resets
                // the counters: keep those of the first part.
                const auto part = cv.stats();
                tr.rhs_evaluations += part.rhs_evaluations;
                tr.steps += part.steps;
                cv.reinit(cv.time(), yn.data());
                cv.set_max_step(st.knee_step);
                y = yn;
                continue;  // to the same t_out (a grid point is emitted when reached)
            }
            const int which = found[0] != 0 ? 0 : 1;
            tr.event = which;
            tr.end = detail::classify_stop<N>(yn, which, st.emptied_mass);
            tr.end_time = cv.time();
            tr.end_state = yn;
            break;
        }
        y = yn;
        if (to_grid) {
            tr.grid_states.push_back(yn);
            ++next;
        }
        if (bounded && cv.time() >= st.t_max) {
            tr.end = outcome::unfinished;
            tr.end_time = cv.time();
            tr.end_state = yn;
            break;
        }
    }
    const auto stats = cv.stats();
    tr.rhs_evaluations += stats.rhs_evaluations;
    tr.steps += stats.steps;
    return tr;
}

/// Integrates with Boost.Odeint's dopri5 (error per component: atol + rtol |y|) and its
/// dense output; events are located on the dense output (detail::first_event). Below
/// y0 = knee_level its steps are at most knee_step, as CVODE's: above the knee of H the
/// quasi-static solution is a polynomial in t that dopri5 integrates exactly, so its steps
/// grow without bound and one of them can reach over the whole bottom of the column (a
/// tall free discharge ended 2e-3 early at every rtol, on the extrapolated straight line).
template <discharge_system System>
trajectory<System::state_size> integrate_dopri5(const System& sys, const integration_settings& st,
                                                long max_steps = 20'000'000) {
    namespace odeint = boost::numeric::odeint;
    constexpr std::size_t N = System::state_size;
    trajectory<N> tr;
    long evaluations = 0;
    struct outside_domain { double t; };
    auto f = [&](const state<N>& y, state<N>& dy, double t) {
        ++evaluations;
        if (!sys.rhs(y, dy)) throw outside_domain{t};  // caught below: retry with a smaller step
    };
    // max_dt = 0: no bound on the step (Boost.Odeint's convention).
    auto make = [&](double max_dt) {
        return odeint::make_dense_output(st.atol, st.rtol, max_dt, odeint::runge_kutta_dopri5<state<N>>());
    };
    state<N> y{};
    (void)sys.initial_state(y);
    const bool has_knee = st.knee_step > 0 && st.knee_level > 0;
    bool in_knee = has_knee && y[0] <= st.knee_level;
    auto stepper = make(in_knee ? st.knee_step : 0.0);
    const double first_step = 1e-6 * st.time_scale;
    stepper.initialize(y, 0.0, in_knee ? std::min(first_step, st.knee_step) : first_step);
    std::size_t next = 0;
    int retries = 0;
    const double level0 = sys.stop_level(), level1 = flow_stop_level(sys);
    auto at = [&](double t, state<N>& out) { stepper.calc_state(t, out); };
    for (long step = 0;; ++step) {
        if (step >= max_steps)
            throw solver_failure("dopri5: more than " + std::to_string(max_steps) +
                                 " steps (the problem is stiff: the step is bounded by stability, not accuracy)");
        std::pair<double, double> interval;
        try {
            interval = stepper.do_step(f);
        } catch (const outside_domain& e) {
            // A trial stage left the model's domain (past the end point): restart from the
            // last accepted state with a smaller step, as CVODE does on a recoverable error.
            if (++retries > 60)
                throw solver_failure("dopri5: stages keep leaving the model's domain near t = " +
                                     std::to_string(e.t) + " s (M < 0 without a piston: the end point of the "
                                     "inertial free discharge is singular)");
            const double t_now = stepper.current_time();
            stepper.initialize(y, t_now, std::max(stepper.current_time_step() / 8, 1e-15 * std::max(t_now, st.time_scale)));
            continue;
        }
        ++tr.steps;
        state<N> y1 = stepper.current_state();
        double step_end = interval.second;
        bool to_knee = false;
        if (has_knee && !in_knee) {  // the part of the step above the knee; the rest is redone below
            // Scanned like an event: past the end M rises again, so y1[0] may be above the knee.
            const auto knee = detail::first_event<N>(at, y, y1, interval.first, interval.second, st.knee_level,
                                                     -std::numeric_limits<double>::infinity());
            to_knee = knee.first == 0;
            if (to_knee) {
                step_end = knee.second;
                at(step_end, y1);
            }
        }
        const auto [which, t_end] = detail::first_event<N>(at, y, y1, interval.first, step_end, level0, level1);
        if (detail::finish_step(at, t_end, step_end, which >= 0, which, st, next, tr)) break;
        y = y1;
        if (to_knee) {  // restart at the knee with steps of at most knee_step
            in_knee = true;
            const double h = std::min(stepper.current_time_step(), st.knee_step);
            stepper = make(st.knee_step);
            stepper.initialize(y, step_end, h);
        }
    }
    tr.rhs_evaluations = evaluations;
    return tr;
}

/// Classical RK4 with a fixed step h; events and grid values from the cubic Hermite
/// interpolant (4th order, like the method). Fails (solver_failure) if the step is
/// beyond the method's stability limit and the state blows up.
template <discharge_system System>
trajectory<System::state_size> integrate_rk4(const System& sys, const integration_settings& st,
                                             long max_steps = 50'000'000) {
    constexpr std::size_t N = System::state_size;
    trajectory<N> tr;
    const double h = st.rk4_step;
    if (!(h > 0)) throw solver_failure("rk4: the step must be positive");
    long evaluations = 0;
    auto f = [&](const state<N>& y, state<N>& dy) {
        ++evaluations;
        if (!sys.rhs(y, dy))
            throw solver_failure("rk4: a stage left the model's domain (M < 0 without a piston): the end point of "
                                 "the inertial free discharge is singular");
    };
    auto axpy = [](const state<N>& a, double s, const state<N>& b) {
        state<N> out{};
        for (std::size_t i = 0; i < N; ++i) out[i] = a[i] + s * b[i];
        return out;
    };
    state<N> y{};
    (void)sys.initial_state(y);
    state<N> k1{};
    f(y, k1);
    double t = 0;
    std::size_t next = 0;
    for (long step = 0;; ++step) {
        if (step >= max_steps) throw solver_failure("rk4: more than " + std::to_string(max_steps) + " steps");
        {
            // Beyond |h lambda| ~ 2.8 an RK4 step is not an approximation at all (it may even
            // jump across the end and report a wrong time): refuse it.
            jacobian<N> J{};
            sys.jacobian(y, J);
            const double hl = h * detail::spectral_radius<N>(J);
            if (hl > 2.78)
                throw solver_failure("rk4: h |lambda| = " + std::to_string(hl) + " at t = " + std::to_string(t) +
                                     " s with h = " + std::to_string(h) + " s is beyond RK4's stability limit 2.78 "
                                     "(the problem is stiff; use cvode-bdf or a step below " +
                                     std::to_string(2.78 / detail::spectral_radius<N>(J)) + " s)");
        }
        state<N> k2{}, k3{}, k4{};
        f(axpy(y, h / 2, k1), k2);
        f(axpy(y, h / 2, k2), k3);
        f(axpy(y, h, k3), k4);
        state<N> yn{};
        for (std::size_t i = 0; i < N; ++i) yn[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        ++tr.steps;
        // The scaled state is O(1): |y0| > 10, |y_i| > 1e3 for i >= 1, or a non-finite value is a blow-up.
        std::size_t blown = N;
        for (std::size_t i = 0; i < N && blown == N; ++i)
            if (!std::isfinite(yn[i]) || std::abs(yn[i]) > (i == 0 ? 10.0 : 1e3)) blown = i;
        if (blown < N)
            throw solver_failure("rk4: the solution blew up at t = " + std::to_string(t) + " s with h = " +
                                 std::to_string(h) + " s (component y" + std::to_string(blown) + " = " +
                                 std::to_string(yn[blown]) + ", beyond " + (blown == 0 ? "10" : "1e3") +
                                 "): the step is beyond RK4's stability limit |h lambda| < 2.8 (the problem is "
                                 "stiff), or a component is not scaled to O(1)");
        {
            // The stiffness can grow within the step (an inertial start from rest): check
            // the end of the step too, so that a wild step is refused, not reported. Near
            // the singular end of an inertial free discharge this refuses the last steps:
            // RK4 cannot end that problem at any fixed step, and says so.
            jacobian<N> J{};
            sys.jacobian(yn, J);
            const double hl = h * detail::spectral_radius<N>(J);
            if (!(hl <= 2.78))
                throw solver_failure("rk4: h |lambda| = " + std::to_string(hl) + " at t = " + std::to_string(t + h) +
                                     " s with h = " + std::to_string(h) + " s is beyond RK4's stability limit 2.78 "
                                     "(the problem is stiff; use cvode-bdf or a smaller step)");
        }
        state<N> kn{};
        const double level0 = sys.stop_level(), level1 = flow_stop_level(sys);
        // The end state may lie outside the model's domain when the step crosses the end.
        if (!sys.rhs(yn, kn)) kn = k4;
        ++evaluations;
        const double t0 = t;
        const state<N> ya = y, fa = k1;
        auto at = [&](double tt, state<N>& out) {  // cubic Hermite on [t0, t0 + h]
            const double s = (tt - t0) / h, s2 = s * s, s3 = s2 * s;
            const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
            for (std::size_t i = 0; i < N; ++i) out[i] = h00 * ya[i] + h10 * h * fa[i] + h01 * yn[i] + h11 * h * kn[i];
        };
        const auto [which, t_end] = detail::first_event<N>(at, y, yn, t0, t0 + h, level0, level1);
        if (detail::finish_step(at, t_end, t0 + h, which >= 0, which, st, next, tr)) break;
        y = yn;
        k1 = kn;
        t = t0 + h;
    }
    tr.rhs_evaluations = evaluations;
    return tr;
}

} // namespace grandis::dynamics
