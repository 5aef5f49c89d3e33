#pragma once
// The paper's protocol on the silo scene (silo_simulation): build the scene from a
// silo_config (the checks of time_step.hpp, the fill of fill.hpp), settle with the
// orifice plugged until the kinetic energy per grain falls below a threshold, measure the
// static column, place the piston and settle again, remove the plug, discharge; the
// removal log and re-insertion, the measurements of each sample (the energy terms of
// Eq. (energy-balance)), the phase transitions and outcomes, progress reports and stop
// requests. Files: outputs.hpp; checkpoints: checkpoint.hpp.

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/files.hpp>
#include <grandis/core/least_squares.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/random.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dem/checkpoint.hpp>
#include <grandis/dem/contact.hpp>
#include <grandis/dem/fill.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/outputs.hpp>
#include <grandis/dem/silo_config.hpp>
#include <grandis/dem/system.hpp>
#include <grandis/dem/threads.hpp>
#include <grandis/dem/time_step.hpp>
#include <grandis/dem/vtk_series.hpp>

namespace grandis::dem {

/// A silo run: the scene built from a silo_config, and the protocol (fill, settle,
/// static measurement, piston, discharge) driven by run() or step by step by advance(),
/// writing the files of docs/dem_runs.md into silo_config::out_dir.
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
        check_silo_config(cfg);
        setup_system();
        fill_.draw(cfg, rng, sys);
        limits = silo_time_step_limits(cfg, fill_.top_of_fill);
        check_silo_stiffness(cfg, limits);
        if (cfg.dt == 0) cfg.dt = limits.recommended;
        check_silo_time_step(cfg.dt, limits);
        check_silo_t_max(cfg);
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
        silo_checkpoint::load(s, path, fresh, c.dt);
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
        silo_checkpoint::load(s, path, fresh, c.dt);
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
        return silo_checkpoint::saved_scene(a, std::move(c));
    }

    /// The scene of a run, as (parameter name, field) pairs: saved in the checkpoint, and
    /// a restart must give the same values (the names are invalid_parameter's).
    template <class Config, class F>
    static void scene_fields(Config& c, F&& f) {
        silo_scene_fields(c, std::forward<F>(f));
    }

    /// Computes the time-step limits for grains of this configuration (silo_time_step_limits).
    static time_step_limits time_step_limits_for(const silo_config& c, double fill_top) {
        return silo_time_step_limits(c, fill_top);
    }

    /// Refuses grains too soft for the run (check_silo_stiffness): names the Young
    /// modulus, or the piston mass where the column alone would be fine.
    static void check_stiffness(const silo_config& c, const time_step_limits& L) { check_silo_stiffness(c, L); }

    /// Refuses a time step beyond the safe limit, or so far below it that the run would
    /// not end (check_silo_time_step).
    static void check_time_step(double dt, const time_step_limits& L) { check_silo_time_step(dt, L); }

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
        if (fill_.pouring() && sys.time + 0.5 * sys.dt >= fill_.pour_next) fill_.pour_next_layer(cfg, sys);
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
        silo_checkpoint::fields(a, self);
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
    /// `format_version`: 0 (the default), the version the run's contact law needs
    /// (checkpoint_format::version_for: 4 for Hertz, 5 for Hooke), or another one from
    /// checkpoint_format::oldest_version to checkpoint_format::version that holds the
    /// state (2: dense wall histories; the same state; a Hooke run needs 5).
    void save(const std::string& path, std::uint32_t format_version = 0) {
        silo_checkpoint::save(*this, path, format_version);
    }

private:
    friend struct silo_checkpoint; // save(), load() and their checks (checkpoint.hpp)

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
    bool resumed_{false};
    std::string loaded_from_;
    bool held_{false}; ///< hold_settled: the column is measured, the piston not yet placed
    int threads_ran_{0};   ///< the OpenMP team of the last step (0: none yet, or unknown)
    int saved_threads_{0}; ///< threads_ran_ as loaded from a checkpoint (saved_threads())
    std::string last_checkpoint_; ///< last_checkpoint()
    double last_checkpoint_time_{0};
    std::chrono::steady_clock::time_point last_wall_checkpoint_{};

    silo_fill fill_;      ///< the lattice and the pour schedule (fill.hpp)
    silo_outputs out_;    ///< the CSV files and VTK collections (outputs.hpp)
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
    std::chrono::steady_clock::time_point wall_start_{}, last_progress_{}, discharge_wall_start_{};
    std::chrono::steady_clock::time_point last_line_wall_{};  // the last progress report's wall time
    std::uint64_t last_line_steps_{0};                         // and step count
    run_observer* observer_{nullptr};
    double discharge_wall_{0};
    bool discharge_clock_running_{false};

    silo_simulation(const silo_config& c, std::nullptr_t) : cfg(c), rng(c.seed) {
        validate(cfg.physics);
        check_silo_config(cfg);
    }

    void setup_system() {
        const auto& g = cfg.physics.grains;
        const material m{g.young_modulus, g.poisson_ratio};
        // The characteristic velocity is a constant of the Hooke law only.
        const double V = cfg.contact_law == contact_model::hooke ? cfg.characteristic_velocity : 0.0;
        sys.pp = contact_constants::make(m, m, g.restitution, g.friction, cfg.limit_force, V);
        sys.pw = contact_constants::make(m, m, g.restitution, g.wall_friction, cfg.limit_force, V);
        sys.law = cfg.contact_law;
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

    // A fresh run writes the headers; a restart cuts each file back to its length at the
    // checkpoint (the rows after it are written again) and appends.
    void open_outputs() {
        if (cfg.out_dir.empty()) return;
        const bool append = resumed_ && out_.bytes[0] != silo_outputs::no_output;
        out_.open(cfg.out_dir, append, loaded_from_, cfg.vtk_every > 0, resumed_ ? vtk_count_ : 0);
    }

    std::string checkpoint_path() const {
        return (cfg.out_dir.empty() ? std::string(".") : cfg.out_dir) + "/checkpoint.bin";
    }

    void handle_removals() {
        const auto& log = sys.removed_log;
        std::size_t fresh = 0;
        for (std::size_t k = removed_seen_; k < log.size(); ++k) {
            discharged_mass_ += log[k].mass;
            ++discharged_n_;
            ++fresh;
            last_removal_ = log[k].time;
            if (out_.log.is_open()) out_.log << log[k].time << ',' << log[k].mass << ',' << log[k].id << '\n';
        }
        if (fresh > 0 && out_.log.is_open()) check_output(out_.log, out_.path(2));
        removed_seen_ = log.size();
        if (cfg.reinsert && fresh > 0) reinsert_grains(cfg, rng, sys, fresh, inserted_u_);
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
        if (out_.series.is_open()) {
            // Without the energy tally E, W_d and what depends on them are nan (not known), not 0.
            out_.series << sys.time << ',' << phase_name(ph) << ',' << k_in << ',' << M << ',' << discharged_mass_ << ','
                    << Q << ',' << qs << ',' << base_f << ',' << base_f / As << ',' << side_f << ','
                    << (h_col > 0 ? side_f / (2 * std::numbers::pi * Rs * h_col) : 0.0) << ','
                    << (sys.walls.piston ? sys.piston_z : 0.0) << ',' << (sys.walls.piston ? sys.piston_v : 0.0) << ','
                    << acc_.piston_force / n << ',' << K << ',' << Kr << ',' << E << ',' << Et << ',' << U << ','
                    << W_g << ',' << W_p << ',' << W_out << ',' << W_d << ',' << dK << ',' << dE << ',' << resid << ','
                    << cum_.W_g << ',' << cum_.W_p << ',' << cum_.W_out << ',' << cum_.W_d << '\n';
            check_output(out_.series, out_.path(0));
        }
        if (out_.profile.is_open()) {
            const double ring = 2 * std::numbers::pi * Rs * sys.profile_dz;
            for (std::size_t b = 0; b < sys.profile_force.size(); ++b)
                out_.profile << sys.time << ',' << (static_cast<double>(b) + 0.5) * sys.profile_dz << ','
                         << sys.profile_force[b] / (n * ring) << '\n';
            check_output(out_.profile, out_.path(1));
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
        write_geometry_vtp({w.silo_radius, fill_.top_of_fill, w.orifice_radius, w.plugged, w.piston, sys.piston_z,
                            w.piston_radius},
                           cfg.out_dir + "/" + walls, sys.time);
        out_.pvd_grains.add(sys.time, grains);
        out_.pvd_walls.add(sys.time, walls);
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
                const double t_fall = std::sqrt(2 * fill_.top_of_fill / cfg.physics.gravity) + 0.02;
                if (!check_now || fill_.pouring()) break;
                if (ph == phase::settling ? sys.time - fill_.last_insert < t_fall : since < 0.02) break;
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
        out_.flush();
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
