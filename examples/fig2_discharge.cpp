// The paper's Fig. 2 from the theory: Q against t and Q/Q_free against M for several
// piston masses, in the paper's silo (D_s = 30 d, D_o = 6 d, d = 1 mm, rho = 2500 kg/m^3).
// Quasi-static model (Eq. diff, tanh-sinh reference) and inertial model from rest (CVODE
// BDF), under the Hagen closure (tan(phi) = mu_o, B = 1/4, alpha = 1/(2 mu_o),
// gamma = (1 - beta)/mu_o: the paper's conditions for Q_ini = Q_free), or with
// --closure walters under Jenike's rule (tan(phi) = sin(delta) = 0.19988 < mu_o, which
// makes the tall-column rate fall with M_p: the bracket of Eq. diff is a small difference
// of large terms). Writes fig2_theory.csv into --out: one header line, then one block of
// rows per (model, M_p), separated by two blank lines (gnuplot's `index`; csv readers
// skip blank lines), and fig2_theory.json beside it (the scene, Q_free and each block's
// outcome). docs/figures/fig2_theory.gp renders it.
//
//   fig2_discharge [--out DIR] [--closure hagen|walters] [--piston-masses 0,1,2,4,6,8] [--M0 kg] [--points N]

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>
#include <grandis/flow/asymptotic.hpp>

#include "program_support.hpp"

int main(int argc, char** argv) {
    using namespace grandis;
    using namespace grandis::dynamics;
    return cli::guarded("fig2_discharge", [&]() -> int {
        std::string out = ".", closure = "hagen", masses_text = "0,1,2,4,6,8";
        double m0 = 0.5;  // kg, about 3.8e5 grains of 1 mm glass
        int points = 401;
        cli::options o("fig2_discharge",
                       "The paper's Fig. 2 from the theory (SI units): Q(t) and Q/Q_free against M for several piston\n"
                       "masses in the reference silo (D_s = 30 mm, D_o = 6 mm, d = 1 mm, glass), quasi-static model\n"
                       "(tanh-sinh quadrature) and inertial model from rest (CVODE BDF). Writes fig2_theory.csv and\n"
                       "fig2_theory.json into --out.");
        o.add("out", out, "DIR", "folder for fig2_theory.csv and fig2_theory.json (created if missing)");
        o.add("closure", closure, "hagen|walters",
              "the Hagen closure tan(phi) = mu_o, B = 1/4 (hagen), or Jenike's rule and Eq. (eq-B) (walters)");
        o.add("piston-masses", masses_text, "kg,kg,...", "piston masses M_p, comma-separated, each >= 0");
        o.add("M0", m0, "kg", "initial mass of grains in the silo");
        o.add("points", points, "count", "time points per discharge, >= 2");
        if (!o.parse(argc, argv)) return 0;
        if (closure != "hagen" && closure != "walters")
            throw cli::usage_error("flag --closure: '" + closure + "' is not one of hagen, walters");
        const std::vector<double> masses = cli::parse_number_list("piston-masses", masses_text);
        for (double mp : masses)
            if (!(mp >= 0)) throw cli::usage_error("flag --piston-masses: " + cli::options::format(mp) + " kg is negative");
        if (points < 2 || points > 10'000'000)
            throw cli::usage_error("flag --points: " + std::to_string(points) + " is outside [2, 10000000]");
        validate_mass("initial_mass", m0);
        const auto dir = cli::prepare_output_folder(out);
        const std::string path = (dir / "fig2_theory.csv").string(), json_path = (dir / "fig2_theory.json").string();
        std::ofstream csv(path);
        if (!csv) throw cli::usage_error("flag --out: cannot write " + path);

        scene<double> s;  // the paper's reference silo
        discharge_solver solver;
        s.piston_mass = 0;
        discharge_options free_o;
        free_o.chosen = model::quasi_static;
        free_o.method = solver::quadrature;
        if (closure == "hagen") free_o.closure = flow::hagen_closure(s.constants.mu_o, s.constants.beta);
        const double q_free = solver.solve(s, m0, free_o).flow_rate_start;  // the tall-column rate
        csv << "model,Mp_kg,t_s,M_kg,Q_kg_per_s,Q_over_Q_free\n";
        csv.precision(10);
        std::string blocks;
        for (model m : {model::quasi_static, model::inertial}) {
            for (double mp : masses) {
                s.piston_mass = mp;
                discharge_options opt;
                opt.chosen = m;
                opt.method = m == model::inertial ? solver::cvode_bdf : solver::quadrature;
                opt.from = start::rest;
                opt.rtol = 1e-8;
                opt.closure = free_o.closure;
                const double te = solver.solve(s, m0, opt).discharge_time;
                for (int i = 0; i < points; ++i) opt.grid.push_back(te * i / (points - 1));
                const auto r = solver.solve(s, m0, opt);
                if (!blocks.empty()) csv << "\n\n";
                for (std::size_t i = 0; i < r.time.size(); ++i)
                    csv << to_string(m) << "," << mp << "," << r.time[i] << "," << r.mass[i] << "," << r.flow_rate[i]
                        << "," << r.flow_rate[i] / q_free << "\n";
                cli::json_object b;
                b.add("model", to_string(m))
                    .add("Mp_kg", mp)
                    .add("outcome", to_string(r.end))
                    .add("discharge_time_s", r.discharge_time)
                    .add("Q_end_kg_per_s", r.flow_rate_end);
                blocks += (blocks.empty() ? "" : ", ") + b.str();
                std::printf("%-13s M_p = %5.1f kg: %s after %.4g s, Q_end = %.4g kg/s\n", to_string(m), mp,
                            to_string(r.end), r.discharge_time, r.flow_rate_end);
            }
        }
        if (!csv.flush()) throw cli::usage_error("flag --out: cannot write " + path);
        cli::json_object j;
        j.add("program", "fig2_discharge")
            .add("csv", "fig2_theory.csv")
            .add("closure", closure)
            .add("silo_diameter_m", s.silo.silo_diameter)
            .add("orifice_diameter_m", s.silo.orifice_diameter)
            .add("grain_diameter_m", s.grains.diameter)
            .add("material_density_kg_per_m3", s.grains.material_density)
            .add("M0_kg", m0)
            .add("Q_free_kg_per_s", q_free)
            .raw("blocks", "[" + blocks + "]");
        std::ofstream js(json_path);
        if (!(js << j.str() << "\n")) throw cli::usage_error("flag --out: cannot write " + json_path);
        return 0;
    });
}
