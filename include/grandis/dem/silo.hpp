#pragma once
// The silo scene and the paper's protocol (Sec. "Simulations"): insert grains without
// overlaps, settle with the orifice plugged until the kinetic energy per grain falls below
// a threshold, place the piston and settle again, remove the plug, discharge. Grains that
// leave are removed and logged; optional re-insertion at the top keeps the column height
// constant. Measurements: CSV time series (M, Q, base and wall stress, piston, the
// energy terms of Eq. (energy-balance)), wall-stress profiles, VTK snapshots, checkpoints.

#include <algorithm>
#include <atomic>
#include <string_view>
#include <array>
#include <charconv>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <grandis/core/error.hpp>
#include <grandis/core/files.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/random.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dem/contact.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/system.hpp>
#include <grandis/dem/vtk_series.hpp>

namespace grandis::dem {

/// Everything a silo run needs. Defaults: the paper's material, the reference
/// scene (D_s = 12 d, D_o = 4 d, 3000 grains, free discharge).
struct silo_config {
    grandis::scene<double> physics{{0.012, 0.004}, {}, 0.0}; ///< silo, grains, piston mass, g
    /// Number of grains inserted, [1, 5e7]
    std::size_t grains{3000};
    double polydispersity{0.05};   ///< radii uniform in r (1 +- p)
    double dt{0};                  ///< s; 0: computed from the Rayleigh and Hertz times
    double skin{0};                ///< Verlet skin (m); 0: 0.1 d
    /// Seed of the random generator (insertion positions, radii, re-insertion); any value
    std::uint64_t seed{1};
    /// OpenMP threads of the kernel, [1, 1024]; a run is bit-identical for a fixed count
    int threads{1};
    bool reinsert{false};          ///< re-insert discharged grains at the top
    bool limit_force{false};       ///< LIGGGHTS limitForce: no attractive normal force
    /// Book the energy terms of Eq. (energy-balance) that need the contacts: dissipation and
    /// elastic energies (particle_system::energy_tally). false: series.csv gives E_el_J,
    /// E_el_t_J, W_d_W, dE_el_dt_W, balance_residual_W and cum_W_d_J as nan, and the kernel
    /// runs about 10 % faster; the trajectory is the same to the bit. Like t_max, not
    /// part of the scene: a restart may change it. The unbooked terms are carried as nan,
    /// checkpoints included, so a restart that turns the tally on gives nan for the first
    /// sample's W_d_W, dE_el_dt_W and balance_residual_W (their interval was not booked in
    /// full) and cum_W_d_J stays nan for the rest of the run.
    bool energy_balance{true};
    /// Pour the grains layer by layer (a lattice layer every 1.2 a / v_pour, just above
    /// the highest grain), as the paper pours them; false: the whole lattice at once (the
    /// LIGGGHTS comparison reads that state). A block drop rebounds and locks the wall
    /// friction downwards (base load above the weight); pouring mobilises it upwards.
    bool pour{true};
    double pour_speed{0.5};        ///< m/s, downward speed of a poured layer
    double ke_threshold{1e-10};    ///< settled when kinetic energy per grain < this (J)
    double settle_max_time{5};     ///< s; a settling phase stops here (flagged) if not settled
    double static_window{0.01};    ///< s of averaging for the static base pressure
    double sample_interval{0.01};  ///< s between CSV rows
    int smooth_samples{10};        ///< trailing window of the smoothed Q (samples)
    double t_max{0};               ///< s of discharge; 0: until empty or clogged (at most 600 s)
    double stall_time{0.5};        ///< s without a discharged grain ending the discharge
    /// m; > 0: the discharge ends (outcome "piston_down") once the piston's face is this
    /// close to the base: the last layers, which a heavy piston crushes, are left out (the
    /// paper's Q_end is the rate just before the final drop). Like t_max, not part of the scene.
    double piston_end_height{0};
    double removal_depth{3e-3};    ///< grains are removed this far below the base (m)
    double max_impact_speed{0};    ///< m/s for the dt check; 0: free fall from the top of the fill
    /// f_R: dt may be at most f_R times the smallest grain's Rayleigh time (time_step_limits::safe)
    double safe_rayleigh_fraction{0.4};
    /// f_V: dt may be at most f_V times the Verlet stability bound 2/omega (time_step_limits::safe)
    double safe_verlet_fraction{0.5};
    double min_dt_fraction{1e-3};  ///< dt below this fraction of the safe limit is refused (runs without end)
    /// A contact overlapping beyond this fraction of r_i + r_j (a wall: 2 r_i) stops the
    /// run: a blow-up detector, not part of the contact law (LIGGGHTS applies Hertz at any
    /// overlap, and so does grandis below this). At 0.3 a pair's centres are still 0.7
    /// (r_i + r_j) apart and a wall grain's centre 0.4 r_i on its side of the wall; the
    /// velocity-Verlet step of the paper's material (Y = 7e7 Pa, d = 1 mm, dt = 5e-6 s) is
    /// stable at overlaps far beyond it (verlet_stability_bound_at_overlap). The undamped
    /// peak overlap of an impact at the expected impact speed must stay below it. In a
    /// forced discharge, a contact beyond it ends the run with outcome "crushed" (the
    /// piston crushing the last layers), not an error.
    double max_overlap_fraction{0.3};
    /// The mean static overlap under the largest load (column weight and piston on the
    /// base, p d^2 per contact) must stay below this fraction of d: the force network's
    /// tail (contact forces 5 times the mean, overlaps 5^(2/3) = 2.9 times) then stays
    /// below max_overlap_fraction. 0.06 admits the paper's material (Y = 7e7 Pa: a mean
    /// overlap of 0.025 d at 100 kPa) up to about 280 kPa.
    double load_overlap_fraction{0.06};
    /// \var steady_from
    /// Q_mean is fitted where the discharged fraction of the initial mass lies in
    /// [steady_from, steady_to] (fractions in [0, 1]; without re-insertion)
    double steady_from{0.1}, steady_to{0.5}; ///< discharged-mass fractions of the Q_mean fit
    double steady_skip{0.3};       ///< s skipped before the Q_mean fit with re-insertion
    std::string out_dir;           ///< CSV and snapshots go here; empty: no files
    double vtk_every{0};           ///< s between VTK snapshots; 0: none
    double checkpoint_every{0};    ///< s between checkpoints; 0: none
    /// s of wall time between checkpoints (0: none), besides checkpoint_every: a long run
    /// loses at most this much work when killed. Does not change the run (a checkpoint
    /// only flushes the files and saves the state).
    double checkpoint_wall_every{0};
    /// Stop once the settled column is measured, before the piston is placed and the plug
    /// removed: run() saves the state to checkpoint.bin (outcome "settled"), which
    /// from_settled() continues with any piston mass. Not part of the scene.
    bool hold_settled{false};
    bool progress{true};           ///< progress reports to the run's observer (silo_simulation::set_observer)
    double progress_every{10};     ///< s of wall time between progress reports
};

/// The time-step limits of a configuration.
struct time_step_limits {
    double rayleigh_time;   ///< of the smallest grain (s)
    double hertz_time;      ///< of the stiffest impact at max_impact_speed (s)
    double verlet_bound;    ///< 2/omega at that impact's peak stiffness (s)
    double safe;            ///< min(f_R t_R, f_V verlet_bound): larger dt is refused
    double recommended;     ///< 0.75 safe: the default dt
    double impact_speed;    ///< the speed used (m/s)
    double minimum;         ///< min_dt_fraction safe: smaller dt is refused
    double impact_overlap;  ///< undamped peak overlap of that impact / d (the wall contact: the deepest)
    double load_pressure;   ///< g (M_grains + M_p) / A_s (Pa), the largest base pressure
    double load_overlap;    ///< static pair overlap / d under the contact force load_pressure d^2
};

/// The stages of the protocol, in order (piston_settling only with a piston).
enum class phase : int { settling = 0, static_measure, piston_settling, discharging, done };
/// \var phase::settling
/// filling and settling with the orifice plugged
/// \var phase::static_measure
/// averaging the static base pressure over static_window
/// \var phase::piston_settling
/// the piston placed on the column, settling again
/// \var phase::discharging
/// the orifice open, grains leaving
/// \var phase::done
/// the run has ended

/// The phase's name in series.csv and the progress lines ("settling", "static",
/// "piston_settling", "discharging", "done").
inline const char* phase_name(phase p) {
    switch (p) {
        case phase::settling: return "settling";
        case phase::static_measure: return "static";
        case phase::piston_settling: return "piston_settling";
        case phase::discharging: return "discharging";
        default: return "done";
    }
}

/// The summary of a run (what `grandis dem --json` prints).
struct silo_result {
    /// Grains inserted (silo_config::grains)
    std::size_t grains{0};
    /// Time step used (s): silo_config::dt, or the recommended one when that was 0
    double dt{0};
    /// OpenMP threads that ran it (of its last piece, after a restart): the team OpenMP
    /// started for silo_config::threads, which is smaller under OMP_THREAD_LIMIT or nested
    /// in a parallel region (run() turns OpenMP's dynamic adjustment off, so the team is
    /// the same for every step)
    int threads{1};
    /// true if every settling phase reached ke_threshold before settle_max_time
    bool settled{false};
    double settle_time{0};            ///< s of the first settling phase
    double bulk_density{0};           ///< rho_b of the settled column (kg/m^3)
    /// false: the column is shorter than the measuring slab and its margins; bulk_density
    /// is then the whole column's mass over its volume, not a bulk value (bulk_density_note says why).
    bool bulk_density_measured{false};
    /// Empty when bulk_density_measured; else why the column gave no bulk value
    std::string bulk_density_note;
    /// bulk_density / material density, in (0, 1)
    double packing_fraction{0};
    double fill_height{0};            ///< M / (rho_b A_s) (m)
    /// \var slab_lo
    /// lower end z of the slab where rho_b was measured (m; 3 d above the base)
    double slab_lo{0}, slab_hi{0};    ///< the slab where rho_b was measured (m)
    double base_pressure_static{0};   ///< base + plug force / A_s after filling (Pa)
    double wall_force_static{0};      ///< radial force on the side wall after filling (N)
    double base_pressure_piston{0};   ///< same after the piston settled (Pa)
    double Q_mean{0};                 ///< steady flow rate (kg/s)
    double discharge_time{0};         ///< s from unplugging to the end
    double t_unplug{0};               ///< s from the start of the run (the origin of every file's t) to unplugging
    double discharged_mass{0};        ///< kg
    /// Grains that left through the orifice during the discharge
    std::size_t discharged_grains{0};
    /// Grains in the system at the end (with re-insertion: including the re-inserted ones)
    std::size_t remaining_grains{0};
    /// "emptied", "clogged", "t_max", "piston_down", "crushed" (a forced discharge whose
    /// piston pressed a contact beyond max_overlap_fraction: the run's end, see end_note),
    /// "interrupted", "settled" (hold_settled)
    std::string outcome;
    /// Outcome "crushed": the contact, the step and the piston's height above the base
    std::string end_note;
    int stop_signal{0};               ///< the signal that interrupted the run (outcome "interrupted")
    std::string checkpoint;           ///< the checkpoint written when the run was interrupted
    double stopped_at{0};             ///< simulated time of the interruption (s)
    double particle_steps_per_second{0}; ///< discharge phase
    double memory_per_grain{0};       ///< bytes (particle arrays + neighbour list)
    bool energy_balance{true};        ///< silo_config::energy_balance of the run (of its last piece, after a restart)
};

/// What a run tells its observer every silo_config::progress_every seconds of wall time
/// (while silo_config::progress) and once at its end.
struct run_progress {
    double time{0};                       ///< simulated time (s)
    std::string_view phase;               ///< phase_name() of the current phase
    std::size_t grains{0};                ///< grains in the system
    double discharged_percent{0};         ///< discharged mass, % of the column's
    double particle_steps_per_second{0};  ///< since the previous report (grains x steps / wall s)
    double eta_seconds{-1};               ///< wall time to the end of the discharge; < 0 unknown
    bool done{false};                     ///< the run's last report
};

/// The caller's side of a run (silo_simulation::set_observer): progress reports and stop
/// requests. The library itself prints nothing and keeps no process-wide state; the
/// grandis program's observer prints the progress line and passes on SIGINT/SIGTERM.
class run_observer {
public:
    virtual ~run_observer() = default;
    /// A progress report (see run_progress).
    virtual void progress(const run_progress& p) { (void)p; }
    /// Nonzero (a signal number, say) asks run() to stop after the current step: it
    /// flushes the outputs, writes a checkpoint and returns with outcome "interrupted" and
    /// stop_signal set to this value. Polled after every step, from the thread that calls
    /// run(): keep it cheap (an atomic load where a signal handler sets it).
    virtual int stop_requested() { return 0; }
};

/// A restart whose configuration differs from the scene saved in the checkpoint: names
/// the parameter, the value given and (in valid_range) the saved one.
class scene_mismatch : public invalid_parameter {
public:
    using invalid_parameter::invalid_parameter;
};

/// A silo run: the scene built from a silo_config, and the protocol (fill, settle,
/// static measurement, piston, discharge) driven by run() or step by step by advance(),
/// writing the files of docs/dem.md into silo_config::out_dir.
class silo_simulation {
public:
    /// The configuration, with dt = 0 and skin = 0 resolved to the values used
    silo_config cfg;
    /// The grains, walls and piston (the DEM kernel)
    particle_system sys;
    /// The random generator of insertion and re-insertion, seeded with cfg.seed
    random_engine rng;
    /// The current phase of the protocol
    phase ph{phase::settling};
    /// The summary so far (complete after run())
    silo_result res{};
    /// The time-step limits of the scene (dt is checked against them)
    time_step_limits limits{};

    /// Builds the scene: checks the configuration (invalid_parameter naming the field and
    /// its range), draws the grains (inserted as a lattice at once, or with pour kept to be
    /// poured layer by layer by advance()) and chooses or checks dt.
    /// Writes no file until run().
    explicit silo_simulation(const silo_config& c) : cfg(c), rng(c.seed) {
        validate(cfg.physics);
        check_config();
        setup_system();
        fill();
        limits = time_step_limits_for(cfg, top_of_fill_);
        check_stiffness(cfg, limits);
        if (cfg.dt == 0) cfg.dt = limits.recommended;
        check_time_step(cfg.dt, limits);
        check_t_max(cfg);
        sys.dt = cfg.dt;
        res.dt = cfg.dt;
        res.threads = cfg.threads;
        res.grains = cfg.grains;
    }

    /// Restarts from a checkpoint written by a run of the same scene (scene_fields(); a
    /// mismatch is a scene_mismatch naming the parameter; dt = 0 takes the saved step);
    /// the thread count, output folder, t_max and the VTK and checkpoint intervals may
    /// differ. The configuration passes the checks of a fresh run, the file is checked
    /// whole (checkpoint_error on any defect), and the outputs in out_dir are cut back to
    /// the checkpoint's rows, so the continued files equal an uninterrupted run's.
    static silo_simulation restart(const std::string& path, const silo_config& c) {
        silo_simulation fresh(c); // every check of a fresh run, and the scene's derived state
        silo_simulation s(c, nullptr);
        s.load(path, fresh, c.dt);
        return s;
    }

    /// Continues a settled column held by a run with hold_settled and no piston (its
    /// checkpoint.bin) with the piston of `c`: the piston is placed and the protocol goes
    /// on exactly as the run of `c` from the start would at that step (the same files in
    /// out_dir when the column's series.csv, wall_profile.csv and discharged.csv are copied
    /// there first). `c` is the column's scene but for piston_mass; its checks are a fresh
    /// run's with that piston (stiffness, time step: dt = 0 takes the column's step, which
    /// must be valid for the piston; the run of `c` from the start equals this one only
    /// with that same dt, as the default dt shrinks with the piston's load). A checkpoint
    /// that is not a held, measured column is a checkpoint_error.
    static silo_simulation from_settled(const std::string& path, const silo_config& c) {
        silo_simulation fresh(c); // the checks of a fresh run with this piston
        silo_config column = c;
        column.physics.piston_mass = 0;
        silo_simulation s(column, nullptr);
        s.load(path, fresh, c.dt);
        if (!s.held_) // load() recognises a held column
            throw checkpoint_error("checkpoint " + path + ": not a settled column held before the piston (phase " +
                                   phase_name(s.ph) + "; write it with hold_settled)");
        s.cfg.physics.piston_mass = c.physics.piston_mass;
        s.cfg.hold_settled = c.hold_settled;
        s.held_ = false;
        s.leave_static_measure(s.sys.time);
        return s;
    }

    /// The scene saved in the checkpoint at `path`: `c` with every field of scene_fields()
    /// replaced by the saved value (the time step and the run settings stay `c`'s). A file
    /// that is not a readable checkpoint is a checkpoint_error.
    static silo_config saved_scene(const std::string& path, silo_config c) {
        archive_in a(path);
        scene_fields(c, [&a](const char*, auto& field) { a.get(field); });
        return c;
    }

    /// The scene of a run, as (parameter name, field) pairs: saved in the checkpoint, and
    /// a restart must give the same values (the names are invalid_parameter's).
    template <class Config, class F>
    static void scene_fields(Config& c, F&& f) {
        auto& p = c.physics;
        auto& g = p.grains;
        f("silo_diameter", p.silo.silo_diameter);
        f("orifice_diameter", p.silo.orifice_diameter);
        f("grain_diameter", g.diameter);
        f("material_density", g.material_density);
        f("packing_fraction", g.packing_fraction);
        f("friction", g.friction);
        f("wall_friction", g.wall_friction);
        f("young_modulus", g.young_modulus);
        f("poisson_ratio", g.poisson_ratio);
        f("restitution", g.restitution);
        f("piston_mass", p.piston_mass);
        f("gravity", p.gravity);
        f("grains", c.grains);
        f("polydispersity", c.polydispersity);
        f("skin", c.skin);
        f("seed", c.seed);
        f("reinsert", c.reinsert);
        f("limit_force", c.limit_force);
        f("pour", c.pour);
        f("pour_speed", c.pour_speed);
        f("ke_threshold", c.ke_threshold);
        f("settle_max_time", c.settle_max_time);
        f("static_window", c.static_window);
        f("sample_interval", c.sample_interval);
        f("smooth_samples", c.smooth_samples);
        f("stall_time", c.stall_time);
        f("removal_depth", c.removal_depth);
        f("max_impact_speed", c.max_impact_speed);
        f("safe_rayleigh_fraction", c.safe_rayleigh_fraction);
        f("safe_verlet_fraction", c.safe_verlet_fraction);
        f("steady_from", c.steady_from);
        f("steady_to", c.steady_to);
        f("steady_skip", c.steady_skip);
    }

    /// Computes the time-step limits for grains of this configuration.
    static time_step_limits time_step_limits_for(const silo_config& c, double fill_top) {
        const auto& g = c.physics.grains;
        const material m{g.young_modulus, g.poisson_ratio};
        const double rmin = 0.5 * g.diameter * (1 - c.polydispersity);
        const double mmin = g.material_density * std::numbers::pi / 6 * std::pow(2 * rmin, 3);
        const double Y = effective_young(m, m);
        double v = c.max_impact_speed;
        if (v == 0)
            v = std::sqrt((c.pour ? c.pour_speed * c.pour_speed : 0.0) + 2 * c.physics.gravity * (fill_top + c.removal_depth)) + 0.1;
        time_step_limits L{};
        L.impact_speed = v;
        L.rayleigh_time = rayleigh_time(rmin, g.material_density, m);
        // Pair (R* = r/2, m* = m/2) and wall (R* = r, m* = m) contacts: the stiffer bounds dt.
        L.verlet_bound = std::min(verlet_stability_bound(Y, rmin / 2, mmin / 2, v), verlet_stability_bound(Y, rmin, mmin, v));
        L.hertz_time = std::min(hertz_contact_time(Y, rmin / 2, mmin / 2, v), hertz_contact_time(Y, rmin, mmin, v));
        // delta_max / d does not depend on the grain size (delta_max scales with r).
        L.impact_overlap = hertz_peak_overlap(Y, rmin, mmin, v) / (2 * rmin);
        // The static load: the whole weight and the piston on the base (no wall friction).
        const double column_mass = static_cast<double>(c.grains) * grain_mass(c.physics);
        L.load_pressure = c.physics.gravity * (column_mass + c.physics.piston_mass) / silo_area(c.physics);
        const double load_force = L.load_pressure * g.diameter * g.diameter;
        const double load_delta = hertz_static_overlap(Y, rmin / 2, load_force);
        L.load_overlap = load_delta / (2 * rmin);
        // The loaded contact's stiffness bounds dt as well (a heavy piston squeezes the grains).
        L.verlet_bound = std::min(L.verlet_bound, verlet_stability_bound_at_overlap(Y, rmin / 2, mmin / 2, load_delta));
        L.safe = std::min(c.safe_rayleigh_fraction * L.rayleigh_time, c.safe_verlet_fraction * L.verlet_bound);
        L.recommended = 0.75 * L.safe;
        L.minimum = c.min_dt_fraction * L.safe;
        return L;
    }

    /// Refuses grains too soft for the run: an impact at the expected speed or the static
    /// load would push contacts beyond the overlaps Hertz' law describes (the run would
    /// stop, or grains pass through each other and the walls). Names the Young modulus,
    /// or the piston mass where the column alone would be fine.
    static void check_stiffness(const silo_config& c, const time_step_limits& L) {
        const double Y = c.physics.grains.young_modulus;
        // delta_max ~ Y^(-2/5) (hertz_peak_overlap), the static delta ~ (F / Y)^(2/3)
        // (hertz_static_overlap): the smallest Y for each rule, and the load allowed.
        const double Y_impact = Y * std::pow(L.impact_overlap / c.max_overlap_fraction, 2.5);
        const double Y_load = Y * std::pow(L.load_overlap / c.load_overlap_fraction, 1.5);
        const double load_ratio = std::pow(c.load_overlap_fraction / L.load_overlap, 1.5); // allowed / actual
        const double column_mass = static_cast<double>(c.grains) * grain_mass(c.physics);
        const double Mp_max = load_ratio * (column_mass + c.physics.piston_mass) - column_mass;
        std::ostringstream os;
        os.precision(4);
        const bool impact_bad = L.impact_overlap > c.max_overlap_fraction, load_bad = L.load_overlap > c.load_overlap_fraction;
        if (!impact_bad && load_bad && c.physics.piston_mass > 0 && Mp_max > 0) {
            os << "[0, " << Mp_max << "] kg at Y = " << Y << " Pa: the base pressure " << L.load_pressure
               << " Pa squeezes the contacts by " << L.load_overlap << " d, beyond " << c.load_overlap_fraction << " d";
            throw invalid_parameter("piston_mass", c.physics.piston_mass, os.str());
        }
        if (impact_bad || load_bad) {
            os << "[" << std::max(Y_impact, Y_load) << ", inf) Pa: an impact at " << L.impact_speed << " m/s overlaps "
               << L.impact_overlap << " d (at most " << c.max_overlap_fraction << " d), the base pressure "
               << L.load_pressure << " Pa squeezes the contacts by " << L.load_overlap << " d (at most "
               << c.load_overlap_fraction << " d)";
            throw invalid_parameter("young_modulus", Y, os.str());
        }
    }

    /// Refuses a time step beyond the safe limit, or so far below it that the run would
    /// not end (more than 1 / min_dt_fraction times the steps it needs).
    static void check_time_step(double dt, const time_step_limits& L) {
        if (!(dt >= L.minimum) || !std::isfinite(dt) || dt > L.safe) {
            std::ostringstream os;
            os.precision(4);
            os << "[" << L.minimum << ", " << L.safe << "] s: at most min(0.4 Rayleigh time " << L.rayleigh_time
               << " s, 0.5 Verlet stability bound " << L.verlet_bound << " s at impact speed " << L.impact_speed
               << " m/s and under the static load), at least " << L.minimum / L.safe << " of that";
            throw invalid_parameter("dt", dt, os.str());
        }
    }

    /// Runs the protocol to the end (or continues it after a restart).
    /// A stop request of the observer (run_observer::stop_requested) ends it after the
    /// current step with a checkpoint (outcome "interrupted"); a restart from it continues
    /// the identical run and files.
    /// A file that cannot be written (a full disk) stops it with an io_error naming the
    /// file; the files then end anywhere after the last checkpoint, and a restart from it
    /// cuts them back and continues them as if the run had not stopped.
    silo_result run() {
        const fixed_openmp_team fixed; // the same team for every step, whatever the load
        open_outputs();
        wall_start_ = std::chrono::steady_clock::now();
        last_line_wall_ = wall_start_;  // a restart's first line counts the steps of this run only
        last_line_steps_ = sys.step_count;
        last_wall_checkpoint_ = wall_start_;
        while (ph != phase::done) {
            if (held_ && cfg.hold_settled) { // the measured column, before the piston
                res.outcome = "settled";
                res.checkpoint = checkpoint_path();
                save(res.checkpoint);
                res.stopped_at = sys.time;
                break;
            }
            if (held_) { // a held column restarted without hold_settled: go on
                held_ = false;
                leave_static_measure(sys.time);
            }
            advance();
            const int stop = observer_ != nullptr ? observer_->stop_requested() : 0;
            if (stop != 0 && ph != phase::done) {
                res.outcome = "interrupted";
                res.stop_signal = stop;
                res.checkpoint = checkpoint_path();
                save(res.checkpoint);
                res.stopped_at = sys.time;
                res.discharge_time = ph == phase::discharging ? sys.time - t_unplug_ : 0.0;
                break;
            }
        }
        finish();
        report(true);
        return res;
    }

    /// The observer of run() (progress reports, stop requests), or none (nullptr, the
    /// default: no reports, no stop but the run's end). Not owned: it must outlive run().
    void set_observer(run_observer* observer) noexcept { observer_ = observer; }
    /// The observer set with set_observer, or nullptr.
    [[nodiscard]] run_observer* observer() const noexcept { return observer_; }

    /// One step of the protocol, with the phase transitions, sampling and files.
    void advance() {
        if (pour_layer_ < layer_end_.size() && sys.time + 0.5 * sys.dt >= pour_next_) pour_layer();
        try {
            sys.step(); // stops with a run_error on a non-finite, escaped or too deep grain
        } catch (const run_error& e) {
            // A forced discharge ends when the piston crushes the last layers: the data up
            // to the last complete step stand, and the run says where it ended.
            if (e.quantity() != "overlap" || ph != phase::discharging || !sys.walls.piston) throw;
            std::string what = e.what();
            what.resize(std::min(what.size(), what.find(": the contact is too soft")));
            std::ostringstream os;
            os.precision(4);
            os << "the piston, " << sys.piston_z / cfg.physics.grains.diameter
               << " d above the base, crushed the last layers: " << what;
            res.outcome = "crushed";
            res.end_note = os.str();
            res.discharge_time = sys.time - t_unplug_;
            ph = phase::done;
            stop_discharge_clock();
            return;
        }
        threads_ran_ = sys.team();
        if (ph != phase::discharging && !sys.removed_log.empty()) {
            const auto& lost = sys.removed_log.front();
            std::ostringstream os;
            os << "DEM run stopped at step " << sys.step_count << " (t = " << sys.time << " s): grain " << lost.id
               << " left the silo while " << phase_name(ph) << " with the orifice plugged (grains lost: "
               << sys.removed_log.size() << ")";
            throw run_error(os.str(), lost.id, sys.step_count, "grains_lost");
        }
        const std::size_t n_after = sys.size();
        if (ph == phase::discharging) {
            steps_discharge_ += static_cast<double>(n_after);
            handle_removals();
        }
        accumulate();
        const double t = sys.time;
        if (t + 0.5 * sys.dt >= next_sample_) { sample(); next_sample_ += cfg.sample_interval; }
        if (cfg.vtk_every > 0 && t + 0.5 * sys.dt >= next_vtk_) { snapshot(); next_vtk_ += cfg.vtk_every; }
        transitions();
        const bool sim_due = cfg.checkpoint_every > 0 && t + 0.5 * sys.dt >= next_checkpoint_;
        bool wall_due = false;
        if (cfg.checkpoint_wall_every > 0) {
            const auto now = std::chrono::steady_clock::now();
            if (last_wall_checkpoint_ == std::chrono::steady_clock::time_point{}) last_wall_checkpoint_ = now;
            wall_due = std::chrono::duration<double>(now - last_wall_checkpoint_).count() >= cfg.checkpoint_wall_every;
        }
        if ((sim_due || wall_due) && ph != phase::done) {
            // A wall change of this step (unplug, piston) is evaluated now, as the next
            // step would: the saved state is the one a restart continues from.
            if (!sys.forces_current()) sys.refresh_forces();
            save(checkpoint_path());
            if (sim_due) next_checkpoint_ += cfg.checkpoint_every;
            if (wall_due) last_wall_checkpoint_ = std::chrono::steady_clock::now();
        }
        report(false);
    }

    /// Grains with centre above the base (in the silo).
    [[nodiscard]] std::pair<std::size_t, double> in_silo() const {
        std::size_t k = 0;
        double m = 0;
        for (std::size_t i = 0; i < sys.size(); ++i)
            if (sys.z[i] > 0) { ++k; m += sys.mass[i]; }
        return {k, m};
    }

    /// Translational + rotational kinetic energy of all grains (J; the piston not included).
    [[nodiscard]] double kinetic_energy() const {
        double k = 0;
        for (std::size_t i = 0; i < sys.size(); ++i) k += sys.kinetic(i);
        return k;
    }

    /// The protocol's state after the particles, the RNG and the phase, in archive order:
    /// one list for save() and load().
    template <class Archive, class Self>
    static void protocol_fields(Archive& a, Self& self) {
        auto& r = self.res;
        a.fields(r.settled, r.settle_time, r.bulk_density, r.packing_fraction, r.fill_height, r.slab_lo, r.slab_hi,
                 r.base_pressure_static, r.wall_force_static, r.base_pressure_piston);
        a.fields(self.phase_start_, self.t_unplug_, self.last_removal_, self.top_of_fill_, self.cfg.dt, self.next_sample_,
                 self.next_vtk_, self.next_checkpoint_, self.vtk_count_, self.acc_, self.acc_steps_, self.prev_, self.window_,
                 self.removed_seen_, self.static_acc_, self.static_steps_, self.cum_, self.q_hist_, self.inserted_u_,
                 self.discharged_mass_, self.discharged_n_, self.steps_discharge_);
        a.each(self.pending_, [](auto& ar, auto& q) { ar.fields(q.x, q.y, q.z, q.r, q.vx, q.vy); });
        a.fields(self.layer_end_, self.pour_layer_, self.pour_next_, self.pour_layer_spacing_, self.last_insert_,
                 self.output_bytes_);
        if (a.version() >= 4) a.fields(self.threads_ran_); // the team that ran (0: no step yet)
    }

    /// The OpenMP team saved in the checkpoint this simulation was restarted from: the
    /// threads that ran the run up to it (0: not a restart, or a file of format version
    /// 2 or 3, which do not record it). The trajectory depends on the team (the order of
    /// the force sums), so a restart on another team matches no uninterrupted run.
    [[nodiscard]] int saved_threads() const noexcept { return saved_threads_; }

    /// The checkpoint this run can be continued from: the last one save() wrote, or the
    /// one it was restarted from ("" if none).
    [[nodiscard]] const std::string& last_checkpoint() const noexcept { return last_checkpoint_; }
    /// Simulated time of last_checkpoint() (s; 0 if none).
    [[nodiscard]] double last_checkpoint_time() const noexcept { return last_checkpoint_time_; }

    /// Writes the whole state to `path` atomically (archive_out::commit). The outputs are
    /// flushed first and their lengths saved, so a restart cuts them back to this step.
    /// A failed write of an output or of the checkpoint is an io_error naming the file
    /// (the previous checkpoint stays).
    /// `format_version`: checkpoint_format::version, or an older one that earlier builds
    /// read (2: dense wall histories; the same state).
    void save(const std::string& path, std::uint32_t format_version = checkpoint_format::version) {
        output_bytes_.fill(no_output);
        if (series_.is_open()) {
            std::ofstream* files[3] = {&series_, &profile_, &log_};
            for (std::size_t k = 0; k < 3; ++k) {
                errno = 0;
                files[k]->flush();
                check_output(*files[k], output_path(k));
                output_bytes_[k] = static_cast<std::uint64_t>(std::filesystem::file_size(output_path(k)));
            }
        }
        archive_out a(format_version);
        scene_fields(cfg, [&a](const char*, const auto& v) { a.put(v); });
        save_system(a, sys);
        std::ostringstream r;
        r << rng;
        a.put(r.str());
        a.put(static_cast<int>(ph));
        protocol_fields(a, *this);
        a.commit(path);
        last_checkpoint_ = path;
        last_checkpoint_time_ = sys.time;
    }

private:
    // Energy accumulators of one sample interval (time integrals, J).
    struct accum {
        double diss{0}, piston_work{0}, out_energy{0}, base_force{0}, side_force{0}, piston_force{0};
        template <class A, class S>
        static void archive_fields(A& a, S& s) { a.fields(s.diss, s.piston_work, s.out_energy, s.base_force, s.side_force, s.piston_force); }
    };
    struct snapshot_state {
        double t{0}, K{0}, E{0}, U{0}, M{0}, discharged{0};
        bool valid{false};
        template <class A, class S>
        static void archive_fields(A& a, S& s) { a.fields(s.t, s.K, s.E, s.U, s.M, s.discharged, s.valid); }
    };
    struct cumulative {
        double W_g{0}, W_p{0}, W_out{0}, W_d{0}, inserted{0};
        template <class A, class S>
        static void archive_fields(A& a, S& s) { a.fields(s.W_g, s.W_p, s.W_out, s.W_d, s.inserted); }
    };
    static constexpr std::uint64_t no_output = ~std::uint64_t{0};
    /// Bytes of series.csv, wall_profile.csv, discharged.csv at the last checkpoint
    /// (no_output: no files were written).
    std::array<std::uint64_t, 3> output_bytes_{no_output, no_output, no_output};
    bool resumed_{false};
    std::string loaded_from_;
    bool held_{false}; ///< hold_settled: the column is measured, the piston not yet placed
    int threads_ran_{0};   ///< the OpenMP team of the last step (0: none yet, or unknown)
    int saved_threads_{0}; ///< threads_ran_ as loaded from a checkpoint (saved_threads())
    std::string last_checkpoint_; ///< last_checkpoint()
    double last_checkpoint_time_{0};
    std::chrono::steady_clock::time_point last_wall_checkpoint_{};

    double top_of_fill_{0};
    struct pending_grain { double x, y, z, r, vx, vy; };
    std::vector<pending_grain> pending_;   ///< grains still to pour (z relative to the layer)
    std::vector<std::size_t> layer_end_;   ///< end index in pending_ of each layer
    std::size_t pour_layer_{0};
    double pour_next_{0}, pour_layer_spacing_{0}, last_insert_{0};
    double phase_start_{0}, t_unplug_{0}, last_removal_{0};
    double next_sample_{0}, next_vtk_{0}, next_checkpoint_{0};
    int vtk_count_{0};
    accum acc_{};
    double acc_steps_{0};
    snapshot_state prev_{};
    accum window_{};
    std::uint64_t removed_seen_{0};
    accum static_acc_{};
    double static_steps_{0};
    cumulative cum_{};
    std::vector<double> q_hist_;
    double inserted_u_{0};
    double discharged_mass_{0};
    std::uint64_t discharged_n_{0};
    double steps_discharge_{0};
    std::ofstream series_, profile_, log_;
    pvd_collection pvd_grains_, pvd_walls_; ///< dem.pvd, geometry.pvd
    std::chrono::steady_clock::time_point wall_start_{}, last_progress_{}, discharge_wall_start_{};
    std::chrono::steady_clock::time_point last_line_wall_{};  // the last progress report's wall time
    std::uint64_t last_line_steps_{0};                         // and step count
    run_observer* observer_{nullptr};
    double discharge_wall_{0};
    bool discharge_clock_running_{false};

    silo_simulation(const silo_config& c, std::nullptr_t) : cfg(c), rng(c.seed) {
        validate(cfg.physics);
        check_config();
    }

    static constexpr double max_steps = 0x1p50; ///< the most steps of discharge t_max may ask for
    /// The clock advances by time += dt: beyond 2^52 steps dt falls below half an ulp of
    /// the time and the run would never end. At most 2^50 steps of discharge keeps a
    /// factor 4 for settling and the rounding of the sum (a bad dt is refused by name
    /// elsewhere; dt = 0, not yet chosen, is checked once it is).
    static void check_t_max(const silo_config& c) {
        if (c.dt > 0 && std::isfinite(c.dt) && c.t_max > max_steps * c.dt) {
            std::ostringstream os;
            os.precision(4);
            os << "[0, " << max_steps * c.dt << "] s: at most 2^50 steps of dt = " << c.dt
               << " s, beyond which the simulated time stops advancing";
            throw invalid_parameter("t_max", c.t_max, os.str());
        }
    }

    void check_config() {
        if (cfg.grains < 1 || cfg.grains > 50'000'000)
            throw invalid_parameter("grains", static_cast<double>(cfg.grains), "[1, 5e7]");
        if (!(cfg.polydispersity >= 0 && cfg.polydispersity < 0.5))
            throw invalid_parameter("polydispersity", cfg.polydispersity, "[0, 0.5)");
        {
            // The smallest grain's mass, moment of inertia and their inverses must be normal
            // numbers (a density of 1e-320 kg/m^3 gives a mass of 0).
            const double dmin = cfg.physics.grains.diameter * (1 - cfg.polydispersity);
            const double volume = std::numbers::pi / 6 * dmin * dmin * dmin;
            constexpr double min_mass = 1e-250, max_mass = 1e250; // kg: I = m d^2 / 10 and 1 / I stay normal
            const double mass = cfg.physics.grains.material_density * volume;
            if (!(mass >= min_mass && mass <= max_mass)) {
                std::ostringstream os;
                os.precision(4);
                os << "[" << min_mass / volume << ", " << max_mass / volume << "] kg/m^3 for grains of " << dmin
                   << " m: the smallest grain's mass in [1e-250, 1e250] kg";
                throw invalid_parameter("material_density", cfg.physics.grains.material_density, os.str());
            }
        }
        if (cfg.threads < 1 || cfg.threads > 1024) throw invalid_parameter("threads", cfg.threads, "[1, 1024]");
        if (cfg.skin == 0) cfg.skin = 0.1 * cfg.physics.grains.diameter;
        if (!(cfg.skin > 0 && cfg.skin < cfg.physics.grains.diameter))
            throw invalid_parameter("skin", cfg.skin, "(0, d) m (0: 0.1 d)");
        if (!(cfg.max_overlap_fraction > 0 && cfg.max_overlap_fraction <= 0.5))
            throw invalid_parameter("max_overlap_fraction", cfg.max_overlap_fraction, "(0, 0.5]");
        if (!(cfg.load_overlap_fraction > 0 && cfg.load_overlap_fraction <= cfg.max_overlap_fraction))
            throw invalid_parameter("load_overlap_fraction", cfg.load_overlap_fraction, "(0, max_overlap_fraction]");
        if (!(cfg.min_dt_fraction > 0 && cfg.min_dt_fraction <= 1))
            throw invalid_parameter("min_dt_fraction", cfg.min_dt_fraction, "(0, 1]");
        if (!(cfg.ke_threshold > 0)) throw invalid_parameter("ke_threshold", cfg.ke_threshold, "(0, inf) J");
        if (!(cfg.sample_interval > 0)) throw invalid_parameter("sample_interval", cfg.sample_interval, "(0, inf) s");
        if (!(cfg.t_max >= 0)) throw invalid_parameter("t_max", cfg.t_max, "[0, inf) s");
        if (!(cfg.piston_end_height >= 0 && std::isfinite(cfg.piston_end_height)))
            throw invalid_parameter("piston_end_height", cfg.piston_end_height, "[0, inf) m (0: off)");
        check_t_max(cfg); // again once dt = 0 is resolved
        if (!(cfg.vtk_every >= 0)) throw invalid_parameter("vtk_every", cfg.vtk_every, "[0, inf) s");
        if (!(cfg.progress_every > 0 && std::isfinite(cfg.progress_every)))
            throw invalid_parameter("progress_every", cfg.progress_every, "(0, inf) s");
        if (!(cfg.checkpoint_every >= 0))
            throw invalid_parameter("checkpoint_every", cfg.checkpoint_every, "[0, inf) s");
        if (cfg.reinsert && cfg.physics.piston_mass > 0)
            throw invalid_parameter("piston_mass", cfg.physics.piston_mass, "0 kg when re-inserting grains");
        if (!(cfg.max_impact_speed >= 0))
            throw invalid_parameter("max_impact_speed", cfg.max_impact_speed, "[0, inf) m/s");
    }

    void setup_system() {
        const auto& g = cfg.physics.grains;
        const material m{g.young_modulus, g.poisson_ratio};
        sys.pp = contact_constants::make(m, m, g.restitution, g.friction, cfg.limit_force);
        sys.pw = contact_constants::make(m, m, g.restitution, g.wall_friction, cfg.limit_force);
        sys.gravity[0] = sys.gravity[1] = 0;
        sys.gravity[2] = -cfg.physics.gravity;
        sys.skin = cfg.skin;
        sys.threads = cfg.threads;
        sys.energy_tally = cfg.energy_balance;
        sys.max_overlap_fraction = cfg.max_overlap_fraction;
        sys.walls.side = true;
        sys.walls.silo_radius = 0.5 * cfg.physics.silo.silo_diameter;
        sys.walls.base = true;
        sys.walls.orifice_radius = 0.5 * cfg.physics.silo.orifice_diameter;
        sys.walls.plugged = true;
        sys.walls.removal_z = -cfg.removal_depth;
    }

    // Lattice insertion: layers of a square lattice (alternately offset) with spacing
    // slightly above the largest diameter, jittered, so that no two grains overlap.
    void fill() {
        const auto& g = cfg.physics.grains;
        const double rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
        const double a = 2 * rmax * 1.05;
        const double jitter = 0.4 * (a - 2 * rmax);
        const double R = sys.walls.silo_radius - rmax * 1.02 - jitter;
        const auto u = [](random_engine& e) { return uniform_real(e, -1.0, 1.0); }; // portable across standard libraries
        if (R < 0)
            throw invalid_parameter("silo_diameter", cfg.physics.silo.silo_diameter,
                                    "> 2.2 (1 + polydispersity) d: the grains must fit in the silo");
        std::vector<std::pair<double, double>> layer[2];
        for (int L = 0; L < 2; ++L) {
            const double off = L * 0.5 * a;
            const int k = static_cast<int>(R / a) + 2;
            for (int ix = -k; ix <= k; ++ix)
                for (int iy = -k; iy <= k; ++iy) {
                    const double px = ix * a + off, py = iy * a + off;
                    if (px * px + py * py <= R * R) layer[L].emplace_back(px, py);
                }
        }
        if (layer[0].empty() && layer[1].empty())
            throw invalid_parameter("silo_diameter", cfg.physics.silo.silo_diameter, "wide enough for one grain");
        std::size_t placed = 0;
        double zl = rmax * 1.02 + jitter;
        const double phi_guess = 0.58;
        for (int L = 0; placed < cfg.grains; ++L, zl += a) {
            std::vector<pending_grain> layer_grains;
            for (const auto& [px, py] : layer[L % 2]) {
                if (placed == cfg.grains) break;
                const double r = 0.5 * g.diameter * (1 + cfg.polydispersity * u(rng));
                layer_grains.push_back({px + jitter * u(rng), py + jitter * u(rng), jitter * u(rng), r, 0.05 * u(rng),
                                        0.05 * u(rng)});
                ++placed;
            }
            if (!cfg.pour) {
                for (const auto& q : layer_grains) sys.add(q.x, q.y, zl + q.z, q.r, g.material_density, q.vx, q.vy, 0.0);
            } else {
                pending_.insert(pending_.end(), layer_grains.begin(), layer_grains.end());
                layer_end_.push_back(pending_.size());
            }
        }
        if (cfg.pour) {
            // Highest insertion: 3 d above the estimated final column.
            const double h_final = static_cast<double>(cfg.grains) * grain_mass(cfg.physics) /
                                   (phi_guess * g.material_density * silo_area(cfg.physics));
            zl = h_final + 3 * g.diameter;
            pour_layer_spacing_ = a;
            pour_next_ = 0;
        }
        top_of_fill_ = zl + a;
        sys.profile_dz = g.diameter;
        sys.profile_force.assign(static_cast<std::size_t>(top_of_fill_ / g.diameter) + 4, 0.0);
    }

    // Drops the next lattice layer just above everything already in the silo.
    void pour_layer() {
        const auto& g = cfg.physics.grains;
        const std::size_t b = pour_layer_ == 0 ? 0 : layer_end_[pour_layer_ - 1], e = layer_end_[pour_layer_];
        // Just above the highest grain (the column or the previous, still falling layer).
        double ztop = 0;
        for (std::size_t i = 0; i < sys.size(); ++i) ztop = std::max(ztop, sys.z[i] + sys.radius[i]);
        const double rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
        const double zl = ztop + 1.1 * rmax + 0.4 * (pour_layer_spacing_ - 2 * rmax);
        for (std::size_t k = b; k < e; ++k) {
            const auto& q = pending_[k];
            sys.add(q.x, q.y, zl + q.z, q.r, g.material_density, q.vx, q.vy, -cfg.pour_speed);
        }
        ++pour_layer_;
        last_insert_ = sys.time;
        // The previous layer falls at least v t: spacing plus a margin before the next.
        pour_next_ = sys.time + 1.2 * pour_layer_spacing_ / cfg.pour_speed;
        if (pour_layer_ == layer_end_.size()) { pending_.clear(); pending_.shrink_to_fit(); }
    }

    static constexpr const char* output_names[3] = {"series.csv", "wall_profile.csv", "discharged.csv"};
    [[nodiscard]] std::string output_path(std::size_t k) const { return cfg.out_dir + "/" + output_names[k]; }

    // A fresh run writes the headers; a restart cuts each file back to its length at the
    // checkpoint (the rows after it are written again) and appends.
    void open_outputs() {
        if (cfg.out_dir.empty()) return;
        std::filesystem::create_directories(cfg.out_dir);
        const bool append = resumed_ && output_bytes_[0] != no_output;
        if (append)
            for (std::size_t k = 0; k < 3; ++k) {
                std::error_code ec;
                const auto have = std::filesystem::file_size(output_path(k), ec);
                if (ec || have < output_bytes_[k])
                    throw checkpoint_error("checkpoint " + loaded_from_ + ": it continues " + output_path(k) + " of " +
                                           std::to_string(output_bytes_[k]) + " bytes, but that file " +
                                           (ec ? std::string("is missing") : "holds " + std::to_string(have)) +
                                           " (restart with the output folder of the run that wrote the checkpoint)");
                std::filesystem::resize_file(output_path(k), output_bytes_[k]);
            }
        const auto mode = append ? std::ios::app : std::ios::trunc;
        std::ofstream* files[3] = {&series_, &profile_, &log_};
        for (std::size_t k = 0; k < 3; ++k) {
            errno = 0;
            files[k]->open(output_path(k), std::ios::out | mode);
            check_output(*files[k], output_path(k));
        }
        if (cfg.vtk_every > 0) {
            // A restart keeps the frames before the checkpoint (vtk_count_ of them).
            pvd_grains_ = pvd_collection(cfg.out_dir + "/dem.pvd");
            pvd_walls_ = pvd_collection(cfg.out_dir + "/geometry.pvd");
            const auto keep = resumed_ ? static_cast<std::size_t>(vtk_count_) : 0;
            pvd_grains_.resume(keep);
            pvd_walls_.resume(keep);
        }
        series_.precision(10);
        profile_.precision(8);
        log_.precision(12);
        if (!append) {
            series_ << "t_s,phase,grains_in_silo_count,M_kg,discharged_mass_kg,Q_kg_per_s,Q_smooth_kg_per_s,"
                       "base_force_N,base_pressure_Pa,wall_force_N,wall_pressure_mean_Pa,piston_z_m,piston_v_m_per_s,"
                       "piston_force_N,K_in_J,K_rot_J,E_el_J,E_el_t_J,U_g_J,W_g_W,W_p_W,W_out_W,W_d_W,dK_dt_W,"
                       "dE_el_dt_W,balance_residual_W,cum_W_g_J,cum_W_p_J,cum_W_out_J,cum_W_d_J\n";
            profile_ << "t_s,z_m,wall_pressure_Pa\n";
            log_ << "t_s,mass_kg,id_index\n"; // t from the start of the run, as series.csv
            for (std::size_t k = 0; k < 3; ++k) {
                errno = 0;
                files[k]->flush();
                check_output(*files[k], output_path(k));
            }
        }
    }

    std::string checkpoint_path() const {
        return (cfg.out_dir.empty() ? std::string(".") : cfg.out_dir) + "/checkpoint.bin";
    }

    // The shortest text that reads back as v.
    template <class T>
    static std::string shortest(T v) {
        if constexpr (std::is_same_v<T, bool>) {
            return v ? "on" : "off";
        } else {
            char buf[64];
            const auto r = std::to_chars(buf, buf + sizeof buf, v);
            return std::string(buf, r.ptr);
        }
    }

    // The valid range of a scene field that differs from the checkpoint's: its saved value.
    static std::string saved_value(const std::string& value, const std::string& checkpoint) {
        return value + ", the value saved in checkpoint " + checkpoint + " (a run from a saved state continues its scene)";
    }

    // Reads a checkpoint over this (unfilled) simulation and checks it against `fresh`,
    // a new simulation of the configuration given for the restart: the scene must be the
    // same, and every array, index, phase and value one this program can produce.
    void load(const std::string& path, const silo_simulation& fresh, double dt_given) {
        archive_in a(path);
        loaded_from_ = path;
        scene_fields(cfg, [&a](const char* name, const auto& given) {
            std::remove_cvref_t<decltype(given)> saved{};
            a.get(saved);
            if (saved != given)
                throw scene_mismatch(name, static_cast<double>(given), saved_value(shortest(saved), a.path()));
        });
        load_system(a, sys, cfg.grains);
        std::string r;
        a.get(r);
        std::istringstream rs(r);
        rs >> rng;
        if (!rs) a.fail("the random generator's state does not parse");
        int p = 0;
        a.get(p);
        if (p < static_cast<int>(phase::settling) || p > static_cast<int>(phase::done))
            a.fail("phase " + std::to_string(p) + " is not one of 0 (settling) to 4 (done)");
        ph = static_cast<phase>(p);
        protocol_fields(a, *this);
        a.finish();
        check_loaded(a, fresh, dt_given);
        // Only a held run saves a measured column still in the static phase (the others
        // leave it in the step that measures it).
        held_ = ph == phase::static_measure && sys.time - phase_start_ >= cfg.static_window;
        sys.threads = cfg.threads;
        sys.energy_tally = cfg.energy_balance;
        resumed_ = true;
        saved_threads_ = threads_ran_;
        last_checkpoint_ = path;
        last_checkpoint_time_ = sys.time;
        if (ph == phase::discharging) {
            // Speed is measured over the resumed part only.
            steps_discharge_ = 0;
            discharge_wall_start_ = std::chrono::steady_clock::now();
            discharge_clock_running_ = true;
        }
        res.dt = cfg.dt;
        res.threads = cfg.threads;
        res.grains = cfg.grains;
    }

    // The loaded state against the fresh run of the same scene (same walls, contact
    // constants, fill, pour schedule) and the rules of a fresh run (the time step).
    void check_loaded(const archive_in& a, const silo_simulation& fresh, double dt_given) {
        const auto& w = sys.walls;
        const auto& fw = fresh.sys.walls;
        if (w.side != fw.side || w.base != fw.base || w.silo_radius != fw.silo_radius ||
            w.orifice_radius != fw.orifice_radius || w.removal_z != fw.removal_z)
            a.fail("the walls differ from the scene's");
        const bool piston_expected = cfg.physics.piston_mass > 0 && ph >= phase::piston_settling;
        if (w.plugged != (ph < phase::discharging) || w.piston != piston_expected)
            a.fail(std::string("the plug or piston state does not fit the phase ") + phase_name(ph));
        if (w.piston && !(w.piston_mass == cfg.physics.piston_mass && w.piston_radius > 0 && w.piston_radius < w.silo_radius))
            a.fail("the piston differs from the scene's");
        auto same = [](const contact_constants& u, const contact_constants& v) {
            return u.Y_eff == v.Y_eff && u.G_eff == v.G_eff && u.beta == v.beta && u.friction == v.friction &&
                   u.limit_force == v.limit_force;
        };
        if (!same(sys.pp, fresh.sys.pp) || !same(sys.pw, fresh.sys.pw)) a.fail("the contact constants differ from the scene's");
        for (int k = 0; k < 3; ++k)
            if (sys.gravity[k] != fresh.sys.gravity[k]) a.fail("gravity differs from the scene's");
        if (sys.skin != cfg.skin) a.fail("the Verlet skin differs from the scene's");
        if (top_of_fill_ != fresh.top_of_fill_ || layer_end_ != fresh.layer_end_ ||
            pour_layer_spacing_ != fresh.pour_layer_spacing_ || sys.profile_dz != fresh.sys.profile_dz ||
            sys.profile_force.size() != fresh.sys.profile_force.size())
            a.fail("the fill (column height, pour layers, profile bins) differs from the scene's");
        if (pour_layer_ > layer_end_.size()) a.fail("pour layer " + std::to_string(pour_layer_) + " is past the last");
        const bool pouring = pour_layer_ < layer_end_.size();
        if (pouring ? pending_.size() != fresh.pending_.size() : !pending_.empty())
            a.fail("the grains still to pour do not fit the pour layer");
        std::size_t unpoured = 0;
        if (pouring) unpoured = pending_.size() - (pour_layer_ == 0 ? 0 : layer_end_[pour_layer_ - 1]);
        if (sys.size() + unpoured > cfg.grains) a.fail("more grains than the scene's " + std::to_string(cfg.grains));
        // Time step: the saved one, under the rules of a fresh run.
        if (dt_given != 0 && dt_given != cfg.dt) {
            throw scene_mismatch("dt", dt_given, saved_value(shortest(cfg.dt), a.path()));
        }
        if (sys.dt != cfg.dt) a.fail("the system's time step differs from the protocol's");
        limits = fresh.limits;
        try {
            check_time_step(cfg.dt, limits);
        } catch (const invalid_parameter& e) {
            std::ostringstream os;
            os.precision(17);
            os << "time step dt = " << cfg.dt << " s is invalid: valid range is " << e.valid_range();
            a.fail(os.str());
        }
        const double t_steps = static_cast<double>(sys.step_count) * sys.dt;
        if (!(std::abs(sys.time - t_steps) <= 1e-8 * t_steps + sys.dt)) a.fail("time and step count disagree");
        // Grains: inside the silo's reach, radii of the scene's distribution.
        const auto& g = cfg.physics.grains;
        const double rmin = 0.5 * g.diameter * (1 - cfg.polydispersity), rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
        const double reach = w.silo_radius + g.diameter, z_top = 1e3 * (top_of_fill_ + g.diameter);
        for (std::size_t i = 0; i < sys.size(); ++i) {
            if (!(sys.radius[i] >= rmin * (1 - 1e-12) && sys.radius[i] <= rmax * (1 + 1e-12)))
                a.fail("grain " + std::to_string(i) + ": radius outside the scene's range");
            if (!(std::abs(sys.mass[i] * sys.inv_mass[i] - 1) < 1e-12)) a.fail("grain " + std::to_string(i) + ": 1/mass");
            if (!(sys.x[i] * sys.x[i] + sys.y[i] * sys.y[i] <= reach * reach && sys.z[i] >= w.removal_z && sys.z[i] <= z_top))
                a.fail("grain " + std::to_string(i) + ": position outside the silo");
        }
        // Protocol values.
        const double values[] = {phase_start_, t_unplug_, last_removal_, next_sample_, next_vtk_, next_checkpoint_,
                                 acc_steps_, static_steps_, inserted_u_, discharged_mass_, steps_discharge_, pour_next_,
                                 last_insert_, prev_.t, prev_.K, prev_.U, prev_.M, prev_.discharged,
                                 acc_.piston_work, acc_.out_energy, acc_.base_force, acc_.side_force,
                                 acc_.piston_force, cum_.W_g, cum_.W_p, cum_.W_out, res.settle_time,
                                 res.bulk_density, res.fill_height, res.base_pressure_static, res.base_pressure_piston};
        for (double v : values)
            if (!std::isfinite(v)) a.fail("a protocol value (time, sum or result) is not finite");
        // The contact energy terms are nan where a piece ran without the tally (energy_balance).
        for (double v : {prev_.E, acc_.diss, cum_.W_d})
            if (std::isinf(v)) a.fail("a protocol energy sum is infinite");
        for (double q : q_hist_)
            if (!std::isfinite(q)) a.fail("a flow-rate sample is not finite");
        if (q_hist_.size() > 4096) a.fail("more flow-rate samples than the window keeps");
        for (const auto& q : pending_)
            if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && q.r >= rmin * (1 - 1e-12) &&
                  q.r <= rmax * (1 + 1e-12) && std::isfinite(q.vx) && std::isfinite(q.vy)))
                a.fail("a grain still to pour is invalid");
        if (vtk_count_ < 0 || removed_seen_ > sys.removed_log.size() || acc_steps_ < 0 || static_steps_ < 0)
            a.fail("a counter is out of range");
        if (threads_ran_ < 0 || threads_ran_ > 1024)
            a.fail("the thread count " + std::to_string(threads_ran_) + " is outside [0, 1024]");
        if (!(sys.dt > 0 && next_sample_ >= 0 && next_sample_ <= sys.time + cfg.sample_interval + sys.dt))
            a.fail("the next sample time does not follow the clock");
        const bool files = output_bytes_[0] != no_output;
        for (auto b : output_bytes_)
            if ((b != no_output) != files || (files && b > (std::uint64_t{1} << 50)))
                a.fail("the recorded output lengths are invalid");
    }

    void handle_removals() {
        const auto& log = sys.removed_log;
        std::size_t fresh = 0;
        for (std::size_t k = removed_seen_; k < log.size(); ++k) {
            discharged_mass_ += log[k].mass;
            ++discharged_n_;
            ++fresh;
            last_removal_ = log[k].time;
            if (log_.is_open()) log_ << log[k].time << ',' << log[k].mass << ',' << log[k].id << '\n';
        }
        if (fresh > 0 && log_.is_open()) check_output(log_, output_path(2));
        removed_seen_ = log.size();
        if (cfg.reinsert && fresh > 0) reinsert(fresh);
    }

    // Drops `k` grains at random points 1.5 d above the highest grain, at rest.
    void reinsert(std::size_t k) {
        const auto& g = cfg.physics.grains;
        double zmax = 0;
        for (std::size_t i = 0; i < sys.size(); ++i) zmax = std::max(zmax, sys.z[i]);
        const double rmax = 0.5 * g.diameter * (1 + cfg.polydispersity);
        const double R = sys.walls.silo_radius - 1.02 * rmax;
        const auto u = [](random_engine& e) { return uniform_real(e, -1.0, 1.0); }; // portable across standard libraries
        std::vector<std::array<double, 3>> placed;
        const double z_ins = zmax + 1.5 * g.diameter;
        for (std::size_t q = 0; q < k; ++q) {
            double px = 0, py = 0, pz = z_ins;
            for (int attempt = 0;; ++attempt) {
                px = R * u(rng);
                py = R * u(rng);
                if (px * px + py * py > R * R) continue;
                bool ok = true;
                for (const auto& p : placed)
                    if ((p[0] - px) * (p[0] - px) + (p[1] - py) * (p[1] - py) + (p[2] - pz) * (p[2] - pz) <
                        4.4 * rmax * rmax)
                        ok = false;
                if (ok) break;
                if (attempt > 200) { pz += 2.2 * rmax; attempt = 0; }
            }
            const double r = 0.5 * g.diameter * (1 + cfg.polydispersity * u(rng));
            sys.add(px, py, pz, r, g.material_density);
            placed.push_back({px, py, pz});
            const std::size_t i = sys.size() - 1;
            inserted_u_ += sys.mass[i] * cfg.physics.gravity * pz;
        }
    }

    void accumulate() {
        const auto& t = sys.tally;
        const double dt = sys.dt;
        // Unbooked (energy_balance off): nan, which a later booked interval inherits.
        acc_.diss = cfg.energy_balance ? acc_.diss + t.dissipation * dt : std::numeric_limits<double>::quiet_NaN();
        acc_.piston_work += t.piston_power * dt;
        acc_.out_energy += sys.out_energy;
        acc_.base_force += t.base_force;
        acc_.side_force += t.side_force;
        acc_.piston_force += t.piston_force;
        acc_steps_ += 1;
        if (ph == phase::static_measure) {
            static_acc_.base_force += t.base_force;
            static_acc_.side_force += t.side_force;
            static_steps_ += 1;
        }
    }

    [[nodiscard]] double potential_energy() const {
        double u = 0;
        for (std::size_t i = 0; i < sys.size(); ++i)
            if (sys.z[i] > 0) u += sys.mass[i] * cfg.physics.gravity * sys.z[i];
        return u;
    }

    void sample() {
        const auto [k_in, M] = in_silo();
        double K = 0, Kr = 0;
        for (std::size_t i = 0; i < sys.size(); ++i)
            if (sys.z[i] > 0) {
                K += 0.5 * sys.mass[i] * (sys.vx[i] * sys.vx[i] + sys.vy[i] * sys.vy[i] + sys.vz[i] * sys.vz[i]);
                Kr += 0.2 * sys.mass[i] * sys.radius[i] * sys.radius[i] * (sys.wx[i] * sys.wx[i] + sys.wy[i] * sys.wy[i] + sys.wz[i] * sys.wz[i]);
            }
        const double U = potential_energy();
        const double unbooked = std::numeric_limits<double>::quiet_NaN(); // energy_balance off
        const double E = cfg.energy_balance ? sys.tally.elastic_normal : unbooked;
        const double Et = cfg.energy_balance ? sys.tally.elastic_tangential : unbooked;
        const double n = std::max(1.0, acc_steps_);
        const double As = silo_area(cfg.physics);
        const double Rs = sys.walls.silo_radius;
        const double rho_b = res.bulk_density > 0 ? res.bulk_density : bulk_density(cfg.physics);
        const double h_col = M / (rho_b * As);
        const double base_f = acc_.base_force / n, side_f = acc_.side_force / n;
        const double e0 = cfg.energy_balance ? 0.0 : unbooked; // the first row's contact terms
        double Q = 0, W_g = 0, W_p = 0, W_out = 0, W_d = e0, dK = 0, dE = e0, resid = e0;
        if (!cfg.energy_balance) cum_.W_d = unbooked; // a run with an unbooked piece has no total
        const double inserted = inserted_u_;
        inserted_u_ = 0;
        if (prev_.valid) {
            const double span = sys.time - prev_.t;
            Q = (discharged_mass_ - prev_.discharged) / span;
            // W_g = -dU_g/dt of the grains in the silo, with U_g = 0 at the base (grains that
            // leave carry none) plus the potential energy of re-inserted grains.
            W_g = (prev_.U - U + inserted) / span;
            W_p = acc_.piston_work / span;
            W_out = acc_.out_energy / span;
            W_d = acc_.diss / span;
            dK = (K + Kr - prev_.K) / span;
            dE = (E + Et - prev_.E) / span;
            resid = dK - (W_g + W_p - W_out - dE - W_d); // Eq. (energy-balance), term by term
            cum_.W_g += W_g * span; cum_.W_p += W_p * span; cum_.W_out += W_out * span; cum_.W_d += W_d * span;
        }
        q_hist_.push_back(Q);
        const std::size_t w = std::min<std::size_t>(q_hist_.size(), static_cast<std::size_t>(std::max(1, cfg.smooth_samples)));
        double qs = 0;
        for (std::size_t j = q_hist_.size() - w; j < q_hist_.size(); ++j) qs += q_hist_[j];
        qs /= static_cast<double>(w);
        if (q_hist_.size() > 4096) q_hist_.erase(q_hist_.begin(), q_hist_.begin() + 2048);
        if (series_.is_open()) {
            // Without the energy tally E, W_d and what depends on them are nan (not known), not 0.
            series_ << sys.time << ',' << phase_name(ph) << ',' << k_in << ',' << M << ',' << discharged_mass_ << ','
                    << Q << ',' << qs << ',' << base_f << ',' << base_f / As << ',' << side_f << ','
                    << (h_col > 0 ? side_f / (2 * std::numbers::pi * Rs * h_col) : 0.0) << ','
                    << (sys.walls.piston ? sys.piston_z : 0.0) << ',' << (sys.walls.piston ? sys.piston_v : 0.0) << ','
                    << acc_.piston_force / n << ',' << K << ',' << Kr << ',' << E << ',' << Et << ',' << U << ','
                    << W_g << ',' << W_p << ',' << W_out << ',' << W_d << ',' << dK << ',' << dE << ',' << resid << ','
                    << cum_.W_g << ',' << cum_.W_p << ',' << cum_.W_out << ',' << cum_.W_d << '\n';
            check_output(series_, output_path(0));
        }
        if (profile_.is_open()) {
            const double ring = 2 * std::numbers::pi * Rs * sys.profile_dz;
            for (std::size_t b = 0; b < sys.profile_force.size(); ++b)
                profile_ << sys.time << ',' << (static_cast<double>(b) + 0.5) * sys.profile_dz << ','
                         << sys.profile_force[b] / (n * ring) << '\n';
            check_output(profile_, output_path(1));
        }
        std::fill(sys.profile_force.begin(), sys.profile_force.end(), 0.0);
        prev_ = {sys.time, K + Kr, E + Et, U, M, discharged_mass_, true};
        acc_ = {};
        acc_steps_ = 0;
    }

    // The grains and the walls of this instant (VTK XML PolyData), each listed in its .pvd
    // collection. Reads the state only: a run with frames is the run without them.
    void snapshot() {
        if (cfg.out_dir.empty()) return;
        char grains[64], walls[64];
        std::snprintf(grains, sizeof grains, "dem_%06d.vtp", vtk_count_);
        std::snprintf(walls, sizeof walls, "geometry_%06d.vtp", vtk_count_);
        ++vtk_count_;
        write_vtp(sys, cfg.out_dir + "/" + grains);
        const auto& w = sys.walls;
        write_geometry_vtp({w.silo_radius, top_of_fill_, w.orifice_radius, w.plugged, w.piston, sys.piston_z,
                            w.piston_radius},
                           cfg.out_dir + "/" + walls, sys.time);
        pvd_grains_.add(sys.time, grains);
        pvd_walls_.add(sys.time, walls);
    }

    void transitions() {
        const double t = sys.time;
        const double since = t - phase_start_;
        const auto every = static_cast<std::uint64_t>(std::clamp(std::round(1e-3 / sys.dt), 1.0, 1e12));
        const bool check_now = sys.step_count % every == 0;
        switch (ph) {
            case phase::settling:
            case phase::piston_settling: {
                // Not before the top layer could have fallen to the base.
                const double t_fall = std::sqrt(2 * top_of_fill_ / cfg.physics.gravity) + 0.02;
                if (!check_now || pour_layer_ < layer_end_.size()) break;
                if (ph == phase::settling ? sys.time - last_insert_ < t_fall : since < 0.02) break;
                // The piston's kinetic energy counts: a heavy disc rocking on the column is
                // not settled even if the grains are.
                const double ke_piston = sys.walls.piston ? 0.5 * sys.walls.piston_mass * sys.piston_v * sys.piston_v : 0.0;
                const double ke = (kinetic_energy() + ke_piston) / static_cast<double>(sys.size());
                const bool ok = ke < cfg.ke_threshold;
                if (ok || since > cfg.settle_max_time) {
                    if (ph == phase::settling) {
                        res.settled = ok;
                        res.settle_time = since;
                        ph = phase::static_measure;
                        static_acc_ = {};
                        static_steps_ = 0;
                    } else {
                        res.settled = res.settled && ok;
                        res.base_pressure_piston = tally_base_pressure_now(); // instantaneous, settled
                        unplug();
                    }
                    phase_start_ = t;
                }
                break;
            }
            case phase::static_measure:
                if (since >= cfg.static_window) {
                    const double As = silo_area(cfg.physics);
                    res.base_pressure_static = static_acc_.base_force / std::max(1.0, static_steps_) / As;
                    res.wall_force_static = static_acc_.side_force / std::max(1.0, static_steps_);
                    measure_bulk_density();
                    if (cfg.hold_settled) { held_ = true; break; } // from_settled() goes on from here
                    leave_static_measure(t);
                }
                break;
            case phase::discharging: {
                const double td = t - t_unplug_;
                const auto [k_in, M] = check_now ? in_silo() : std::pair<std::size_t, double>{1, 1};
                std::string outcome;
                if (sys.size() == 0 || (check_now && k_in == 0 && !cfg.reinsert)) outcome = "emptied";
                else if (cfg.t_max > 0 && td >= cfg.t_max) outcome = "t_max";
                else if (cfg.t_max == 0 && td >= 600) outcome = "t_max";
                else if (check_now && cfg.piston_end_height > 0 && sys.walls.piston && sys.piston_z < cfg.piston_end_height)
                    outcome = "piston_down";
                else if (check_now && t - std::max(last_removal_, t_unplug_) > cfg.stall_time) {
                    // An arch sits over the orifice if grains rest there; else the silo
                    // emptied down to the dead zone around it.
                    bool over = false;
                    const double Ro = sys.walls.orifice_radius, d = cfg.physics.grains.diameter;
                    for (std::size_t i = 0; i < sys.size() && !over; ++i)
                        over = sys.z[i] > 0 && sys.z[i] < 2 * d && sys.x[i] * sys.x[i] + sys.y[i] * sys.y[i] < Ro * Ro;
                    outcome = over ? "clogged" : "emptied";
                }
                if (!outcome.empty()) {
                    res.outcome = outcome;
                    res.discharge_time = outcome == "emptied" || outcome == "clogged"
                                             ? std::max(last_removal_, t_unplug_) - t_unplug_ : td;
                    ph = phase::done;
                    stop_discharge_clock();
                }
                break;
            }
            default: break;
        }
    }

    // The end of the static measurement: the piston is placed on the column (or, with
    // none, the plug removed) at time t.
    void leave_static_measure(double t) {
        if (cfg.physics.piston_mass > 0) {
            double zmax = 0;
            for (std::size_t i = 0; i < sys.size(); ++i) zmax = std::max(zmax, sys.z[i] + sys.radius[i]);
            const double dmin = cfg.physics.grains.diameter * (1 - cfg.polydispersity);
            sys.place_piston(zmax + 1e-3 * dmin, cfg.physics.piston_mass, sys.walls.silo_radius - 0.25 * dmin);
            ph = phase::piston_settling;
        } else {
            unplug();
        }
        phase_start_ = t;
    }

    double tally_base_pressure_now() const { return sys.tally.base_force / silo_area(cfg.physics); }

    void unplug() {
        sys.walls.plugged = false;
        sys.invalidate();
        ph = phase::discharging;
        t_unplug_ = sys.time;
        last_removal_ = sys.time;
        sys.removed_log.clear();
        removed_seen_ = 0;
        discharge_wall_start_ = std::chrono::steady_clock::now();
        discharge_clock_running_ = true;
    }

    void stop_discharge_clock() {
        if (!discharge_clock_running_) return;
        discharge_wall_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - discharge_wall_start_).count();
        discharge_clock_running_ = false;
    }

    // Centres counted in a slab away from base and free surface: rho_b = m / V_slab. A
    // slab thinner than min_slab_diameters d (a column below 9 d) measures no bulk value.
    static constexpr double min_slab_diameters = 3;
    void measure_bulk_density() {
        double zmax = 0, mtot = 0;
        for (std::size_t i = 0; i < sys.size(); ++i) { zmax = std::max(zmax, sys.z[i]); mtot += sys.mass[i]; }
        const double d = cfg.physics.grains.diameter, As = silo_area(cfg.physics);
        const double lo = 3 * d, hi = zmax - 3 * d; // margins of 3 d at the base and the top
        double m = 0;
        res.slab_lo = lo;
        res.slab_hi = hi;
        if (hi - lo >= min_slab_diameters * d) {
            for (std::size_t i = 0; i < sys.size(); ++i)
                if (sys.z[i] >= lo && sys.z[i] < hi) m += sys.mass[i];
            res.bulk_density = m / (As * (hi - lo));
        } else {
            res.bulk_density = mtot / (As * (zmax + 0.5 * d));
        }
        res.packing_fraction = res.bulk_density / cfg.physics.grains.material_density;
        res.fill_height = mtot / (res.bulk_density * As);
    }

    // A progress report to the observer every progress_every seconds of wall time, and
    // the last one (`last`) when run() returns.
    void report(bool last) {
        if (!cfg.progress || observer_ == nullptr) return;
        const auto now = std::chrono::steady_clock::now();
        if (last_progress_ == std::chrono::steady_clock::time_point{}) last_progress_ = wall_start_;
        const double since = std::chrono::duration<double>(now - last_progress_).count();
        if (since < cfg.progress_every && !last) return;
        last_progress_ = now;
        // the speed since the last report (the grains present times the steps taken, over
        // the wall time), not the run's average: it follows the column as it empties
        const double wall = std::chrono::duration<double>(now - last_line_wall_).count();
        const double steps = static_cast<double>(sys.step_count - last_line_steps_);
        const double rate = steps > 0 && wall > 0 ? static_cast<double>(sys.size()) * steps / wall : 0;
        last_line_wall_ = now;
        last_line_steps_ = sys.step_count;
        const double column_mass = static_cast<double>(cfg.grains) * grain_mass(cfg.physics);
        run_progress p;
        p.time = sys.time;
        p.phase = phase_name(ph);
        p.grains = sys.size();
        p.discharged_percent = column_mass > 0 ? std::min(100.0, 100 * discharged_mass_ / column_mass) : 0;
        p.particle_steps_per_second = rate;
        p.done = last;
        if (ph == phase::discharging) {
            const double td = sys.time - t_unplug_;
            const double remain_sim = cfg.t_max > 0 ? cfg.t_max - td
                                                    : (discharged_mass_ > 0 ? td * (column_mass - discharged_mass_) / discharged_mass_ : -1);
            if (remain_sim > 0) p.eta_seconds = remain_sim / sys.dt * static_cast<double>(sys.size()) / std::max(rate, 1.0);
        }
        observer_->progress(p);
    }

    void finish() {
        stop_discharge_clock();
        res.discharged_mass = discharged_mass_;
        res.discharged_grains = static_cast<std::size_t>(discharged_n_);
        res.remaining_grains = sys.size();
        res.particle_steps_per_second = discharge_wall_ > 0 ? steps_discharge_ / discharge_wall_ : 0;
        res.memory_per_grain = memory_per_grain();
        res.energy_balance = cfg.energy_balance;
        res.Q_mean = steady_rate();
        res.t_unplug = ph >= phase::discharging ? t_unplug_ : 0.0;
        const double d = cfg.physics.grains.diameter;
        res.bulk_density_measured = res.slab_hi - res.slab_lo >= min_slab_diameters * d;
        if (!res.bulk_density_measured) {
            std::ostringstream os;
            os.precision(3);
            if (res.slab_hi == 0 && res.slab_lo == 0) os << "the run stopped before the settled column was measured";
            else
                os << "the settled column is " << (res.slab_hi + 3 * d) / d << " d tall, short of the "
                   << min_slab_diameters + 6 << " d the measurement needs (a slab of " << min_slab_diameters
                   << " d between margins of 3 d at the base and at the top)";
            res.bulk_density_note = os.str();
        }
        res.threads = threads_ran_ > 0 ? threads_ran_ : openmp_team(cfg.threads);
        // The rows since the last checkpoint reach the files here: checked like every write.
        std::ofstream* files[3] = {&series_, &profile_, &log_};
        for (std::size_t k = 0; k < 3; ++k)
            if (files[k]->is_open()) {
                errno = 0;
                files[k]->flush();
                check_output(*files[k], output_path(k));
            }
    }

    [[nodiscard]] double memory_per_grain() const { return sys.memory_per_grain(); }

    // Least-squares slope of the cumulative discharged mass against time over the
    // steady window (math::fit_line: QR on centred data; the times are absolute, offset
    // by the settling phase, which the uncentred normal equations would cancel).
    [[nodiscard]] double steady_rate() const {
        const auto& log = sys.removed_log;
        if (log.size() < 3) return 0;
        const double total0 = static_cast<double>(cfg.grains) * grain_mass(cfg.physics);
        double cum = 0;
        std::vector<double> t, m;
        for (const auto& r : log) {
            cum += r.mass;
            const bool in = cfg.reinsert ? (r.time - t_unplug_ >= cfg.steady_skip)
                                         : (cum >= cfg.steady_from * total0 && cum <= cfg.steady_to * total0);
            if (!in) continue;
            t.push_back(r.time);
            m.push_back(cum);
        }
        if (t.size() < 3) return 0;
        const math::line_fit line = math::fit_line(t, m);
        return line.slope_determined ? line.slope : 0;
    }
};

} // namespace grandis::dem
