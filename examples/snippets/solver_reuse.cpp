#include <grandis/dynamics/discharge.hpp>
#include <cstdio>

int main() {
    grandis::scene<double> s;                    // the paper's silo, M_p = 6 kg
    grandis::dynamics::discharge_solver solver;  // keep it: CVODE memory is re-used
    grandis::dynamics::discharge_options o;
    o.chosen = grandis::dynamics::model::automatic;
    o.rtol = 1e-6;
    o.grid = {0, 10, 20, 30};                    // optional output times (s)
    const auto r = solver.solve(s, 0.5, o);
    // r.used, r.model_error_estimate, r.end (emptied / arrested / unfinished),
    // r.discharge_time, r.mass_left, r.flow_rate_start, r.flow_rate_end, r.mass, r.flow_rate ...
    for (std::size_t i = 0; i < r.time.size(); ++i)
        std::printf("t = %4g s  M = %.6f kg  Q = %.6g kg/s\n", r.time[i], r.mass[i], r.flow_rate[i]);
    std::printf("%s (%s): %s after %.6g s\n", grandis::dynamics::to_string(r.used),
                grandis::dynamics::to_string(r.method), grandis::dynamics::to_string(r.end), r.discharge_time);
}
