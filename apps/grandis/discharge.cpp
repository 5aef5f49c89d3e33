// `grandis discharge`: the whole discharge M(t), Q(t) of one scene with a chosen model
// and solver (grandis::dynamics).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <grandis/core/equations.hpp>
#include <grandis/dynamics/discharge.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/stress/walters.hpp>

#include "cli.hpp"

namespace {

using namespace grandis;
using namespace grandis::dynamics;

model parse_model(const std::string& v) {
    if (v == "quasi-static") return model::quasi_static;
    if (v == "orifice-plate") return model::orifice_plate;
    if (v == "inertial") return model::inertial;
    if (v == "auto") return model::automatic;
    throw cli::usage_error("flag --model: '" + v + "' is not one of quasi-static, orifice-plate, inertial, auto");
}

solver parse_solver(const std::string& v) {
    if (v == "quadrature") return solver::quadrature;
    if (v == "cvode-bdf") return solver::cvode_bdf;
    if (v == "cvode-adams") return solver::cvode_adams;
    if (v == "dopri5") return solver::dopri5;
    if (v == "rk4") return solver::rk4;
    if (v == "auto") return solver::automatic;
    throw cli::usage_error("flag --solver: '" + v +
                           "' is not one of auto, quadrature, cvode-bdf, cvode-adams, dopri5, rk4");
}

start parse_start(const std::string& v) {
    if (v == "rest") return start::rest;
    if (v == "quasi-static") return start::quasi_static;
    throw cli::usage_error("flag --start: '" + v + "' is not one of rest, quasi-static");
}

// FILE and FILE.json appear together, complete, or not at all: each is written under a
// temporary name (FILE.tmp, FILE.json.tmp) and renamed once both are whole; a failure
// removes the temporaries (and FILE.json if FILE then cannot be renamed) and is an
// io_error naming the file (exit status 3).
void write_csv(const std::string& path, const scene<double>& scene_in, double initial_mass,
               const discharge_options& opt, const discharge_result& r) {
    const scene<double> s = opt.closure ? flow::with_closure(scene_in, *opt.closure) : scene_in;
    atomic_output out(path);
    out.precision(12);
    out << "t_s,M_kg,Q_kg_per_s,sigma_zz_base_Pa,mean_sigma_rr_Pa,W_g_W,W_p_W,W_out_W,W_d_W,dK_in_dt_W\n";
    const auto w = opt.closure ? stress::make_walters(s, opt.closure->tan_phi, opt.closure->B) : stress::make_walters(s);
    for (std::size_t i = 0; i < r.time.size(); ++i) {
        const double m = r.mass[i], q = r.flow_rate[i];
        const double z = column_height(s, m);
        // The state of the model: dM/dt = -Q, d2M/dt2 = -dQ/dt.
        const discharge_state<double> x{m, -q, -r.flow_rate_rate[i]};
        const auto b = energy::evaluate_balance(s, w, x);  // the same closure as the solve
        out << r.time[i] << "," << m << "," << q << "," << stress::base_sigma_zz(w, z) << ","
            << stress::mean_sigma_rr(w, z) << "," << b.gravity << "," << b.piston << "," << b.outflow << ","
            << b.dissipation() << "," << b.kinetic_rate << "\n";
    }
    check_output(out, path);
    // The run's metadata beside the CSV (which starts with its header line): <csv>.json.
    cli::json_object j;
    j.add("program", "grandis discharge")
        .add("csv", path)
        .add("model", to_string(r.used))
        .add("solver", to_string(r.method))
        .add("outcome", to_string(r.end))
        .add("closure", opt.closure ? "hagen" : "walters")
        .add("rtol", opt.rtol)
        .add("initial_mass_kg", initial_mass)
        .add("discharge_time_s", r.discharge_time)
        .add("points", static_cast<long long>(r.time.size()));
    atomic_output meta(path + ".json");
    meta << j.str() << "\n";
    meta.commit();
    try {
        out.commit();
    } catch (const io_error&) {
        std::remove((path + ".json").c_str()); // not without its CSV
        throw;
    }
}

int run_discharge(int argc, char** argv) {
    return cli::guarded("grandis discharge", [&]() -> int {
        scene<double> s;
        double initial_mass = 0.5;
        std::string model_name = "auto", solver_name = "auto", start_name = "rest", csv_path;
        std::string closure_name = "walters";
        double rtol = 1e-8, t_max = 0;
        int points = 200;
        bool json = false;
        cli::options o("grandis discharge",
                       "The whole discharge M(t), Q(t) of one scene (SI units): quasi-static (" + equation_ref("diff") + "), with the\n"
                       "orifice-plate correction, or inertial (state M, Q), and the time it takes to empty or arrest.\n"
                       "Defaults: the paper's reference silo, D_s = 30 d, D_o = 6 d, d = 1 mm, glass, M_p = 6 kg.");
        cli::add_scene_flags(o, s, initial_mass);
        cli::add_closure_flag(o, closure_name);
        std::string scene_path;
        o.add("scene", scene_path, "FILE",
              "read the scene from this JSON file first (the parameters' keys, M0 and closure, as grandis predict "
              "--json prints them); the flags given override it");
        o.add("model", model_name, "quasi-static|orifice-plate|inertial|auto",
              "model; auto: the cheapest whose estimated error is below --rtol");
        o.add("solver", solver_name, "auto|quadrature|cvode-bdf|cvode-adams|dopri5|rk4",
              "solver; quadrature only for the quasi-static models; auto: quadrature for those, for the "
              "inertial model dopri5 or, where it is stiff, cvode-bdf (each falling back on the other); "
              "the output names the one that ran");
        o.add("rtol", rtol, "1", "relative tolerance, in [1e-14, 0.1]");
        o.add("start", start_name, "rest|quasi-static", "inertial model's initial flow rate: 0, or its steady rate");
        o.add("t-max", t_max, "s", "time limit (0: none); the outcome is unfinished if reached");
        o.add("csv", csv_path, "FILE",
              "write t, M, Q, sigma_zz at the base, mean sigma_rr and the power terms (header line first; the "
              "model, solver and outcome in FILE.json)");
        o.add("points", points, "1", "number of time points in --csv, >= 2");
        o.add_switch("json", json, "print one JSON object instead of the summary");
        if (const std::string file = cli::scene_argument(argc, argv); !file.empty())
            cli::apply_theory_scene_file(file, s, initial_mass, closure_name, "grandis discharge");
        if (!o.parse(argc, argv)) return 0;

        const bool hagen = cli::hagen_closure_selected(o, closure_name);
        discharge_options opt;
        if (hagen) opt.closure = flow::hagen_closure(s.constants.mu_o, s.constants.beta);
        opt.chosen = parse_model(model_name);
        opt.method = parse_solver(solver_name);
        opt.from = parse_start(start_name);
        if (opt.chosen == model::inertial && opt.method == solver::quadrature)
            throw cli::usage_error("flag --solver: quadrature needs a separable model (quasi-static or orifice-plate); "
                                   "the inertial model is second order in M");
        if (!(rtol >= 1e-14 && rtol <= 0.1)) throw cli::usage_error("flag --rtol: " + cli::options::format(rtol) +
                                                                     " is outside [1e-14, 0.1]");
        if (t_max < 0) throw cli::usage_error("flag --t-max: " + cli::options::format(t_max) + " is negative");
        if (points < 2 || points > 10'000'000)
            throw cli::usage_error("flag --points: " + std::to_string(points) + " is outside [2, 10000000]");
        validate(s);
        validate_mass("initial_mass", initial_mass);
        opt.rtol = rtol;
        if (t_max > 0) opt.t_max = t_max;

        discharge_solver solver;
        auto r = solver.solve(s, initial_mass, opt);
        if (!csv_path.empty()) {
            // A second solve with the grid over the discharge found by the first.
            const double span = r.discharge_time > 0 ? r.discharge_time : (t_max > 0 ? t_max : 1.0);
            for (int i = 0; i < points; ++i) opt.grid.push_back(span * i / (points - 1));
            if (opt.chosen == model::automatic) opt.chosen = r.used;  // same model as reported
            const double estimate = r.model_error_estimate;
            const auto used_solver = r.method;
            opt.method = used_solver;
            if (model_name == "auto") opt.rtol = std::max(rtol / 10, 1e-14);  // as automatic does
            r = solver.solve(s, initial_mass, opt);
            r.model_error_estimate = estimate;
            write_csv(csv_path, s, initial_mass, opt, r);
        }
        if (json) {
            cli::json_object j;
            j.add("model", to_string(r.used))
                .add("solver", to_string(r.method))
                .add("outcome", to_string(r.end))
                .add("discharge_time", r.discharge_time)
                .add("mass_left", r.mass_left)
                .add("Q_start", r.flow_rate_start)
                .add("Q_end", r.flow_rate_end)
                .add("rhs_evaluations", static_cast<long long>(r.rhs_evaluations))
                .add("steps", static_cast<long long>(r.steps))
                .add("model_error_estimate", r.model_error_estimate)
                .add("rtol", rtol)
                .add("start", start_name)
                .add("closure", closure_name)
                .add("initial_mass", initial_mass);
            std::cout << j.str() << "\n";
        } else {
            std::cout << "model               " << to_string(r.used) << "\n"
                      << "solver              " << to_string(r.method) << "\n"
                      << "outcome             " << to_string(r.end) << "\n"
                      << "discharge time      " << cli::options::format(r.discharge_time) << " s\n"
                      << "mass left           " << cli::options::format(r.mass_left) << " kg\n"
                      << "Q at the start      " << cli::options::format(r.flow_rate_start) << " kg/s\n"
                      << "Q before the end    " << cli::options::format(r.flow_rate_end) << " kg/s\n"
                      << "rhs evaluations     " << r.rhs_evaluations << "\n"
                      << "steps               " << r.steps << "\n";
            if (model_name == "auto")
                std::cout << "model error (est.)  " << cli::options::format(r.model_error_estimate)
                          << " (relative, against the inertial model)\n";
        }
        return 0;
    });
}

const grandis::cli::registrar reg{{"discharge", "the whole discharge M(t), Q(t): quasi-static, orifice-plate or inertial",
                                   &run_discharge}};

} // namespace
