// Runs of the silo protocol for the theory checks: Janssen saturation of the static base
// pressure against fill height, and the Beverloo fit over D_o (re-insertion keeps the
// column height). One run per call; docs/dem.md has the driver script.
//
//   dem_sweep --out DIR [--grains N] [--Ds m] [--Do m] [--Mp kg] [--reinsert] [--t-max s]
//             [--threads T] [--seed S] [--static-only]
#include <cstdio>
#include <iostream>
#include <string>

#include <grandis/dem/dem.hpp>

using namespace grandis::dem;

int main(int argc, char** argv) {
    silo_config cfg;
    cfg.dt = 5e-6;
    cfg.progress = false;
    bool static_only = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) { std::cerr << "missing value after " << a << '\n'; std::exit(2); }
            return argv[++i];
        };
        if (a == "--out") cfg.out_dir = next();
        else if (a == "--grains") cfg.grains = std::stoul(next());
        else if (a == "--Ds") cfg.physics.silo.silo_diameter = std::stod(next());
        else if (a == "--Do") cfg.physics.silo.orifice_diameter = std::stod(next());
        else if (a == "--Mp") cfg.physics.piston_mass = std::stod(next());
        else if (a == "--reinsert") cfg.reinsert = true;
        else if (a == "--t-max") cfg.t_max = std::stod(next());
        else if (a == "--threads") cfg.threads = std::stoi(next());
        else if (a == "--seed") cfg.seed = std::stoull(next());
        else if (a == "--static-only") static_only = true;
        else { std::cerr << "unknown option " << a << '\n'; return 2; }
    }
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
