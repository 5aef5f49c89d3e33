// grandis against LIGGGHTS 3.8 on the same scene and the same initial grains: bulk
// density, static base pressure, flow rate, and speed (particle-steps per second of the
// discharge) for grandis on 1 and 2 threads and LIGGGHTS serial and mpirun -np 2. With
// --Mp, a forced discharge: both codes place the piston on their settled column, settle
// for grandis' piston settling time and unplug.
//
//   dem_compare [--out DIR] [--grains 3000] [--Ds 0.012] [--Do 0.004] [--Mp 0] [--discharge 3.5]
//               [--threads 1,2] [--no-liggghts] [--no-mpi] [--no-energy-balance] [--seed 1]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>
#include <grandis/dem/liggghts.hpp>

#include "program_support.hpp"

using namespace grandis::dem;

namespace {

struct series_point { double t, M; };

// M(t) (mass with centres above the base) from grandis' series.csv, discharge rows only.
std::vector<series_point> grandis_series(const std::string& path, double t_unplug) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    std::vector<series_point> out;
    while (std::getline(f, line)) {
        std::stringstream ss(line);
        std::string cell[5];
        for (auto& c : cell) std::getline(ss, c, ',');
        if (cell[1] != "discharging") continue;
        out.push_back({std::stod(cell[0]) - t_unplug, std::stod(cell[3])});
    }
    return out;
}

// Least-squares slope of the discharged mass M0 - M(t) where the discharged fraction of
// the initial mass lies in [lo, hi].
double flow_rate(const std::vector<series_point>& s, double M0, double lo, double hi) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, k = 0;
    for (const auto& p : s) {
        const double f = (M0 - p.M) / M0;
        if (f < lo || f > hi) continue;
        sx += p.t; sy += M0 - p.M; sxx += p.t * p.t; sxy += p.t * (M0 - p.M); k += 1;
    }
    const double den = k * sxx - sx * sx;
    return k >= 3 && den > 0 ? (k * sxy - sx * sy) / den : 0.0;
}

struct outcome {
    std::string code;
    int workers;
    double bulk_density, base_pressure, Q, Q_late, psps, wall;
};

} // namespace

// The program, run by main() under the parser's error contract (exit 2 naming the flag).
static int run(int argc, char** argv) {
    namespace cli = grandis::cli;
    std::string out = ".", threads_text = "1,2";
    silo_config cfg;
    cfg.dt = 5e-6;
    cfg.t_max = 3.5;
    cfg.progress = false;
    cfg.pour = false; // LIGGGHTS starts from the same whole inserted lattice
    std::vector<int> threads;
    bool no_liggghts = false, no_mpi = false;
    int grains = static_cast<int>(cfg.grains), seed = static_cast<int>(cfg.seed);
    cli::options o("dem_compare",
                   "grandis against LIGGGHTS on the same scene and initial grains: bulk density, static base\n"
                   "pressure, flow rate (Q: slope of the discharged mass between 10 and 50 % of the initial mass\n"
                   "discharged, Q_late: 50-90 %) and speed (docs/dem.md). Writes grandis_t<T>/ and liggghts_np<N>/\n"
                   "run folders and compare.json into --out.");
    o.add("out", out, "DIR", "folder for the runs and compare.json (created if missing)");
    o.add("grains", grains, "count", "number of grains");
    o.add("Ds", cfg.physics.silo.silo_diameter, "m", "silo diameter D_s");
    o.add("Do", cfg.physics.silo.orifice_diameter, "m", "orifice diameter D_o");
    o.add("Mp", cfg.physics.piston_mass, "kg", "piston mass M_p (0: free discharge)");
    o.add("discharge", cfg.t_max, "s", "simulated discharge time");
    o.add("seed", seed, "int", "random seed of insertion");
    o.add("threads", threads_text, "T,T,...", "grandis thread counts, comma-separated");
    o.add_switch("no-liggghts", no_liggghts, "run grandis only");
    o.add_switch("no-mpi", no_mpi, "leave out LIGGGHTS under mpirun -np 2");
    bool no_energy = false;
    o.add_switch("no-energy-balance", no_energy,
                 "run grandis without its energy tally (LIGGGHTS books none; the same trajectory)");
    if (!o.parse(argc, argv)) return 0;
    if (grains < 1) throw cli::usage_error("flag --grains: " + std::to_string(grains) + " is not a positive count");
    if (seed < 0) throw cli::usage_error("flag --seed: " + std::to_string(seed) + " is negative");
    if (!(cfg.t_max > 0)) throw cli::usage_error("flag --discharge: " + cli::options::format(cfg.t_max) + " s is not positive");
    for (double t : cli::parse_number_list("threads", threads_text)) {
        if (!(t >= 1 && t <= 1024 && t == std::floor(t)))
            throw cli::usage_error("flag --threads: " + cli::options::format(t) + " is not a thread count in [1, 1024]");
        threads.push_back(static_cast<int>(t));
    }
    cfg.grains = static_cast<std::size_t>(grains);
    cfg.seed = static_cast<std::uint64_t>(seed);
    cfg.energy_balance = !no_energy;
    const bool run_liggghts = !no_liggghts, run_mpi = !no_mpi;
    out = cli::prepare_output_folder(out).string();
    const double As = grandis::silo_area(cfg.physics);
    const double M0 = static_cast<double>(cfg.grains) * grandis::grain_mass(cfg.physics);
    std::vector<outcome> rows;
    silo_result ref{};
    double t_unplug = 0;
    for (int t : threads) {
        silo_config c = cfg;
        c.threads = t;
        c.out_dir = out + "/grandis_t" + std::to_string(t);
        silo_simulation sim(c);
        const auto w0 = std::chrono::steady_clock::now();
        const silo_result r = sim.run();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        t_unplug = r.t_unplug;
        const auto series = grandis_series(c.out_dir + "/series.csv", t_unplug);
        rows.push_back({"grandis", t, r.bulk_density, r.base_pressure_static, flow_rate(series, M0, 0.1, 0.5),
                        flow_rate(series, M0, 0.5, 0.9), r.particle_steps_per_second, wall});
        if (t == threads.front()) ref = r;
        std::printf("grandis %d thread(s): settled %d in %.4f s, outcome %s, %.3g particle-steps/s, %.1f B/grain%s\n", t,
                    r.settled, r.settle_time, r.outcome.c_str(), r.particle_steps_per_second, r.memory_per_grain,
                    c.energy_balance ? "" : ", energy tally off");
        std::fflush(stdout);
    }
    auto liggghts = [&](int np) {
        const std::string dir = out + "/liggghts_np" + std::to_string(np);
        std::filesystem::create_directories(dir);
        silo_config c = cfg;
        silo_simulation fresh(c); // the same inserted grains as the grandis runs
        liggghts_case lc;
        lc.settle_time = ref.settle_time;
        lc.static_window = c.static_window;
        lc.discharge_time = c.t_max;
        // grandis' piston settling: from the end of the static window to unplugging.
        lc.piston_settle_time = std::max(0.0, ref.t_unplug - ref.settle_time - c.static_window);
        lc.slab_lo = ref.slab_lo;
        lc.slab_hi = ref.slab_hi;
        write_liggghts_case(dir, fresh, lc);
        const std::string cmd = "cd " + dir + " && " + (np > 1 ? "mpirun --allow-run-as-root --oversubscribe -np " + std::to_string(np) + " " : std::string()) +
                                "liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1";
        const auto w0 = std::chrono::steady_clock::now();
        const int rc = std::system(cmd.c_str());
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        if (rc != 0) { std::printf("LIGGGHTS np=%d failed (rc %d), see %s/stdout.txt\n", np, rc, dir.c_str()); return; }
        const auto st = read_liggghts_rows(dir + "/out_static.txt");
        const auto dis = read_liggghts_rows(dir + "/out_discharge.txt");
        const auto loops = read_liggghts_loops(dir + "/log.liggghts");
        double fb = 0, ms = 0;
        for (const auto& r : st) { fb += std::abs(r.base_force); ms += r.slab_mass; }
        fb /= static_cast<double>(std::max<std::size_t>(1, st.size()));
        ms /= static_cast<double>(std::max<std::size_t>(1, st.size()));
        std::vector<series_point> s;
        double psteps = 0;
        const double t0 = dis.empty() ? 0 : dis.front().t;
        const long every = std::max<long>(1, std::lround(lc.print_interval / c.dt));
        for (const auto& r : dis) { s.push_back({r.t - t0, r.mass_in_silo}); psteps += r.atoms * static_cast<double>(every); }
        const double loop = loops.size() >= 3 ? loops[2].seconds : 0;
        const double slab_vol = As * (lc.slab_hi - lc.slab_lo);
        rows.push_back({"LIGGGHTS", np, slab_vol > 0 ? ms / slab_vol : 0.0, fb / As, flow_rate(s, M0, 0.1, 0.5),
                        flow_rate(s, M0, 0.5, 0.9), loop > 0 ? psteps / loop : 0, wall});
        std::printf("LIGGGHTS np=%d: discharge loop %.1f s, %.3g particle-steps/s\n", np, loop, rows.back().psps);
        std::fflush(stdout);
    };
    if (run_liggghts) {
        liggghts(1);
        if (run_mpi) liggghts(2);
    }
    std::ofstream js(out + "/compare.json");
    std::printf("\n%-9s %7s %14s %16s %12s %12s %16s %9s\n", "code", "workers", "rho_b kg/m^3", "p_base static Pa",
                "Q kg/s", "Q_late kg/s", "particle-steps/s", "wall s");
    js << "[\n";
    for (std::size_t k = 0; k < rows.size(); ++k) {
        const auto& r = rows[k];
        std::printf("%-9s %7d %14.2f %16.2f %12.5g %12.5g %16.4g %9.1f\n", r.code.c_str(), r.workers, r.bulk_density,
                    r.base_pressure, r.Q, r.Q_late, r.psps, r.wall);
        js << "  {\"code\": \"" << r.code << "\", \"workers\": " << r.workers << ", \"bulk_density\": " << r.bulk_density
           << ", \"base_pressure_static\": " << r.base_pressure << ", \"Q\": " << r.Q << ", \"Q_late\": " << r.Q_late
           << ", \"particle_steps_per_second\": " << r.psps << ", \"wall_seconds\": " << r.wall
           << (r.code == "grandis" ? std::string(", \"energy_balance\": ") + (cfg.energy_balance ? "true" : "false") : std::string())
           << "}"
           << (k + 1 < rows.size() ? "," : "") << "\n";
    }
    js << "]\n";
    std::printf("grandis memory per grain: %.1f bytes\n", ref.memory_per_grain);
    return 0;
}

int main(int argc, char** argv) {
    return grandis::cli::guarded("dem_compare", [&] { return run(argc, argv); });
}
