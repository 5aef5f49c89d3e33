#pragma once
// The report of a study (docs/validation.md, "The study's results"): every finished point
// of a study folder read (point_file.hpp), its Q(M) from least-squares slopes of its
// discharged mass over disjoint windows (analysis::windowed_flow_rate) fitted by the
// paper's exponential form (analysis::fit_discharge_log, Fig. 2 of arXiv:2509.04368),
// the sweeps of Figs. 3-7 as power laws in log-log (analysis::fit_power_law) and chi of
// Eq. (eq:scaling) (analysis::fit_chi), the scenes over their seeds
// (analysis::summarize_replicates), the theory's curves from the library's closed forms
// and its dynamics for the same scenes, and the comparison with a twin study. make_report
// returns it all as data (and fits.json's object); writing the tables is the caller's.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <grandis/analysis/fits.hpp>
#include <grandis/analysis/replicates.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/dynamics/discharge.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/flow/asymptotic.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/empirical.hpp>
#include <grandis/flow/quasi_static.hpp>
#include <grandis/study/json.hpp>
#include <grandis/study/point_file.hpp>
#include <grandis/study/study_file.hpp>

namespace grandis::study {

/// Bad input to a report: the setting it concerns ("study", "reference", "window",
/// "skip", "plateau_fraction") and what is wrong, naming the file, the value and its range.
class report_error : public std::invalid_argument {
public:
    /// `setting`: what the error concerns; `message`: what is wrong.
    report_error(std::string setting, const std::string& message) : std::invalid_argument(message), setting_(std::move(setting)) {}
    /// The report_settings field (or "study": the folder and its points) the error concerns.
    [[nodiscard]] const std::string& setting() const noexcept { return setting_; }

private:
    std::string setting_;
};

/// How a report reads its points and which of them form the sweeps.
struct report_settings {
    double window{0.05};           ///< s: window of each least-squares slope
    double skip{0.1};              ///< s: left out after the unplug (the start-up)
    double plateau_fraction{0.25}; ///< the mean rate uses the windows with M >= this fraction of M0
    double window_spread{0.4};     ///< refits with windows (1 -+ this) x window
    int min_windows{12};           ///< a point's window is shortened so that this many fit (0: off)
    std::string reference{"g12"};  ///< the geometry whose free discharge gives Q_free and whose pressures form Fig. 3
    double sweep_pressure{4e4};    ///< Pa: the pressure of the density, orifice and silo sweeps (Figs. 4-6)
    double high_pressure{1e4};     ///< Pa: Fig. 3's high-pressure power law uses P >= this
    double low_pressure{7e3};      ///< Pa: Peng et al.'s linear law is fitted on 0 < P <= this
};

/// A value with its 95 % interval.
struct interval {
    double value{0};  ///< the estimate
    double lower{0};  ///< lower end of the 95 % interval
    double upper{0};  ///< upper end of the 95 % interval
};

/// One finished study point, read, windowed and fitted, with the theory for its scene.
struct report_point {
    std::string id;             ///< the point's id (GEOMETRY_MpMASS_sSEED)
    std::string geometry;       ///< its geometry's name in the study file
    std::string outcome;        ///< emptied, clogged, piston_down or t_max
    scene<double> s;            ///< the theory's scene: the DEM's geometry, material and measured bulk density
    double pressure{0};         ///< P (Pa)
    double seed{0};             ///< the fill seed
    double initial_mass{0};     ///< M0 (kg): the mass in the silo at the unplug
    double wall_time{0};        ///< s: the point's own run and its column's (grandis study's record)
    double threads{0};          ///< the OpenMP threads it ran on; 0: not recorded (points written before the field)
    bool resumed{false};        ///< resumed from a checkpoint: wall_time is its last piece only
    std::vector<double> t;      ///< s since the unplug, each row of the CSV
    std::vector<double> M;      ///< kg in the silo
    std::vector<double> m;      ///< kg discharged
    std::vector<analysis::windowed_rate> rates;  ///< Q(M) over the point's window
    analysis::exponential_rate_fit fit;          ///< the exponential fit at the point's window
    /// Half the spread of Q_ini over the window_spread windows (kg/s): NaN where there is
    /// no spread (a mean-rate point, the nominal fit not converged, or fewer than 2
    /// windows' fits converged).
    double q_ini_window_half_range{std::numeric_limits<double>::quiet_NaN()};
    /// The same for Q_end (kg/s).
    double q_end_window_half_range{std::numeric_limits<double>::quiet_NaN()};
    std::size_t window_fits{0};            ///< windows fitted (the nominal and the spread ones)
    std::size_t window_fits_converged{0};  ///< of those, the converged fits
    double window{0};  ///< s: the point's window (--window, shorter where --min-windows asks)
    interval mean_rate;         ///< mean of the window rates with M >= plateau_fraction M0, Student t
    interval q_ini;             ///< Q_ini from the exponential fit, or the mean rate (source says which)
    interval q_end;             ///< Q_end, the same
    std::string source;         ///< "exponential" or "mean"
    double theory_ini{0};        ///< the theory's Q_ini at M0, Eq. (eq-q-asint-inf) (kg/s)
    double theory_end{0};        ///< the theory's Q_end, Eq. (eq-q-inf) (kg/s; forced points)
    double theory_empirical{0};  ///< the empirical final rate, Eq. (eq:scaling) (kg/s; forced points)
    double theory_beverloo{0};   ///< Beverloo's rate (kg/s)
    bool theory_end_flowing{false};  ///< the theory's final stage flows
    bool empirical_valid{false};     ///< the scene is within Eq. (eq:scaling)'s stated validity
    double q_fast3{0};  ///< measured, not extrapolated: the mean of the three fastest windows (kg/s)
    /// Q_end over q_fast3 (the extrapolation factor); NaN for a mean-rate point.
    double extrapolation{std::numeric_limits<double>::quiet_NaN()};
    /// Q at the column heights h = heights[k] D_s, interpolated in M between the two
    /// windows around it (kg/s; NaN where the windows do not reach that height).
    std::vector<double> q_at_height;
};

/// The column heights h / D_s at which the measured rates are compared: 1 D_s, about one
/// decay mass above the base on every silo of the study (M_decay ~ rho_b D_s^3), in the
/// final stage; and 1.5 D_s, higher in the rise. Lower heights are not resolved at high P:
/// a window of 0.05 s at 37 g/s spans 0.9 D_s of the 12 mm silo's column.
inline const std::vector<double> heights{1.0, 1.5};

/// A number with `digits` significant digits (%g), as the report's tables show it.
inline std::string fmt(double v, int digits = 3) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

/// The number `key` of a point's JSON; a report_error naming the file where it has none.
inline double json_number_of(const std::map<std::string, double>& j, const std::string& key, const std::filesystem::path& file) {
    const auto it = j.find(key);
    if (it == j.end()) throw report_error("study", "'" + file.string() + "' has no number \"" + key + "\" (not a study point)");
    return it->second;
}

/// A point of the study read (read_point) for the report: its scene with the measured bulk
/// density, its series; a damaged file, or one without what the report needs, is a
/// report_error naming it.
inline report_point read_report_point(const std::filesystem::path& json_path) {
    namespace fs = std::filesystem;
    point_file file;
    try {
        file = read_point(json_path);
    } catch (const damaged_point& e) {
        throw report_error("study", std::string(e.what()) + ": grandis study runs it again");
    }
    const fs::path& csv_path = file.csv_path;
    const std::string& csv = file.csv;
    report_point p;
    p.id = file.string("id").value_or("");
    p.geometry = file.string("geometry").value_or("");
    p.outcome = file.string("outcome").value_or("");
    // a point resumed from a checkpoint records only its last piece's wall time
    p.resumed = file.is_true("resumed");
    const auto& j = file.numbers;
    p.s = dem::silo_config{}.physics;
    p.s.silo.silo_diameter = json_number_of(j, "Ds_m", json_path);
    p.s.silo.orifice_diameter = json_number_of(j, "Do_m", json_path);
    p.s.grains.diameter = json_number_of(j, "d_m", json_path);
    p.s.grains.material_density = json_number_of(j, "rho_kg_per_m3", json_path);
    p.s.grains.packing_fraction = json_number_of(j, "bulk_density_kg_per_m3", json_path) / p.s.grains.material_density;
    p.s.grains.friction = json_number_of(j, "mu", json_path);
    p.s.grains.wall_friction = json_number_of(j, "mu_wall", json_path);
    p.s.piston_mass = json_number_of(j, "Mp_kg", json_path);
    p.s.gravity = json_number_of(j, "g_m_per_s2", json_path);
    p.pressure = json_number_of(j, "P_Pa", json_path);
    p.seed = json_number_of(j, "seed", json_path);
    p.wall_time = json_number_of(j, "wall_time_s", json_path) + (j.count("column_wall_time_s") ? j.at("column_wall_time_s") : 0.0);
    if (j.count("threads")) {
        p.threads = j.at("threads");
        if (!(p.threads >= 1 && p.threads <= 1024 && p.threads == std::floor(p.threads)))
            throw report_error("study", "'" + json_path.string() + "': threads = " + format_value(p.threads) +
                                   " is invalid: valid range is an integer in [1, 1024]");
    }
    validate(p.s);

    const csv_table table = csv_split(csv);
    const auto& header = table.header;
    auto column = [&](const std::string& name) {
        const auto c = table.column(name);
        if (!c) throw report_error("study", "'" + csv_path.string() + "' has no column " + name);
        return *c;
    };
    const std::size_t ct = column("t_s"), cm = column("M_kg"), cd = column("discharged_mass_kg");
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& cells = table.rows[r];
        if (cells.size() != header.size()) throw report_error("study", "'" + csv_path.string() + "' has a short row");
        auto value = [&](std::size_t c) {
            const std::string& cell = cells[c];
            const auto v = csv_number(cell);
            if (!v)
                throw report_error("study", "'" + csv_path.string() + "' line " + std::to_string(table.lines[r]) + ", column " +
                                       header[c] + ": '" + cell.substr(0, 40) + "' is not a finite number");
            return *v;
        };
        p.t.push_back(value(ct));
        p.M.push_back(value(cm));
        p.m.push_back(value(cd));
    }
    if (p.t.size() < 10) throw report_error("study", "'" + csv_path.string() + "' has fewer than 10 rows");
    p.initial_mass = p.M.front();
    return p;
}

/// Q(M), the exponential fit and the mean rate of one point.
inline void analyse(report_point& p, const report_settings& o) {
    std::size_t last = 0;  ///< the last sample whose discharged mass grew: no rate after it
    for (std::size_t i = 1; i < p.t.size(); ++i)
        if (p.m[i] > p.m[i - 1]) last = i;
    std::vector<double> t, m, M;
    for (std::size_t i = 0; i <= last; ++i)
        if (p.t[i] >= p.t.front() + o.skip) {
            t.push_back(p.t[i]);
            m.push_back(p.m[i]);
            M.push_back(p.M[i]);
        }
    if (t.size() < 10)
        throw report_error("skip", "" + format_value(o.skip) + " s leaves point " + p.id +
                               " fewer than 10 samples with flow");
    p.window = analysis::discharge_window(t, o.window, o.min_windows);
    const auto fitted = analysis::fit_discharge_log(t, m, M, analysis::spread_windows(t, p.window, o.window_spread));
    p.rates = fitted.nominal_rates();
    p.fit = fitted.nominal();
    p.window_fits = fitted.windows.size();
    p.window_fits_converged = fitted.converged;
    if (p.pressure > 0 && fitted.nominal().estimates && fitted.converged >= 2) {
        p.q_ini_window_half_range = fitted.initial_rate_half_range;
        p.q_end_window_half_range = fitted.final_rate_half_range;
    }
    std::vector<double> plateau;
    for (const auto& r : p.rates)
        if (r.mass >= o.plateau_fraction * p.initial_mass) plateau.push_back(r.flow_rate);
    if (plateau.size() < 2) throw report_error("plateau_fraction", "point " + p.id + " has fewer than 2 windows above it");
    double mean = 0, ss = 0;
    for (double q : plateau) mean += q / static_cast<double>(plateau.size());
    for (double q : plateau) ss += (q - mean) * (q - mean);
    const double se = std::sqrt(ss / static_cast<double>(plateau.size() - 1) / static_cast<double>(plateau.size()));
    const double tq = analysis::student_t_95(plateau.size() - 1);
    p.mean_rate = {mean, mean - tq * se, mean + tq * se};
    if (p.pressure > 0 && p.fit.estimates) {
        const auto& e = *p.fit.estimates;
        p.q_ini = {e.initial_rate.value, e.initial_rate.lower, e.initial_rate.upper};
        p.q_end = {e.final_rate.value, e.final_rate.lower, e.final_rate.upper};
        p.source = "exponential";
    } else {  // a free discharge (Beverloo: no rise), or a forced one whose rise the fit does not resolve
        p.q_ini = p.q_end = p.mean_rate;
        p.source = "mean";
    }
    // measured rates: the three fastest windows, and Q at fixed column heights
    {
        std::vector<double> q;
        for (const auto& r : p.rates) q.push_back(r.flow_rate);
        std::sort(q.begin(), q.end(), std::greater<>());
        const std::size_t k = std::min<std::size_t>(3, q.size());
        for (std::size_t i = 0; i < k; ++i) p.q_fast3 += q[i] / static_cast<double>(k);
        if (p.source == "exponential" && p.q_fast3 > 0) p.extrapolation = p.q_end.value / p.q_fast3;
        std::vector<analysis::windowed_rate> by_mass = p.rates;
        std::sort(by_mass.begin(), by_mass.end(), [](const auto& a, const auto& b) { return a.mass < b.mass; });
        const double mass_per_height = bulk_density(p.s) * silo_area(p.s) * p.s.silo.silo_diameter;  // kg per D_s of column
        for (double h : heights) {
            const double Mh = h * mass_per_height;
            double q_h = std::numeric_limits<double>::quiet_NaN();
            for (std::size_t i = 1; i < by_mass.size(); ++i)
                if (by_mass[i - 1].mass <= Mh && Mh <= by_mass[i].mass) {
                    const double f = (Mh - by_mass[i - 1].mass) / (by_mass[i].mass - by_mass[i - 1].mass);
                    q_h = by_mass[i - 1].flow_rate + f * (by_mass[i].flow_rate - by_mass[i - 1].flow_rate);
                    break;
                }
            p.q_at_height.push_back(q_h);
        }
    }
    // the theory for the same scene: Eq. (eq-q-asint-inf), Eq. (eq-q-inf), Eq. (eq:scaling)
    const auto c = flow::closure_from_scene(p.s);
    const auto qi = flow::initial_rate(p.s, p.initial_mass, c);
    p.theory_ini = qi.flow_rate;
    if (p.pressure > 0) {
        const auto qe = flow::final_rate(p.s, c);
        p.theory_end = qe.flow_rate;
        p.theory_end_flowing = qe.flowing;
        const auto emp = flow::final_rate_empirical(p.s);
        p.theory_empirical = emp.flow_rate;
        p.empirical_valid = emp.within_validity;
    }
    p.theory_beverloo = flow::beverloo_rate(p.s);
}

/// Whether two values agree to 1e-9 relative (scenes from different files).
inline bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

/// A fitted parameter as JSON: value, standard error and its 95 % interval.
inline json_object param_json(const analysis::fitted_parameter& p) {
    json_object j;
    j.add("value", p.value).add("standard_error", p.standard_error).add("lower_95", p.lower).add("upper_95", p.upper);
    return j;
}

/// One fitted exponent, for results.md.
struct exponent_row {
    std::string figure;                  ///< the sweep ("Fig. 3, P >= 1e+04 Pa", ...)
    std::string quantity;                ///< what against what ("Q_end vs P", ...)
    std::size_t points{0};               ///< the points fitted
    analysis::power_law_fit fit;         ///< y = A x^b in log-log, with 95 % intervals
    double paper_dem;                    ///< the paper's DEM exponent
    double theory;                       ///< the theory's local exponent over the sweep's range
    analysis::curvature_test curvature;  ///< the same points against ln y bending in ln x
};

/// A power law y = A x^b over a sweep's points, as JSON (outcome, exponent, prefactor);
/// the row goes to `rows` for results.md.
inline json_object power_json(const std::vector<double>& x, const std::vector<double>& y, double paper_dem, double theory,
                            std::vector<exponent_row>& rows, const std::string& figure, const std::string& quantity,
                            std::optional<analysis::power_law_fit>* keep = nullptr) {
    json_object j;
    const auto f = analysis::fit_power_law(x, y);
    const auto c = analysis::power_law_curvature(x, y);
    rows.push_back({figure, quantity, x.size(), f, paper_dem, theory, c});
    j.add("outcome", std::string(analysis::name(f.outcome))).add("reason", f.reason).add("points", static_cast<long long>(x.size()));
    if (f.estimates) j.add("exponent", param_json(f.estimates->exponent)).add("prefactor", param_json(f.estimates->prefactor));
    if (c.curvature) j.add("curvature", param_json(*c.curvature)).add("curvature_p_value", c.p_value);
    j.add("paper_dem_exponent", paper_dem).add("theory_exponent", theory);
    if (keep) *keep = f;
    return j;
}

/// The theory's local exponent d ln y / d ln x between x_lo and x_hi.
inline double theory_exponent(const std::function<double(double)>& y, double x_lo, double x_hi) {
    return std::log(y(x_hi) / y(x_lo)) / std::log(x_hi / x_lo);
}

/// A height in D_s as it stands in a column name: "1", "1p5" (a '.' would not survive
/// numpy.genfromtxt's names).
inline std::string height_tag(double h) {
    std::string t = fmt(h);
    std::replace(t.begin(), t.end(), '.', 'p');
    return t;
}

/// A sweep's measured rates (Q at fixed h / D_s) and extrapolation factors, fitted as
/// power laws beside the fitted Q_end's: the measured side of each law.
struct measured_series {
    std::vector<std::vector<double>> x{heights.size()};  ///< the swept quantity, at each of `heights`
    std::vector<std::vector<double>> q{heights.size()};  ///< Q at that height (kg/s)
    std::vector<double> xe;             ///< the swept quantity of the points with an extrapolation factor
    std::vector<double> extrapolation;  ///< their Q_end / Q_fast3
    /// Adds a point at x = xv (where its values are finite).
    void add(double xv, const report_point& p) {
        for (std::size_t k = 0; k < heights.size(); ++k)
            if (std::isfinite(p.q_at_height[k])) {
                x[k].push_back(xv);
                q[k].push_back(p.q_at_height[k]);
            }
        if (std::isfinite(p.extrapolation)) {
            xe.push_back(xv);
            extrapolation.push_back(p.extrapolation);
        }
    }
    /// Adds "Q_at_<h>_Ds" (height_tag) and "Q_end_over_Q_fast3" power laws to `j` and their rows.
    void fit(json_object& j, std::vector<exponent_row>& rows, const std::string& figure, const std::string& symbol,
             double paper, double theory) const {
        for (std::size_t k = 0; k < heights.size(); ++k)
            j.add("Q_at_" + height_tag(heights[k]) + "_Ds",
                  power_json(x[k], q[k], paper, theory, rows, figure,
                             "Q(h = " + fmt(heights[k]) + " D_s) vs " + symbol + " (measured)"));
        j.add("Q_end_over_Q_fast3", power_json(xe, extrapolation, 0.0, 0.0, rows, figure,
                                               "Q_end / Q_fast3 vs " + symbol + " (extrapolation factor)"));
    }
};

/// A clogged point: the flow stopped with grains over the orifice.
struct clog_record {
    std::string id;        ///< the point's id
    std::string geometry;  ///< its geometry
    double pressure{0};    ///< P (Pa)
    double discharged_fraction{0};  ///< of M0, when the flow stopped
};

/// A scene with a clog: its runs (seeds), the clogged ones, those clogged mid-flow (at
/// least 5 % of M0 out before the arch), and the clog fraction with Clopper and Pearson's
/// 95 % interval.
struct clog_scene {
    std::string geometry;                    ///< the geometry
    double pressure{0};                      ///< P (Pa)
    std::size_t runs{0};                     ///< the scene's runs (seeds), clogged or not
    std::size_t clogged{0};                  ///< of those, clogged
    std::size_t mid_flow{0};                 ///< of those, clogged with at least 5 % of M0 out
    analysis::proportion_interval fraction;  ///< clogged / runs with its 95 % interval
};

/// The scenes with a clog, in the order of (geometry, pressure).
inline std::vector<clog_scene> clog_scenes(const std::vector<clog_record>& clogs, const std::vector<report_point>& pts) {
    std::map<std::pair<std::string, double>, std::pair<std::size_t, std::size_t>> runs;  ///< scene -> (runs, clogs)
    std::map<std::pair<std::string, double>, std::size_t> mid_flow;
    for (const auto& p : pts)
        if (p.outcome != "clogged") ++runs[{p.geometry, p.pressure}].first;
    for (const auto& c : clogs) {
        auto& r = runs[{c.geometry, c.pressure}];
        ++r.first;
        ++r.second;
        mid_flow[{c.geometry, c.pressure}] += c.discharged_fraction >= 0.05;
    }
    std::vector<clog_scene> out;
    for (const auto& [scene, r] : runs) {
        if (r.second == 0) continue;
        out.push_back({scene.first, scene.second, r.first, r.second, mid_flow[scene], analysis::clopper_pearson(r.second, r.first)});
    }
    return out;
}

/// One scene (geometry and pressure) over its seeds.
struct scene_group {
    std::string geometry;                    ///< the geometry's name
    double pressure{0};                      ///< P (Pa)
    std::vector<const report_point*> seeds;  ///< not clogged
    analysis::replicate_summary q_ini;       ///< Q_ini over the seeds (kg/s)
    analysis::replicate_summary q_end;       ///< Q_end over the seeds (kg/s)
    analysis::replicate_summary decay_mass;  ///< M_decay over the fitted seeds (kg)
    analysis::replicate_summary q_fast3;     ///< the three fastest windows' mean over the seeds (kg/s)
    analysis::replicate_summary extrapolation;  ///< Q_end / Q_fast3 over the fitted seeds
    std::vector<analysis::replicate_summary> q_at_height;  ///< Q at each of `heights` (kg/s)
    std::size_t fitted{0};             ///< seeds whose Q_end is the exponential fit's
};

/// The points' scenes (geometry and pressure), each over its seeds, clogged points left out.
inline std::vector<scene_group> group_scenes(const std::vector<report_point>& pts) {
    std::map<std::pair<std::string, double>, scene_group> by;
    for (const auto& p : pts) {
        if (p.outcome == "clogged") continue;
        auto& g = by[{p.geometry, p.pressure}];
        g.geometry = p.geometry;
        g.pressure = p.pressure;
        g.seeds.push_back(&p);
    }
    auto summary = [](const std::vector<double>& v) {
        return v.empty() ? analysis::replicate_summary{} : analysis::summarize_replicates(v);
    };
    std::vector<scene_group> out;
    for (auto& [key, g] : by) {
        std::vector<double> qi, qe, md, qf, ex;
        std::vector<std::vector<double>> qh(heights.size());
        for (const auto* p : g.seeds) {
            qi.push_back(p->q_ini.value);
            qe.push_back(p->q_end.value);
            qf.push_back(p->q_fast3);
            if (p->source == "exponential") {
                ++g.fitted;
                md.push_back(p->fit.estimates->decay_mass.value);
                ex.push_back(p->extrapolation);
            }
            for (std::size_t k = 0; k < heights.size(); ++k)
                if (std::isfinite(p->q_at_height[k])) qh[k].push_back(p->q_at_height[k]);
        }
        g.q_ini = summary(qi);
        g.q_end = summary(qe);
        g.decay_mass = summary(md);
        g.q_fast3 = summary(qf);
        g.extrapolation = summary(ex);
        for (const auto& v : qh) g.q_at_height.push_back(summary(v));
        out.push_back(std::move(g));
    }
    return out;
}

/// How often a seed's own 95 % fit interval of Q_end holds the mean of its scene's other
/// seeds (the fit's interval alone, without the scatter between seeds), and how often the
/// others' 95 % prediction interval holds the seed (with it): over the scenes whose seeds
/// are all fitted, at least 3 of them.
struct coverage_count {
    std::size_t own{0};         ///< a seed's own interval holds the others' mean
    std::size_t prediction{0};  ///< the others' prediction interval holds the seed
    std::size_t cases{0};       ///< seeds counted
};

/// The coverage count over the scenes.
inline coverage_count replicate_coverage(const std::vector<scene_group>& scenes) {
    coverage_count c;
    for (const auto& g : scenes) {
        if (g.seeds.size() < 3 || g.fitted != g.seeds.size()) continue;
        for (std::size_t i = 0; i < g.seeds.size(); ++i) {
            std::vector<double> others;
            for (std::size_t k = 0; k < g.seeds.size(); ++k)
                if (k != i) others.push_back(g.seeds[k]->q_end.value);
            const auto o = analysis::summarize_replicates(others);
            const auto& me = g.seeds[i]->q_end;
            ++c.cases;
            c.own += me.lower <= o.mean && o.mean <= me.upper;
            c.prediction += o.prediction_lower <= me.value && me.value <= o.prediction_upper;
        }
    }
    return c;
}

/// fits.json's "replicates": the coverage count.
inline json_object replicates_json(const std::vector<scene_group>& scenes) {
    const auto c = replicate_coverage(scenes);
    json_object j;
    j.add("cases", static_cast<long long>(c.cases))
        .add("own_interval_holds_others_mean", static_cast<long long>(c.own))
        .add("others_prediction_interval_holds_seed", static_cast<long long>(c.prediction));
    return j;
}

/// The wall time of the points of one figure (grandis study's records): hours, core-hours
/// where every point records its threads, and the resumed points (whose records hold only
/// their last piece).
struct cost_row {
    std::string name;       ///< the figure
    int points{0};          ///< its points
    int resumed{0};         ///< of those, resumed from a checkpoint
    double hours{0};        ///< their wall time summed (h)
    double core_hours{0};   ///< wall time x threads summed (h)
    bool every_thread_count{true};  ///< every point records its threads (core_hours holds)
};

/// Fig. 2: one pressure of the reference geometry (its lowest seed): the windowed rates,
/// the fitted law at each window's mass, and the theory's M(t) from the same M0.
struct fig2_series {
    double pressure{0};                  ///< P (Pa)
    const report_point* point{nullptr};  ///< the pressure's point of the lowest seed
    std::vector<double> fit_rate;  ///< at each of point->rates: the fitted law (the mean rate where none)
    std::vector<double> grid;               ///< the theory's times, every 0.01 s from the unplug (s)
    std::vector<double> quasi_static_mass;  ///< the quasi-static M(t), Eq. (diff) (kg)
    std::vector<double> quasi_static_rate;  ///< its Q(t) (kg/s)
    std::vector<double> inertial_rate;      ///< the inertial balance's Q(t) from rest (kg/s)
};

/// A sweep of Figs. 4-6 (or Fig. 3 against P): the points in it and the theory's curve.
struct sweep_result {
    std::string name;      ///< fig3_pressure, fig4_density, fig5_orifice, fig6_silo
    std::string x_column;  ///< the swept quantity's column name (P_Pa, rho_kg_per_m3, De_m, Ds_m)
    std::vector<std::pair<double, const report_point*>> rows;  ///< every point of the sweep (not clogged), with its x
    /// The theory's curve, each row: x, then Q_ini, Q_end, the empirical Q_end, and two
    /// fitted laws (Fig. 3: Peng et al.'s and the high-pressure power law; Figs. 4-6: the
    /// Q_end and Q_ini power laws; 0 where not drawn), all over Q_free.
    std::vector<std::array<double, 6>> theory;
};

/// Fig. 7: a forced point with a fitted Q_end against Eq. (eq:scaling) with chi = 1.
struct scaling_row {
    const report_point* point{nullptr};  ///< the point
    double law_chi1{0};       ///< Eq. (eq:scaling) with chi = 1 (kg/s)
    bool within_validity{false};  ///< the scene is within the law's stated validity
};

/// Everything a report computes from one study folder.
struct study_report {
    std::string study_dir;     ///< the study's folder
    report_settings settings;  ///< the settings it was made with
    std::shared_ptr<const std::vector<report_point>> owned;  ///< what the pointers below point into
    const std::vector<report_point>* points{nullptr};        ///< analysed, in the order of their files
    std::vector<std::string> not_points;  ///< JSON files in points/ that are not study points (left out)
    std::vector<std::string> left_out;    ///< finished points in no fit, and why
    std::vector<clog_record> clogs;       ///< every clogged point, analysed or not
    const report_point* reference{nullptr};     ///< the reference geometry's first point
    std::vector<const report_point*> free_reference;  ///< its free discharges (not clogged)
    interval q_free;                      ///< Q_free (kg/s) with its 95 % interval
    std::vector<fig2_series> fig2;        ///< Fig. 2: each pressure of the reference geometry
    sweep_result fig3;                    ///< Fig. 3: the reference geometry against P
    std::vector<sweep_result> sweeps;     ///< Figs. 4-6
    std::vector<scaling_row> fig7;        ///< Fig. 7: every forced point with a fitted Q_end
    analysis::chi_fit chi_all;            ///< chi of Eq. (eq:scaling) over them
    analysis::chi_fit chi_within_validity;  ///< over those within the law's stated validity
    std::vector<exponent_row> exponents;  ///< every power law fitted, in the order of fits.json
    std::vector<scene_group> scenes;      ///< every scene over its seeds
    coverage_count coverage;              ///< how often the seeds' intervals hold each other
    std::vector<clog_scene> clog_table;   ///< the scenes with a clog
    std::vector<cost_row> costs;          ///< the wall time of each figure's points
    json_object fits;                     ///< fits.json's object
};

/// The report of the study in `study_dir` (its points/): report_error naming the setting
/// where the folder has no finished point, the reference geometry no free discharge, or a
/// point is damaged or too short for the settings.
inline study_report make_report(const std::string& study_dir, const report_settings& o) {
    namespace fs = std::filesystem;
    const std::string& reference = o.reference;
    const double sweep_pressure = o.sweep_pressure, high_pressure = o.high_pressure, low_pressure = o.low_pressure;
    study_report rep;
    rep.study_dir = study_dir;
    rep.settings = o;
    const fs::path points_dir = fs::path(study_dir) / "points";
    std::error_code ec;
    if (!fs::is_directory(points_dir, ec)) throw report_error("study", "'" + points_dir.string() + "' is not a folder");
    const auto owned_points = std::make_shared<std::vector<report_point>>();
    std::vector<report_point>& pts = *owned_points;
    rep.owned = owned_points;
    rep.points = owned_points.get();
    auto& left_out = rep.left_out;
    auto& clogs = rep.clogs;
    for (const auto& f : point_paths(study_dir)) {
        {
            // not a study point (a stray JSON file), or a point whose column was too short
            // for a bulk density (grandis study writes null): left out, and said so
            const std::string text = read_file(f);
            if (!is_point_text(text)) {
                rep.not_points.push_back(f.string());
                continue;
            }
            const auto body = sealed_body(text);  // a damaged one is refused by read_report_point
            if (body && body->find("\"bulk_density_kg_per_m3\": null") != std::string::npos) {
                left_out.push_back(f.stem().string() + " (no bulk density: its settled column was too short to measure one)");
                continue;
            }
        }
        pts.push_back(read_report_point(f));
        if (pts.back().outcome == "clogged") {
            const auto& c = pts.back();
            clogs.push_back({c.id, c.geometry, c.pressure, (c.M.front() - c.M.back()) / c.M.front()});
            // a clog at the unplugging leaves no rate to analyse: the point is in the clog table only
            try {
                analyse(pts.back(), o);
            } catch (const std::exception&) {
                pts.pop_back();
            }
            continue;
        }
        try {
            analyse(pts.back(), o);
        } catch (const invalid_parameter& e) {
            if (e.parameter() == "window") throw report_error("window", format_value(o.window) + " is invalid for point " +
                                                                  pts.back().id + ": valid range is " + e.valid_range());
            throw;
        }
    }
    if (pts.empty()) throw report_error("study", "'" + points_dir.string() + "' has no finished point");

    // Q_free: the reference geometry's free discharges (the mean over seeds)
    const report_point* ref = nullptr;
    std::vector<const report_point*>& free_ref = rep.free_reference;
    for (const auto& p : pts)
        if (p.geometry == reference) {
            if (!ref) ref = &p;
            if (p.pressure == 0 && p.outcome != "clogged") free_ref.push_back(&p);  // a clogged seed has no rate
        }
    if (!ref) throw report_error("reference", "no finished point of the geometry '" + reference + "'");
    if (free_ref.empty()) throw report_error("reference", "the geometry '" + reference + "' has no finished free discharge (P = 0): Q_free is needed");
    rep.reference = ref;
    double q_free = 0;
    for (const auto* p : free_ref) q_free += p->mean_rate.value / static_cast<double>(free_ref.size());
    // its 95 % interval: over the seeds where there are several, else the point's own
    interval q_free_i{q_free, free_ref[0]->mean_rate.lower, free_ref[0]->mean_rate.upper};
    if (free_ref.size() >= 2) {
        double ss = 0;
        for (const auto* p : free_ref) ss += (p->mean_rate.value - q_free) * (p->mean_rate.value - q_free);
        const double se = std::sqrt(ss / static_cast<double>(free_ref.size() - 1) / static_cast<double>(free_ref.size()));
        const double tq = analysis::student_t_95(free_ref.size() - 1);
        q_free_i = {q_free, q_free - tq * se, q_free + tq * se};
    }
    rep.q_free = q_free_i;
    const scene<double> rs = ref->s;
    // the reference column's height at the unplug: the theory's M0 for other geometries
    double h0 = 0;
    for (const auto& p : pts)
        if (p.geometry == reference) h0 += column_height(p.s, p.initial_mass);
    h0 /= static_cast<double>(std::count_if(pts.begin(), pts.end(), [&](const report_point& p) { return p.geometry == reference; }));
    auto theory_scene = [&](scene<double> s, double pressure) { return with_piston_pressure(s, pressure); };
    auto m0_of = [&](const scene<double>& s) { return h0 * bulk_density(s) * silo_area(s); };
    auto th_ini = [&](const scene<double>& s) { return flow::initial_rate(s, m0_of(s), flow::closure_from_scene(s)).flow_rate; };
    auto th_end = [&](const scene<double>& s) { return flow::final_rate(s, flow::closure_from_scene(s)).flow_rate; };
    auto th_emp = [&](const scene<double>& s) { return flow::final_rate_empirical(s).flow_rate; };

    std::vector<exponent_row>& exponents = rep.exponents;
    json_object& fits = rep.fits;
    fits.add("format", "grandis-study-report 1").add("study", study_dir).add("points", static_cast<long long>(pts.size()))
        .add("reference", reference).add("window_s", o.window).add("min_windows", static_cast<long long>(o.min_windows)).add("window_spread", o.window_spread).add("skip_s", o.skip).add("plateau_fraction", o.plateau_fraction)
        .add("Q_free_kg_per_s", json_object{}.add("value", q_free_i.value).add("lower_95", q_free_i.lower).add("upper_95", q_free_i.upper)
                                     .add("seeds", static_cast<long long>(free_ref.size())))
        .add("Q_beverloo_kg_per_s", ref->theory_beverloo);

    // ---- Fig. 2: Q(t) and Q/Q_free against M for the reference geometry, seed of the first point of each P
    {
        std::map<double, const report_point*> by_p;
        for (const auto& p : pts)
            if (p.geometry == reference && (!by_p.count(p.pressure) || p.seed < by_p[p.pressure]->seed)) by_p[p.pressure] = &p;
        dynamics::discharge_solver solver;
        for (const auto& [P, p] : by_p) {
            fig2_series f;
            f.pressure = P;
            f.point = p;
            for (const auto& r : p->rates) f.fit_rate.push_back(p->fit.estimates && P > 0 ? p->fit.estimates->law()(r.mass) : p->mean_rate.value);
            // the theory's M(t) from the same M0: quasi-static Eq. (diff), and the inertial balance from rest
            const double t_end = 1.5 * (p->t.back() - p->t.front());
            std::vector<double> grid;
            for (double t = 0; t <= t_end; t += 0.01) grid.push_back(t);
            dynamics::discharge_options qs, in;
            qs.chosen = dynamics::model::quasi_static;
            in.chosen = dynamics::model::inertial;
            qs.grid = in.grid = grid;
            qs.rtol = in.rtol = 1e-6;
            const auto a = solver.solve(p->s, p->initial_mass, qs);
            const auto b = solver.solve(p->s, p->initial_mass, in);
            f.grid = grid;
            for (std::size_t i = 0; i < grid.size(); ++i) {
                f.quasi_static_mass.push_back(a.mass[i]);
                f.quasi_static_rate.push_back(a.flow_rate[i]);
                f.inertial_rate.push_back(b.flow_rate[i]);
            }
            rep.fig2.push_back(std::move(f));
        }
    }

    // ---- Fig. 3: against P (reference geometry)
    {
        rep.fig3.name = "fig3_pressure";
        rep.fig3.x_column = "P_Pa";
        std::vector<double> hx, hy, hi, lx, ly;
        measured_series pm;
        for (const auto& p : pts) {
            if (p.geometry != reference || p.pressure == 0 || p.outcome == "clogged") continue;
            rep.fig3.rows.emplace_back(p.pressure, &p);
            if (p.pressure >= high_pressure && p.source == "exponential") {
                hx.push_back(p.pressure);
                hy.push_back(p.q_end.value);
                hi.push_back(p.q_ini.value);
            }
            if (p.pressure >= high_pressure) pm.add(p.pressure, p);
            if (p.pressure <= low_pressure) {
                lx.push_back(p.pressure);
                ly.push_back(p.q_end.value);
            }
        }
        std::optional<analysis::power_law_fit> high;
        const double ex_end = theory_exponent([&](double P) { return th_end(theory_scene(rs, P)); }, high_pressure, 1e5);
        json_object j;
        j.add("high_pressure_Pa", high_pressure).add("Q_end_high_pressure", power_json(hx, hy, 0.5, ex_end, exponents, "Fig. 3, P >= " + fmt(high_pressure) + " Pa", "Q_end vs P", &high))
            .add("Q_ini_high_pressure",
                 power_json(hx, hi, 0.0, theory_exponent([&](double P) { return th_ini(theory_scene(rs, P)); }, high_pressure, 1e5),
                            exponents, "Fig. 3, P >= " + fmt(high_pressure) + " Pa", "Q_ini vs P"));
        // Peng et al.: Q = Q_free + a P, a by least squares on the low pressures
        double sxy = 0, sxx = 0;
        for (std::size_t i = 0; i < lx.size(); ++i) {
            sxy += lx[i] * (ly[i] - q_free);
            sxx += lx[i] * lx[i];
        }
        const double peng_a = sxx > 0 ? sxy / sxx : 0;
        j.add("low_pressure_Pa", low_pressure).add("peng_coefficient_kg_per_s_Pa", peng_a).add("peng_points", static_cast<long long>(lx.size()));
        pm.fit(j, exponents, "Fig. 3, P >= " + fmt(high_pressure) + " Pa", "P", 0.5, ex_end);
        fits.add("fig3_pressure", j);
        for (int i = 0; i <= 60; ++i) {
            const double P = 300 * std::pow(2e5 / 300, i / 60.0);
            const auto s = theory_scene(rs, P);
            // the fitted laws over their own range only (0 elsewhere: not drawn)
            const double fitted = high && high->estimates && P >= high_pressure
                                      ? high->estimates->prefactor.value * std::pow(P, high->estimates->exponent.value)
                                      : 0.0;
            const double peng = lx.empty() ? 0.0 : flow::peng_linear_rate(q_free, peng_a, P);
            rep.fig3.theory.push_back({P, th_ini(s) / q_free, th_end(s) / q_free, th_emp(s) / q_free, peng / q_free, fitted / q_free});
        }
    }

    // ---- Figs. 4-6: sweeps at the sweep pressure, one quantity varying
    struct sweep {
        const char* name;
        const char* label;   // for results.md
        const char* symbol;  // the swept quantity's symbol
        const char* x_column;
        std::function<double(const scene<double>&)> x;          // the swept quantity
        std::function<bool(const scene<double>&)> others_fixed;  // the other two as the reference
        std::function<scene<double>(double)> at;                 // the reference scene with x set
        double x_lo, x_hi;                                        // the theory curve's range
        double paper_end, paper_ini;                              // the paper's DEM exponents
    };
    const double kd = rs.constants.k * rs.grains.diameter;
    const std::vector<sweep> sweeps{
        {"fig4_density", "Fig. 4, P = 40 kPa", "rho", "rho_kg_per_m3", [](const scene<double>& s) { return s.grains.material_density; },
         [&](const scene<double>& s) { return same(s.silo.silo_diameter, rs.silo.silo_diameter) && same(s.silo.orifice_diameter, rs.silo.orifice_diameter); },
         [&](double rho) { auto s = rs; s.grains.material_density = rho; return theory_scene(s, sweep_pressure); }, 1000, 12000, 0.5, 1.0},
        {"fig5_orifice", "Fig. 5, P = 40 kPa", "D_o - k d", "De_m", [](const scene<double>& s) { return effective_orifice_diameter(s); },
         [&](const scene<double>& s) { return same(s.silo.silo_diameter, rs.silo.silo_diameter) && same(s.grains.material_density, rs.grains.material_density); },
         [&](double de) { auto s = rs; s.silo.orifice_diameter = de + kd; return theory_scene(s, sweep_pressure); }, 2.5e-3, 8.5e-3, 3.0, 2.5},
        {"fig6_silo", "Fig. 6, P = 40 kPa", "D_s", "Ds_m", [](const scene<double>& s) { return s.silo.silo_diameter; },
         [&](const scene<double>& s) { return same(s.silo.orifice_diameter, rs.silo.orifice_diameter) && same(s.grains.material_density, rs.grains.material_density); },
         [&](double ds) { auto s = rs; s.silo.silo_diameter = ds; return theory_scene(s, sweep_pressure); }, 7e-3, 22e-3, -1.0, 0.0},
    };
    for (const auto& sw : sweeps) {
        sweep_result res;
        res.name = sw.name;
        res.x_column = sw.x_column;
        std::vector<double> x, ye, yi;
        measured_series sm;
        double x_min = 1e300, x_max = 0;
        for (const auto& p : pts) {
            if (!same(p.pressure, sweep_pressure) || !sw.others_fixed(p.s) || p.outcome == "clogged") continue;
            const double xv = sw.x(p.s);
            sm.add(xv, p);
            res.rows.emplace_back(xv, &p);
            if (p.source != "exponential") continue;
            x.push_back(xv);
            ye.push_back(p.q_end.value);
            yi.push_back(p.q_ini.value);
            x_min = std::min(x_min, xv);
            x_max = std::max(x_max, xv);
        }
        const bool spread = x_max > x_min;
        const double lo = spread ? x_min : sw.x_lo, hi = spread ? x_max : sw.x_hi;
        std::optional<analysis::power_law_fit> fe, fi;
        json_object j;
        j.add("pressure_Pa", sweep_pressure)
            .add("Q_end", power_json(x, ye, sw.paper_end, theory_exponent([&](double v) { return th_end(sw.at(v)); }, lo, hi), exponents,
                                     sw.label, std::string("Q_end vs ") + sw.symbol, &fe))
            .add("Q_ini", power_json(x, yi, sw.paper_ini, theory_exponent([&](double v) { return th_ini(sw.at(v)); }, lo, hi), exponents,
                                     sw.label, std::string("Q_ini vs ") + sw.symbol, &fi));
        sm.fit(j, exponents, sw.label, sw.symbol, sw.paper_end, theory_exponent([&](double v) { return th_end(sw.at(v)); }, lo, hi));
        fits.add(sw.name, j);
        for (int i = 0; i <= 40; ++i) {
            const double v = sw.x_lo * std::pow(sw.x_hi / sw.x_lo, i / 40.0);
            const auto s = sw.at(v);
            auto law = [&](const std::optional<analysis::power_law_fit>& fl) {
                return fl && fl->estimates ? fl->estimates->prefactor.value * std::pow(v, fl->estimates->exponent.value) / q_free : 0.0;
            };
            res.theory.push_back({v, th_ini(s) / q_free, th_end(s) / q_free, th_emp(s) / q_free, law(fe), law(fi)});
        }
        rep.sweeps.push_back(std::move(res));
    }

    // ---- Fig. 7: every fitted Q_end against Eq. (eq:scaling) with chi = 1
    {
        std::vector<scene<double>> scenes, valid_scenes;
        std::vector<double> q, qv;
        for (const auto& p : pts) {
            if (p.pressure == 0 || p.source != "exponential") continue;
            auto s1 = p.s;
            s1.constants.chi = 1;
            const auto law = flow::final_rate_empirical(s1);
            rep.fig7.push_back({&p, law.flow_rate, law.within_validity});
            scenes.push_back(p.s);
            q.push_back(p.q_end.value);
            if (law.within_validity) {
                valid_scenes.push_back(p.s);
                qv.push_back(p.q_end.value);
            }
        }
        rep.chi_all = analysis::fit_chi(scenes, q);
        rep.chi_within_validity = analysis::fit_chi(valid_scenes, qv);
        auto chi_json = [](const analysis::chi_fit& c) {
            json_object j;
            j.add("outcome", std::string(analysis::name(c.outcome))).add("reason", c.reason).add("points", static_cast<long long>(c.samples))
                .add("outside_validity", static_cast<long long>(c.outside_validity));
            if (c.chi) j.add("chi", param_json(*c.chi));
            if (c.prediction) j.add("chi_prediction", param_json(*c.prediction));
            return j;
        };
        json_object j;
        j.add("all", chi_json(rep.chi_all)).add("within_validity", chi_json(rep.chi_within_validity)).add("paper_chi", 0.25);
        fits.add("fig7_scaling", j);
    }

    // ---- every scene: its seeds together
    rep.scenes = group_scenes(pts);
    rep.coverage = replicate_coverage(rep.scenes);
    fits.add("replicates", replicates_json(rep.scenes));
    rep.clog_table = clog_scenes(clogs, pts);

    // ---- what each figure cost: the wall time of its points, a shared point in every figure it is in
    auto cost = [&](const std::string& name, const std::function<bool(const report_point&)>& in) {
        cost_row c;
        c.name = name;
        for (const auto& p : pts)
            if (in(p)) {
                c.hours += p.wall_time / 3600;
                c.core_hours += p.wall_time * p.threads / 3600;
                c.every_thread_count = c.every_thread_count && p.threads > 0;
                ++c.points;
                c.resumed += p.resumed;
            }
        rep.costs.push_back(c);
    };
    auto at_sweep = [&](const report_point& p) { return same(p.pressure, sweep_pressure); };
    cost("Figs. 2-3 (" + reference + ", every P)", [&](const report_point& p) { return p.geometry == reference; });
    cost("Fig. 4 (rho)", [&](const report_point& p) {
        return at_sweep(p) && same(p.s.silo.silo_diameter, rs.silo.silo_diameter) && same(p.s.silo.orifice_diameter, rs.silo.orifice_diameter);
    });
    cost("Fig. 5 (D_o)", [&](const report_point& p) {
        return at_sweep(p) && same(p.s.silo.silo_diameter, rs.silo.silo_diameter) && same(p.s.grains.material_density, rs.grains.material_density);
    });
    cost("Fig. 6 (D_s)", [&](const report_point& p) {
        return at_sweep(p) && same(p.s.silo.orifice_diameter, rs.silo.orifice_diameter) && same(p.s.grains.material_density, rs.grains.material_density);
    });
    cost("all points", [](const report_point&) { return true; });
    return rep;
}

/// A ratio of two studies' seed means with its 95 % Welch interval; nothing where either
/// has fewer than 2 values or the interval does not exist.
inline std::optional<analysis::ratio_interval> twin_ratio(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() < 2 || b.size() < 2) return std::nullopt;
    try {
        return analysis::welch_ratio(a, b);
    } catch (const invalid_parameter&) {
        return std::nullopt;
    }
}

/// One scene (geometry and pressure) of both studies: this study's seed means over the twin's.
struct twin_scene {
    const scene_group* mine{nullptr};  ///< this study's scene
    const scene_group* twin{nullptr};  ///< the twin's
    std::optional<analysis::ratio_interval> q_ini;       ///< Q_ini (the fitted seeds of a forced scene)
    std::optional<analysis::ratio_interval> q_end;       ///< Q_end (forced scenes only)
    std::optional<analysis::ratio_interval> decay_mass;  ///< M_decay (forced scenes only)
    std::optional<analysis::ratio_interval> q_fast3;     ///< the three fastest windows' mean
    std::vector<std::optional<analysis::ratio_interval>> q_at_height;           ///< at each of `heights`
};

/// One power law of both studies and this one's exponent minus the twin's with a 95 %
/// interval (the fits' standard errors in quadrature, Student t at the smaller fit's
/// degrees of freedom); no difference where either fit has no estimate or 2 points or fewer.
struct twin_exponent {
    const exponent_row* mine{nullptr};   ///< this study's fit
    const exponent_row* twin{nullptr};   ///< the twin's
    std::optional<interval> difference;  ///< this one's exponent minus the twin's
};

/// A study against its twin (the same scenes, another material or code).
struct twin_comparison {
    std::vector<twin_scene> scenes;        ///< the scenes both have
    std::vector<twin_exponent> exponents;  ///< the power laws both fitted
};

/// The scenes both studies have (geometry and pressure), and the exponents both fitted.
inline twin_comparison compare_twin(const study_report& mine, const study_report& twin) {
    twin_comparison out;
    auto values = [](const scene_group& g, const std::function<double(const report_point&)>& v, bool fitted_only) {
        std::vector<double> r;
        for (const auto* p : g.seeds)
            if ((!fitted_only || p->source == "exponential") && std::isfinite(v(*p))) r.push_back(v(*p));
        return r;
    };
    for (const auto& a : mine.scenes)
        for (const auto& b : twin.scenes) {
            if (a.geometry != b.geometry || !same(a.pressure, b.pressure)) continue;
            const bool forced = a.pressure > 0;
            twin_scene t;
            t.mine = &a;
            t.twin = &b;
            t.q_ini = twin_ratio(values(a, [](const report_point& p) { return p.q_ini.value; }, forced),
                                 values(b, [](const report_point& p) { return p.q_ini.value; }, forced));
            if (forced) {
                t.q_end = twin_ratio(values(a, [](const report_point& p) { return p.q_end.value; }, true),
                                     values(b, [](const report_point& p) { return p.q_end.value; }, true));
                t.decay_mass = twin_ratio(values(a, [](const report_point& p) { return p.fit.estimates->decay_mass.value; }, true),
                                          values(b, [](const report_point& p) { return p.fit.estimates->decay_mass.value; }, true));
            }
            t.q_fast3 = twin_ratio(values(a, [](const report_point& p) { return p.q_fast3; }, false),
                                   values(b, [](const report_point& p) { return p.q_fast3; }, false));
            for (std::size_t k = 0; k < heights.size(); ++k)
                t.q_at_height.push_back(twin_ratio(values(a, [k](const report_point& p) { return p.q_at_height[k]; }, false),
                                                   values(b, [k](const report_point& p) { return p.q_at_height[k]; }, false)));
            out.scenes.push_back(std::move(t));
        }
    for (const auto& e : mine.exponents)
        for (const auto& t : twin.exponents) {
            if (e.figure != t.figure || e.quantity != t.quantity) continue;
            twin_exponent x{&e, &t, std::nullopt};
            if (e.fit.estimates && t.fit.estimates && std::min(e.fit.samples, t.fit.samples) > 2) {
                const auto& a = e.fit.estimates->exponent;
                const auto& b = t.fit.estimates->exponent;
                const double d = a.value - b.value;
                const double half = analysis::student_t_95(std::min(e.fit.samples, t.fit.samples) - 2) *
                                    std::hypot(a.standard_error, b.standard_error);
                x.difference = interval{d, d - half, d + half};
            }
            out.exponents.push_back(x);
        }
    return out;
}

}  // namespace grandis::study
