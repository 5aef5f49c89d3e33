#pragma once
// The silo run's value types: its configuration (silo_config), the time-step limits of a
// scene (time_step_limits), the protocol's phases (phase, phase_name), the summary of a
// run (silo_result), the progress reports and stop requests of its observer
// (run_progress, run_observer), and the error of a restart from another scene
// (scene_mismatch).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <grandis/core/error.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/dem/contact_law.hpp>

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
    /// The contact law (contact_law.hpp): LIGGGHTS' hertz/history (the default) or
    /// hooke/history. Part of the scene: a restart must give the same.
    contact_model contact_law{contact_model::hertz};
    /// The Hooke law's characteristic velocity V (m/s; LIGGGHTS' characteristicVelocity),
    /// [0.01, inf): its k_n is the secant stiffness of a Hertz impact at V. Read only with
    /// contact_law = hooke (then part of the scene).
    double characteristic_velocity{1.0};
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
    double hertz_time;      ///< contact time of the stiffest impact at max_impact_speed (s; Hooke: its half period)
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

} // namespace grandis::dem
