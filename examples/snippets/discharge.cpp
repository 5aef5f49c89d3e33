#include <grandis/dynamics/discharge.hpp>   // links grandis::dynamics (SUNDIALS CVODE)
#include <cstdio>

int main() {
    grandis::scene<double> s;                          // reference silo, 6 kg piston
    grandis::dynamics::discharge_options o;
    o.chosen = grandis::dynamics::model::automatic;    // the cheapest model within o.rtol
    o.rtol = 1e-3;
    const auto r = grandis::dynamics::solve_discharge(s, 0.5, o);   // M0 = 0.5 kg
    std::printf("model %s: %s after %g s, %g kg left (model error ~ %.1e)\n",
                grandis::dynamics::to_string(r.used), grandis::dynamics::to_string(r.end),
                r.discharge_time, r.mass_left, r.model_error_estimate);
}
