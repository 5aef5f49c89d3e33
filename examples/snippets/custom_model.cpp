// A discharge model the library does not ship, on the library's solvers: one component,
// y0 = M / M0, emptied at a constant rate Q (Beverloo's law without the column's effect).
// A discharge_system is an ODE and its events; it needs no scene, stress or balance.
#include <grandis/dynamics/discharge.hpp>
#include <cmath>
#include <cstdio>
using namespace grandis;
using namespace grandis::dynamics;

struct constant_rate {
    static constexpr std::size_t state_size = 1;
    static constexpr bool second_order = false;  // y1 does not exist here
    constant_rate(double m0, double q) : m0_(m0), q_(q) {}
    bool rhs(const state<1>&, state<1>& dy) const { dy[0] = -q_ / m0_; return true; }
    void jacobian(const state<1>&, jacobian<1>& J) const { J[0][0] = 0; }
    bool initial_state(state<1>& y) const { y = {1.0}; return true; }
    physical_state physical(const state<1>& y) const { return {y[0] * m0_, q_, 0.0}; }
    double mass_scale() const { return m0_; }
    double end_mass() const { return 0; }           // it empties
    double stop_level() const { return 0; }         // the event y0 = 0
    double m0_, q_;
};
static_assert(discharge_system<constant_rate>);

int main() {
    const double m0 = 2.0, q = 0.05;  // kg, kg/s: empty after 40 s
    discharge_solver runner;  // keeps CVODE's memory between runs
    for (const auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4}) {
        discharge_options o;
        o.method = method;
        o.rtol = 1e-8;
        discharge_result r;
        runner.run(constant_rate(m0, q), m0, o, r);
        std::printf("%-12s %s after %.10g s\n", to_string(method), to_string(r.end), r.discharge_time);
        if (r.end != outcome::emptied || !(std::abs(r.discharge_time / (m0 / q) - 1) < 1e-9)) return 1;
    }
}
