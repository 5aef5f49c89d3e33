// The paper's Fig. 2 from the theory: Q against t and Q/Q_free against M for several
// piston masses, in the paper's silo (D_s = 30 d, D_o = 6 d, d = 1 mm, rho = 2500 kg/m^3).
// Quasi-static model (Eq. diff, tanh-sinh reference) and inertial model from rest (CVODE
// BDF), under the Hagen closure (tan(phi) = mu_o, B = 1/4, alpha = 1/(2 mu_o),
// gamma = (1 - beta)/mu_o: the paper's conditions for Q_ini = Q_free), or with
// "walters" as second argument under Jenike's rule (tan(phi) = sin(delta) = 0.19988 <
// mu_o, which makes the tall-column rate fall with M_p: the bracket of Eq. diff is a
// small difference of large terms). Writes one CSV block per (model, M_p), separated by two blank lines for gnuplot;
// docs/figures/fig2_theory.gp renders it.
//
//   fig2_discharge [out.csv [hagen|walters]]   (default: docs/figures/fig2_theory.csv hagen)

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>
#include <grandis/flow/asymptotic.hpp>

int main(int argc, char** argv) {
    using namespace grandis;
    using namespace grandis::dynamics;
    const std::string path = argc > 1 ? argv[1] : "docs/figures/fig2_theory.csv";
    std::ofstream out(path);
    if (!out) {
        std::fprintf(stderr, "fig2_discharge: cannot write %s\n", path.c_str());
        return 2;
    }
    const std::string closure = argc > 2 ? argv[2] : "hagen";
    if (closure != "hagen" && closure != "walters") {
        std::fprintf(stderr, "fig2_discharge: closure '%s' is not one of hagen, walters\n", closure.c_str());
        return 2;
    }
    const double m0 = 0.5;  // kg, about 3.8e5 grains of 1 mm glass
    scene<double> s;        // the paper's reference silo
    discharge_solver solver;
    s.piston_mass = 0;
    discharge_options free_o;
    free_o.chosen = model::quasi_static;
    free_o.method = solver::quadrature;
    if (closure == "hagen") free_o.closure = flow::hagen_closure(s.constants.mu_o, s.constants.beta);
    const double q_free = solver.solve(s, m0, free_o).flow_rate_start;  // the tall-column rate
    out << "# Fig. 2 from the theory: Ds = 30 mm, Do = 6 mm, d = 1 mm, rho = 2500 kg/m^3, M0 = " << m0
        << " kg, closure " << closure << ", Q_free = " << q_free << " kg/s\n";
    out.precision(10);
    for (model m : {model::quasi_static, model::inertial}) {
        for (double mp : {0.0, 1.0, 2.0, 4.0, 6.0, 8.0}) {
            s.piston_mass = mp;
            discharge_options o;
            o.chosen = m;
            o.method = m == model::inertial ? solver::cvode_bdf : solver::quadrature;
            o.from = start::rest;
            o.rtol = 1e-8;
            o.closure = free_o.closure;
            const double te = solver.solve(s, m0, o).discharge_time;
            for (int i = 0; i <= 400; ++i) o.grid.push_back(te * i / 400.0);
            const auto r = solver.solve(s, m0, o);
            out << "# model " << to_string(m) << ", M_p = " << mp << " kg, outcome " << to_string(r.end)
                << ", discharge time " << r.discharge_time << " s\n";
            out << "t_s,M_kg,Q_kg_per_s,Q_over_Q_free\n";
            for (std::size_t i = 0; i < r.time.size(); ++i)
                out << r.time[i] << "," << r.mass[i] << "," << r.flow_rate[i] << "," << r.flow_rate[i] / q_free << "\n";
            out << "\n\n";
            std::printf("%-13s M_p = %5.1f kg: %s after %.4g s, Q_end = %.4g kg/s\n", to_string(m), mp, to_string(r.end),
                        r.discharge_time, r.flow_rate_end);
        }
    }
    return 0;
}
