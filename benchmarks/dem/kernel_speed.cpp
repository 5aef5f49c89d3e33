// Speed of the DEM kernel on the discharge of the reference scene, from a saved state, so
// that two builds (two versions of the kernel) can be timed alternately on the same grains.
//
//   dem_kernel_speed --prepare FILE [--grains 3000] [--Do 0.006] [--flowing 0.02]
//       settles the scene (whole lattice, as dem_compare), unplugs it, lets it flow
//       --flowing seconds and saves a checkpoint to FILE;
//   dem_kernel_speed --state FILE [--steps 4000] [--threads 1] [--no-energy-balance]
//       restarts from FILE and times --steps steps of the protocol (silo_simulation::advance:
//       the kernel, removals, sampling); the scene flags (--grains, --Do, --skin, and --Ds,
//       --Y, --dt, --Mp, --pour for a state of another scene) must be the state's, e.g. for a
//       point's checkpoint of `grandis study` on the paper's silo: --grains 30000 --Ds 0.03
//       --Y 7e8 --dt 1.45e-6 --Mp 6.124664576952577 --pour (the values saved in the checkpoint);
//       prints one JSON line: particle-steps per second,
//       and per second of process CPU time (all threads: on a loaded machine the CPU
//       time of one thread is the steadier measure), steps, rebuilds, grains, threads,
//       half-list entries and contacts per grain, bytes per grain
//       (particle_system::memory_per_grain) and a hash of the final state.
//
// benchmarks/dem/speed_ratios.sh runs two builds of it alternately and reports the ratios.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>

#include "program_support.hpp"

using namespace grandis::dem;

// The program, run by main() under the parser's error contract (exit 2 naming the flag).
static int run(int argc, char** argv) {
    namespace cli = grandis::cli;
    silo_config cfg;
    cfg.dt = 5e-6;
    cfg.progress = false;
    cfg.pour = false;
    cfg.physics.silo.orifice_diameter = 0.006;
    std::string prepare, state;
    double flowing = 0.02;
    int grains = static_cast<int>(cfg.grains), steps = 4000, threads = 1;
    cli::options o("dem_kernel_speed",
                   "Speed of the DEM kernel on the reference scene's discharge from a saved state\n"
                   "(docs/performance.md): --prepare FILE writes the state, --state FILE times it.");
    o.add("prepare", prepare, "FILE", "settle, unplug, flow --flowing s and save the state here");
    o.add("state", state, "FILE", "time --steps steps from this state");
    o.add("grains", grains, "count", "number of grains (with --prepare, and the same with --state)");
    o.add("Do", cfg.physics.silo.orifice_diameter, "m", "orifice diameter D_o");
    o.add("Ds", cfg.physics.silo.silo_diameter, "m", "silo diameter D_s (the same with --state)");
    o.add("Y", cfg.physics.grains.young_modulus, "Pa", "Young modulus (the same with --state)");
    o.add("dt", cfg.dt, "s", "time step (the same with --state)");
    o.add("Mp", cfg.physics.piston_mass, "kg", "piston mass (the same with --state)");
    bool pour = false;
    o.add_switch("pour", pour, "a poured fill (the state of a `grandis study` point) instead of the lattice");
    o.add("skin", cfg.skin, "m", "Verlet skin (0: the scene's default 0.1 d; the same with --state)");
    o.add("flowing", flowing, "s", "discharge before the state is saved");
    o.add("steps", steps, "count", "steps timed");
    o.add("threads", threads, "count", "OpenMP threads of the kernel");
    bool no_energy = false;
    o.add_switch("no-energy-balance", no_energy, "time the kernel without its energy tally (the same trajectory)");
    if (!o.parse(argc, argv)) return 0;
    if (grains < 1) throw cli::usage_error("flag --grains: " + std::to_string(grains) + " is not a positive count");
    if (steps < 1) throw cli::usage_error("flag --steps: " + std::to_string(steps) + " is not a positive count");
    if (threads < 1 || threads > 1024) throw cli::usage_error("flag --threads: " + std::to_string(threads) + " is not in [1, 1024]");
    if (!(flowing >= 0)) throw cli::usage_error("flag --flowing: " + cli::options::format(flowing) + " s is negative");
    if (prepare.empty() == state.empty()) throw cli::usage_error("flag --prepare or --state: give exactly one");
    cfg.grains = static_cast<std::size_t>(grains);
    cfg.threads = threads;
    cfg.pour = pour;
    if (!prepare.empty()) {
        cfg.threads = 1;
        silo_simulation sim(cfg);
        double t_open = -1;
        while (sim.ph != phase::done) {
            sim.advance();
            if (sim.ph == phase::discharging && t_open < 0) t_open = sim.sys.time;
            if (t_open >= 0 && sim.sys.time >= t_open + flowing) break;
        }
        if (sim.ph != phase::discharging) throw cli::usage_error("flag --prepare: the scene did not reach a discharge");
        sim.save(prepare);
        std::printf("{\"state\": \"%s\", \"grains\": %zu, \"t_s\": %.6g, \"t_unplug_s\": %.6g}\n", prepare.c_str(),
                    sim.sys.size(), sim.sys.time, t_open);
        return 0;
    }
    cfg.t_max = 600;
    cfg.energy_balance = !no_energy;
    silo_simulation sim = silo_simulation::restart(state, cfg);
    const auto rebuilds0 = sim.sys.rebuilds;
    double psteps = 0;
    const auto w0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    for (int k = 0; k < steps && sim.ph != phase::done; ++k) {
        sim.advance();
        psteps += static_cast<double>(sim.sys.size());
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC; // all threads
    // The half list at the end: entries and entries in contact, per grain.
    const auto& s = sim.sys;
    std::size_t touching = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
        for (std::uint32_t k = s.row_start[i]; k < s.row_start[i + 1]; ++k) {
            const std::size_t j = s.nbr[k];
            const double dx = s.x[i] - s.x[j], dy = s.y[i] - s.y[j], dz = s.z[i] - s.z[j], rs = s.radius[i] + s.radius[j];
            touching += dx * dx + dy * dy + dz * dz < rs * rs ? 1 : 0;
        }
    const double n = static_cast<double>(std::max<std::size_t>(1, s.size()));
    // FNV-1a of the grains' positions and velocities in id order: equal hashes, the same
    // trajectory bit for bit (builds that only reorder work keep it).
    std::vector<std::size_t> order(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s.id[a] < s.id[b]; });
    std::uint64_t hash = 1469598103934665603ull;
    for (std::size_t i : order)
        for (double v : {s.x[i], s.y[i], s.z[i], s.vx[i], s.vy[i], s.vz[i], s.wx[i], s.wy[i], s.wz[i]}) {
            std::uint64_t bits;
            std::memcpy(&bits, &v, sizeof bits);
            for (int b = 0; b < 8; ++b) { hash ^= (bits >> (8 * b)) & 0xffu; hash *= 1099511628211ull; }
        }
    std::printf("{\"threads\": %d, \"grains\": %zu, \"steps\": %d, \"rebuilds\": %llu, \"wall_s\": %.4f, \"cpu_s\": %.4f, "
                "\"list_entries_per_grain\": %.3f, \"contacts_per_grain\": %.3f, \"particle_steps_per_second\": %.6g, "
                "\"particle_steps_per_cpu_second\": %.6g, \"bytes_per_grain\": %.1f, \"state_hash\": \"%016llx\"}\n",
                threads, sim.sys.size(), steps, static_cast<unsigned long long>(sim.sys.rebuilds - rebuilds0), wall, cpu,
                static_cast<double>(s.nbr.size()) / n, static_cast<double>(touching) / n, psteps / wall, psteps / cpu, s.memory_per_grain(),
                static_cast<unsigned long long>(hash));
    return 0;
}

int main(int argc, char** argv) {
    return grandis::cli::guarded("dem_kernel_speed", [&] { return run(argc, argv); });
}
