// The state size is a template parameter of every solver: a model of one component and
// one of three, neither shipped by the library, are integrated by the same drivers as the
// library's two-component models.
//  * one component: a constant outflow Q (Beverloo's law, no dependence on M), whose
//    discharge time is M0 / Q exactly and whose M(t) is linear;
//  * three components: the inertial model with the discharged mass D carried as a third
//    component, dD/dt = Q. M + D = M0 is a linear invariant, which Runge-Kutta methods,
//    BDF and Adams (and their interpolants) keep to rounding; the discharge time is that of
//    the two-component model, to the solvers' tolerance;
//  * a model with none of the optional hints (no head, tail time or rate scale; no scene):
//    dM/dt = -(a + b M), whose discharge time is ln(1 + b M0 / a) / b, run without a scene;
//  * the spectral radius of the three-component Jacobian (Eigen's eigenvalues) equals the
//    closed form of its two-component block (the third column is zero).
// Scenes: tests/support/random_scenes.hpp (seeded; its ranges are stated there).
#include <doctest/doctest.h>

#include "draws.hpp"
#include "random_scenes.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

/// dM/dt = -Q with Q fixed (kg/s): a one-component model written outside the library.
class constant_rate_system {
public:
    constant_rate_system(const scene<double>& s, double initial_mass, double rate)
        : head_(s), mass_ref_(initial_mass), rate_(rate) {}
    static constexpr std::size_t state_size = 1;
    static constexpr bool second_order = false;
    bool rhs(const state<1>&, state<1>& dy) const {
        dy[0] = -rate_ / mass_ref_;
        return true;
    }
    void jacobian(const state<1>&, jacobian<1>& J) const { J[0][0] = 0; }
    bool initial_state(state<1>& y) const {
        y = {1.0};
        return true;
    }
    physical_state physical(const state<1>& y) const { return {y[0] * mass_ref_, rate_, 0.0}; }
    double mass_scale() const { return mass_ref_; }
    double end_mass() const { return 0.0; }
    double stop_level() const { return 0.0; }
    double tail_time(const state<1>&) const { return 0.0; }
    const head_function<double>& head() const { return head_; }

private:
    head_function<double> head_;
    double mass_ref_, rate_;
};
static_assert(discharge_system<constant_rate_system>);

/// dM/dt = -(a + b M): an ODE and its emptied event, nothing else (a kg/s, b 1/s).
class linear_law_system {
public:
    linear_law_system(double initial_mass, double a, double b) : mass_ref_(initial_mass), a_(a), b_(b) {}
    static constexpr std::size_t state_size = 1;
    static constexpr bool second_order = false;
    bool rhs(const state<1>& y, state<1>& dy) const {
        dy[0] = -(a_ + b_ * y[0] * mass_ref_) / mass_ref_;
        return true;
    }
    void jacobian(const state<1>&, jacobian<1>& J) const { J[0][0] = -b_; }
    bool initial_state(state<1>& y) const {
        y = {1.0};
        return true;
    }
    physical_state physical(const state<1>& y) const {
        const double q = a_ + b_ * y[0] * mass_ref_;
        return {y[0] * mass_ref_, q, -b_ * q};
    }
    double mass_scale() const { return mass_ref_; }
    double end_mass() const { return 0.0; }
    double stop_level() const { return 0.0; }

private:
    double mass_ref_, a_, b_;
};
static_assert(discharge_system<linear_law_system>);
static_assert(!dynamics::detail::has_head_hint<linear_law_system> && !dynamics::detail::has_rate_hint<linear_law_system>);

/// The inertial model with y2 = D / M0, the discharged mass, as a third component.
class inertial_with_discharged_mass {
public:
    explicit inertial_with_discharged_mass(const inertial_system& inner) : inner_(inner) {}
    static constexpr std::size_t state_size = 3;
    static constexpr bool second_order = true;
    static state2 first(const state<3>& y) { return {y[0], y[1]}; }
    bool rhs(const state<3>& y, state<3>& dy) const {
        state2 d{};
        const bool ok = inner_.rhs(first(y), d);
        dy = {d[0], d[1], -d[0]};  // dD/dt = Q = -dM/dt
        return ok;
    }
    void jacobian(const state<3>& y, jacobian<3>& J) const {
        jacobian2 j{};
        inner_.jacobian(first(y), j);
        J = {{{j[0][0], j[0][1], 0.0}, {j[1][0], j[1][1], 0.0}, {-j[0][0], -j[0][1], 0.0}}};
    }
    bool initial_state(state<3>& y) const {
        state2 y2{};
        const bool ok = inner_.initial_state(y2);
        y = {y2[0], y2[1], 0.0};
        return ok;
    }
    physical_state physical(const state<3>& y) const { return inner_.physical(first(y)); }
    double mass_scale() const { return inner_.mass_scale(); }
    double end_mass() const { return inner_.end_mass(); }
    double stop_level() const { return inner_.stop_level(); }
    double flow_stop_level() const { return inner_.flow_stop_level(); }
    double tail_time(const state<3>& y) const { return inner_.tail_time(first(y)); }
    const head_function<double>& head() const { return inner_.head(); }

private:
    inertial_system inner_;
};
static_assert(discharge_system<inertial_with_discharged_mass>);

#ifdef GRANDIS_SANITIZE_BUILD
constexpr int scenes = 15;
#else
constexpr int scenes = 120;
#endif

}  // namespace

TEST_CASE("a one-component model: the constant outflow empties at M0 / Q with every solver") {
    std::mt19937_64 rng(20261218);
    discharge_solver solver;
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < scenes; ++k) {
        const auto draw = grandis_test::random_balance_scene(rng);
        const double rate = std::exp(std::log(1e-3) + u(rng) * std::log(1e3));  // 1 g/s - 1 kg/s
        const constant_rate_system sys(draw.s, draw.mass, rate);
        const double t_end = draw.mass / rate;
        for (const auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4}) {
            discharge_options o;
            o.method = method;
            o.rtol = 1e-8;
            o.grid = {0.0, 0.25 * t_end, 0.5 * t_end, 0.9 * t_end, 2 * t_end};
            discharge_result r;
            solver.run(sys, draw.s, stress::make_walters(draw.s), draw.mass, o, r);
            CAPTURE(k);
            CAPTURE(std::string(to_string(method)));
            REQUIRE(r.end == outcome::emptied);
            CHECK(r.discharge_time == rel(t_end).epsilon(1e-9));
            CHECK(r.mass_left == 0.0);
            for (std::size_t i = 1; i + 1 < o.grid.size(); ++i)
                CHECK(r.mass[i] == rel(draw.mass - rate * o.grid[i]).epsilon(1e-9));
            CHECK(r.mass.back() == 0.0);
        }
    }
}

TEST_CASE("a model with no hints and no scene: dM/dt = -(a + b M) from every solver, to the closed form") {
    // M0 in [1e-3, 1e2] kg, a in [1e-3, 1] kg/s, b M0 / a in [1e-3, 1e2] (from a constant rate
    // to a decay 100 times the constant part), 60 draws.
    std::mt19937_64 rng(20261225);
    discharge_solver solver;
    for (int k = 0; k < 60; ++k) {
        const double m0 = grandis_test::log_uniform(rng, 1e-3, 1e2);
        const double a = grandis_test::log_uniform(rng, 1e-3, 1.0);
        const double b = grandis_test::log_uniform(rng, 1e-3, 1e2) * a / m0;
        const linear_law_system sys(m0, a, b);
        const double t_end = std::log1p(b * m0 / a) / b;
        const auto mass_at = [&](double t) { return (m0 + a / b) * std::exp(-b * t) - a / b; };
        for (const auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4}) {
            discharge_options o;
            o.method = method;
            o.rtol = 1e-8;
            o.grid = {0.0, 0.25 * t_end, 0.5 * t_end, 0.9 * t_end, 2 * t_end};
            discharge_result r;
            solver.run(sys, m0, o, r);
            CAPTURE(k);
            CAPTURE(std::string(to_string(method)));
            REQUIRE(r.end == outcome::emptied);
            CHECK(r.discharge_time == rel(t_end).epsilon(1e-7));
            CHECK(r.flow_rate_end == rel(a).epsilon(1e-7));
            for (std::size_t i = 1; i + 1 < o.grid.size(); ++i) CHECK(r.mass[i] == rel(mass_at(o.grid[i])).epsilon(1e-6));
            CHECK(r.mass.back() == 0.0);
        }
    }
}

TEST_CASE("a three-component model: M + D = M0 to rounding, and the two-component model's discharge time") {
    std::mt19937_64 rng(181226);
    discharge_solver solver;
    int compared = 0;
    for (int k = 0; k < scenes; ++k) {
        const auto draw = grandis_test::random_balance_scene(rng);
        inertial_system inner(draw.s, draw.mass, start::rest);
        if (!(inner.steady_rate(draw.mass) > 0)) continue;  // arrested at M0: nothing to integrate
        const double rtol = 1e-8;
        inner.set_stop_mass_fraction(0.1 * std::pow(rtol, 2.0 / 3.0));
        const inertial_with_discharged_mass wide(inner);
        for (const auto method : {solver::cvode_bdf, solver::dopri5}) {
            discharge_options o;
            o.method = method;
            o.rtol = rtol;
            o.from = start::rest;
            discharge_result two, three;
            try {
                solver.run(inner, draw.s, stress::make_walters(draw.s), draw.mass, o, two);
            } catch (const solver_failure&) {
                continue;  // a stiff scene for dopri5: not this test's subject
            }
            solver.run(wide, draw.s, stress::make_walters(draw.s), draw.mass, o, three);
            CAPTURE(k);
            CAPTURE(std::string(to_string(method)));
            CAPTURE(two.discharge_time);
            CAPTURE(three.discharge_time);
            CHECK(three.end == two.end);
            CHECK(three.discharge_time == rel(two.discharge_time).epsilon(1e-7));  // 10 rtol
            if (two.mass_left > 0) CHECK(three.mass_left == rel(two.mass_left).epsilon(1e-5));
            else CHECK(three.mass_left == 0.0);
            ++compared;
        }

        // The invariant along each driver's own trajectory and interpolant.
        integration_settings st;
        st.rtol = rtol;
        st.atol = rtol * 1e-2;
        const double q0 = inner.steady_rate(draw.mass);
        st.time_scale = q0 > 0 ? draw.mass / q0 : 1.0;
        st.emptied_mass = inner.end_mass() > 0 ? -1.0 : std::numeric_limits<double>::infinity();
        for (int i = 1; i <= 8; ++i) st.grid.push_back(st.time_scale * i / 10);
        cvode::integrator cv(3, cvode::method::bdf, dynamics::cvode_root_count<3>);
        std::vector<trajectory<3>> runs;
        runs.push_back(integrate_cvode(cv, wide, st));
        try {
            runs.push_back(integrate_dopri5(wide, st, 200'000));
        } catch (const solver_failure&) {
        }
        for (const auto& tr : runs) {
            CHECK(tr.end_state[0] + tr.end_state[2] == rel(1.0).epsilon(1e-12));
            for (const auto& y : tr.grid_states) CHECK(y[0] + y[2] == rel(1.0).epsilon(1e-12));
        }
    }
    CHECK(compared >= scenes);  // on average at least one solver per scene
}

TEST_CASE("the three-component spectral radius (Eigen) equals the two-component closed form") {
    std::mt19937_64 rng(7);
    int compared = 0;
    for (int k = 0; k < scenes; ++k) {
        const auto draw = grandis_test::random_balance_scene(rng);
        const inertial_system inner(draw.s, draw.mass, start::rest);
        const inertial_with_discharged_mass wide(inner);
        for (const double m : {1.0, 0.5, 0.01}) {
            const double q = inner.steady_rate(m * draw.mass) / inner.rate_scale();
            if (!(q > 0)) continue;  // no flow there (an arrested column): no scale for the state
            jacobian2 j2{};
            jacobian<3> j3{};
            inner.jacobian({m, q}, j2);
            wide.jacobian({m, q, 1 - m}, j3);
            CAPTURE(k);
            const double closed = dynamics::detail::spectral_radius<2>(j2);
            if (!std::isfinite(closed)) continue;  // Q'(M) overflows near the empty silo without a piston
            CHECK(dynamics::detail::spectral_radius<3>(j3) == rel(closed).epsilon(1e-12));
            ++compared;
        }
    }
    CHECK(compared >= scenes);
}
