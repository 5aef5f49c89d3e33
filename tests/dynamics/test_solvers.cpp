// Tolerance proportionality and agreement of the solvers on the quasi-static models,
// against the tanh-sinh reference (discharge time and M(t) on a grid).
#include <doctest/doctest.h>

#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

struct reference {
    double time;
    std::vector<double> grid;
    std::vector<double> mass;
};

reference make_reference(const scene<double>& s, double m0, bool orifice_plate) {
    quadrature_solver<long double> q;  // long double: the reference is well below 1e-12
    const auto sl = s.cast<long double>();
    const auto r = q.solve(sl, m0, orifice_plate, 1e-9L);
    reference ref;
    ref.time = static_cast<double>(r.discharge_time);
    for (int i = 0; i <= 48; ++i) ref.grid.push_back(0.98 * ref.time * i / 48);
    ref.grid.push_back(1.05 * ref.time);
    std::vector<long double> g(ref.grid.begin(), ref.grid.end());
    for (auto m : q.mass_on_grid(g, r.discharge_time)) ref.mass.push_back(static_cast<double>(m));
    return ref;
}

double max_mass_error(const discharge_result& r, const reference& ref, double m0) {
    double e = 0;
    for (std::size_t i = 0; i < ref.mass.size(); ++i) e = std::max(e, std::abs(r.mass[i] - ref.mass[i]) / m0);
    return e;
}

scene<double> forced(double mp) {
    scene<double> s;
    s.piston_mass = mp;
    return s;
}

} // namespace

TEST_CASE("tolerance proportionality: error within 10 rtol for rtol = 1e-4 ... 1e-10") {
    discharge_solver solver;
    for (double mp : {0.0, 0.3, 6.0}) {
        for (bool op : {false, true}) {
            const auto s = forced(mp);
            const double m0 = 1.0;
            const auto ref = make_reference(s, m0, op);
            for (auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4, solver::quadrature}) {
                for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
                    if (method == solver::rk4 && rtol < 1e-8) continue;  // 1e5 steps: kept out of CI
                    discharge_options o;
                    o.chosen = op ? model::orifice_plate : model::quasi_static;
                    o.method = method;
                    o.rtol = rtol;
                    o.grid = ref.grid;
                    const auto r = solver.solve(s, m0, o);
                    CAPTURE(mp);
                    CAPTURE(op);
                    CAPTURE(to_string(method));
                    CAPTURE(rtol);
                    REQUIRE(r.end == outcome::emptied);
                    CHECK(r.mass_left == 0.0);
                    const double et = std::abs(r.discharge_time / ref.time - 1);
                    CHECK(et <= 10 * rtol);
                    CHECK(max_mass_error(r, ref, m0) <= 10 * rtol);
                    CHECK(*std::min_element(r.mass.begin(), r.mass.end()) >= 0.0);
                    CHECK(r.mass.back() == 0.0);
                    CHECK(r.flow_rate_end >= 0.0);
                    if (method != solver::quadrature) CHECK(r.rhs_evaluations > 0);
                }
            }
        }
    }
}

TEST_CASE("the naive CVODE setup misses 10 rtol at rtol = 1e-8; the regular one does not") {
    // Free discharge: Q(0) = 0 and M ~ (t_e - t)^2, a double root of the event M = 0. The
    // time error goes like sqrt(atol / M0) with a fixed atol (docs/reports/dynamics_numerics.md).
    const auto s = forced(0.0);
    const auto ref = make_reference(s, 1.0, false);
    discharge_solver solver;
    discharge_options o;
    o.rtol = 1e-8;
    o.posed = formulation::naive;
    const auto naive = solver.solve(s, 1.0, o);
    o.posed = formulation::regular;
    const auto regular = solver.solve(s, 1.0, o);
    const double e_naive = std::abs(naive.discharge_time / ref.time - 1);
    const double e_regular = std::abs(regular.discharge_time / ref.time - 1);
    CHECK(e_naive > 10 * o.rtol);
    CHECK(e_regular <= 10 * o.rtol);
    CHECK(e_naive > 20 * e_regular);
}

TEST_CASE("a time limit gives the unfinished outcome with the mass left then") {
    const auto s = forced(6.0);
    const auto ref = make_reference(s, 1.0, false);
    quadrature_solver<double> q;
    (void)q.solve(s, 1.0, false);
    const double t_max = 0.5 * ref.time;
    const double m_half = q.mass_on_grid({t_max}, ref.time)[0];
    discharge_solver solver;
    for (auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4, solver::quadrature}) {
        discharge_options o;
        o.method = method;
        o.rtol = 1e-8;
        o.t_max = t_max;
        const auto r = solver.solve(s, 1.0, o);
        CAPTURE(to_string(method));
        CHECK(r.end == outcome::unfinished);
        CHECK(r.discharge_time == rel(t_max));
        CHECK(r.mass_left == rel(m_half).epsilon(1e-6));
        // Q_end is the rate of the state at t_max, Q(mass_left), not Q at the end of the run.
        CHECK(r.flow_rate_end == rel(quasi_static_system(s, 1.0, false).flow_rate(r.mass_left)).epsilon(1e-6));
    }
}

TEST_CASE("arrest is an outcome for every solver, never a NaN or a CVODE failure") {
    discharge_solver solver;
    // At once: mu_o > tan(phi) for a tall column.
    scene<double> s;
    s.constants.mu_o = 0.5;
    // After flowing: strong piston friction (H(0) < 0 < H(M0)).
    scene<double> f;
    f.piston_mass = 6;
    f.constants.mu_o = 0.1;
    f.constants.gamma = 12.0;
    quadrature_solver<double> q;
    const auto ref = q.solve(f, 10.0, false);
    REQUIRE(ref.end == outcome::arrested);
    for (auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4, solver::quadrature}) {
        CAPTURE(to_string(method));
        discharge_options o;
        o.method = method;
        o.rtol = 1e-6;
        const auto r0 = solver.solve(s, 2.0, o);
        CHECK(r0.end == outcome::arrested);
        CHECK(r0.mass_left == 2.0);
        CHECK(r0.discharge_time == 0.0);
        const auto r = solver.solve(f, 10.0, o);
        CHECK(r.end == outcome::arrested);
        CHECK(std::isfinite(r.discharge_time));
        CHECK(r.discharge_time == rel(ref.discharge_time).epsilon(1e-4));
        CHECK(r.mass_left == rel(ref.mass_left).epsilon(1e-4));
        CHECK(r.flow_rate_end == 0.0);
    }
}

TEST_CASE("bad options are invalid_parameter or a clear error") {
    discharge_solver solver;
    const auto s = forced(1.0);
    discharge_options o;
    o.rtol = 0;
    CHECK_THROWS_AS(solver.solve(s, 1.0, o), invalid_parameter);
    o.rtol = 1e-6;
    o.t_max = -1;
    CHECK_THROWS_AS(solver.solve(s, 1.0, o), invalid_parameter);
    o.t_max = 10;
    o.grid = {2.0, 1.0};
    CHECK_THROWS_AS(solver.solve(s, 1.0, o), invalid_parameter);
    o.grid = {};
    o.chosen = model::inertial;
    o.method = solver::quadrature;
    CHECK_THROWS_WITH_AS(solver.solve(s, 1.0, o), doctest::Contains("quadrature"), std::invalid_argument);
    CHECK_THROWS_AS(solver.solve(s, 0.0, discharge_options{}), invalid_parameter);
    // An enumeration value that names nothing (cast from an integer) is refused by name,
    // not run to an 'unfinished' result with T = 0.
    discharge_options bad;
    bad.method = static_cast<grandis::dynamics::solver>(7);
    CHECK_THROWS_WITH_AS(solver.solve(s, 1.0, bad), doctest::Contains("solver"), invalid_parameter);
    bad = {};
    bad.chosen = static_cast<model>(9);
    CHECK_THROWS_WITH_AS(solver.solve(s, 1.0, bad), doctest::Contains("model"), invalid_parameter);
    bad = {};
    bad.from = static_cast<start>(-1);
    CHECK_THROWS_WITH_AS(solver.solve(s, 1.0, bad), doctest::Contains("start"), invalid_parameter);
}

TEST_CASE("CVODE failures in the project's words: which solver, why, what to try") {
    // Every flag CVODE can end a solve with becomes one line naming the solver, the time,
    // a reason and a remedy; CVODE's own text ("CVODE::...") never reaches the user.
    const char* flags[] = {"CV_TOO_MUCH_WORK", "CV_TOO_MUCH_ACC", "CV_ERR_FAILURE", "CV_CONV_FAILURE",
                           "CV_REPTD_RHSFUNC_ERR", "CV_FIRST_RHSFUNC_ERR", "CV_UNREC_RHSFUNC_ERR", "CV_LSETUP_FAIL"};
    for (const solver m : {solver::cvode_bdf, solver::cvode_adams}) {
        for (const char* flag : flags) {
            const cvode::error e("CVode", -1, flag, "CVODE::CVode (-1): raw text of the library");
            const std::string text = discharge_solver::cvode_failure_text(m, e, 12.5);
            INFO(text);
            CHECK(text.rfind(std::string(to_string(m)) + ": failed near t = 12.5 s: ", 0) == 0);
            CHECK(text.find("; try ") != std::string::npos);
            CHECK(text.find(std::string("[") + flag + "]") != std::string::npos);
            CHECK(text.find("CVODE::") == std::string::npos);
            CHECK(text.find('\n') == std::string::npos);
        }
    }
    // Adams on too much work points to BDF (the problem may be stiff), BDF does not.
    const cvode::error work("CVode", -1, "CV_TOO_MUCH_WORK", "");
    CHECK(discharge_solver::cvode_failure_text(solver::cvode_adams, work, 1).find("try cvode-bdf") != std::string::npos);
    CHECK(discharge_solver::cvode_failure_text(solver::cvode_bdf, work, 1).find("try cvode-bdf") == std::string::npos);
}
