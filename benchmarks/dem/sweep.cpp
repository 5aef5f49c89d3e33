// Runs of the silo protocol for the theory checks: Janssen saturation of the static base
// pressure against fill height, and the Beverloo fit over D_o (re-insertion keeps the
// column height). One run per call; docs/reports/dem_theory_checks.md has the driver script.
//
//   dem_sweep [--out DIR] [--grains N] [--Ds m] [--Do m] [--Mp kg] [--reinsert] [--t-max s]
//             [--threads T] [--seed S] [--static-only]
#include <cstdio>
#include <iostream>
#include <string>

#include <grandis/dem/dem.hpp>

#include "program_support.hpp"

using namespace grandis::dem;

// The program, run by main() under the parser's error contract (exit 2 naming the flag).
static int run(int argc, char** argv) {
    namespace cli = grandis::cli;
    silo_config cfg;
    cfg.dt = 5e-6;
    cfg.progress = false;
    bool static_only = false;
    std::string out = ".";
    int grains = static_cast<int>(cfg.grains), threads = 1, seed = static_cast<int>(cfg.seed);
    cli::options o("dem_sweep",
                   "One run of the DEM silo protocol for the theory checks (docs/dem.md): series.csv,\n"
                   "wall_profile.csv and discharged.csv in --out, one JSON line of results on stdout.");
    o.add("out", out, "DIR", "folder for the CSV files (created if missing)");
    o.add("grains", grains, "count", "number of grains");
    o.add("Ds", cfg.physics.silo.silo_diameter, "m", "silo diameter D_s");
    o.add("Do", cfg.physics.silo.orifice_diameter, "m", "orifice diameter D_o");
    o.add("Mp", cfg.physics.piston_mass, "kg", "piston mass M_p (0: free discharge)");
    o.add_switch("reinsert", cfg.reinsert, "re-insert discharged grains at the top (steady flow rate)");
    o.add("t-max", cfg.t_max, "s", "discharge time limit (0: until emptied or clogged)");
    o.add("threads", threads, "count", "OpenMP threads");
    o.add("seed", seed, "int", "random seed of insertion");
    o.add_switch("static-only", static_only, "stop 1 ms after the plug's removal (static base pressure only)");
    if (!o.parse(argc, argv)) return 0;
    if (grains < 1) throw cli::usage_error("flag --grains: " + std::to_string(grains) + " is not a positive count");
    if (threads < 1) throw cli::usage_error("flag --threads: " + std::to_string(threads) + " is not a positive count");
    if (seed < 0) throw cli::usage_error("flag --seed: " + std::to_string(seed) + " is negative");
    if (cfg.t_max < 0) throw cli::usage_error("flag --t-max: " + cli::options::format(cfg.t_max) + " is negative");
    cfg.grains = static_cast<std::size_t>(grains);
    cfg.threads = threads;
    cfg.seed = static_cast<std::uint64_t>(seed);
    cfg.out_dir = cli::prepare_output_folder(out).string();
    if (static_only) cfg.t_max = 1e-3;
    silo_simulation sim(cfg);
    const silo_result r = sim.run();
    std::printf("{\"grains\": %zu, \"Ds\": %g, \"Do\": %g, \"Mp\": %g, \"settled\": %d, \"bulk_density\": %.6g, "
                "\"fill_height\": %.6g, \"base_pressure_static\": %.6g, \"wall_force_static\": %.6g, "
                "\"base_pressure_piston\": %.6g, \"Q_mean\": %.6g, \"outcome\": \"%s\", \"discharge_time\": %.6g, "
                "\"particle_steps_per_second\": %.4g}\n",
                r.grains, cfg.physics.silo.silo_diameter, cfg.physics.silo.orifice_diameter, cfg.physics.piston_mass,
                r.settled, r.bulk_density, r.fill_height, r.base_pressure_static, r.wall_force_static,
                r.base_pressure_piston, r.Q_mean, r.outcome.c_str(), r.discharge_time, r.particle_steps_per_second);
    return 0;
}

int main(int argc, char** argv) {
    return grandis::cli::guarded("dem_sweep", [&] { return run(argc, argv); });
}
