#pragma once
// The study's scheduler (docs/validation.md, "Study"): the tasks of a study file, one
// column per (geometry, seed), filled, settled with the orifice plugged and held
// (columns/<geometry>_s<seed>/settled.bin), and one point per (geometry, seed, piston
// mass) continued from its column (dem::silo_simulation::from_settled); run in `jobs`
// worker threads, each point on `threads` OpenMP threads. Resumable: a finished point
// (point_file.hpp) is skipped, a damaged or stale one run again, and a running point or
// column continues from its last checkpoint (written every `checkpoint_wall` seconds of
// wall time) unless that checkpoint ran on another thread count. One process at a time
// may use a folder (a lock on DIR/.lock).
//
// The scheduler prints nothing and keeps no process-wide state: what it has to say (the
// progress, a finished or failed point, a checkpoint it cannot use) goes to a
// study_observer the caller gives, which also asks it to stop (every running point and
// column is then saved at its current step).

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/study/point_file.hpp>
#include <grandis/study/study_file.hpp>

namespace grandis::study {

/// One column (a (geometry, seed) filled and settled) or one point (a piston mass on it).
struct task {
    /// A column or a point.
    enum class kind { column, point };
    kind type;                         ///< a column or a point
    std::size_t geometry{0};           ///< its geometry (the study file's order)
    std::uint64_t seed{0};             ///< its fill seed
    double mass{0};                    ///< a point's piston mass (kg)
    double pressure{0};                ///< a point's pressure as the study file gives it (Pa; NaN: given as a mass)
    std::string id;                    ///< file name stem: GEOMETRY_sSEED (a column), GEOMETRY_MpMASS_sSEED (a point)
    std::size_t column{0};             ///< a point's column task
    dem::silo_config cfg;              ///< the run's configuration (out_dir set by the scheduler)
    std::string scene_key;             ///< every scene value, to detect a changed study file
    /// Where it stands: pending, running, done (in this run), failed, skipped (finished earlier, or a column not needed).
    enum class state { pending, running, done, failed, skipped };
    state st{state::pending};          ///< where it stands
    double weight{0};                  ///< for the ETA: grains
    double wall{0};                    ///< s of wall time in this run
    double earlier_wall{-1};           ///< a point finished earlier: its run's wall time (s); -1 unknown or resumed
    bool partial{false};               ///< went on from a checkpoint: its wall time is only the last piece's
    std::chrono::steady_clock::time_point started{}; ///< when this run started it
    std::string message;               ///< a finished point's outcome, a column's "built"/"verified", a failure's reason
    bool io_failure{false};            ///< failed because a file could not be written
};

/// Every scene value of a point's configuration, as one text (a point's "scene_key").
[[nodiscard]] inline std::string scene_key(dem::silo_config c) {
    std::ostringstream os;
    dem::silo_simulation::scene_fields(c, [&os](const char* name, const auto& v) {
        os << name << '=';
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(v)>, bool>) os << (v ? "on" : "off");
        else if constexpr (std::is_floating_point_v<std::remove_cvref_t<decltype(v)>>) os << shortest(v);
        else os << v;
        os << ';';
    });
    os << "dt=" << shortest(c.dt) << ";t_max=" << shortest(c.t_max) << ";piston_end_height=" << shortest(c.piston_end_height);
    return os.str();
}

/// The progress of a study run, as the observer gets it.
struct study_progress {
    std::size_t points{0};    ///< points of the study
    std::size_t finished{0};  ///< finished, in this run or an earlier one
    std::size_t earlier{0};   ///< of those, finished by an earlier run
    std::size_t running{0};   ///< points running
    std::size_t failed{0};    ///< points failed
    double elapsed{0};        ///< s since the run started
    /// s left: the wall time per grain of the tasks finished (columns and points apart),
    /// times the grains of the tasks left, less the wall time the running ones have had,
    /// over the workers; NaN while no rate is known.
    double eta{0};
};

/// What a study run tells its caller, and how the caller asks it to stop. The calls but
/// stop_requested() are serialised (one at a time, from any thread).
class study_observer {
public:
    virtual ~study_observer() = default;
    /// Nonzero (a signal number, say) asks every running point and column to stop after
    /// its current step, saved; polled from every worker thread: keep it cheap.
    virtual int stop_requested() { return 0; }
    /// Every progress_every seconds while it runs, and once at the end (`final`).
    virtual void progress(const study_progress& p, bool final) { (void)p; (void)final; }
    /// A point finished (t.message: its outcome, t.wall: its wall time).
    virtual void finished(const task& t) { (void)t; }
    /// A point or column failed (t.message says why); the others go on.
    virtual void failed(const task& t) { (void)t; }
    /// Something the run does about the folder: a damaged point run again, a checkpoint
    /// or settled column that does not load, rebuilt.
    virtual void note(const std::string& message) { (void)message; }
};

/// How a study runs.
struct study_options {
    int jobs{1};                 ///< worker threads, each running one point (or column) at a time
    int threads{1};              ///< OpenMP threads of each point
    double checkpoint_wall{180}; ///< s of wall time between checkpoints of a running column or point
    std::size_t max_rows{5000};  ///< rows of a point's CSV at most (compact_series)
    double poll{0.2};            ///< s between looks at the progress
    double progress_every{60};   ///< s between progress() calls (0: at every look)
};

/// What a study run did.
struct study_summary {
    std::size_t points{0};         ///< points of the study
    std::size_t ran{0};            ///< finished in this run
    std::size_t skipped{0};        ///< finished before
    std::size_t rerun_damaged{0};  ///< run again: their files were damaged or stale
    std::size_t failed{0};         ///< failed (each told to the observer)
    std::size_t columns_built{0};  ///< columns filled and settled in this run
    std::size_t left{0};        ///< points not finished (a stop, or a failed column)
    std::size_t io_failed{0};   ///< tasks failed because a file could not be written
    int stop_signal{0};         ///< the observer's stop request at the end (0: not stopped)
    double wall_time{0};        ///< s
};

/// A point of a study's plan: whether it is finished, and why it runs again.
struct planned_point {
    std::string id;         ///< the point's id
    bool finished{false};   ///< its files are intact and of this scene
    std::string again;  ///< why a point with files runs again (damaged or stale); empty otherwise
};

/// Another process holds the folder's lock.
class study_busy : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The study of a study file in a folder: its tasks, which are finished, and run().
class study_run {
public:
    /// Builds the tasks; every point's scene passes a fresh run's checks (study_file_error
    /// naming the line). dt: the geometry's, or the recommended step of its heaviest piston
    /// (the smallest), shared by all its points.
    study_run(study_file file, std::filesystem::path out, study_options options)
        : file_(std::move(file)), out_(std::move(out)), o_(options) {
        auto& geoms = file_.geometries;
        for (std::size_t gi = 0; gi < geoms.size(); ++gi) {
            auto& g = geoms[gi];
            g.cfg.threads = o_.threads;
            double dt = g.cfg.dt;
            for (std::size_t m = 0; m < g.masses.size(); ++m) {
                dem::silo_config c = g.cfg;
                c.physics.piston_mass = g.masses[m];
                c.seed = g.seeds.front();
                try {
                    validate(c.physics);
                    dem::silo_simulation probe(c);
                    if (g.cfg.dt == 0) dt = dt == 0 ? probe.cfg.dt : std::min(dt, probe.cfg.dt);
                } catch (const invalid_parameter& e) {
                    const int line = e.parameter() == "piston_mass" ? g.mass_lines[m] : g.line;
                    const std::string field = study_field(e.parameter());
                    throw study_file_error(file_.path, line, field,
                                           file_.where(line) + "geometry '" + shown(g.name) + "', piston mass " + label(g.masses[m]) +
                                               " kg: " + field + " = " + format_value(e.value()) +
                                               " is invalid: valid range is " + e.valid_range());
                }
            }
            g.cfg.dt = dt;
            for (const auto seed : g.seeds) {
                task col{};
                col.type = task::kind::column;
                col.geometry = gi;
                col.seed = seed;
                col.id = g.name + "_s" + std::to_string(seed);
                col.cfg = g.cfg;
                col.cfg.seed = seed;
                col.cfg.physics.piston_mass = 0;
                col.weight = static_cast<double>(g.cfg.grains);
                const std::size_t ci = tasks_.size();
                tasks_.push_back(col);
                for (std::size_t m = 0; m < g.masses.size(); ++m) {
                    task p{};
                    p.type = task::kind::point;
                    p.geometry = gi;
                    p.seed = seed;
                    p.mass = g.masses[m];
                    p.pressure = g.pressures[m];
                    p.column = ci;
                    p.cfg = col.cfg;
                    p.cfg.physics.piston_mass = g.masses[m];
                    p.id = g.name + "_Mp" + label(g.masses[m]) + "_s" + std::to_string(seed);
                    p.scene_key = scene_key(p.cfg);
                    p.weight = static_cast<double>(g.cfg.grains);
                    tasks_.push_back(p);
                }
            }
        }
    }

    /// The tasks (columns and points, each column before its points).
    [[nodiscard]] const std::vector<task>& tasks() const { return tasks_; }
    /// The study file's geometries.
    [[nodiscard]] const study_file& file() const { return file_; }

    /// Why a finished point's files in the folder are not intact or not of this scene, or
    /// nothing where they are; an empty reason where it has no files.
    [[nodiscard]] std::optional<std::string> point_damage_of(const task& t) const {
        const auto js = out_ / "points" / (t.id + ".json"), csv = out_ / "points" / (t.id + ".csv");
        std::error_code ec;
        if (!std::filesystem::exists(js, ec)) return std::string();
        const std::string json = read_file(js);
        if (auto why = seal_damage(json)) return why;
        const std::string body = *sealed_body(json);
        if (json_string(body, "id") != t.id) return std::string("its JSON names another point");
        if (json_string(body, "scene_key") != t.scene_key) return std::string("the study file changed its scene");
        if (!csv_matches(body, read_file(csv))) return std::string("its CSV is missing or damaged");
        return std::nullopt;
    }

    /// The points and what is finished, reading the folder only (it creates, locks and
    /// removes nothing).
    [[nodiscard]] std::vector<planned_point> plan() const {
        std::vector<planned_point> out;
        for (const auto& t : tasks_) {
            if (t.type != task::kind::point) continue;
            const auto why = point_damage_of(t);
            out.push_back({t.id, !why, why ? *why : std::string()});
        }
        return out;
    }

    /// Runs what is not finished into the folder (which must exist), under its lock
    /// (study_busy where another process holds it). Damaged or stale points are removed and
    /// run again (observer.note names each). Returns once every task has finished or
    /// failed, or the observer asked to stop.
    study_summary run(study_observer& observer) {
        const int lock = lock_folder();
        study_summary s;
        for (auto& t : tasks_) {
            if (t.type != task::kind::point) continue;
            const auto why = point_damage_of(t);
            if (!why) {
                t.st = task::state::skipped;
                t.earlier_wall = earlier_wall_time(out_ / "points" / (t.id + ".json"));
            } else if (!why->empty()) {
                ++s.rerun_damaged;
                observer.note(t.id + ": " + *why + "; running it again");
                std::error_code ec;
                std::filesystem::remove(out_ / "points" / (t.id + ".json"), ec);
                std::filesystem::remove(out_ / "points" / (t.id + ".csv"), ec);
            }
        }
        // A column all of whose points are finished is not needed.
        for (std::size_t k = 0; k < tasks_.size(); ++k) {
            if (tasks_[k].type != task::kind::column) continue;
            bool needed = false;
            for (const auto& t : tasks_)
                if (t.type == task::kind::point && t.column == k && t.st != task::state::skipped) needed = true;
            if (!needed) tasks_[k].st = task::state::skipped;
        }
        for (const auto& t : tasks_)
            if (t.type == task::kind::point) {
                ++s.points;
                if (t.st == task::state::skipped) ++s.skipped;
            }
        const auto t0 = std::chrono::steady_clock::now();
        observer_ = &observer;
        execute();
        observer_ = nullptr;
        s.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        for (const auto& t : tasks_) {
            if (t.io_failure) ++s.io_failed;
            if (t.type == task::kind::column) {
                if (t.st == task::state::done && t.message == "built") ++s.columns_built;
                continue;
            }
            if (t.st == task::state::done) ++s.ran;
            else if (t.st == task::state::failed) ++s.failed;
            else if (t.st != task::state::skipped) ++s.left;
        }
        ::close(lock);
        s.stop_signal = observer.stop_requested();
        return s;
    }

private:
    study_file file_;
    std::filesystem::path out_;
    study_options o_;
    std::vector<task> tasks_;
    study_observer* observer_{nullptr};
    std::mutex mu_, observer_mu_;
    std::condition_variable cv_, cv_main_;
    int running_{0}, finished_workers_{0};
    std::chrono::steady_clock::time_point start_;

    // Every run of a point or column stops (with its checkpoint) once the observer asks.
    class stop_forwarder final : public dem::run_observer {
    public:
        explicit stop_forwarder(study_observer& o) : o_(o) {}
        int stop_requested() override { return o_.stop_requested(); }

    private:
        study_observer& o_;
    };

    int lock_folder() const {
        const int fd = ::open((out_ / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0 || ::flock(fd, LOCK_EX | LOCK_NB) != 0) {
            if (fd >= 0) ::close(fd);
            throw study_busy("another grandis study is running on '" + out_.string() + "'");
        }
        return fd;
    }

    // The wall time (s) the run that finished a point spent on it, for the ETA of a later
    // run: -1 where it is unknown, or partial (a point resumed from a checkpoint: that run
    // saw only its last piece).
    static double earlier_wall_time(const std::filesystem::path& json_path) {
        const std::string json = read_file(json_path);
        if (json.find("\"resumed\": false") == std::string::npos) return -1;
        const auto numbers = json_numbers(json);
        const auto it = numbers.find("wall_time_s");
        return it != numbers.end() && it->second > 0 ? it->second : -1;
    }

    void execute() {
        start_ = std::chrono::steady_clock::now();
        running_ = finished_workers_ = 0;
        std::vector<std::thread> workers;
        for (int k = 0; k < o_.jobs; ++k) workers.emplace_back([this] { work(); });
        auto last = start_;
        for (;;) {
            {
                std::unique_lock lk(mu_);
                cv_main_.wait_for(lk, std::chrono::duration<double>(o_.poll));
                if (finished_workers_ == o_.jobs) break;
            }
            const auto now = std::chrono::steady_clock::now();
            if (std::chrono::duration<double>(now - last).count() >= o_.progress_every) {
                progress(false);
                last = now;
            }
        }
        for (auto& w : workers) w.join();
        progress(true);
    }

    [[nodiscard]] bool ready(const task& t) const {
        return t.type == task::kind::column || tasks_[t.column].st == task::state::done;
    }

    void note(const std::string& s) {
        std::lock_guard le(observer_mu_);
        observer_->note(s);
    }

    void work() {
        for (;;) {
            std::size_t pick = tasks_.size();
            {
                std::unique_lock lk(mu_);
                for (;;) {
                    if (observer_->stop_requested() != 0) break;
                    bool waiting = false;
                    for (std::size_t k = 0; k < tasks_.size() && pick == tasks_.size(); ++k) {
                        auto& t = tasks_[k];
                        if (t.st != task::state::pending) continue;
                        if (t.type == task::kind::point && tasks_[t.column].st == task::state::failed) {
                            t.st = task::state::failed;
                            t.message = "its column " + tasks_[t.column].id + " failed";
                            continue;
                        }
                        if (ready(t)) pick = k;
                        else waiting = true;
                    }
                    if (pick != tasks_.size() || !waiting) break;
                    cv_.wait(lk);
                }
                if (pick == tasks_.size()) {
                    ++finished_workers_;
                    cv_.notify_all();
                    cv_main_.notify_all();
                    return;
                }
                tasks_[pick].st = task::state::running;
                tasks_[pick].started = std::chrono::steady_clock::now();
                ++running_;
            }
            task& t = tasks_[pick];
            const auto t0 = std::chrono::steady_clock::now();
            task::state result = task::state::failed;
            std::string message;
            bool io_failure = false;
            try {
                result = t.type == task::kind::column ? run_column(t) : run_point(t);
            } catch (const io_error& e) {
                message = e.what();
                io_failure = true;
            } catch (const std::filesystem::filesystem_error& e) {
                message = e.what();
                io_failure = true;
            } catch (const std::exception& e) {
                message = e.what();
            }
            {
                std::lock_guard lk(mu_);
                t.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                t.st = result;
                t.io_failure = io_failure && result == task::state::failed;
                if (!message.empty()) t.message = message;
                --running_;
                if (result == task::state::done && t.type == task::kind::point) {
                    std::lock_guard le(observer_mu_);
                    observer_->finished(t);
                }
                if (result == task::state::failed) {
                    std::lock_guard le(observer_mu_);
                    observer_->failed(t);
                }
            }
            cv_.notify_all();
            cv_main_.notify_all();
        }
    }

    [[nodiscard]] std::filesystem::path column_dir(const task& c) const { return out_ / "columns" / c.id; }

    // The column, built (or continued from its checkpoint) up to the held, settled state;
    // an existing settled.bin is checked by loading it.
    task::state run_column(task& t) {
        namespace fs = std::filesystem;
        const fs::path dir = column_dir(t), settled = dir / "settled.bin", ckpt = dir / "checkpoint.bin";
        dem::silo_config c = t.cfg;
        c.out_dir = dir.string();
        c.hold_settled = true;
        c.checkpoint_wall_every = o_.checkpoint_wall;
        std::error_code ec;
        if (fs::exists(settled, ec)) {
            try {
                (void)dem::silo_simulation::restart(settled.string(), c);
                t.message = "verified";
                return task::state::done;
            } catch (const std::exception& e) {
                note(t.id + ": the settled column is not usable (" + e.what() + "); building it again");
                fs::remove_all(dir, ec);
            }
        }
        std::optional<dem::silo_simulation> sim;
        if (fs::exists(ckpt, ec)) {
            try {
                sim.emplace(dem::silo_simulation::restart(ckpt.string(), c));
                t.partial = true;
            } catch (const std::exception& e) {
                note(t.id + ": its checkpoint is not usable (" + e.what() + "); starting it again");
                sim.reset();
            }
            if (sim && sim->saved_threads() > 0 && sim->saved_threads() != dem::openmp_team(c.threads)) {
                note(t.id + ": its checkpoint ran on " + std::to_string(sim->saved_threads()) + " thread(s), this run has " +
                     std::to_string(dem::openmp_team(c.threads)) + "; starting it again");
                sim.reset();
                t.partial = false;
            }
        }
        if (!sim) {
            fs::remove_all(dir, ec);
            fs::create_directories(dir);
            sim.emplace(c);
        }
        stop_forwarder stop(*observer_);
        sim->set_observer(&stop);
        const auto r = sim->run();
        if (r.outcome == "interrupted") return task::state::pending;
        if (r.outcome != "settled") throw std::runtime_error("the column ended as " + r.outcome + ", not settled");
        sim.reset();
        fs::rename(ckpt, settled);
        t.message = "built";
        return task::state::done;
    }

    task::state run_point(task& t) {
        namespace fs = std::filesystem;
        const auto& col = tasks_[t.column];
        const fs::path work = out_ / "work" / t.id, ckpt = work / "checkpoint.bin";
        dem::silo_config c = t.cfg;
        c.out_dir = work.string();
        c.checkpoint_wall_every = o_.checkpoint_wall;
        std::error_code ec;
        std::optional<dem::silo_simulation> sim;
        bool resumed = false;
        if (fs::exists(ckpt, ec)) {
            try {
                sim.emplace(dem::silo_simulation::restart(ckpt.string(), c));
                resumed = true;
                t.partial = true;
            } catch (const std::exception& e) {
                note(t.id + ": its checkpoint is not usable (" + e.what() + "); starting it again from the column");
                sim.reset();
            }
            // Its trajectory depends on the thread count: a piece on another would match no run.
            if (sim && sim->saved_threads() > 0 && sim->saved_threads() != dem::openmp_team(c.threads)) {
                note(t.id + ": its checkpoint ran on " + std::to_string(sim->saved_threads()) + " thread(s), this run has " +
                     std::to_string(dem::openmp_team(c.threads)) + "; starting it again from the column");
                sim.reset();
                resumed = false;
                t.partial = false;
            }
        }
        if (!sim) {
            fs::remove_all(work, ec);
            fs::create_directories(work);
            for (const char* f : {"series.csv", "wall_profile.csv", "discharged.csv"})
                fs::copy_file(column_dir(col) / f, work / f, fs::copy_options::overwrite_existing);
            sim.emplace(dem::silo_simulation::from_settled((column_dir(col) / "settled.bin").string(), c));
        }
        const auto t0 = std::chrono::steady_clock::now();
        stop_forwarder stop(*observer_);
        sim->set_observer(&stop);
        const auto r = sim->run();
        if (r.outcome == "interrupted") return task::state::pending;
        sim.reset(); // closes the files
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::size_t rows = 0;
        const std::string csv = compact_series(work / "series.csv", r.t_unplug, o_.max_rows, rows);
        const auto j = point_json(t.id, file_.geometries[t.geometry].name, t.cfg, t.seed, t.scene_key, r, wall, resumed, col.wall,
                                  rows, csv);
        write_point(out_, t.id, csv, j);
        fs::remove_all(work, ec);
        t.message = r.outcome;
        return task::state::done;
    }

    // The counts and the ETA. Finished tasks: those of this run, and the points an earlier
    // run finished in one piece (their JSON's wall time), so that a study resumed in pieces
    // has an ETA from its first call. A task that went on from a checkpoint gives no rate
    // (its wall time is only its last piece's). A running task is credited with the wall
    // time it has run so far.
    void progress(bool final) {
        study_progress p;
        double rate[2] = {0, 0}, weight_done[2] = {0, 0}, left[2] = {0, 0}, ran[2] = {0, 0};
        std::size_t done = 0;
        const auto now = std::chrono::steady_clock::now();
        {
            std::lock_guard lk(mu_);
            for (const auto& t : tasks_) {
                const int k = t.type == task::kind::column ? 0 : 1;
                if (k == 1) ++p.points;
                if (t.st == task::state::skipped) {
                    if (k == 1) ++p.earlier;
                    if (t.earlier_wall > 0) { rate[k] += t.earlier_wall; weight_done[k] += t.weight; }
                    continue;
                }
                if (t.st == task::state::done) {
                    if (k == 1) ++done;
                    if (t.message != "verified" && !t.partial) { rate[k] += t.wall; weight_done[k] += t.weight; }
                } else if (t.st == task::state::failed) {
                    if (k == 1) ++p.failed;
                } else {
                    left[k] += t.weight;
                    if (t.st == task::state::running) {
                        ran[k] += std::chrono::duration<double>(now - t.started).count();
                        if (k == 1) ++p.running;
                    }
                }
            }
        }
        double eta = 0;
        bool known = true;
        for (int k = 0; k < 2; ++k) {
            const double r = weight_done[k] > 0 ? rate[k] / weight_done[k]
                                                : (weight_done[1 - k] > 0 ? rate[1 - k] / weight_done[1 - k] : -1);
            if (left[k] > 0 && r < 0) known = false;
            if (left[k] > 0 && r >= 0) eta += std::max(r * left[k] - ran[k], 0.0);
        }
        p.finished = done + p.earlier;
        p.eta = known ? eta / o_.jobs : std::numeric_limits<double>::quiet_NaN();
        p.elapsed = std::chrono::duration<double>(now - start_).count();
        std::lock_guard le(observer_mu_);
        observer_->progress(p, final);
    }
};

}  // namespace grandis::study
