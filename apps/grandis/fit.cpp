// `grandis fit`: the paper's exponential Q(M) fitted to a discharge log (grandis dem's
// series.csv, or the fix-print file of the LIGGGHTS deck), next to the theory's values for
// the same scene. Q(M) comes from least-squares slopes of the discharged mass over windows
// (grandis::analysis::windowed_flow_rate), the fit from
// grandis::analysis::fit_exponential_rate_lm (docs/fits.md).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/core/equations.hpp>
#include <grandis/analysis/fits.hpp>
#include <grandis/dem/liggghts.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/grandis.hpp>

#include <grandis/core/csv.hpp>

#include "cli.hpp"
#include <grandis/study/point_file.hpp>

namespace {

using namespace grandis;
namespace fs = std::filesystem;

/// The discharge phase of a log: time, discharged mass and mass in the silo.
struct discharge_log {
    std::string path, format;  ///< the file read; "grandis" or "liggghts"
    std::vector<double> t, discharged, mass;
};

// A token of a damaged file as an error message shows it: at most 60 characters.
std::string shown(const std::string& token) { return token.size() <= 60 ? token : token.substr(0, 57) + "..."; }

// grandis dem's series.csv (docs/dem_runs.md): the rows of the phase "discharging". Every row
// is checked, whatever its phase: as many cells as the header, a known phase, finite
// numbers, the time strictly increasing, the masses non-negative; a damaged row is refused
// naming the file and line (path:line).
discharge_log read_series(const std::string& path) {
    csv_table table;
    try {
        table = csv_read(path);
    } catch (const io_error&) {
        throw cli::usage_error("flag --log: cannot read '" + path + "'");
    }
    if (table.header.empty() || (table.header.size() == 1 && table.header[0].empty()))
        throw cli::usage_error("flag --log: '" + path + "' is empty");
    const auto& header = table.header;
    auto column = [&](const std::string& name) {
        const auto c = table.column(name);
        if (!c) throw cli::usage_error("flag --log: '" + path + "' has no column " + name + " (a grandis dem series.csv and a study point's CSV have)");
        return *c;
    };
    // a study point's CSV (grandis study, points/ID.csv) holds the discharge phase only
    // and has no phase column
    const bool phased = table.has("phase");
    const std::size_t ct = column("t_s"), cp = phased ? column("phase") : 0, cm = column("M_kg"), cd = column("discharged_mass_kg");
    discharge_log log{path, "grandis", {}, {}, {}};
    double t_before = -std::numeric_limits<double>::infinity();
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& cells = table.rows[r];
        std::string where = path;
        where += ':';
        where += std::to_string(table.lines[r]);
        where += ": ";
        if (cells.size() != header.size())
            throw cli::usage_error("flag --log: " + where + std::to_string(cells.size()) + " cells where the header has " +
                                   std::to_string(header.size()));
        auto number = [&](std::size_t c, bool mass) {
            const std::string& text = cells[c];
            const auto v = csv_number(text);
            if (!v) throw cli::usage_error("flag --log: " + where + header[c] + " = '" + shown(text) + "' is not a finite number");
            if (mass && !(*v >= 0))
                throw cli::usage_error("flag --log: " + where + header[c] + " = " + cli::options::format(*v) +
                                       " is invalid: valid range is [0, inf) kg");
            return *v;
        };
        const double t = number(ct, false), M = number(cm, true), discharged = number(cd, true);
        if (!(t > t_before))
            throw cli::usage_error("flag --log: " + where + "the time t_s = " + cli::options::format(t) +
                                   " s does not increase (the row before has " + cli::options::format(t_before) + " s)");
        t_before = t;
        if (phased) {
            const std::string& ph = cells[cp];
            static const char* const phases[] = {"settling", "static", "piston_settling", "discharging", "done"};
            if (std::find(std::begin(phases), std::end(phases), ph) == std::end(phases))
                throw cli::usage_error("flag --log: " + where + "phase = '" + shown(ph) +
                                       "' is not one of settling, static, piston_settling, discharging, done");
            if (ph != "discharging") continue;
        }
        log.t.push_back(t);
        log.mass.push_back(M);
        log.discharged.push_back(discharged);
    }
    return log;
}

// The LIGGGHTS deck's out_discharge.txt (dem/liggghts.hpp): t, atoms, grains and mass in
// the silo, ...; the discharged mass is the mass in the silo at the first row minus now.
discharge_log read_liggghts(const std::string& path) {
    std::vector<dem::liggghts_row> rows;
    try {
        rows = dem::read_liggghts_rows(path);
    } catch (const std::runtime_error& e) {
        throw cli::usage_error(std::string("flag --log: ") + e.what());
    }
    discharge_log log{path, "liggghts", {}, {}, {}};
    for (const auto& r : rows) {
        log.t.push_back(r.t);
        log.mass.push_back(r.mass_in_silo);
        log.discharged.push_back(rows.front().mass_in_silo - r.mass_in_silo);
    }
    return log;
}

// --log: a folder with series.csv (grandis) or out_discharge.txt (LIGGGHTS), or a file
// (a header starting with t_s: series.csv; otherwise LIGGGHTS fix-print rows).
discharge_log read_log(const std::string& given_path) {
    if (given_path.empty()) throw cli::usage_error("flag --log: a discharge log is required (a grandis dem --out folder, series.csv, or out_discharge.txt)");
    std::error_code ec;
    // a study point: points/ID, points/ID.json or points/ID.csv are its CSV, checked
    // against its JSON
    std::string given = given_path;
    fs::path p(given);
    if (p.extension() == ".json" || (!fs::exists(p, ec) && fs::exists(given + ".csv", ec))) {
        fs::path csv = p;
        if (p.extension() == ".json") csv.replace_extension(".csv");
        else csv = given + ".csv";
        given = csv.string();
        p = csv;
    }
    if (p.extension() == ".csv") {
        fs::path json = p;
        json.replace_extension(".json");
        // a study point's JSON beside it: the two must be an intact, sealed point
        if (fs::exists(json, ec))
            if (const std::string text = study::read_file(json); study::is_point_text(text) || study::has_seal(text))
                if (const auto why = study::point_damage(text, study::read_file(p)))
                    throw cli::usage_error("flag --log: '" + given + "': " + *why);
    }
    if (fs::is_directory(p, ec)) {
        if (fs::exists(p / "series.csv", ec)) return read_series((p / "series.csv").string());
        if (fs::exists(p / "out_discharge.txt", ec)) return read_liggghts((p / "out_discharge.txt").string());
        throw cli::usage_error("flag --log: the folder '" + given + "' has neither series.csv nor out_discharge.txt");
    }
    std::ifstream f(given);
    if (!f) throw cli::usage_error("flag --log: cannot read '" + given + "'");
    std::string first;
    std::getline(f, first);
    return first.rfind("t_s,", 0) == 0 ? read_series(given) : read_liggghts(given);
}

// A JSON summary (grandis dem --json or its summary.json, a study point's JSON, or one
// written by hand): its text and its members. It must be one whole object, read strictly
// (study::json_members: no key twice in one object, no value that is not JSON), and a
// sealed one (a study point's) must match its check.
struct summary_file {
    std::string path, text;
    std::vector<study::json_member> members;

    /// The members with this key, at any depth.
    [[nodiscard]] std::vector<const study::json_member*> find(const std::string& key) const {
        std::vector<const study::json_member*> found;
        for (const auto& m : members)
            if (m.key == key) found.push_back(&m);
        return found;
    }
};

summary_file read_summary(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw cli::usage_error("flag --summary: cannot read '" + path + "'");
    std::stringstream ss;
    ss << f.rdbuf();
    summary_file out{path, ss.str(), {}};
    const auto b = out.text.find_first_not_of(" \t\r\n"), e = out.text.find_last_not_of(" \t\r\n");
    if (b == std::string::npos || out.text[b] != '{' || out.text[e] != '}')
        throw cli::usage_error("flag --summary: '" + path + "' is not one whole JSON object (empty, truncated or damaged)");
    if (study::has_seal(out.text) && !study::sealed_body(out.text))
        throw cli::usage_error("flag --summary: '" + path + "': its JSON does not match its check (damaged)");
    try {
        out.members = study::json_members(out.text);
    } catch (const std::runtime_error& err) {
        throw cli::usage_error("flag --summary: '" + path + "' is not valid JSON: " + err.what());
    }
    return out;
}

int run_fit(int argc, char** argv) {
    return cli::guarded("grandis fit", [&]() -> int {
        scene<double> s = dem::silo_config{}.physics;  // grandis dem's reference scene
        double initial_mass = 0, window = 0.1, stride = 0, skip = 0, mass_min = 0, window_spread = 0.4;
        int min_windows = 0;
        bool json = false;
        std::string log_path, summary_path, csv_path, closure_name = "walters";
        cli::options o("grandis fit",
                       "Fits Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini (arXiv:2509.04368, Fig. 2) to a discharge log and\n"
                       "prints Q_ini, Q_end, M_decay with standard errors and 95 % intervals next to the theory for the same\n"
                       "scene. Q(M): least-squares slopes of the discharged mass over windows of the discharge phase.\n"
                       "The scene: the numbers of --summary (Ds, Do, d, rho, Mp, g, packing_fraction; default: summary.json\n"
                       "beside series.csv, or a study point's JSON), then the flags. Without a summary --Ds, --Do, --d and --Mp\n"
                       "are required (--rho, --packing-fraction and --g: glass, 0.6, 9.81 m/s^2 unless given). M0: the mass in\n"
                       "the silo at the first discharge sample unless --M0 is given.");
        o.add("log", log_path, "PATH", "a grandis dem --out folder or its series.csv, a study point's CSV, or the LIGGGHTS out_discharge.txt (or its folder)");
        o.add("summary", summary_path, "FILE", "JSON summary of the run (default: summary.json beside series.csv, if there)");
        o.add("window", window, "s", "window of each least-squares slope");
        o.add("stride", stride, "s", "start-to-start distance of the windows (0: the window, disjoint windows)");
        o.add("skip", skip, "s", "leave out the first seconds of the discharge (the start-up)");
        o.add("M-min", mass_min, "kg", "fit only windows whose mean mass in the silo is at least this (leave out the final drop)");
        o.add("min-windows", min_windows, "count",
              "shorten --window so that at least this many fit in the discharge (not below 3 sample intervals; 0: off)");
        o.add("window-spread", window_spread, "1",
              "refit with windows (1 -+ this) x --window and report half the spread of the estimates (0: --window alone)");
        cli::add_scene_flags(o, s, initial_mass);
        cli::add_closure_flag(o, closure_name);
        o.add("csv", csv_path, "FILE", "write the windowed Q(M) and the fitted curve here, the fit in FILE.json");
        o.add_switch("json", json, "print one JSON object instead of the table");
        if (!o.parse(argc, argv)) return 0;
        const bool hagen = cli::hagen_closure_selected(o, closure_name);
        discharge_log log = read_log(log_path);

        // the scene: defaults, then the summary's numbers, then the flags given
        if (summary_path.empty() && log.format == "grandis") {
            const fs::path beside = fs::path(log.path).parent_path() / "summary.json";
            std::error_code ec;
            if (fs::exists(beside, ec)) summary_path = beside.string();
            // a study point: points/ID.csv with its points/ID.json
            fs::path point_json = fs::path(log.path);
            point_json.replace_extension(".json");
            if (summary_path.empty() && fs::path(log.path).extension() == ".csv" && fs::exists(point_json, ec))
                summary_path = point_json.string();
        }
        // the parameters (grandis::invalid_parameter's names) the summary set, with its key
        std::map<std::string, std::string> from_summary;
        if (!summary_path.empty()) {
            const scene<double> from_flags = s;
            const auto summary = read_summary(summary_path);
            // grandis dem --json's keys, or a study point's (grandis study, points/ID.json): the
            // number at `key`, nothing where the key is absent (or null, where it may be: not
            // measured); any other value is refused, also where a flag overrides it, and so is
            // a key that occurs more than once (at different depths: which is the scene's?)
            bool named = false;
            auto number_at = [&](const char* key, const char* flag, bool null_ok) -> std::optional<double> {
                const auto found = summary.find(key);
                if (found.empty()) return std::nullopt;
                if (found.size() > 1)
                    throw cli::usage_error("flag --summary: '" + summary_path + "': the key " + key + " occurs " +
                                           std::to_string(found.size()) + " times (which is the scene's?)");
                const auto& m = *found.front();
                if (m.number) {
                    const double v = std::strtod(m.token.c_str(), nullptr);
                    if (std::isfinite(v)) {
                        named = true;
                        return v;
                    }
                }
                if (!(null_ok && m.token == "null"))
                    throw cli::usage_error("flag --summary: '" + summary_path + "': " + key + " = " + shown(m.token) +
                                           " is invalid: valid range is a finite JSON number (or give --" + flag + ")");
                return std::nullopt;
            };
            auto take = [&](std::initializer_list<const char*> keys, const char* flag, const char* parameter, double& target,
                            double flag_value, bool null_ok) {
                std::optional<std::pair<const char*, double>> found;
                for (const char* key : keys)
                    if (const auto v = number_at(key, flag, null_ok)) {
                        if (found && found->second != *v)
                            throw cli::usage_error("flag --summary: '" + summary_path + "': " + found->first + " = " +
                                                   cli::options::format(found->second) + " and " + key + " = " +
                                                   cli::options::format(*v) + " disagree (give --" + flag + ")");
                        if (!found) found.emplace(key, *v);
                    }
                if (o.given(flag)) {
                    target = flag_value;
                } else if (found) {
                    target = found->second;
                    from_summary[parameter] = std::string(found->first) + " = " + cli::options::format(found->second);
                }
            };
            take({"Ds", "Ds_m"}, "Ds", "silo_diameter", s.silo.silo_diameter, from_flags.silo.silo_diameter, false);
            take({"Do", "Do_m"}, "Do", "orifice_diameter", s.silo.orifice_diameter, from_flags.silo.orifice_diameter, false);
            take({"d", "d_m"}, "d", "grain_diameter", s.grains.diameter, from_flags.grains.diameter, false);
            take({"rho", "rho_kg_per_m3"}, "rho", "material_density", s.grains.material_density, from_flags.grains.material_density, false);
            take({"Mp", "Mp_kg"}, "Mp", "piston_mass", s.piston_mass, from_flags.piston_mass, false);
            take({"g", "g_m_per_s2"}, "g", "gravity", s.gravity, from_flags.gravity, false);
            const auto phi_member = summary.find("packing_fraction");
            const bool phi_given = o.given("packing-fraction") || (phi_member.size() == 1 && phi_member.front()->number);
            take({"packing_fraction"}, "packing-fraction", "packing_fraction", s.grains.packing_fraction,
                 from_flags.grains.packing_fraction, true);
            // a study point gives the measured bulk density instead of the packing fraction
            const char* rho_b_key = "bulk_density_kg_per_m3";
            if (const auto rho_b = number_at(rho_b_key, "packing-fraction", true); rho_b && !phi_given) {
                s.grains.packing_fraction = *rho_b / s.grains.material_density;
                from_summary["packing_fraction"] = std::string(rho_b_key) + " = " + cli::options::format(*rho_b) +
                                                   " over rho = " + cli::options::format(s.grains.material_density);
            }
            for (const auto& m : summary.members)
                if (!m.valid)
                    throw cli::usage_error("flag --summary: '" + summary_path + "': " + m.key + " = " + shown(m.token) +
                                           " is not a JSON value");
            if (!named)
                throw cli::usage_error("flag --summary: '" + summary_path +
                                       "' names none of the scene's numbers (Ds, Do, d, rho, Mp, g, packing_fraction, or a study "
                                       "point's Ds_m, Do_m, d_m, rho_kg_per_m3, Mp_kg, g_m_per_s2, bulk_density_kg_per_m3)");
        }
        // without a summary the scene is the flags': its geometry and piston must be given,
        // not taken from grandis dem's defaults (a 12 mm silo) unawares
        if (summary_path.empty()) {
            std::string missing;
            for (const char* f : {"Ds", "Do", "d", "Mp"})
                if (!o.given(f)) (missing += missing.empty() ? "--" : ", --") += f;
            if (!missing.empty())
                throw cli::usage_error(std::string("flag --summary: no summary of the run's scene (") +
                                       (log.format == "grandis" ? "none given, and no summary.json beside the log"
                                                                : "none given; a LIGGGHTS log has none") +
                                       "): give --summary FILE, or the flags --Ds, --Do, --d and --Mp (missing: " + missing +
                                       "); --rho, --packing-fraction and --g are 2500 kg/m^3, 0.6 and 9.81 m/s^2 unless given");
        }
        try {
            validate(s);
        } catch (const invalid_parameter& e) {
            if (const auto it = from_summary.find(e.parameter()); it != from_summary.end())
                throw cli::usage_error("flag --summary: '" + summary_path + "': " + it->second + " gives " + e.parameter() + " = " +
                                       cli::options::format(e.value()) + ", whose valid range is " + e.valid_range());
            throw;
        }

        // the discharge phase, from --skip on and up to the last sample whose discharged
        // mass grew (the rows after the flow stopped carry no rate)
        std::size_t last = 0;
        for (std::size_t i = 1; i < log.t.size(); ++i)
            if (log.discharged[i] > log.discharged[i - 1]) last = i;
        if (!(std::isfinite(skip) && skip >= 0)) throw cli::usage_error("flag --skip: " + cli::options::format(skip) + " is not in [0, inf) s");
        std::vector<double> t, m, M;
        for (std::size_t i = 0; i <= last && i < log.t.size(); ++i)
            if (log.t[i] >= log.t.front() + skip) {
                t.push_back(log.t[i]);
                m.push_back(log.discharged[i]);
                M.push_back(log.mass[i]);
            }
        if (t.size() < 3)
            throw cli::usage_error("flag --log: '" + log.path + "' has " + std::to_string(t.size()) +
                                   " discharge samples with flow after --skip; at least 3 are needed");
        if (!o.given("M0")) initial_mass = log.mass.front();
        validate_mass("initial_mass", initial_mass);

        if (!(std::isfinite(window_spread) && window_spread >= 0 && window_spread < 1))
            throw cli::usage_error("flag --window-spread: " + cli::options::format(window_spread) + " is not in [0, 1)");
        if (!(std::isfinite(mass_min) && mass_min >= 0))
            throw cli::usage_error("flag --M-min: " + cli::options::format(mass_min) + " is not in [0, inf) kg");
        if (min_windows < 0) throw cli::usage_error("flag --min-windows: " + std::to_string(min_windows) + " is not in [0, inf)");
        std::vector<double> windows;
        analysis::discharge_log_fit fitted;
        try {
            window = analysis::discharge_window(t, window, min_windows);
            windows = analysis::spread_windows(t, window, window_spread);
            fitted = analysis::fit_discharge_log(t, m, M, windows, mass_min, stride);
        } catch (const invalid_parameter& e) {
            if (e.parameter() == "window" || e.parameter() == "stride")
                throw cli::usage_error("--" + e.parameter() + " = " + cli::options::format(e.value()) + " is invalid: valid range is " + e.valid_range());
            throw cli::usage_error("flag --log: '" + log.path + "': " + e.what());
        }
        const auto& rates = fitted.nominal_rates();
        const auto& fit = fitted.nominal();
        std::vector<double> fm;
        for (const auto& r : rates)
            if (r.mass >= mass_min) fm.push_back(r.mass);

        // the theory for the same scene, as grandis predict evaluates it
        const auto closure = hagen ? flow::hagen_closure(s.constants.mu_o, s.constants.beta) : flow::closure_from_scene(s);
        if (hagen) s = flow::with_closure(s, closure);
        // Eq. (eq-q-asint-inf); none for a frictionless wall (tan(phi) = 0: no tall-column limit)
        std::optional<flow::rate_result<double>> q_ini;
        if (closure.tan_phi > 0) q_ini = flow::initial_rate(s, initial_mass, closure);
        const auto q_end = flow::final_rate(s, closure);                  // Eq. (eq-q-inf)
        const auto q_emp = flow::final_rate_empirical(s);                 // Eq. (eq:scaling)
        const double q_bev = flow::beverloo_rate(s);
        // the quasi-static Q(M) of Eq. (diff) at the same masses, fitted by the same form
        const auto qs = flow::make_quasi_static_model(s, closure);
        std::vector<double> theory_q;
        for (double mass : fm) theory_q.push_back(qs.rate(mass).flow_rate);
        const auto theory_fit = analysis::fit_exponential_rate_lm(fm, theory_q);

        double mean_se = 0;
        for (const auto& r : rates) mean_se += r.standard_error / static_cast<double>(rates.size());

        auto fit_json = [](const analysis::exponential_rate_fit& f) {
            cli::json_object j;
            j.add("outcome", std::string(analysis::name(f.outcome))).add("reason", f.reason).add("samples", static_cast<long long>(f.samples));
            if (f.estimates) {
                auto param = [](const analysis::fitted_parameter& p) {
                    cli::json_object q;
                    q.add("value", p.value).add("standard_error", p.standard_error).add("lower_95", p.lower).add("upper_95", p.upper);
                    return q;
                };
                j.add("Q_ini_kg_per_s", param(f.estimates->initial_rate))
                    .add("Q_end_kg_per_s", param(f.estimates->final_rate))
                    .add("M_decay_kg", param(f.estimates->decay_mass))
                    .add("residual_sd_kg_per_s", f.residual_standard_deviation);
            }
            return j;
        };
        cli::json_object spread_json;
        {
            // a spread needs the nominal fit and one more: null otherwise
            const bool spread = fitted.converged >= 2 && fit.estimates;
            const double none = std::numeric_limits<double>::quiet_NaN();
            spread_json.add("windows_s", std::vector<double>(windows.begin(), windows.end()))
                .add("converged", static_cast<long long>(fitted.converged))
                .add("Q_ini_half_range_kg_per_s", spread ? fitted.initial_rate_half_range : none)
                .add("Q_end_half_range_kg_per_s", spread ? fitted.final_rate_half_range : none)
                .add("M_decay_half_range_kg", spread ? fitted.decay_mass_half_range : none);
        }
        cli::json_object theory;
        if (q_ini) theory.add("Q_ini_kg_per_s", q_ini->flow_rate).add("Q_ini_flowing", q_ini->flowing);
        theory.add("Q_ini_tall_column_limit", q_ini.has_value())
            .add("Q_end_kg_per_s", q_end.flow_rate).add("Q_end_flowing", q_end.flowing)
            .add("Q_end_empirical_kg_per_s", q_emp.flow_rate).add("Q_end_empirical_valid", q_emp.within_validity)
            .add("Q_beverloo_kg_per_s", q_bev).add("quasi_static_fit", fit_json(theory_fit));
        cli::json_object result;
        result.add("log", log.path).add("format", log.format).add("summary", summary_path)
            .add("Ds", s.silo.silo_diameter).add("Do", s.silo.orifice_diameter).add("d", s.grains.diameter)
            .add("rho", s.grains.material_density).add("packing_fraction", s.grains.packing_fraction).add("Mp", s.piston_mass)
            .add("g", s.gravity).add("M0", initial_mass).add("closure", closure_name)
            .add("window_s", window).add("min_windows", min_windows).add("stride_s", stride == 0 ? window : stride).add("skip_s", skip).add("M_min_kg", mass_min)
            .add("windows", static_cast<long long>(rates.size())).add("mean_rate_standard_error_kg_per_s", mean_se)
            .add("weights", std::string("shot noise: sd of a window's Q ~ sqrt(Q)"))
            .add("fit", fit_json(fit)).add("window_spread", spread_json).add("theory", theory);

        if (!csv_path.empty()) {
            // FILE and FILE.json together or neither: temporaries renamed once both are
            // whole; a failure is an io_error naming the file (exit status 3).
            atomic_output out(csv_path);
            out.precision(12);
            // Q_fit_kg_per_s only where the fit converged (no empty cells)
            out << "t_s,M_kg,Q_kg_per_s,Q_standard_error_kg_per_s,samples_count,fitted_flag,Q_quasi_static_kg_per_s"
                << (fit.estimates ? ",Q_fit_kg_per_s\n" : "\n");
            for (const auto& r : rates) {
                out << r.time << ',' << r.mass << ',' << r.flow_rate << ',' << r.standard_error << ',' << r.samples << ','
                    << (r.mass >= mass_min ? 1 : 0) << ',' << qs.rate(std::max(r.mass, 0.0)).flow_rate;
                if (fit.estimates) out << ',' << fit.estimates->law()(r.mass);
                out << '\n';
            }
            check_output(out, csv_path);
            atomic_output meta(csv_path + ".json");
            meta << result.str() << "\n";
            meta.commit();
            try {
                out.commit();
            } catch (const io_error&) {
                std::remove((csv_path + ".json").c_str()); // not without its CSV
                throw;
            }
        }
        if (json) {
            std::cout << result.str() << "\n";
            return 0;
        }
        std::printf("grandis fit: %s (%s log, discharge phase)\n", log.path.c_str(), log.format.c_str());
        std::printf("scene: D_s = %g m, D_o = %g m, d = %g m, rho = %g kg/m^3, phi = %g, M_p = %g kg, M0 = %g kg%s%s\n",
                    s.silo.silo_diameter, s.silo.orifice_diameter, s.grains.diameter, s.grains.material_density,
                    s.grains.packing_fraction, s.piston_mass, initial_mass, summary_path.empty() ? "" : "; summary ",
                    summary_path.c_str());
        std::printf("Q(M): %zu windows of %g s (stride %g s) over t = %g..%g s; mean standard error of a window's Q %.3g kg/s\n",
                    rates.size(), window, stride == 0 ? window : stride, t.front(), t.back(), mean_se);
        if (min_windows > 0 && rates.size() < static_cast<std::size_t>(min_windows))
            std::printf("(fewer than --min-windows %d: a window is not shortened below 3 sample intervals)\n", min_windows);
        std::printf("fitted: %zu windows with M >= %g kg, M = %g..%g kg\n\n", fm.size(), mass_min,
                    fm.empty() ? 0.0 : *std::min_element(fm.begin(), fm.end()), fm.empty() ? 0.0 : *std::max_element(fm.begin(), fm.end()));
        auto print_fit = [](const char* title, const analysis::exponential_rate_fit& f) {
            std::printf("%s: %s\n", title, std::string(analysis::name(f.outcome)).c_str());
            if (!f.estimates) {
                std::printf("  no estimates: %s\n", f.reason.c_str());
                return;
            }
            auto row = [](const char* name, const analysis::fitted_parameter& p, const char* unit) {
                std::printf("  %-8s %12.5g +- %-10.3g 95 %% [%.5g, %.5g] %s\n", name, p.value, p.standard_error, p.lower, p.upper, unit);
            };
            row("Q_ini", f.estimates->initial_rate, "kg/s");
            row("Q_end", f.estimates->final_rate, "kg/s");
            row("M_decay", f.estimates->decay_mass, "kg");
        };
        print_fit("exponential fit to the log (weights for shot noise: sd of a window's Q ~ sqrt(Q))", fit);
        if (window_spread > 0 && fit.estimates) {
            std::printf("  windows");
            for (double w : windows) std::printf(" %g", w);
            if (fitted.converged >= 2)
                std::printf(" s: %zu of %zu fits converge; half their spread: Q_ini %.3g, Q_end %.3g kg/s, M_decay %.3g kg\n",
                            fitted.converged, windows.size(), fitted.initial_rate_half_range, fitted.final_rate_half_range,
                            fitted.decay_mass_half_range);
            else
                std::printf(" s: %zu of %zu fits converge; half their spread: - (no other window's fit to compare)\n",
                            fitted.converged, windows.size());
            if (windows.size() < 3)
                std::printf("  (of the windows %g and %g s, those this log's sampling does not allow are left out: more than 2 "
                            "sample intervals, at most the discharge's duration plus one)\n",
                            (1 - window_spread) * window, (1 + window_spread) * window);
        }
        print_fit(("the exponential fit, unweighted (no noise), to the theory's quasi-static Q(M), " + equation_ref("diff") + ", at the same masses").c_str(), theory_fit);
        std::printf("\ntheory (closure: %s)\n", hagen ? "Hagen" : ("Jenike's rule and " + equation_ref("eq-B")).c_str());
        auto row = [](const std::string& name, double v, const char* note) {
            std::printf("  %-44s %12.5g kg/s %s\n", name.c_str(), v, note);
        };
        auto eq = [](const char* name, const char* label) { return std::string(name) + ", " + equation_ref(label); };
        if (q_ini)
            row(eq("Q_ini at M0", "eq-q-asint-inf"), q_ini->flow_rate, q_ini->flowing ? "" : "arrested: no real rate");
        else
            std::printf("  %-44s %12s      no tall-column limit: a frictionless wall (tan(phi) = 0)\n",
                        eq("Q_ini at M0", "eq-q-asint-inf").c_str(), "n/a");
        row(eq("Q_end", "eq-q-inf"), q_end.flow_rate, q_end.flowing ? "" : "no real rate (M_p = 0 or the bracket <= 0)");
        row(eq("Q_end empirical", "eq:scaling"), q_emp.flow_rate, q_emp.within_validity ? "" : "outside its stated validity");
        row("Q Beverloo", q_bev, "");
        return 0;
    });
}

cli::registrar reg{{"fit", "fit the paper's exponential Q(M) to a discharge log, next to the theory", &run_fit}};

}  // namespace
