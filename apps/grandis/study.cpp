// `grandis study`: a sweep of DEM discharges given by a study file (docs/validation.md,
// "Study"), run with the paper's protocol shared per geometry: one filled, settled column
// per (geometry, seed), held before the piston and continued with every piston mass
// (silo_simulation::from_settled). Resumable: every finished point is written atomically
// into the output folder (a compact CSV and a JSON that seals it); a rerun skips them, a
// damaged or stale one is run again, and an interrupted point or column continues from its
// last checkpoint (written every --checkpoint-wall seconds of wall time). Points run in
// --jobs worker threads, each point on --threads threads. A point's or column's
// checkpoint saved on another thread count is started again (its trajectory depends on
// the count); a point records the threads that ran it.
//
// Exit status: 0 all points finished, 1 some failed (named on stderr), 2 bad input
// (the study file's line and field named, nothing on stdout), 3 some failed because a
// file could not be written (a full disk; the others as for 1), 128 + signal when
// stopped by SIGINT/SIGTERM (every running point saved; rerun the same command to go on).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <optional>
#include <thread>

#include <grandis/study/scheduler.hpp>

#include "cli.hpp"
#include "../program_support.hpp"

namespace {

using namespace grandis;
namespace fs = std::filesystem;

// Set by the signal handler, read by the worker threads: a lock-free atomic (safe in a
// handler, and no data race between the threads).
std::atomic<int> study_stop{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void study_signal(int signo) { study_stop.store(signo); }

std::string clock_text(double s) {
    if (!(s >= 0) || !std::isfinite(s)) return "?";
    const long t = std::lround(s);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    return buf;
}

// The study's lines on stderr: the progress (one line redrawn on a terminal), each point
// finished or failed, and what the run does about the folder; a signal stops the run.
class printing_observer final : public study::study_observer {
public:
    explicit printing_observer(bool tty) : tty_(tty) {}
    int stop_requested() override { return study_stop.load(); }
    void progress(const study::study_progress& p, bool final) override {
        std::ostringstream os;
        os << "grandis study: " << p.finished << "/" << p.points << " points finished (" << p.earlier << " earlier), " << p.running
           << " running, " << p.failed << " failed; elapsed " << clock_text(p.elapsed) << ", ETA " << clock_text(p.eta);
        if (tty_) std::cerr << "\r\033[K" << os.str() << (final ? "\n" : "") << std::flush;
        else std::cerr << os.str() << "\n";
    }
    void finished(const study::task& t) override {
        if (tty_) std::cerr << "\r\033[K";
        std::cerr << "grandis study: finished " << t.id << " (" << t.message << ", " << clock_text(t.wall) << ")\n";
    }
    void failed(const study::task& t) override { std::cerr << "grandis study: " << t.id << " failed: " << t.message << "\n"; }
    void note(const std::string& s) override { std::cerr << "grandis study: " << s << "\n"; }

private:
    bool tty_;
};

int run_study(int argc, char** argv) {
    return cli::guarded("grandis study", [&]() -> int {
        std::string file, out;
        int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency())), threads = 1;
        double ckpt_wall = 180, progress_every = 60;
        int max_rows = 5000;
        bool json = false, plan = false;
        cli::options o("grandis study",
                       "A sweep of DEM silo discharges given by a study file (docs/validation.md, \"Study\"): one settled\n"
                       "column per (geometry, seed), shared by every piston mass; resumable (rerun to continue).");
        o.add("file", file, "FILE", "the study file");
        o.add("out", out, "DIR", "the study's folder: points/ (results), columns/, work/ (checkpoints)");
        o.add("jobs", jobs, "count", "worker threads, each running one point at a time");
        o.add("threads", threads, "count", "OpenMP threads of each point");
        o.add("checkpoint-wall", ckpt_wall, "s", "wall time between checkpoints of a running column or point");
        o.add("progress-every", progress_every, "s", "wall time between progress lines when stderr is not a terminal");
        o.add("max-rows", max_rows, "count", "rows of a point's CSV at most (blocks of rows averaged beyond)");
        o.add_switch("plan", plan, "check the study file, list the points and what is finished, run nothing (creates and removes nothing)");
        o.add_switch("json", json, "print the summary as one JSON object");
        if (!o.parse(argc, argv)) return 0;
        if (file.empty()) throw cli::usage_error("flag --file: no study file given");
        if (out.empty()) throw cli::usage_error("flag --out: no output folder given");
        if (jobs < 1 || jobs > 256) throw cli::usage_error("flag --jobs: " + std::to_string(jobs) + " is invalid: valid range is [1, 256]");
        if (threads < 1 || threads > 1024)
            throw cli::usage_error("flag --threads: " + std::to_string(threads) + " is invalid: valid range is [1, 1024]");
        if (!(ckpt_wall > 0)) throw cli::usage_error("flag --checkpoint-wall: " + cli::options::format(ckpt_wall) + " is invalid: valid range is (0, inf) s");
        if (!(progress_every > 0)) throw cli::usage_error("flag --progress-every: " + cli::options::format(progress_every) + " is invalid: valid range is (0, inf) s");
        if (max_rows < 10) throw cli::usage_error("flag --max-rows: " + std::to_string(max_rows) + " is invalid: valid range is [10, 2^31)");

        study::study_options so;
        so.jobs = jobs;
        so.threads = threads;
        so.checkpoint_wall = ckpt_wall;
        so.max_rows = static_cast<std::size_t>(max_rows);
        const bool tty = isatty(2) != 0;
        so.poll = tty ? 0.5 : 0.2;
        so.progress_every = tty ? 0 : progress_every;
        std::optional<study::study_run> run;
        try {
            run.emplace(study::parse_study_file(file), fs::path(out), so);
        } catch (const study::study_file_error& e) {
            throw cli::usage_error(e.unreadable() ? "flag --file: " + std::string(e.what()) : std::string(e.what()));
        }
        // --plan only reads: it creates no folder and no lock, and removes nothing.
        if (plan) {
            std::size_t points = 0, finished = 0;
            for (const auto& p : run->plan()) {
                ++points;
                finished += p.finished;
                std::cout << p.id << (p.finished ? " finished" : " to run")
                          << (!p.again.empty() ? " (again: " + p.again + ")" : std::string()) << "\n";
            }
            std::cout << points << " points, " << finished << " finished, " << points - finished << " to run\n";
            return 0;
        }
        const fs::path dir = cli::prepare_output_folder(out);
        printing_observer observer(tty);
        study::study_summary r;
        cli::install_stop_signals(study_signal);
        try {
            r = run->run(observer);
        } catch (const study::study_busy& e) {
            throw cli::usage_error("flag --out: " + std::string(e.what()));
        }
        if (r.stop_signal != 0) {
            std::cerr << "grandis study: stopped by signal " << r.stop_signal << "; " << r.ran << " points finished in this run, "
                      << r.left << " left (saved); rerun the same command to go on\n";
            return 128 + r.stop_signal;
        }
        if (json) {
            cli::json_object j;
            j.add("points", static_cast<long long>(r.points))
                .add("ran", static_cast<long long>(r.ran))
                .add("skipped", static_cast<long long>(r.skipped))
                .add("rerun_damaged", static_cast<long long>(r.rerun_damaged))
                .add("failed", static_cast<long long>(r.failed))
                .add("columns_built", static_cast<long long>(r.columns_built))
                .add("jobs", jobs)
                .add("threads", threads)
                .add("wall_time_s", r.wall_time);
            std::cout << j.str() << "\n";
        } else {
            std::cout << "points                     " << r.points << "\n"
                      << "ran                        " << r.ran << "\n"
                      << "skipped (finished before)  " << r.skipped << "\n"
                      << "run again (damaged/stale)  " << r.rerun_damaged << "\n"
                      << "failed                     " << r.failed << "\n"
                      << "columns built              " << r.columns_built << "\n"
                      << "wall time                  " << r.wall_time << " s on " << jobs << " worker(s) x " << threads
                      << " thread(s)\n"
                      << "results                    " << (dir / "points").string() << "\n";
        }
        return r.io_failed > 0 ? cli::exit_io_error : r.failed > 0 ? 1 : 0;
    });
}

grandis::cli::registrar reg{{"study", "a resumable sweep of DEM discharges from a study file (shared settled columns)", &run_study}};

} // namespace
