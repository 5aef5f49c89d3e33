// `grandis dem`: a silo discharge with the embedded DEM kernel (docs/dem.md): insertion,
// settling with the orifice plugged, optional piston, discharge; a summary on stdout
// (a table, or one JSON object with --json), CSV time series and snapshots in --out.
// SIGINT/SIGTERM end the run after the current step with a checkpoint: exit status
// 128 + the signal number (130, 143), a message on stderr, nothing on stdout; --restart
// from it continues the run and its files as if it had not stopped. A second signal
// kills the program at once. A file that cannot be written (a full disk) stops the run:
// exit status 3, the file named on stderr, and the last checkpoint continues it.
// summary.json (and --json) records every flag of the run with the grandis version;
// --scene FILE reads them back, so `grandis dem --scene DIR/summary.json --out NEW` reruns
// the same scene to the same files (flags given besides it override its fields).
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <csignal>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <variant>
#include <vector>

#include <grandis/core/version.hpp>
#include <grandis/dem/dem.hpp>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "dem_scene.hpp"
#include "../program_support.hpp"

namespace {

namespace fs = std::filesystem;

using namespace grandis;

using cli::dem_flag;

// The signal that asked the run to stop (0: none): set by the handler, read by the observer.
std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void request_stop(int signo) { stop_signal.store(signo); }

// The program's side of the run: the progress line on stderr (one line redrawn on a
// terminal, else a plain line per report) and the stop requests of SIGINT/SIGTERM.
class stderr_observer final : public dem::run_observer {
public:
    explicit stderr_observer(bool terminal) : tty_(terminal) {}
    void progress(const dem::run_progress& p) override {
        const std::string eta = p.eta_seconds >= 0 ? std::to_string(static_cast<long>(p.eta_seconds)) + " s" : "?";
        const std::string phase(p.phase);
        if (tty_) {
            std::fprintf(stderr, "\r t=%.4f s  %-15s grains=%zu  %3.0f %% discharged  %.3g particle-steps/s  ETA %s   ",
                         p.time, phase.c_str(), p.grains, p.discharged_percent, p.particle_steps_per_second, eta.c_str());
            if (p.done) std::fputc('\n', stderr);
        } else if (!p.done) {
            std::fprintf(stderr,
                         "grandis dem: t=%.4f s phase=%s grains=%zu discharged=%.1f%% speed=%.3g particle-steps/s ETA=%s\n",
                         p.time, phase.c_str(), p.grains, p.discharged_percent, p.particle_steps_per_second, eta.c_str());
        }
    }
    int stop_requested() override { return stop_signal.load(); }

private:
    bool tty_;
};


// --out must name a folder this program can write into (created if missing): checked
// before the run, so a long run cannot end without its files.
void check_out_dir(const std::string& out) {
    std::error_code ec;
    const fs::path dir(out);
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw cli::usage_error("flag --out: '" + out + "' is a file, not a folder");
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
        throw cli::usage_error("flag --out: cannot create the folder '" + out + "' (" + ec.message() + ")");
    const fs::path probe = dir / ".grandis-write-test";
    bool writable = false;
    int err = 0;
    {
        errno = 0;
        std::ofstream f(probe);
        writable = static_cast<bool>(f << "x" << std::flush);
        err = errno;
    }
    fs::remove(probe, ec);
    if (writable) return;
    // A folder that takes no file (permissions, read-only) is bad input; one whose disk is
    // full or failing is an I/O failure.
    if (err == ENOSPC || err == EDQUOT || err == EFBIG || err == EIO)
        throw io_error("cannot write into the folder " + out + " (--out): " + io_reason(err), out);
    throw cli::usage_error("flag --out: the folder '" + out + "' is not writable");
}

// Where the run stopped by a failed write can be continued from, for the message.
std::string continue_hint(const dem::silo_simulation& sim) {
    std::ostringstream os;
    os << "the run stopped at t = " << sim.sys.time << " s";
    if (sim.last_checkpoint().empty())
        os << " with no checkpoint to continue from (--checkpoint-every saves them); the files in --out are incomplete";
    else
        os << "; once the disk has room, --restart " << sim.last_checkpoint() << " (t = " << sim.last_checkpoint_time()
           << " s) with the same flags continues it (the files are cut back to the checkpoint)";
    return os.str();
}

// ---- --scene FILE: a run's summary.json read back as flags ----

// The summary.json key of a flag: the flag with '_' for '-' ("mu-wall" -> "mu_wall");
// --no-energy-balance is the key energy_balance (true when the tally was on).
std::string scene_key(const std::string& flag) {
    if (flag == "no-energy-balance") return "energy_balance";
    std::string k = flag;
    for (char& ch : k)
        if (ch == '-') ch = '_';
    return k;
}

// Flags that say where and how to write, not what to run: not read from a scene.
bool scene_flag(const std::string& flag) {
    return flag != "out" && flag != "restart" && flag != "json" && flag != "scene";
}

// The value of a field as an error message shows it (at most 60 characters).
std::string shown(const nlohmann::json& v) {
    const std::string text = v.dump();
    return text.size() <= 60 ? text : text.substr(0, 57) + "...";
}

// Sets every scene flag of `o` from the summary at `path` (the fields summary.json
// writes, see run_dem). A file that cannot be read or parsed, a missing field or a
// value of the wrong kind is a usage_error naming the file, the field, its value and
// the valid range. Returns the grandis version that wrote it.
std::string apply_scene(const std::string& path, cli::options& o) {
    const nlohmann::json j = cli::read_scene_json(path, "the summary.json of a grandis dem run");
    auto field = [&](const std::string& key, const std::string& range) -> const nlohmann::json& {
        if (!j.contains(key))
            throw cli::usage_error("flag --scene: " + path + ": field \"" + key + "\" is missing: valid range is " + range +
                                   " (every summary.json of this build records it)");
        return j.at(key);
    };
    auto bad = [&](const std::string& key, const nlohmann::json& v, const std::string& range) {
        return cli::usage_error("flag --scene: " + path + ": field \"" + key + "\" = " + shown(v) +
                                " is invalid: valid range is " + range);
    };
    const std::string version_range = "the version string of the grandis that wrote it (this is " GRANDIS_VERSION_STRING ")";
    const auto& version = field("grandis_version", version_range);
    if (!version.is_string()) throw bad("grandis_version", version, version_range);
    o.for_each_flag([&](const std::string& flag, const std::string& unit, const cli::options::target_ref& target) {
        if (!scene_flag(flag)) return;
        const std::string key = scene_key(flag);
        // A summary of an earlier build, without the contact law and its characteristic
        // velocity, is a Hertz run: the defaults stand.
        if ((flag == "contact-law" || flag == "characteristic-velocity") && !j.contains(key)) return;
        if (auto* d = std::get_if<double*>(&target)) {
            const std::string range = "a finite number" + (unit.empty() || unit == "1" ? std::string() : " in " + unit);
            const auto& v = field(key, range);
            if (!v.is_number() || !std::isfinite(v.get<double>())) throw bad(key, v, range);
            **d = v.get<double>();
        } else if (auto* n = std::get_if<int*>(&target)) {
            const std::string range = "an integer in [1, 2147483647]";
            const auto& v = field(key, range);
            if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > std::numeric_limits<int>::max() ||
                (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max())))
                throw bad(key, v, range);
            **n = static_cast<int>(v.get<long long>());
        } else if (auto* u = std::get_if<std::uint64_t*>(&target)) {
            const std::string range = "an integer in [0, 2^64 - 1]";
            const auto& v = field(key, range);
            if (!v.is_number_unsigned()) throw bad(key, v, range);
            **u = v.get<std::uint64_t>();
        } else if (auto* str = std::get_if<std::string*>(&target)) {
            const std::string range = flag == "fill"          ? "one of \"poured\", \"lattice\""
                                      : flag == "contact-law" ? "one of \"hertz\", \"hooke\""
                                                              : "a string";
            const auto& v = field(key, range);
            if (!v.is_string() || (flag == "fill" && v != "poured" && v != "lattice") ||
                (flag == "contact-law" && !dem::contact_model_of(v.get<std::string>())))
                throw bad(key, v, range);
            **str = v.get<std::string>();
        } else if (auto* b = std::get_if<bool*>(&target)) {
            const std::string range = "true or false";
            const auto& v = field(key, range);
            if (!v.is_boolean()) throw bad(key, v, range);
            **b = flag == "no-energy-balance" ? !v.get<bool>() : v.get<bool>();
        }
    });
    return version.get<std::string>();
}

// The flag `name` (with its dashes, "--Y") came from the scene, not the command line.
bool from_scene(const cli::options& o, const std::string& scene_path, const std::string& name) {
    return !scene_path.empty() && name.rfind("--", 0) == 0 && !o.given(name.substr(2));
}

int run_dem(int argc, char** argv) {
    return cli::guarded("grandis dem", [&]() -> int {
        cli::dem_scene scene;
        dem::silo_config& c = scene.config;
        auto& s = c.physics;
        int threads = 1;
        bool json = false, reinsert = false, no_energy = false;
        std::string out, restart, fill = "poured", scene_path;
        cli::options o("grandis dem",
                       "DEM simulation of a silo discharge (LIGGGHTS' hertz/tangential-history model, or its hooke model, SI units).\n"
                       "Defaults: the reference scene D_s = 12 d, D_o = 4 d, 3000 glass grains d = 1 mm, free discharge.");
        scene.add_flags(o);
        o.add("threads", threads, "count",
              "OpenMP threads (results are deterministic per thread count; the run records those that ran, fewer "
              "under OMP_THREAD_LIMIT)");
        o.add("fill", fill, "poured|lattice",
              "fill protocol: pour lattice layers one by one (default), or drop the whole lattice at once (as the "
              "LIGGGHTS comparison)");
        o.add_switch("reinsert", reinsert, "re-insert discharged grains at the top (steady flow rate)");
        o.add_switch("no-energy-balance", no_energy,
                     "do not book the contacts' energies (series.csv: E_el_J, E_el_t_J, W_d_W, dE_el_dt_W, "
                     "balance_residual_W, cum_W_d_J are nan); the same trajectory, about 10 % faster");
        o.add("ke-threshold", c.ke_threshold, "J", "settled when the kinetic energy per grain is below this");
        o.add("out", out, "DIR", "write series.csv, wall_profile.csv, discharged.csv, snapshots, checkpoints here");
        o.add("vtk-every", c.vtk_every, "s", "VTK snapshot interval (0: none; needs --out)");
        o.add("checkpoint-every", c.checkpoint_every, "s", "checkpoint interval (0: none)");
        o.add("restart", restart, "FILE",
              "continue the run saved in this checkpoint (same scene flags and thread count; --dt may be left out; the CSV "
              "files in --out are cut back to the checkpoint and continued)");
        o.add("progress-every", c.progress_every, "s",
              "wall-time interval of the plain progress lines on stderr when it is not a terminal (on a terminal the "
              "line is redrawn twice a second)");
        o.add_switch("json", json, "print one JSON object instead of the table");
        o.add("scene", scene_path, "FILE",
              "rerun the run that wrote this summary.json (or --json output): every flag but --out, --restart and "
              "--json from its fields; flags given besides it override them");
        // The scene first, then the command line over it.
        const std::string scene_file = cli::scene_argument(argc, argv);
        if (!scene_file.empty()) {
            const std::string version = apply_scene(scene_file, o);
            if (version != GRANDIS_VERSION_STRING)
                std::cerr << "grandis dem: note: " << scene_file << " was written by grandis " << version << ", this is "
                          << GRANDIS_VERSION_STRING << ": the rerun may differ from that run\n";
        }
        if (!o.parse(argc, argv)) return 0;
        if (o.given("scene") && scene_path.empty()) throw cli::usage_error("flag --scene: no summary file name given");
        if (o.given("restart") && restart.empty()) throw cli::usage_error("flag --restart: no checkpoint file name given");
        if (fill != "poured" && fill != "lattice")
            throw cli::usage_error("flag --fill: '" + fill + "' is not one of poured, lattice");
        c.pour = fill == "poured";
        scene.finish();
        if (threads < 1) throw cli::usage_error("flag --threads: " + std::to_string(threads) + " is not a positive count");
        if (c.vtk_every > 0 && out.empty()) {
            if (from_scene(o, scene_path, "--vtk-every"))
                throw cli::usage_error("flag --scene: " + scene_path + ": field \"vtk_every\" = " +
                                       cli::options::format(c.vtk_every) +
                                       " needs --out DIR: valid range is 0 without --out (give --out DIR, or --vtk-every 0)");
            throw cli::usage_error("flag --vtk-every needs --out DIR");
        }
        if (!out.empty()) check_out_dir(out);
        c.threads = threads;
        c.reinsert = reinsert;
        c.energy_balance = !no_energy;
        if (!out.empty()) c.out_dir = cli::prepare_output_folder(out).string();  // an unusable --out is exit 2
        if (reinsert && c.t_max == 0) c.t_max = 2.0; // a steady run needs an end
        // The threads that will run: OpenMP may start fewer than asked (OMP_THREAD_LIMIT);
        // the run records those, and its trajectory depends on them.
        const int team = dem::openmp_team(threads);
        dem::silo_result r;
        std::optional<dem::silo_simulation> sim;
        try {
            validate(s);
            if (restart.empty()) sim.emplace(c);
            else sim.emplace(dem::silo_simulation::restart(restart, c));
            if (const int saved = sim->saved_threads(); saved > 0 && saved != team)
                throw cli::usage_error(
                    "--threads = " + std::to_string(threads) + " runs " + std::to_string(team) +
                    " thread(s) here, but the run saved in " + restart + " ran on " + std::to_string(saved) +
                    ": its trajectory depends on the thread count (the order of the force sums), so the restart would match "
                    "neither run; give --threads " + std::to_string(saved) +
                    (saved > team ? " where OpenMP can start that many (OMP_THREAD_LIMIT)" : ""));
            if (team != threads)
                std::cerr << "grandis dem: note: --threads " << threads << ": OpenMP starts " << team
                          << " thread(s) here (OMP_THREAD_LIMIT, or nested in a parallel region); the run uses and records "
                          << team << "\n";
            if (!out.empty()) { // a summary is of a finished run only
                std::error_code ec;
                fs::remove(fs::path(out) / "summary.json", ec);
            }
            cli::install_stop_signals(request_stop); // SIGINT, SIGTERM: stop with the state saved
            const bool tty = isatty(2) != 0;
            if (tty) sim->cfg.progress_every = 0.5; // the terminal's line, redrawn twice a second
            stderr_observer observer(tty);
            sim->set_observer(&observer);
            r = sim->run();
        } catch (const io_error& e) {
            if (isatty(2)) std::cerr << "\n"; // after the progress line
            std::cerr << "grandis dem: " << e.what() << (sim ? "; " + continue_hint(*sim) : std::string()) << "\n";
            return cli::exit_io_error;
        } catch (const dem::checkpoint_error& e) {
            throw cli::usage_error(std::string("flag --restart: ") + e.what());
        } catch (const dem::scene_mismatch& e) {
            if (e.parameter() == "pour")
                throw cli::usage_error("--fill = " + std::string(c.pour ? "poured" : "lattice") +
                                       " differs from the run given to --restart; give the flags of that run");
            if (e.parameter() == "contact_law")
                throw cli::usage_error("--contact-law = " + std::string(dem::contact_model_name(c.contact_law)) +
                                       " differs from the run given to --restart: " + e.valid_range() +
                                       "; give the flags of that run");
            throw cli::usage_error(dem_flag(e.parameter()) + " = " +
                                   cli::options::format(e.value()) +
                                   " differs from the run given to --restart: " + e.valid_range() +
                                   "; give the flags of that run");
        } catch (const invalid_parameter& e) {
            const std::string flag = dem_flag(e.parameter());
            if (from_scene(o, scene_path, flag))  // a field of the summary given to --scene
                throw cli::usage_error("flag --scene: " + scene_path + ": field \"" + scene_key(flag.substr(2)) + "\" = " +
                                       cli::options::format(e.value()) + " is invalid: valid range is " + e.valid_range() +
                                       (flag == "--dt" ? " (--dt 0: the recommended step of this scene)" : ""));
            throw cli::usage_error(flag + " = " + cli::options::format(e.value()) +
                                   " is invalid: valid range is " + e.valid_range());
        }
        if (r.outcome == "interrupted") {
            std::cerr << "grandis dem: stopped by signal " << r.stop_signal << " at t = " << r.stopped_at
                      << " s; state saved in " << r.checkpoint << "; continue with --restart " << r.checkpoint
                      << " and the same flags\n";
            return 128 + r.stop_signal;
        }
        if (!r.bulk_density_measured)
            std::cerr << "grandis dem: warning: no bulk density measured: " << r.bulk_density_note << "\n";
        const double nan = std::numeric_limits<double>::quiet_NaN();
        const double rho_b = r.bulk_density_measured ? r.bulk_density : nan;
        const double phi = r.bulk_density_measured ? r.packing_fraction : nan;
        // the summary: printed with --json, and written as summary.json beside series.csv
        // (grandis fit reads its scene from there). It names every flag of the run (keys:
        // the flags with '_' for '-'; dt the step used, threads the team that ran), so
        // --scene reruns it; grains, dt, energy_balance and threads stand with the results.
        {
            cli::json_object j;
            j.add("grandis_version", GRANDIS_VERSION_STRING);
            j.add("Ds", s.silo.silo_diameter).add("Do", s.silo.orifice_diameter).add("d", s.grains.diameter)
                .add("rho", s.grains.material_density).add("Mp", s.piston_mass).add("g", s.gravity);
            j.add("Y", s.grains.young_modulus).add("nu", s.grains.poisson_ratio).add("e", s.grains.restitution)
                .add("mu", s.grains.friction).add("mu_wall", s.grains.wall_friction)
                .add("polydispersity", c.polydispersity).add("seed", c.seed).add("limit_force", c.limit_force)
                .add("contact_law", dem::contact_model_name(c.contact_law))
                .add("characteristic_velocity", c.characteristic_velocity) // read by the Hooke law only
                .add("fill", fill).add("reinsert", c.reinsert).add("t_max", c.t_max)
                .add("sample_interval", c.sample_interval).add("piston_end_height", c.piston_end_height)
                .add("ke_threshold", c.ke_threshold).add("vtk_every", c.vtk_every)
                .add("checkpoint_every", c.checkpoint_every).add("progress_every", c.progress_every);
            j.add("grains", static_cast<long long>(r.grains))
                .add("bulk_density", rho_b) // null when not measurable
                .add("packing_fraction", phi);
            if (!r.bulk_density_measured) j.add("bulk_density_note", r.bulk_density_note);
            j
                .add("fill_height", r.fill_height)
                .add("base_pressure_static", r.base_pressure_static)
                .add("base_pressure_piston", r.base_pressure_piston)
                .add("Q_mean", r.Q_mean)
                .add("t_unplug_s", r.t_unplug)
                .add("discharge_time", r.discharge_time)
                .add("discharged_mass", r.discharged_mass)
                .add("discharged_grains", static_cast<long long>(r.discharged_grains))
                .add("remaining_grains", static_cast<long long>(r.remaining_grains))
                .add("outcome", r.outcome);
            if (!r.end_note.empty()) j.add("end_note", r.end_note);
            j
                .add("settled", r.settled)
                .add("dt", r.dt)
                .add("particle_steps_per_second", r.particle_steps_per_second)
                .add("memory_per_grain", r.memory_per_grain)
                .add("energy_balance", r.energy_balance)
                .add("threads", r.threads);
            if (!out.empty()) { // whole or absent: written as summary.json.tmp, renamed once complete
                atomic_output f((fs::path(out) / "summary.json").string());
                f << j.str() << "\n";
                f.commit();
            }
            if (json) std::cout << j.str() << "\n";
        }
        if (!json) {
            std::ostringstream bulk;
            if (r.bulk_density_measured) bulk << rho_b << " kg/m^3 (phi = " << phi << ")";
            else bulk << "not measurable (" << r.bulk_density_note << ")";
            const std::string bulk_text = bulk.str();
            std::cout << "grains                     " << r.grains << "\n"
                      << "settled (KE threshold)     " << (r.settled ? "yes" : "no (settle_max_time reached)") << "\n"
                      << "time step                  " << r.dt << " s\n"
                      << "bulk density               "
                      << bulk_text << "\n"
                      << "fill height                " << r.fill_height << " m\n"
                      << "static base pressure       " << r.base_pressure_static << " Pa\n";
            if (s.piston_mass > 0) std::cout << "base pressure with piston  " << r.base_pressure_piston << " Pa\n";
            std::cout << "steady flow rate Q_mean    " << r.Q_mean << " kg/s\n"
                      << "unplugged at               " << r.t_unplug << " s (from the start)\n"
                      << "outcome                    " << r.outcome << " after " << r.discharge_time << " s"
                      << (r.end_note.empty() ? "" : " (" + r.end_note + ")") << "\n"
                      << "discharged                 " << r.discharged_grains << " grains, " << r.discharged_mass << " kg\n"
                      << "speed                      " << r.particle_steps_per_second << " particle-steps/s on "
                      << r.threads << " thread(s)\n";
        }
        return 0;
    });
}

grandis::cli::registrar reg{{"dem", "DEM simulation of a silo discharge (embedded kernel, LIGGGHTS' contact model)", &run_dem}};

} // namespace
