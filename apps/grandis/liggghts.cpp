// `grandis liggghts`: writes the LIGGGHTS 3.8 deck (liggghts.hpp, docs/dem_runs.md Sec. 5) for
// the scene given with `grandis dem`'s scene flags into --out, heavy piston included
// when --Mp > 0, and prints how to run it. The grains start from grandis' whole inserted
// lattice (as `grandis dem --fill lattice`), or with --from-settled from a column grandis
// poured and settled (a study's columns/<id>/settled.bin): the route to continue a
// column in LIGGGHTS, e.g. under MPI. The phases run for fixed times.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <grandis/dem/dem.hpp>
#include <grandis/dem/liggghts.hpp>

#include "cli.hpp"
#include "dem_scene.hpp"
#include "../program_support.hpp"

namespace {

using namespace grandis;

// With --from-settled the scene is the column's: `c` takes every scene value saved in the
// column but the piston (the deck's, --Mp) and keeps its run settings. A scene flag given
// on the command line must agree with the column (it is not silently replaced).
void adopt_column_scene(const cli::options& o, const std::string& path, dem::silo_config& c) {
    dem::silo_config col;
    try {
        col = dem::silo_simulation::saved_scene(path, c);
    } catch (const dem::checkpoint_error& e) {
        throw cli::usage_error(std::string("flag --from-settled: ") + e.what());
    }
    if (col.physics.piston_mass != 0)
        throw cli::usage_error("flag --from-settled: " + path + " is not a settled column: it holds a piston of M_p = " +
                               cli::options::format(col.physics.piston_mass) +
                               " kg (a settled column is a study's columns/<id>/settled.bin)");
    std::vector<std::pair<std::string, double>> given, saved;
    auto collect = [](std::vector<std::pair<std::string, double>>& out) {
        return [&out](const char* name, const auto& v) { out.emplace_back(name, static_cast<double>(v)); };
    };
    dem::silo_simulation::scene_fields(c, collect(given));
    dem::silo_simulation::scene_fields(col, collect(saved));
    for (std::size_t k = 0; k < given.size(); ++k) {
        // the deck's own: its piston and its rows' interval
        if (given[k].first == "piston_mass" || given[k].first == "sample_interval") continue;
        const std::string flag = cli::dem_flag(given[k].first); // "--Ds", or the name where no flag sets it
        if (flag.rfind("--", 0) != 0 || !o.given(flag.substr(2)) || given[k].second == saved[k].second) continue;
        throw cli::usage_error(flag + " = " + cli::options::format(given[k].second) + " differs from the settled column's " +
                               cli::options::format(saved[k].second) + " (" + path +
                               "): leave the flag out, the deck takes the column's scene");
    }
    const double piston_mass = c.physics.piston_mass;
    c = col;
    c.physics.piston_mass = piston_mass;
}

int run_liggghts(int argc, char** argv) {
    return cli::guarded("grandis liggghts", [&]() -> int {
        cli::dem_scene scene;
        dem::silo_config& c = scene.config;
        c.t_max = 1.0; // the deck runs a fixed discharge time
        c.pour = false;
        c.progress = false;
        dem::liggghts_case lc;
        double settle = 0;
        std::string out, settled;
        cli::options o("grandis liggghts",
                       "Writes the LIGGGHTS 3.8 input deck (in.silo, data.grains, STL meshes) of a silo scene, with\n"
                       "the heavy piston when --Mp > 0 (docs/dem.md). Scene flags as `grandis dem`; the grains start\n"
                       "from its inserted lattice (--fill lattice). Phases: settle, static window, piston settling\n"
                       "(--Mp > 0), discharge for --t-max; out_settle/static/piston/discharge.txt rows: t_s,\n"
                       "grains, grains in silo, M_kg, base force F_z N, slab mass kg, and with a piston z_m, v_m_per_s,\n"
                       "force of the grains on it N.");
        scene.add_flags(o, true);
        o.add("out", out, "DIR", "folder for the deck (created if missing; required)");
        o.add("settle-time", settle, "s", "settling time before the static window (0: fall time of the lattice top + 0.2 s)");
        o.add("static-window", lc.static_window, "s", "static window with the plug in");
        o.add("piston-settle-time", lc.piston_settle_time, "s", "settling time with the piston before unplugging");
        o.add("piston-mu", lc.piston_friction, "1", "grain-piston friction (< 0: --mu-wall, as grandis' piston)");
        o.add("from-settled", settled, "FILE",
              "start from this settled column instead of the lattice (a study's columns/<id>/settled.bin); the scene is "
              "the column's (a scene flag given must agree with it), the piston --Mp; the contact histories are rebuilt "
              "by the settling phase (--settle-time 0: 0.02 s)");
        if (!o.parse(argc, argv)) return 0;
        if (o.given("from-settled") && settled.empty())
            throw cli::usage_error("flag --from-settled: the path is empty; give a settled column, e.g. a study's columns/<id>/settled.bin");
        scene.finish();
        if (out.empty()) throw cli::usage_error("flag --out: a folder for the deck is required");
        if (!(c.t_max > 0)) throw cli::usage_error("flag --t-max: " + cli::options::format(c.t_max) +
                                                   " s; the deck runs a fixed discharge time, give one > 0");
        for (auto [flag, v] : {std::pair{"settle-time", settle}, {"static-window", lc.static_window},
                               {"piston-settle-time", lc.piston_settle_time}})
            if (!(v >= 0)) throw cli::usage_error(std::string("flag --") + flag + ": " + cli::options::format(v) + " s is negative");
        if (!(c.sample_interval > 0))
            throw cli::usage_error("flag --sample-interval: " + cli::options::format(c.sample_interval) + " s is not positive");
        const double print_interval = c.sample_interval;
        if (!settled.empty()) adopt_column_scene(o, settled, c);
        std::string dir;
        double dt = 0;
        dem::liggghts_piston p{};
        std::size_t grains_written = 0;
        try {
            validate(c.physics);
            std::optional<dem::silo_simulation> held;
            if (!settled.empty()) {
                try {
                    held.emplace(dem::silo_simulation::from_settled(settled, c));
                } catch (const dem::checkpoint_error& e) {
                    throw cli::usage_error(std::string("flag --from-settled: ") + e.what() +
                                           " (a settled column is a study's columns/<id>/settled.bin)");
                }
            } else {
                held.emplace(c); // the inserted, not yet settled lattice
            }
            const dem::silo_simulation& sim = *held;
            const auto& g = c.physics.grains;
            double ztop = 0;
            for (std::size_t i = 0; i < sim.sys.size(); ++i) ztop = std::max(ztop, sim.sys.z[i] + sim.sys.radius[i]);
            lc.settle_time = settle > 0 ? settle : (settled.empty() ? std::sqrt(2 * ztop / c.physics.gravity) + 0.2 : 0.02);
            lc.discharge_time = c.t_max;
            lc.print_interval = settled.empty() || o.given("sample-interval") ? print_interval : c.sample_interval;
            // Bulk-density slab as grandis measures it: 3 d above the base to 3 d below the
            // settled top, the top estimated at packing fraction 0.6.
            const double fill = static_cast<double>(c.grains) * grain_mass(c.physics) /
                                (0.6 * g.material_density * silo_area(c.physics));
            lc.slab_lo = 3 * g.diameter;
            lc.slab_hi = std::max(lc.slab_lo + g.diameter, fill - 3 * g.diameter);
            dem::check_liggghts_case(lc, sim.sys.dt); // before the folder: a refused deck leaves nothing
            dir = cli::prepare_output_folder(out).string();
            dem::write_liggghts_case(dir, sim, lc);
            dt = sim.sys.dt;
            p = dem::liggghts_piston_of(sim);
            grains_written = sim.sys.size();
        } catch (const invalid_parameter& e) {
            throw cli::usage_error(cli::dem_flag(e.parameter()) + " = " + cli::options::format(e.value()) +
                                   " is invalid: valid range is " + e.valid_range());
        }
        std::cout << "wrote the LIGGGHTS deck " << dir << "/in.silo (" << grains_written << " grains, "
                  << (p.mass > 0 ? "piston M_p = " + cli::options::format(p.mass) + " kg, M_p g / A_s = " +
                                       cli::options::format(p.pressure(c)) + " Pa"
                                 : std::string("free discharge"))
                  << (settled.empty() ? std::string("; grains from the lattice") : "; grains from the settled column " + settled)
                  << "; settle " << lc.settle_time << " s, static " << lc.static_window << " s"
                  << (p.mass > 0 ? ", piston settle " + cli::options::format(lc.piston_settle_time) + " s" : std::string())
                  << ", discharge " << lc.discharge_time << " s, dt " << dt << " s)\n"
                  << "run it:\n"
                  << "  cd " << dir << " && liggghts -in in.silo -log log.liggghts > stdout.txt\n"
                  << "  cd " << dir << " && mpirun -np N liggghts -in in.silo -log log.liggghts > stdout.txt\n"
                  << "(redirect stdout: `-screen none` crashes Debian's LIGGGHTS 3.8 when it reads the STL meshes)\n";
        return 0;
    });
}

grandis::cli::registrar reg{{"liggghts", "write the LIGGGHTS input deck of a DEM scene (heavy piston included)", &run_liggghts}};

} // namespace
