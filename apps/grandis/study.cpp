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
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <grandis/dem/dem.hpp>

#include "cli.hpp"
#include <grandis/core/csv.hpp>

#include "point_files.hpp"
#include "../program_support.hpp"

namespace {

using namespace grandis;
using cli::csv_matches;
using cli::hex64;
using cli::json_string;
using cli::read_file;
using cli::seal;
using cli::sealed_body;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------
// The study file.

struct study_error : cli::usage_error {
    using cli::usage_error::usage_error;
};

struct geometry_spec {
    std::string name;
    int line{0};                       ///< of the geometry line
    dem::silo_config cfg;              ///< the scene without piston
    std::vector<std::uint64_t> seeds;
    std::vector<double> masses;        ///< kg
    std::vector<double> pressures;     ///< Pa as given (NaN: given as a mass)
    std::vector<int> mass_lines;
    int seeds_line{0};
};

std::string shortest(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

// A token of the study file as an error message echoes it: at most 60 characters.
std::string shown(const std::string& token) { return token.size() <= 60 ? token : token.substr(0, 57) + "..."; }

std::string label(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

class study_parser {
public:
    explicit study_parser(std::string file) : file_(std::move(file)) {}

    std::vector<geometry_spec> parse() {
        std::ifstream in(file_);
        if (!in) throw cli::usage_error("flag --file: cannot read the study file '" + file_ + "'");
        std::string raw;
        geometry_spec defaults;
        defaults.cfg.progress = false;
        defaults.seeds = {1, 2, 3};
        std::vector<geometry_spec> out;
        while (std::getline(in, raw)) {
            ++line_;
            if (const auto hash = raw.find('#'); hash != std::string::npos) raw.erase(hash);
            std::istringstream ws(raw);
            std::vector<std::string> tok;
            for (std::string t; ws >> t;) tok.push_back(t);
            if (tok.empty()) continue;
            const std::string& kw = tok[0];
            line_keys_.clear();
            if (kw == "defaults") {
                for (std::size_t k = 1; k < tok.size(); ++k) field(defaults, tok[k]);
            } else if (kw == "geometry") {
                if (tok.size() < 2 || tok[1].find('=') != std::string::npos)
                    fail("'geometry' needs a name first (letters, digits, '_', '-', '.')");
                geometry_spec g = defaults;
                g.name = tok[1];
                g.line = line_;
                g.masses.clear();
                g.pressures.clear();
                g.mass_lines.clear();
                for (char ch : g.name)
                    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
                        fail("geometry name '" + shown(g.name) + "': only letters, digits, '_', '-', '.'");
                for (const auto& o : out)
                    if (o.name == g.name)
                        fail("geometry name '" + shown(g.name) + "' is already used on line " + std::to_string(o.line));
                for (std::size_t k = 2; k < tok.size(); ++k) field(g, tok[k]);
                out.push_back(std::move(g));
            } else if (kw == "pressures" || kw == "masses") {
                if (out.empty()) fail("'" + kw + "' before the first 'geometry' line");
                if (tok.size() < 2) fail("'" + kw + "' lists no value");
                auto& g = out.back();
                const bool p = kw == "pressures";
                for (std::size_t k = 1; k < tok.size(); ++k) {
                    const double v = number(kw, tok[k]);
                    if (!(v >= 0)) range(kw, v, p ? "[0, inf) Pa (0: free discharge)" : "[0, inf) kg (0: free discharge)");
                    const double As = std::numbers::pi / 4 * g.cfg.physics.silo.silo_diameter * g.cfg.physics.silo.silo_diameter;
                    const double m = p ? v * As / g.cfg.physics.gravity : v; // P = M_p g / A_s
                    for (std::size_t j = 0; j < g.masses.size(); ++j)
                        if (label(g.masses[j]) == label(m))
                            fail(kw + " " + shown(tok[k]) + ": the piston mass " + label(m) + " kg of geometry '" + g.name +
                                 "' is already listed on line " + std::to_string(g.mass_lines[j]));
                    g.masses.push_back(m);
                    g.pressures.push_back(p ? v : std::numeric_limits<double>::quiet_NaN());
                    g.mass_lines.push_back(line_);
                }
            } else {
                fail("unknown keyword '" + shown(kw) + "' (one of defaults, geometry, pressures, masses)");
            }
        }
        if (out.empty()) throw study_error(file_ + ": no 'geometry' line: the study has no point");
        for (const auto& g : out)
            if (g.masses.empty())
                throw study_error(where(g.line) + "geometry '" + shown(g.name) + "' has no 'pressures' or 'masses' line");
        return out;
    }

    [[nodiscard]] std::string where(int line) const { return file_ + ":" + std::to_string(line) + ": "; }

private:
    std::string file_;
    int line_{0};
    std::vector<std::string> line_keys_;  ///< the fields given on the current line

    [[noreturn]] void fail(const std::string& what) const { throw study_error(where(line_) + what); }
    [[noreturn]] void range(const std::string& key, double v, const std::string& valid) const {
        fail("field " + key + " = " + cli::options::format(v) + " is invalid: valid range is " + valid);
    }

    double number(const std::string& key, const std::string& text) const {
        double v = 0;
        const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
            fail("field " + shown(key) + " = '" + shown(text) + "' is not a finite number");
        return v;
    }

    void field(geometry_spec& g, const std::string& tok) {
        const auto eq = tok.find('=');
        if (eq == std::string::npos || eq == 0) fail("'" + shown(tok) + "' is not key=value");
        const std::string key = tok.substr(0, eq), text = tok.substr(eq + 1);
        // a field twice on one line: which one is meant? (a geometry line may override the defaults' field)
        if (std::find(line_keys_.begin(), line_keys_.end(), key) != line_keys_.end())
            fail("field " + shown(key) + " is given twice on this line (" + shown(key) + "=" + shown(text) + " again)");
        line_keys_.push_back(key);
        auto& c = g.cfg;
        auto& gr = c.physics.grains;
        if (key == "seeds") {
            g.seeds.clear();
            std::size_t b = 0;
            for (;;) {
                const std::size_t e = std::min(text.find(',', b), text.size());
                const std::string item = text.substr(b, e - b);
                std::uint64_t s = 0;
                const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), s);
                if (item.empty() || ec != std::errc() || ptr != item.data() + item.size())
                    fail("field seeds: '" + shown(item) + "' in '" + shown(text) +
                         "' is not a non-negative integer: valid range is [0, 2^64 - 1], as grandis dem --seed");
                if (std::find(g.seeds.begin(), g.seeds.end(), s) != g.seeds.end())
                    fail("field seeds: seed " + shown(item) + " is listed twice");
                g.seeds.push_back(s);
                if (e == text.size()) break;
                b = e + 1;
            }
            g.seeds_line = line_;
            return;
        }
        if (key == "energy_balance") { // the trajectory is the same either way: not part of the scene key
            if (text == "on") g.cfg.energy_balance = true;
            else if (text == "off") g.cfg.energy_balance = false;
            else fail("field energy_balance = '" + shown(text) + "' is invalid: valid values are on, off");
            return;
        }
        static const char* const known[] = {"Ds", "Do", "d", "rho", "grains", "Y", "nu", "e", "mu", "mu_wall",
                                            "polydispersity", "dt", "t_max", "sample_interval", "ke_threshold",
                                            "stall_time", "settle_max_time", "load_overlap_fraction",
                                            "piston_end_height"};
        if (std::find(std::begin(known), std::end(known), key) == std::end(known))
            fail("unknown field '" + shown(key) +
                 "' (Ds, Do, d, rho, grains, seeds, Y, nu, e, mu, mu_wall, polydispersity, dt, t_max, sample_interval, "
                 "ke_threshold, stall_time, settle_max_time, load_overlap_fraction, piston_end_height, energy_balance)");
        const double v = number(key, text);
        auto positive = [&](double& target, const char* unit) {
            if (!(v > 0)) range(key, v, std::string("(0, inf) ") + unit);
            target = v;
        };
        auto non_negative = [&](double& target, const char* unit, const char* zero) {
            if (!(v >= 0)) range(key, v, std::string("[0, inf) ") + unit + zero);
            target = v;
        };
        if (key == "Ds") positive(c.physics.silo.silo_diameter, "m");
        else if (key == "Do") positive(c.physics.silo.orifice_diameter, "m");
        else if (key == "d") positive(gr.diameter, "m");
        else if (key == "rho") positive(gr.material_density, "kg/m^3");
        else if (key == "Y") positive(gr.young_modulus, "Pa");
        else if (key == "nu") gr.poisson_ratio = v;
        else if (key == "e") gr.restitution = v;
        else if (key == "mu") gr.friction = v;
        else if (key == "mu_wall") gr.wall_friction = v;
        else if (key == "polydispersity") c.polydispersity = v;
        else if (key == "dt") non_negative(c.dt, "s", " (0: the recommended step of the heaviest piston)");
        else if (key == "t_max") non_negative(c.t_max, "s", " (0: until emptied or clogged, at most 600 s)");
        else if (key == "sample_interval") positive(c.sample_interval, "s");
        else if (key == "ke_threshold") positive(c.ke_threshold, "J");
        else if (key == "stall_time") positive(c.stall_time, "s");
        else if (key == "settle_max_time") positive(c.settle_max_time, "s");
        else if (key == "load_overlap_fraction") positive(c.load_overlap_fraction, "(fraction of d)");
        else if (key == "piston_end_height") non_negative(c.piston_end_height, "m", " (0: off)");
        else if (key == "grains") {
            if (!(v >= 1 && v <= 5e7 && v == std::floor(v))) range(key, v, "integers in [1, 5e7]");
            c.grains = static_cast<std::size_t>(v);
        }
    }
};

// The study file's field for a kernel parameter.
std::string study_field(const std::string& parameter) {
    static const std::map<std::string, std::string> fields = {
        {"silo_diameter", "Ds"},      {"orifice_diameter", "Do"},  {"grain_diameter", "d"},
        {"material_density", "rho"},  {"young_modulus", "Y"},      {"poisson_ratio", "nu"},
        {"restitution", "e"},         {"friction", "mu"},          {"wall_friction", "mu_wall"},
        {"piston_mass", "piston mass (from pressures/masses)"},    {"load_overlap_fraction", "load_overlap_fraction"}};
    const auto it = fields.find(parameter);
    return it != fields.end() ? it->second : parameter;
}

// ---------------------------------------------------------------------------------------
// Tasks: one column per (geometry, seed), one point per (geometry, seed, piston mass).

struct task {
    enum class kind { column, point } type;
    std::size_t geometry{0};
    std::uint64_t seed{0};
    double mass{0}, pressure{0};
    std::string id;                    ///< file name stem
    std::size_t column{0};             ///< a point's column task
    dem::silo_config cfg;              ///< the run's configuration (out_dir set by the runner)
    std::string scene_key;             ///< every scene value, to detect a changed study file
    enum class state { pending, running, done, failed, skipped } st{state::pending};
    double weight{0};                  ///< for the ETA: grains
    double wall{0};                    ///< s of wall time in this run of the program
    double earlier_wall{-1};           ///< a point finished earlier: its run's wall time (s); -1 unknown or resumed
    bool partial{false};               ///< went on from a checkpoint: its wall time is only the last piece's
    std::chrono::steady_clock::time_point started{}; ///< when this run of the program started it
    std::string message;
    bool io_failure{false};            ///< failed because a file could not be written
};

std::string scene_key(dem::silo_config c) {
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



// Writes `text` to `path` atomically and durably (core/files.hpp); a failure is an
// io_error naming the file.
void write_atomic(const fs::path& path, const std::string& text) { write_durably(path.string(), {text}); }



// Whether a finished point's files are intact and of this scene; why not in `why`.
bool point_intact(const fs::path& json_path, const fs::path& csv_path, const task& t, std::string& why) {
    std::error_code ec;
    if (!fs::exists(json_path, ec)) { why.clear(); return false; }
    const std::string json = read_file(json_path);
    const auto cp = json.rfind(", \"check\": \"");
    if (cp == std::string::npos || json.size() < cp + 30) { why = "its JSON is incomplete"; return false; }
    const auto sealed = sealed_body(json);
    if (!sealed) { why = "its JSON does not match its check (damaged)"; return false; }
    const std::string& body = *sealed;
    if (json_string(body, "id") != t.id) { why = "its JSON names another point"; return false; }
    if (json_string(body, "scene_key") != t.scene_key) { why = "the study file changed its scene"; return false; }
    if (!csv_matches(body, read_file(csv_path))) {
        why = "its CSV is missing or damaged";
        return false;
    }
    return true;
}

// The wall time (s) the run that finished a point spent on it, for the ETA of a later run:
// -1 where it is unknown, or partial (a point resumed from a checkpoint: that run saw only
// its last piece).
double earlier_wall_time(const fs::path& json_path) {
    const std::string json = read_file(json_path);
    if (json.find("\"resumed\": false") == std::string::npos) return -1;
    const auto numbers = cli::json_numbers(json);
    const auto it = numbers.find("wall_time_s");
    return it != numbers.end() && it->second > 0 ? it->second : -1;
}

// The discharge rows of series.csv reduced to what the fits and figures read: time from
// unplugging, the state columns (the block's last value) and the rate columns (the
// block's mean: equal sample spans, so a block mean of Q is the block's discharged mass
// over its span) in blocks of k rows, k the smallest that keeps at most max_rows rows.
std::string compact_series(const fs::path& series, double t_unplug, std::size_t max_rows, std::size_t& rows_out) {
    const csv_table table = csv_read(series.string());
    if (table.header.empty()) throw std::runtime_error("cannot read " + series.string());
    auto col = [&](const std::string& n) {
        const auto c = table.column(n);
        if (!c) throw std::runtime_error(series.string() + " has no column " + n);
        return *c;
    };
    struct out_col { const char* name; bool rate; };
    static const out_col cols[] = {
        {"M_kg", false}, {"discharged_mass_kg", false}, {"Q_kg_per_s", true}, {"Q_smooth_kg_per_s", true},
        {"base_pressure_Pa", true}, {"wall_pressure_mean_Pa", true}, {"piston_z_m", false},
        {"piston_v_m_per_s", true}, {"W_g_W", true}, {"W_p_W", true}, {"W_out_W", true}, {"W_d_W", true},
        {"dK_dt_W", true}, {"dE_el_dt_W", true}, {"K_in_J", false}, {"E_el_J", false}};
    std::vector<std::size_t> idx;
    for (const auto& c : cols) idx.push_back(col(c.name));
    const std::size_t t_col = col("t_s"), phase_col = col("phase");
    std::vector<std::vector<double>> rows;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& f = table.rows[r];
        const std::string where = series.string() + ":" + std::to_string(table.lines[r]);
        if (f.size() != table.header.size())
            throw std::runtime_error(where + ": a row of " + std::to_string(f.size()) + " fields");
        if (f[phase_col] != "discharging") continue;
        auto value = [&](std::size_t c) {
            const auto v = csv_number(f[c], true);  // the energy columns are nan without the tally
            if (!v) throw std::runtime_error(where + ": " + table.header[c] + " = '" + f[c] + "' is not a number");
            return *v;
        };
        std::vector<double> row{value(t_col) - t_unplug};
        for (auto k : idx) row.push_back(value(k));
        rows.push_back(std::move(row));
    }
    const std::size_t k = std::max<std::size_t>(1, (rows.size() + max_rows - 1) / max_rows);
    std::ostringstream os;
    os.precision(10);
    os << "t_s";
    for (const auto& c : cols) os << ',' << c.name;
    os << '\n';
    rows_out = 0;
    for (std::size_t b = 0; b < rows.size(); b += k) {
        const std::size_t e = std::min(rows.size(), b + k);
        os << rows[e - 1][0];
        for (std::size_t j = 0; j < std::size(cols); ++j) {
            double v = rows[e - 1][j + 1];
            if (cols[j].rate) {
                v = 0;
                for (std::size_t i = b; i < e; ++i) v += rows[i][j + 1];
                v /= static_cast<double>(e - b);
            }
            os << ',' << v;
        }
        os << '\n';
        ++rows_out;
    }
    return os.str();
}

// ---------------------------------------------------------------------------------------
// The runner.

// Set by the signal handler, read by the worker threads: a lock-free atomic (safe in a
// handler, and no data race between the threads).
std::atomic<int> study_stop{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void study_signal(int signo) { study_stop.store(signo); }

// Every point's run stops (with its checkpoint) once a signal asked the study to stop.
class study_observer final : public dem::run_observer {
public:
    int stop_requested() override { return study_stop.load(); }
};

std::string clock_text(double s) {
    if (!(s >= 0) || !std::isfinite(s)) return "?";
    const long t = std::lround(s);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    return buf;
}

class runner {
public:
    runner(std::vector<geometry_spec> g, std::vector<task> t, fs::path out, int jobs, double ckpt_wall, double progress_every,
           std::size_t max_rows)
        : geoms_(std::move(g)), tasks_(std::move(t)), out_(std::move(out)), jobs_(jobs), ckpt_wall_(ckpt_wall),
          progress_every_(progress_every), max_rows_(max_rows) {}

    std::vector<task>& tasks() { return tasks_; }

    void run() {
        start_ = std::chrono::steady_clock::now();
        std::vector<std::thread> workers;
        for (int k = 0; k < jobs_; ++k) workers.emplace_back([this] { work(); });
        const bool tty = isatty(2) != 0;
        auto last = start_;
        for (;;) {
            {
                std::unique_lock lk(mu_);
                cv_main_.wait_for(lk, std::chrono::milliseconds(tty ? 500 : 200));
                if (finished_workers_ == jobs_) break;
            }
            const auto now = std::chrono::steady_clock::now();
            if (tty || std::chrono::duration<double>(now - last).count() >= progress_every_) {
                progress(tty, false);
                last = now;
            }
        }
        for (auto& w : workers) w.join();
        progress(tty, true);
    }

private:
    std::vector<geometry_spec> geoms_;
    std::vector<task> tasks_;
    fs::path out_;
    int jobs_;
    double ckpt_wall_, progress_every_;
    std::size_t max_rows_;
    std::mutex mu_, err_mu_;
    std::condition_variable cv_, cv_main_;
    int running_{0}, finished_workers_{0};
    std::chrono::steady_clock::time_point start_;

    [[nodiscard]] bool ready(const task& t) const {
        return t.type == task::kind::column || tasks_[t.column].st == task::state::done;
    }

    void work() {
        for (;;) {
            std::size_t pick = tasks_.size();
            {
                std::unique_lock lk(mu_);
                for (;;) {
                    if (study_stop.load() != 0) break;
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
            } catch (const fs::filesystem_error& e) {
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
                if (result == task::state::done && t.type == task::kind::point) report(t);
                if (result == task::state::failed) {
                    std::lock_guard le(err_mu_);
                    std::cerr << "grandis study: " << t.id << " failed: " << t.message << "\n";
                }
            }
            cv_.notify_all();
            cv_main_.notify_all();
        }
    }

    void report(const task& t) {
        std::lock_guard le(err_mu_);
        if (isatty(2)) std::cerr << "\r\033[K";
        std::cerr << "grandis study: finished " << t.id << " (" << t.message << ", " << clock_text(t.wall) << ")\n";
    }

    fs::path column_dir(const task& c) const { return out_ / "columns" / c.id; }

    // The column, built (or continued from its checkpoint) up to the held, settled state;
    // an existing settled.bin is checked by loading it.
    task::state run_column(task& t) {
        const fs::path dir = column_dir(t), settled = dir / "settled.bin", ckpt = dir / "checkpoint.bin";
        dem::silo_config c = t.cfg;
        c.out_dir = dir.string();
        c.hold_settled = true;
        c.checkpoint_wall_every = ckpt_wall_;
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
        study_observer observer;
        sim->set_observer(&observer);
        const auto r = sim->run();
        if (r.outcome == "interrupted") return task::state::pending;
        if (r.outcome != "settled") throw std::runtime_error("the column ended as " + r.outcome + ", not settled");
        sim.reset();
        fs::rename(ckpt, settled);
        t.message = "built";
        return task::state::done;
    }

    task::state run_point(task& t) {
        const auto& col = tasks_[t.column];
        const fs::path work = out_ / "work" / t.id, ckpt = work / "checkpoint.bin";
        dem::silo_config c = t.cfg;
        c.out_dir = work.string();
        c.checkpoint_wall_every = ckpt_wall_;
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
        study_observer observer;
        sim->set_observer(&observer);
        const auto r = sim->run();
        if (r.outcome == "interrupted") return task::state::pending;
        sim.reset(); // closes the files
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::size_t rows = 0;
        const std::string csv = compact_series(work / "series.csv", r.t_unplug, max_rows_, rows);
        const auto& g = geoms_[t.geometry];
        const auto& ph = t.cfg.physics;
        cli::json_object scene;
        scene.add("Ds_m", ph.silo.silo_diameter)
            .add("Do_m", ph.silo.orifice_diameter)
            .add("d_m", ph.grains.diameter)
            .add("rho_kg_per_m3", ph.grains.material_density)
            .add("Mp_kg", ph.piston_mass)
            .add("P_Pa", ph.piston_mass * ph.gravity / (std::numbers::pi / 4 * ph.silo.silo_diameter * ph.silo.silo_diameter))
            .add("grains", static_cast<long long>(t.cfg.grains))
            .raw("seed", std::to_string(t.seed)) // [0, 2^64 - 1]: not a long long
            .add("dt_s", t.cfg.dt)
            .add("t_max_s", t.cfg.t_max)
            .add("piston_end_height_m", t.cfg.piston_end_height)
            .add("Y_Pa", ph.grains.young_modulus)
            .add("nu", ph.grains.poisson_ratio)
            .add("e", ph.grains.restitution)
            .add("mu", ph.grains.friction)
            .add("mu_wall", ph.grains.wall_friction)
            .add("polydispersity", t.cfg.polydispersity)
            .add("g_m_per_s2", ph.gravity);
        cli::json_object j;
        j.add("format", "grandis-study-point 1")
            .add("id", t.id)
            .add("geometry", g.name)
            .add("scene", scene)
            .add("scene_key", t.scene_key)
            .add("outcome", r.outcome);
        if (!r.end_note.empty()) j.add("end_note", r.end_note);
        j.add("settled", r.settled)
            .add("grains", static_cast<long long>(r.grains))
            .add("discharged_grains", static_cast<long long>(r.discharged_grains))
            .add("remaining_grains", static_cast<long long>(r.remaining_grains))
            .add("discharged_mass_kg", r.discharged_mass)
            .add("discharge_time_s", r.discharge_time)
            .add("Q_mean_kg_per_s", r.Q_mean)
            .add("bulk_density_kg_per_m3", r.bulk_density_measured ? r.bulk_density : std::numeric_limits<double>::quiet_NaN())
            .add("base_pressure_static_Pa", r.base_pressure_static)
            .add("base_pressure_piston_Pa", r.base_pressure_piston)
            .add("t_unplug_s", r.t_unplug)
            .add("wall_time_s", wall)
            .add("threads", static_cast<long long>(r.threads)) // that ran the last piece: wall time x threads is its cores' time
            .add("resumed", resumed)
            .add("energy_balance", r.energy_balance)
            .add("column_wall_time_s", col.wall)
            .add("rows", static_cast<long long>(rows))
            .add("csv", t.id + ".csv")
            .add("csv_fnv1a64", hex64(dem::fnv1a64(csv.data(), csv.size())));
        const fs::path points = out_ / "points";
        fs::create_directories(points);
        write_atomic(points / (t.id + ".csv"), csv);
        write_atomic(points / (t.id + ".json"), seal(j.str())); // last: the point is finished once this exists
        fs::remove_all(work, ec);
        t.message = r.outcome;
        return task::state::done;
    }

    void note(const std::string& s) {
        std::lock_guard le(err_mu_);
        std::cerr << "grandis study: " << s << "\n";
    }

    // One line: points finished / to run, running, failed, elapsed, ETA. The ETA scales the
    // wall time per grain of the tasks finished (columns and points apart) to the tasks left,
    // over the workers. Finished tasks: those of this run of the program, and the points an
    // earlier run finished in one piece (their JSON's wall time), so that a study resumed in
    // pieces has an ETA from its first line. A task that went on from a checkpoint gives no
    // rate (its wall time is only its last piece's). A running task is credited with the
    // wall time it has run so far.
    void progress(bool tty, bool final) {
        std::size_t points = 0, done = 0, skipped = 0, failed = 0, running = 0;
        double rate[2] = {0, 0}, weight_done[2] = {0, 0}, left[2] = {0, 0}, ran[2] = {0, 0};
        const auto now = std::chrono::steady_clock::now();
        {
            std::lock_guard lk(mu_);
            for (const auto& t : tasks_) {
                const int k = t.type == task::kind::column ? 0 : 1;
                if (k == 1) ++points;
                if (t.st == task::state::skipped) {
                    if (k == 1) ++skipped;
                    if (t.earlier_wall > 0) { rate[k] += t.earlier_wall; weight_done[k] += t.weight; }
                    continue;
                }
                if (t.st == task::state::done) {
                    if (k == 1) ++done;
                    if (t.message != "verified" && !t.partial) { rate[k] += t.wall; weight_done[k] += t.weight; }
                } else if (t.st == task::state::failed) {
                    if (k == 1) ++failed;
                } else {
                    left[k] += t.weight;
                    if (t.st == task::state::running) {
                        ran[k] += std::chrono::duration<double>(now - t.started).count();
                        if (k == 1) ++running;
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
        eta /= jobs_;
        const double elapsed = std::chrono::duration<double>(now - start_).count();
        std::ostringstream os;
        os << "grandis study: " << done + skipped << "/" << points << " points finished (" << skipped << " earlier), "
           << running << " running, " << failed << " failed; elapsed " << clock_text(elapsed) << ", ETA "
           << (known ? clock_text(eta) : std::string("?"));
        std::lock_guard le(err_mu_);
        if (tty) std::cerr << "\r\033[K" << os.str() << (final ? "\n" : "") << std::flush;
        else std::cerr << os.str() << "\n";
    }
};

// A lock on the output folder: one study process at a time.
int lock_folder(const fs::path& out) {
    const int fd = ::open((out / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0 || ::flock(fd, LOCK_EX | LOCK_NB) != 0)
        throw cli::usage_error("flag --out: another grandis study is running on '" + out.string() + "'");
    return fd;
}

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

        study_parser parser(file);
        auto geoms = parser.parse();
        // Every point's scene passes a fresh run's checks; dt: the geometry's, or the
        // recommended step of its heaviest piston (the smallest), shared by all its points.
        std::vector<task> tasks;
        for (std::size_t gi = 0; gi < geoms.size(); ++gi) {
            auto& g = geoms[gi];
            g.cfg.threads = threads;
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
                    throw study_error(parser.where(line) + "geometry '" + shown(g.name) + "', piston mass " + label(g.masses[m]) +
                                      " kg: " + study_field(e.parameter()) + " = " + cli::options::format(e.value()) +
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
                const std::size_t ci = tasks.size();
                tasks.push_back(col);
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
                    tasks.push_back(p);
                }
            }
        }
        // --plan only reads: it creates no folder and no lock, and removes nothing.
        const fs::path dir = plan ? fs::path(out) : cli::prepare_output_folder(out);
        const int lock = plan ? -1 : lock_folder(dir);
        // Finished points are skipped; damaged or stale ones are run again.
        std::size_t rerun = 0;
        std::map<std::string, std::string> damaged; // point id -> why (for --plan)
        for (auto& t : tasks) {
            if (t.type != task::kind::point) continue;
            std::string why;
            const fs::path js = dir / "points" / (t.id + ".json"), csv = dir / "points" / (t.id + ".csv");
            if (point_intact(js, csv, t, why)) {
                t.st = task::state::skipped;
                t.earlier_wall = earlier_wall_time(js);
            } else if (!why.empty()) {
                ++rerun;
                if (plan) {
                    damaged[t.id] = why;
                    continue;
                }
                std::cerr << "grandis study: " << t.id << ": " << why << "; running it again\n";
                std::error_code ec;
                fs::remove(js, ec);
                fs::remove(csv, ec);
            }
        }
        // A column all of whose points are finished is not needed.
        for (std::size_t k = 0; k < tasks.size(); ++k) {
            if (tasks[k].type != task::kind::column) continue;
            bool needed = false;
            for (const auto& t : tasks)
                if (t.type == task::kind::point && t.column == k && t.st != task::state::skipped) needed = true;
            if (!needed) tasks[k].st = task::state::skipped;
        }
        std::size_t points = 0, skipped = 0;
        for (const auto& t : tasks)
            if (t.type == task::kind::point) { ++points; if (t.st == task::state::skipped) ++skipped; }
        if (plan) {
            for (const auto& t : tasks)
                if (t.type == task::kind::point)
                    std::cout << t.id << (t.st == task::state::skipped ? " finished" : " to run")
                              << (damaged.count(t.id) ? " (again: " + damaged[t.id] + ")" : std::string()) << "\n";
            std::cout << points << " points, " << skipped << " finished, " << points - skipped << " to run\n";
            return 0;
        }
        cli::install_stop_signals(study_signal);
        runner r(geoms, tasks, dir, jobs, ckpt_wall, progress_every, static_cast<std::size_t>(max_rows));
        const auto t0 = std::chrono::steady_clock::now();
        r.run();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::size_t ran = 0, failed = 0, left = 0, built = 0, io_failed = 0;
        for (const auto& t : r.tasks()) {
            if (t.io_failure) ++io_failed;
            if (t.type == task::kind::column) { if (t.st == task::state::done && t.message == "built") ++built; continue; }
            if (t.st == task::state::done) ++ran;
            else if (t.st == task::state::failed) ++failed;
            else if (t.st != task::state::skipped) ++left;
        }
        ::close(lock);
        if (study_stop.load() != 0) {
            std::cerr << "grandis study: stopped by signal " << study_stop.load() << "; " << ran << " points finished in this run, "
                      << left << " left (saved); rerun the same command to go on\n";
            return 128 + study_stop.load();
        }
        if (json) {
            cli::json_object j;
            j.add("points", static_cast<long long>(points))
                .add("ran", static_cast<long long>(ran))
                .add("skipped", static_cast<long long>(skipped))
                .add("rerun_damaged", static_cast<long long>(rerun))
                .add("failed", static_cast<long long>(failed))
                .add("columns_built", static_cast<long long>(built))
                .add("jobs", jobs)
                .add("threads", threads)
                .add("wall_time_s", wall);
            std::cout << j.str() << "\n";
        } else {
            std::cout << "points                     " << points << "\n"
                      << "ran                        " << ran << "\n"
                      << "skipped (finished before)  " << skipped << "\n"
                      << "run again (damaged/stale)  " << rerun << "\n"
                      << "failed                     " << failed << "\n"
                      << "columns built              " << built << "\n"
                      << "wall time                  " << wall << " s on " << jobs << " worker(s) x " << threads
                      << " thread(s)\n"
                      << "results                    " << (dir / "points").string() << "\n";
        }
        return io_failed > 0 ? cli::exit_io_error : failed > 0 ? 1 : 0;
    });
}

grandis::cli::registrar reg{{"study", "a resumable sweep of DEM discharges from a study file (shared settled columns)", &run_study}};

} // namespace
