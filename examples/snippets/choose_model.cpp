#include <grandis/dynamics/discharge.hpp>
#include <cstdio>

int main() {
    using namespace grandis::dynamics;
    discharge_solver solver;                           // re-used: keeps its integrators
    std::printf("M_p(kg)  qs-vs-op   op-vs-in   automatic (rtol 1e-3)\n");
    for (const double piston_mass : {0.0, 0.5, 6.0, 20.0}) {
        grandis::scene<double> s;                      // reference silo, D_o = 6 mm
        s.piston_mass = piston_mass;
        const auto e = solver.estimate_model_errors(s, 0.5, start::rest);   // M0 = 0.5 kg
        discharge_options o;
        o.chosen = model::automatic;
        o.rtol = 1e-3;
        const auto r = solver.solve(s, 0.5, o);
        std::printf("%7.1f  %9.2e  %9.2e   %s: %s at t = %.4g s\n", piston_mass, e.quasi_static_vs_orifice_plate,
                    e.orifice_plate_vs_inertial, to_string(r.used), to_string(r.end), r.discharge_time);
    }
}
