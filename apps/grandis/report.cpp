// `grandis report`: the validation study's figures from its finished points
// (docs/validation.md, "The study's results"). Every point's Q(M) comes from
// least-squares slopes of its discharged mass over disjoint windows
// (analysis::windowed_flow_rate) and is fitted by the paper's exponential form
// (analysis::fit_exponential_rate_lm, Fig. 2 of arXiv:2509.04368); the sweeps of
// Figs. 3-7 are power laws in log-log (analysis::fit_power_law) and chi of
// Eq. (eq:scaling) (analysis::fit_chi); the theory's curves are the library's closed
// forms and its dynamics for the same scenes. Writes CSV files, fits.json and nothing
// else; docs/figures/study/study.gp draws them (benchmarks/study/make_figures.sh runs both).
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/analysis/fits.hpp>
#include <grandis/analysis/replicates.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/dynamics/discharge.hpp>
#include <grandis/grandis.hpp>

#include "cli.hpp"
#include <grandis/core/csv.hpp>

#include <grandis/study/point_file.hpp>

namespace {

using namespace grandis;
namespace fs = std::filesystem;

/// A value with its 95 % interval.
struct interval {
    double value{0}, lower{0}, upper{0};
};

/// One finished study point, read, windowed and fitted, with the theory for its scene.
struct point {
    std::string id, geometry, outcome;
    scene<double> s;            // the theory's scene: the DEM's geometry, material and measured bulk density
    double pressure{0};         // P (Pa)
    double seed{0};
    double initial_mass{0};     // M0 (kg): the mass in the silo at the unplug
    double wall_time{0};        // s: the point's own run and its column's (grandis study's record)
    double threads{0};          // the OpenMP threads it ran on; 0: not recorded (points written before the field)
    bool resumed{false};        // resumed from a checkpoint: wall_time is its last piece only
    std::vector<double> t, M, m;
    std::vector<analysis::windowed_rate> rates;
    analysis::exponential_rate_fit fit;
    // over the --window-spread windows (kg/s): NaN where there is no spread (a mean-rate
    // point, the nominal fit not converged, or fewer than 2 windows' fits converged)
    double q_ini_window_half_range{std::numeric_limits<double>::quiet_NaN()};
    double q_end_window_half_range{std::numeric_limits<double>::quiet_NaN()};
    std::size_t window_fits{0}, window_fits_converged{0};
    double window{0};  // s: the point's window (--window, shorter where --min-windows asks)
    interval mean_rate;         // mean of the window rates with M >= plateau_fraction M0, Student t
    interval q_ini, q_end;      // from the exponential fit, or the mean rate (source says which)
    std::string source;         // "exponential" or "mean"
    double theory_ini{0}, theory_end{0}, theory_empirical{0}, theory_beverloo{0};
    bool theory_end_flowing{false}, empirical_valid{false};
    // measured, not extrapolated: the mean of the three fastest windows, Q_end over it (the
    // extrapolation factor; NaN for a mean-rate point), and Q at the column heights
    // h = heights[k] D_s, interpolated in M between the two windows around it (NaN where
    // the windows do not reach that height)
    double q_fast3{0};
    double extrapolation{std::numeric_limits<double>::quiet_NaN()};
    std::vector<double> q_at_height;
};

/// The column heights h / D_s at which the measured rates are compared: 1 D_s, about one
/// decay mass above the base on every silo of the study (M_decay ~ rho_b D_s^3), in the
/// final stage; and 1.5 D_s, higher in the rise. Lower heights are not resolved at high P:
/// a window of 0.05 s at 37 g/s spans 0.9 D_s of the 12 mm silo's column.
const std::vector<double> heights{1.0, 1.5};

double number(const std::map<std::string, double>& j, const std::string& key, const fs::path& file) {
    const auto it = j.find(key);
    if (it == j.end()) throw cli::usage_error("flag --study: '" + file.string() + "' has no number \"" + key + "\" (not a study point)");
    return it->second;
}

/// Reads points/ID.json and points/ID.csv (study::read_point); a damaged file is an error naming it.
point read_point(const fs::path& json_path) {
    study::point_file file;
    try {
        file = study::read_point(json_path);
    } catch (const study::damaged_point& e) {
        throw cli::usage_error("flag --study: " + std::string(e.what()) + ": grandis study runs it again");
    }
    const std::string* body = &file.body;
    const fs::path& csv_path = file.csv_path;
    const std::string& csv = file.csv;
    point p;
    p.id = file.string("id").value_or("");
    p.geometry = file.string("geometry").value_or("");
    p.outcome = file.string("outcome").value_or("");
    // a point resumed from a checkpoint records only its last piece's wall time
    p.resumed = body->find("\"resumed\": true") != std::string::npos;
    const auto& j = file.numbers;
    p.s = dem::silo_config{}.physics;
    p.s.silo.silo_diameter = number(j, "Ds_m", json_path);
    p.s.silo.orifice_diameter = number(j, "Do_m", json_path);
    p.s.grains.diameter = number(j, "d_m", json_path);
    p.s.grains.material_density = number(j, "rho_kg_per_m3", json_path);
    p.s.grains.packing_fraction = number(j, "bulk_density_kg_per_m3", json_path) / p.s.grains.material_density;
    p.s.grains.friction = number(j, "mu", json_path);
    p.s.grains.wall_friction = number(j, "mu_wall", json_path);
    p.s.piston_mass = number(j, "Mp_kg", json_path);
    p.s.gravity = number(j, "g_m_per_s2", json_path);
    p.pressure = number(j, "P_Pa", json_path);
    p.seed = number(j, "seed", json_path);
    p.wall_time = number(j, "wall_time_s", json_path) + (j.count("column_wall_time_s") ? j.at("column_wall_time_s") : 0.0);
    if (j.count("threads")) {
        p.threads = j.at("threads");
        if (!(p.threads >= 1 && p.threads <= 1024 && p.threads == std::floor(p.threads)))
            throw cli::usage_error("flag --study: '" + json_path.string() + "': threads = " + cli::options::format(p.threads) +
                                   " is invalid: valid range is an integer in [1, 1024]");
    }
    validate(p.s);

    const csv_table table = csv_split(csv);
    const auto& header = table.header;
    auto column = [&](const std::string& name) {
        const auto c = table.column(name);
        if (!c) throw cli::usage_error("flag --study: '" + csv_path.string() + "' has no column " + name);
        return *c;
    };
    const std::size_t ct = column("t_s"), cm = column("M_kg"), cd = column("discharged_mass_kg");
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& cells = table.rows[r];
        if (cells.size() != header.size()) throw cli::usage_error("flag --study: '" + csv_path.string() + "' has a short row");
        auto value = [&](std::size_t c) {
            const std::string& cell = cells[c];
            const auto v = csv_number(cell);
            if (!v)
                throw cli::usage_error("flag --study: '" + csv_path.string() + "' line " + std::to_string(table.lines[r]) + ", column " +
                                       header[c] + ": '" + cell.substr(0, 40) + "' is not a finite number");
            return *v;
        };
        p.t.push_back(value(ct));
        p.M.push_back(value(cm));
        p.m.push_back(value(cd));
    }
    if (p.t.size() < 10) throw cli::usage_error("flag --study: '" + csv_path.string() + "' has fewer than 10 rows");
    p.initial_mass = p.M.front();
    return p;
}

struct settings {
    double window{0.05}, skip{0.1}, plateau_fraction{0.25}, window_spread{0.4};
    int min_windows{12};
};

/// Q(M), the exponential fit and the mean rate of one point.
void analyse(point& p, const settings& o) {
    std::size_t last = 0;  // the last sample whose discharged mass grew: no rate after it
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
        throw cli::usage_error("flag --skip: " + cli::options::format(o.skip) + " s leaves point " + p.id +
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
    if (plateau.size() < 2) throw cli::usage_error("flag --plateau-fraction: point " + p.id + " has fewer than 2 windows above it");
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

bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

// Each output file is written as FILE.tmp and renamed once complete (commit()); a
// failure removes the temporary and is an io_error naming the file (exit status 3).
atomic_output open_out(const fs::path& path) {
    atomic_output f(path.string());
    f.precision(10);
    return f;
}

cli::json_object param_json(const analysis::fitted_parameter& p) {
    cli::json_object j;
    j.add("value", p.value).add("standard_error", p.standard_error).add("lower_95", p.lower).add("upper_95", p.upper);
    return j;
}

/// One fitted exponent, for results.md.
struct exponent_row {
    std::string figure, quantity;
    analysis::power_law_fit fit;
    double paper_dem, theory;
    analysis::curvature_test curvature;  // the same points against ln y bending in ln x
};

std::string fmt(double v, int digits = 3) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

/// A power law y = A x^b over a sweep's points, as JSON (outcome, exponent, prefactor);
/// the row goes to `rows` for results.md.
cli::json_object power_json(const std::vector<double>& x, const std::vector<double>& y, double paper_dem, double theory,
                            std::vector<exponent_row>& rows, const std::string& figure, const std::string& quantity,
                            std::optional<analysis::power_law_fit>* keep = nullptr) {
    cli::json_object j;
    const auto f = analysis::fit_power_law(x, y);
    const auto c = analysis::power_law_curvature(x, y);
    rows.push_back({figure, quantity, f, paper_dem, theory, c});
    j.add("outcome", std::string(analysis::name(f.outcome))).add("reason", f.reason).add("points", static_cast<long long>(x.size()));
    if (f.estimates) j.add("exponent", param_json(f.estimates->exponent)).add("prefactor", param_json(f.estimates->prefactor));
    if (c.curvature) j.add("curvature", param_json(*c.curvature)).add("curvature_p_value", c.p_value);
    j.add("paper_dem_exponent", paper_dem).add("theory_exponent", theory);
    if (keep) *keep = f;
    return j;
}

/// The theory's local exponent d ln y / d ln x between x_lo and x_hi.
double theory_exponent(const std::function<double(double)>& y, double x_lo, double x_hi) {
    return std::log(y(x_hi) / y(x_lo)) / std::log(x_hi / x_lo);
}

/// A height in D_s as it stands in a column name: "1", "1p5" (a '.' would not survive
/// numpy.genfromtxt's names).
std::string height_tag(double h) {
    std::string t = fmt(h);
    std::replace(t.begin(), t.end(), '.', 'p');
    return t;
}

/// A sweep's measured rates (Q at fixed h / D_s) and extrapolation factors, fitted as
/// power laws beside the fitted Q_end's: the measured side of each law.
struct measured_series {
    std::vector<std::vector<double>> x{heights.size()}, q{heights.size()};
    std::vector<double> xe, extrapolation;
    void add(double xv, const point& p) {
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
    void fit(cli::json_object& j, std::vector<exponent_row>& rows, const std::string& figure, const std::string& symbol,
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
    std::string id, geometry;
    double pressure{0};
    double discharged_fraction{0};  ///< of M0, when the flow stopped
};

/// The clogged points, and each scene's clog fraction with Clopper and Pearson's 95 %
/// interval over its runs (seeds); a clog with at least 5 % of M0 discharged is mid-flow.
std::string clogging_markdown(const std::vector<clog_record>& clogs, const std::vector<point>& pts) {
    std::map<std::pair<std::string, double>, std::pair<std::size_t, std::size_t>> runs;  // scene -> (runs, clogs)
    std::map<std::pair<std::string, double>, std::size_t> mid_flow;
    for (const auto& p : pts)
        if (p.outcome != "clogged") ++runs[{p.geometry, p.pressure}].first;
    for (const auto& c : clogs) {
        auto& r = runs[{c.geometry, c.pressure}];
        ++r.first;
        ++r.second;
        mid_flow[{c.geometry, c.pressure}] += c.discharged_fraction >= 0.05;
    }
    std::ostringstream f;
    f << "## Clogged\n\nThese points clogged (the flow stopped with grains over the orifice); they have no rate and are "
         "left out of every figure and fit: ";
    for (std::size_t i = 0; i < clogs.size(); ++i)
        f << (i ? ", " : "") << clogs[i].id << " (after " << fmt(100 * clogs[i].discharged_fraction, 3) << " % of M0)";
    f << ".\n\nThe clog fraction of each scene with a clog, over its runs (95 %: Clopper-Pearson; mid-flow: at least 5 % "
         "of M0 out before the arch):\n\n| geometry | P (kPa) | runs | clogged | mid-flow | fraction (95 %) |\n"
         "|---|---|---|---|---|---|\n";
    for (const auto& [scene, r] : runs) {
        if (r.second == 0) continue;
        const auto cp = analysis::clopper_pearson(r.second, r.first);
        f << "| " << scene.first << " | " << fmt(scene.second / 1e3) << " | " << r.first << " | " << r.second << " | "
          << mid_flow[scene] << " | " << fmt(cp.value, 2) << " [" << fmt(cp.lower, 2) << ", " << fmt(cp.upper, 2) << "] |\n";
    }
    f << "\n";
    return f.str();
}

/// One scene (geometry and pressure) over its seeds.
struct scene_group {
    std::string geometry;
    double pressure{0};
    std::vector<const point*> seeds;  // not clogged
    analysis::replicate_summary q_ini, q_end, decay_mass, q_fast3, extrapolation;
    std::vector<analysis::replicate_summary> q_at_height;
    std::size_t fitted{0};             // seeds whose Q_end is the exponential fit's
};

std::vector<scene_group> group_scenes(const std::vector<point>& pts) {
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

void write_scenes_csv(const fs::path& path, const std::vector<scene_group>& scenes) {
    auto f = open_out(path);
    f << "geometry,P_Pa,seeds_count,fitted_count";
    auto head = [&](const std::string& q, const std::string& unit) {
        f << ',' << q << "_mean" << unit << ',' << q << "_sd" << unit << ',' << q << "_mean_lower" << unit << ',' << q << "_mean_upper"
          << unit << ',' << q << "_prediction_lower" << unit << ',' << q << "_prediction_upper" << unit;
    };
    head("Q_ini", "_kg_per_s");
    head("Q_end", "_kg_per_s");
    head("M_decay", "_kg");
    head("Q_fast3", "_kg_per_s");
    head("Q_end_over_Q_fast3", "");
    for (double h : heights) head("Q_at_" + height_tag(h) + "_Ds", "_kg_per_s");
    f << '\n';
    auto row = [&](const analysis::replicate_summary& r) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        f << ',' << (r.count ? r.mean : nan) << ',' << (r.count > 1 ? r.standard_deviation : nan) << ',' << r.mean_lower << ','
          << r.mean_upper << ',' << r.prediction_lower << ',' << r.prediction_upper;
    };
    for (const auto& g : scenes) {
        f << g.geometry << ',' << g.pressure << ',' << g.seeds.size() << ',' << g.fitted;
        row(g.q_ini);
        row(g.q_end);
        row(g.decay_mass);
        row(g.q_fast3);
        row(g.extrapolation);
        for (const auto& r : g.q_at_height) row(r);
        f << '\n';
    }
    f.commit();
}

/// How often a seed's own 95 % fit interval of Q_end holds the mean of its scene's other
/// seeds (the fit's interval alone, without the scatter between seeds), and how often the
/// others' 95 % prediction interval holds the seed (with it): over the scenes whose seeds
/// are all fitted, at least 3 of them.
struct coverage_count {
    std::size_t own{0}, prediction{0}, cases{0};
};

coverage_count replicate_coverage(const std::vector<scene_group>& scenes) {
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

cli::json_object replicates_json(const std::vector<scene_group>& scenes) {
    const auto c = replicate_coverage(scenes);
    cli::json_object j;
    j.add("cases", static_cast<long long>(c.cases))
        .add("own_interval_holds_others_mean", static_cast<long long>(c.own))
        .add("others_prediction_interval_holds_seed", static_cast<long long>(c.prediction));
    return j;
}

std::string scenes_markdown(const std::vector<scene_group>& scenes) {
    std::ostringstream f;
    const auto c = replicate_coverage(scenes);
    auto mean_ci = [](const analysis::replicate_summary& r, double scale) {
        if (r.count == 0) return std::string("-");
        if (r.count < 2) return fmt(r.mean * scale) + " (1 seed)";
        return fmt(r.mean * scale) + " [" + fmt(r.mean_lower * scale) + ", " + fmt(r.mean_upper * scale) + "]";
    };
    auto prediction = [](const analysis::replicate_summary& r, double scale) {
        if (r.count < 2) return std::string("-");
        std::string out = "[";
        out += fmt(r.prediction_lower * scale) + ", " + fmt(r.prediction_upper * scale) + "]";
        return out;
    };
    f << "## Scenes: the seeds together\n\n"
      << "Each scene's seeds (clogged ones left out): the mean with the 95 % interval of the mean (Student t over the seeds, "
         "so the scatter between seeds is in it), and the 95 % prediction interval for one more seed. Q_fast3: the mean of "
         "each seed's three fastest measured windows; Q_end / Q_fast3: the extrapolation factor of the fitted Q_end; Q(h): "
         "the measured rate when the column is h tall. A seed's own fit interval of Q_end holds the mean of its scene's other "
         "seeds in "
      << c.own << " of " << c.cases << " cases; the other seeds' prediction interval holds it in " << c.prediction << " of "
      << c.cases << " (scenes of at least 3 fitted seeds).\n\n"
      << "| geometry | P (kPa) | seeds | Q_ini (g/s) | Q_end (g/s) | Q_end, new seed | M_decay (g) | Q_fast3 (g/s) | Q_end / Q_fast3 |";
    for (double h : heights) f << " Q(" << fmt(h) << " D_s) (g/s) |";
    f << "\n|---|---|---|---|---|---|---|---|---|";
    for (std::size_t k = 0; k < heights.size(); ++k) f << "---|";
    f << "\n";
    for (const auto& g : scenes) {
        f << "| " << g.geometry << " | " << fmt(g.pressure / 1e3) << " | " << g.seeds.size() << " | " << mean_ci(g.q_ini, 1e3) << " | "
          << mean_ci(g.q_end, 1e3) << " | " << prediction(g.q_end, 1e3) << " | " << mean_ci(g.decay_mass, 1e3) << " | "
          << mean_ci(g.q_fast3, 1e3) << " | " << mean_ci(g.extrapolation, 1) << " |";
        for (const auto& r : g.q_at_height) f << " " << mean_ci(r, 1e3) << " |";
        f << "\n";
    }
    return f.str();
}

/// What one report computes, for a comparison with another study (--twin).
struct report_output {
    std::shared_ptr<const std::vector<point>> points;  ///< what the scenes point into
    std::vector<exponent_row> exponents;
    std::vector<scene_group> scenes;
};

/// A report's input: the study, where it goes, and the settings of the flags.
struct report_request {
    std::string study_dir, out_dir, reference;
    settings o;
    double sweep_pressure{4e4}, high_pressure{1e4}, low_pressure{7e3};
    bool print{true};                          ///< the summary on stdout
    const report_output* twin{nullptr};        ///< the twin study's, compared in results.md
    std::string twin_dir;
};

std::string twin_markdown(const report_output& mine, const report_output& twin, const std::string& twin_dir);

report_output write_report(const report_request& rq) {
    const std::string& study_dir = rq.study_dir;
    const std::string& out_dir = rq.out_dir;
    const std::string& reference = rq.reference;
    const settings& o = rq.o;
    const double sweep_pressure = rq.sweep_pressure, high_pressure = rq.high_pressure, low_pressure = rq.low_pressure;
    const fs::path points_dir = fs::path(study_dir) / "points";
    std::error_code ec;
    if (!fs::is_directory(points_dir, ec)) throw cli::usage_error("flag --study: '" + points_dir.string() + "' is not a folder");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(points_dir))
        if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    const auto owned_points = std::make_shared<std::vector<point>>();
    std::vector<point>& pts = *owned_points;
    std::vector<std::string> left_out;  // finished points without what a fit needs, and why
    std::vector<clog_record> clogs;      // every clogged point, analysed or not
    for (const auto& f : files) {
        {
            // not a study point (a stray JSON file), or a point whose column was too short
            // for a bulk density (grandis study writes null): left out, and said so
            const std::string text = study::read_file(f);
            if (!study::is_point_text(text)) {
                if (rq.print) std::cerr << "grandis report: " << f.string() << " is not a study point; left out\n";
                continue;
            }
            const auto body = study::sealed_body(text);  // a damaged one is refused by read_point
            if (body && body->find("\"bulk_density_kg_per_m3\": null") != std::string::npos) {
                left_out.push_back(f.stem().string() + " (no bulk density: its settled column was too short to measure one)");
                continue;
            }
        }
        pts.push_back(read_point(f));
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
            if (e.parameter() == "window") throw cli::usage_error("flag --window: " + cli::options::format(o.window) + " is invalid for point " +
                                                                  pts.back().id + ": valid range is " + e.valid_range());
            throw;
        }
    }
    if (pts.empty()) throw cli::usage_error("flag --study: '" + points_dir.string() + "' has no finished point");

    // Q_free: the reference geometry's free discharges (the mean over seeds)
    const point* ref = nullptr;
    std::vector<const point*> free_ref;
    for (const auto& p : pts)
        if (p.geometry == reference) {
            if (!ref) ref = &p;
            if (p.pressure == 0 && p.outcome != "clogged") free_ref.push_back(&p);  // a clogged seed has no rate
        }
    if (!ref) throw cli::usage_error("flag --reference: no finished point of the geometry '" + reference + "'");
    if (free_ref.empty()) throw cli::usage_error("flag --reference: the geometry '" + reference + "' has no finished free discharge (P = 0): Q_free is needed");
    // the folder only once the input is known good: a refused run leaves nothing behind
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir, ec)) throw cli::usage_error("flag --out: cannot create the folder '" + out_dir + "'");
    const fs::path out(out_dir);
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
    const scene<double> rs = ref->s;
    // the reference column's height at the unplug: the theory's M0 for other geometries
    double h0 = 0;
    for (const auto& p : pts)
        if (p.geometry == reference) h0 += column_height(p.s, p.initial_mass);
    h0 /= static_cast<double>(std::count_if(pts.begin(), pts.end(), [&](const point& p) { return p.geometry == reference; }));
    auto theory_scene = [&](scene<double> s, double pressure) { return with_piston_pressure(s, pressure); };
    auto m0_of = [&](const scene<double>& s) { return h0 * bulk_density(s) * silo_area(s); };
    auto th_ini = [&](const scene<double>& s) { return flow::initial_rate(s, m0_of(s), flow::closure_from_scene(s)).flow_rate; };
    auto th_end = [&](const scene<double>& s) { return flow::final_rate(s, flow::closure_from_scene(s)).flow_rate; };
    auto th_emp = [&](const scene<double>& s) { return flow::final_rate_empirical(s).flow_rate; };

    // ---- every point
    {
        auto f = open_out(out / "points.csv");
        f << "id,geometry,seed_index,outcome,Ds_m,Do_m,De_m,rho_kg_per_m3,bulk_density_kg_per_m3,P_Pa,M0_kg,windows_count,"
             "fit_outcome,source,Q_ini_kg_per_s,Q_ini_lower_kg_per_s,Q_ini_upper_kg_per_s,Q_end_kg_per_s,Q_end_lower_kg_per_s,"
             "Q_end_upper_kg_per_s,M_decay_kg,Q_mean_kg_per_s,Q_ini_over_Q_free,Q_end_over_Q_free,theory_Q_ini_kg_per_s,"
             "theory_Q_end_kg_per_s,empirical_Q_end_kg_per_s,empirical_valid_flag,beverloo_Q_kg_per_s,"
             "Q_ini_window_half_range_kg_per_s,Q_end_window_half_range_kg_per_s,window_fits_count,window_fits_converged_count,window_s,"
             "Q_fast3_kg_per_s,Q_end_over_Q_fast3";
        for (double h : heights) f << ",Q_at_" << height_tag(h) << "_Ds_kg_per_s";
        f << '\n';
        for (const auto& p : pts) {
            f << p.id << ',' << p.geometry << ',' << p.seed << ',' << p.outcome << ',' << p.s.silo.silo_diameter << ','
              << p.s.silo.orifice_diameter << ',' << effective_orifice_diameter(p.s) << ',' << p.s.grains.material_density << ','
              << bulk_density(p.s) << ',' << p.pressure << ',' << p.initial_mass << ',' << p.rates.size() << ','
              << analysis::name(p.fit.outcome) << ',' << p.source << ',' << p.q_ini.value << ',' << p.q_ini.lower << ','
              << p.q_ini.upper << ',' << p.q_end.value << ',' << p.q_end.lower << ',' << p.q_end.upper << ','
              << (p.fit.estimates ? p.fit.estimates->decay_mass.value : 0.0) << ',' << p.mean_rate.value << ','
              << p.q_ini.value / q_free << ',' << p.q_end.value / q_free << ',' << p.theory_ini << ',' << p.theory_end << ','
              << p.theory_empirical << ',' << (p.empirical_valid ? 1 : 0) << ',' << p.theory_beverloo << ','
              << p.q_ini_window_half_range << ',' << p.q_end_window_half_range << ',' << p.window_fits << ','
              << p.window_fits_converged << ',' << p.window << ',' << p.q_fast3 << ',' << p.extrapolation;
            for (double q : p.q_at_height) f << ',' << q;
            f << '\n';
        }
        f.commit();
    }

    std::vector<exponent_row> exponents;
    cli::json_object fits;
    fits.add("format", "grandis-study-report 1").add("study", study_dir).add("points", static_cast<long long>(pts.size()))
        .add("reference", reference).add("window_s", o.window).add("min_windows", static_cast<long long>(o.min_windows)).add("window_spread", o.window_spread).add("skip_s", o.skip).add("plateau_fraction", o.plateau_fraction)
        .add("Q_free_kg_per_s", cli::json_object{}.add("value", q_free_i.value).add("lower_95", q_free_i.lower).add("upper_95", q_free_i.upper)
                                     .add("seeds", static_cast<long long>(free_ref.size())))
        .add("Q_beverloo_kg_per_s", ref->theory_beverloo);

    // ---- Fig. 2: Q(t) and Q/Q_free against M for the reference geometry, seed of the first point of each P
    {
        auto f = open_out(out / "fig2_dem.csv");
        auto g = open_out(out / "fig2_theory.csv");
        f << "P_Pa,t_s,M_kg,Q_kg_per_s,Q_over_Q_free,Q_fit_kg_per_s\n";
        g << "P_Pa,t_s,M_kg,Q_quasi_static_kg_per_s,Q_inertial_kg_per_s\n";
        std::map<double, const point*> by_p;
        for (const auto& p : pts)
            if (p.geometry == reference && (!by_p.count(p.pressure) || p.seed < by_p[p.pressure]->seed)) by_p[p.pressure] = &p;
        bool first = true;
        dynamics::discharge_solver solver;
        for (const auto& [P, p] : by_p) {
            if (!first) {
                f << "\n\n";
                g << "\n\n";
            }
            first = false;
            for (const auto& r : p->rates) {
                f << P << ',' << r.time << ',' << r.mass << ',' << r.flow_rate << ',' << r.flow_rate / q_free << ','
                  << (p->fit.estimates && P > 0 ? p->fit.estimates->law()(r.mass) : p->mean_rate.value) << '\n';
            }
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
            for (std::size_t i = 0; i < grid.size(); ++i)
                g << P << ',' << grid[i] << ',' << a.mass[i] << ',' << a.flow_rate[i] << ',' << b.flow_rate[i] << '\n';
        }
        f.commit();
        g.commit();
    }

    // ---- Fig. 3: against P (reference geometry)
    {
        auto f = open_out(out / "fig3_pressure.csv");
        f << "P_Pa,seed_index,Q_ini_over_Q_free,Q_ini_lower_over_Q_free,Q_ini_upper_over_Q_free,Q_end_over_Q_free,"
             "Q_end_lower_over_Q_free,Q_end_upper_over_Q_free,fitted_flag\n";
        std::vector<double> hx, hy, hi, lx, ly;
        measured_series pm;
        for (const auto& p : pts) {
            if (p.geometry != reference || p.pressure == 0 || p.outcome == "clogged") continue;
            f << p.pressure << ',' << p.seed << ',' << p.q_ini.value / q_free << ',' << p.q_ini.lower / q_free << ','
              << p.q_ini.upper / q_free << ',' << p.q_end.value / q_free << ',' << p.q_end.lower / q_free << ','
              << p.q_end.upper / q_free << ',' << (p.source == "exponential" ? 1 : 0) << '\n';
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
        cli::json_object j;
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
        f.commit();
        auto g = open_out(out / "fig3_theory.csv");
        g << "P_Pa,theory_Q_ini_over_Q_free,theory_Q_end_over_Q_free,empirical_Q_end_over_Q_free,peng_over_Q_free,"
             "high_pressure_fit_over_Q_free\n";
        for (int i = 0; i <= 60; ++i) {
            const double P = 300 * std::pow(2e5 / 300, i / 60.0);
            const auto s = theory_scene(rs, P);
            // the fitted laws over their own range only (0 elsewhere: not drawn)
            const double fitted = high && high->estimates && P >= high_pressure
                                      ? high->estimates->prefactor.value * std::pow(P, high->estimates->exponent.value)
                                      : 0.0;
            const double peng = lx.empty() ? 0.0 : flow::peng_linear_rate(q_free, peng_a, P);
            g << P << ',' << th_ini(s) / q_free << ',' << th_end(s) / q_free << ',' << th_emp(s) / q_free << ',' << peng / q_free << ','
              << fitted / q_free << '\n';
        }
        g.commit();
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
        auto f = open_out(out / (std::string(sw.name) + ".csv"));
        f << sw.x_column << ",seed_index,Q_ini_over_Q_free,Q_ini_lower_over_Q_free,Q_ini_upper_over_Q_free,Q_end_over_Q_free,"
             "Q_end_lower_over_Q_free,Q_end_upper_over_Q_free,fitted_flag\n";
        std::vector<double> x, ye, yi;
        measured_series sm;
        double x_min = 1e300, x_max = 0;
        for (const auto& p : pts) {
            if (!same(p.pressure, sweep_pressure) || !sw.others_fixed(p.s) || p.outcome == "clogged") continue;
            const double xv = sw.x(p.s);
            sm.add(xv, p);
            f << xv << ',' << p.seed << ',' << p.q_ini.value / q_free << ',' << p.q_ini.lower / q_free << ',' << p.q_ini.upper / q_free
              << ',' << p.q_end.value / q_free << ',' << p.q_end.lower / q_free << ',' << p.q_end.upper / q_free << ','
              << (p.source == "exponential" ? 1 : 0) << '\n';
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
        cli::json_object j;
        j.add("pressure_Pa", sweep_pressure)
            .add("Q_end", power_json(x, ye, sw.paper_end, theory_exponent([&](double v) { return th_end(sw.at(v)); }, lo, hi), exponents,
                                     sw.label, std::string("Q_end vs ") + sw.symbol, &fe))
            .add("Q_ini", power_json(x, yi, sw.paper_ini, theory_exponent([&](double v) { return th_ini(sw.at(v)); }, lo, hi), exponents,
                                     sw.label, std::string("Q_ini vs ") + sw.symbol, &fi));
        sm.fit(j, exponents, sw.label, sw.symbol, sw.paper_end, theory_exponent([&](double v) { return th_end(sw.at(v)); }, lo, hi));
        fits.add(sw.name, j);
        f.commit();
        auto g = open_out(out / (std::string(sw.name) + "_theory.csv"));
        g << sw.x_column << ",theory_Q_ini_over_Q_free,theory_Q_end_over_Q_free,empirical_Q_end_over_Q_free,"
                            "fit_Q_end_over_Q_free,fit_Q_ini_over_Q_free\n";
        for (int i = 0; i <= 40; ++i) {
            const double v = sw.x_lo * std::pow(sw.x_hi / sw.x_lo, i / 40.0);
            const auto s = sw.at(v);
            auto law = [&](const std::optional<analysis::power_law_fit>& fl) {
                return fl && fl->estimates ? fl->estimates->prefactor.value * std::pow(v, fl->estimates->exponent.value) / q_free : 0.0;
            };
            g << v << ',' << th_ini(s) / q_free << ',' << th_end(s) / q_free << ',' << th_emp(s) / q_free << ',' << law(fe) << ','
              << law(fi) << '\n';
        }
        g.commit();
    }

    analysis::chi_fit chi_all;
    // ---- Fig. 7: every fitted Q_end against Eq. (eq:scaling) with chi = 1
    {
        std::vector<scene<double>> scenes, valid_scenes;
        std::vector<double> q, qv;
        std::vector<const point*> used;
        std::vector<flow::empirical_result<double>> law;
        for (const auto& p : pts) {
            if (p.pressure == 0 || p.source != "exponential") continue;
            auto s1 = p.s;
            s1.constants.chi = 1;
            law.push_back(flow::final_rate_empirical(s1));
            used.push_back(&p);
            scenes.push_back(p.s);
            q.push_back(p.q_end.value);
            if (law.back().within_validity) {
                valid_scenes.push_back(p.s);
                qv.push_back(p.q_end.value);
            }
        }
        const auto all = analysis::fit_chi(scenes, q);
        chi_all = all;
        auto chi_json = [](const analysis::chi_fit& c) {
            cli::json_object j;
            j.add("outcome", std::string(analysis::name(c.outcome))).add("reason", c.reason).add("points", static_cast<long long>(c.samples))
                .add("outside_validity", static_cast<long long>(c.outside_validity));
            if (c.chi) j.add("chi", param_json(*c.chi));
            if (c.prediction) j.add("chi_prediction", param_json(*c.prediction));
            return j;
        };
        auto f = open_out(out / "fig7_scaling.csv");
        f << "id,scaling_chi1_kg_per_s,Q_end_kg_per_s,Q_end_lower_kg_per_s,Q_end_upper_kg_per_s,theory_Q_end_kg_per_s,valid_flag,"
             "chi_fitted_law_kg_per_s\n";
        for (std::size_t i = 0; i < used.size(); ++i)
            f << used[i]->id << ',' << law[i].flow_rate << ',' << used[i]->q_end.value << ',' << used[i]->q_end.lower << ','
              << used[i]->q_end.upper << ',' << used[i]->theory_end << ',' << (law[i].within_validity ? 1 : 0) << ','
              << (all.chi ? all.chi->value * law[i].flow_rate : 0.0) << '\n';
        f.commit();
        cli::json_object j;
        j.add("all", chi_json(all)).add("within_validity", chi_json(analysis::fit_chi(valid_scenes, qv))).add("paper_chi", 0.25);
        fits.add("fig7_scaling", j);
    }

    // ---- every scene: its seeds together (scenes.csv, results.md, fits.json)
    const auto scenes = group_scenes(pts);
    write_scenes_csv(out / "scenes.csv", scenes);
    fits.add("replicates", replicates_json(scenes));

    // ---- results.md: the tables of docs/validation.md, "The study's results"
    {
        auto f = open_out(out / "results.md");
        f << "# The validation study's results\n\n"
          << "Written by `grandis report --study " << study_dir << " --reference " << reference << "` from the " << pts.size()
          << " finished points in `" << points_dir.generic_string() << "/` (the study's: `bash benchmarks/study/make_figures.sh`); "
          << "described in [validation.md](../../validation.md). "
          << "Q_free = " << fmt(q_free_i.value * 1e3, 4) << " g/s (95 % [" << fmt(q_free_i.lower * 1e3, 4) << ", "
          << fmt(q_free_i.upper * 1e3, 4) << "], " << free_ref.size() << " seed(s) of the free discharge of " << reference
          << "); Beverloo (C = " << fmt(rs.constants.beverloo_C) << ", k = " << fmt(rs.constants.k) << ") gives "
          << fmt(ref->theory_beverloo * 1e3, 4) << " g/s.\n\n"
          << "## Exponents (power laws in log-log, every seed a point; 95 % intervals, Student t)\n\n"
          << "Curvature p: the two-sided p-value of c = 0 in ln y = a + b ln x + c (ln x)^2 over the same points "
             "(analysis::power_law_curvature; below 0.05 one power law does not describe them; '-' with fewer than 4 "
             "points or 3 distinct x).\n\n"
          << "| sweep | quantity | DEM exponent | 95 % interval | points | curvature p | paper's DEM | theory |\n"
             "|---|---|---|---|---|---|---|---|\n";
        for (const auto& e : exponents) {
            f << "| " << e.figure << " | " << e.quantity << " | ";
            if (e.fit.estimates)
                f << fmt(e.fit.estimates->exponent.value) << " | [" << fmt(e.fit.estimates->exponent.lower) << ", "
                  << fmt(e.fit.estimates->exponent.upper) << "]";
            else
                f << analysis::name(e.fit.outcome) << " | -";
            f << " | " << e.fit.samples << " | " << (e.curvature.curvature ? fmt(e.curvature.p_value, 2) : std::string("-"))
              << " | " << fmt(e.paper_dem) << " | " << fmt(e.theory) << " |\n";
        }
        f << "\nchi of Eq. (eq:scaling) over every forced point with a fitted Q_end: ";
        if (chi_all.chi)
            f << fmt(chi_all.chi->value) << " (95 % [" << fmt(chi_all.chi->lower) << ", " << fmt(chi_all.chi->upper) << "], "
              << chi_all.samples << " points, " << chi_all.outside_validity << " outside the stated validity)"
              << (chi_all.prediction ? "; for a new scene (95 % prediction, the scatter between scenes and seeds): [" +
                                           fmt(chi_all.prediction->lower) + ", " + fmt(chi_all.prediction->upper) + "]"
                                     : std::string())
              << "; the paper: 0.25.\n\n";
        else
            f << analysis::name(chi_all.outcome) << " (" << chi_all.reason << ").\n\n";
        // what each figure cost: the wall time of its points (one core each), a shared point in every figure it is in
        f << "## Cost\n\nWall-clock time per point (grandis study's record: the point's run and the load of its settled "
             "column; the fill and settling of each column, a few minutes once per geometry and seed, are not in the points' "
             "records), summed over the points each figure uses (a shared point counts in each), in hours; a point runs on "
             "`grandis study --threads` cores (1 unless given), and its cores' time, wall time x threads, is summed where "
             "every point of a row records its threads (\"-\" otherwise); a point resumed from a checkpoint records only "
             "its last piece, so a sum with resumed points is a lower bound:\n\n"
          << "| figure | points | wall-clock hours | core-hours | resumed points |\n|---|---|---|---|---|\n";
        auto cost_row = [&](const std::string& name, const std::function<bool(const point&)>& in) {
            double h = 0, core_h = 0;
            int n = 0, resumed = 0;
            bool every_thread_count = true;
            for (const auto& p : pts)
                if (in(p)) {
                    h += p.wall_time / 3600;
                    core_h += p.wall_time * p.threads / 3600;
                    every_thread_count = every_thread_count && p.threads > 0;
                    ++n;
                    resumed += p.resumed;
                }
            const std::string least = resumed ? " (at least)" : "";
            f << "| " << name << " | " << n << " | " << fmt(h, 2) << least << " | "
              << (every_thread_count && n > 0 ? fmt(core_h, 2) + least : std::string("-")) << " | " << resumed << " |\n";
        };
        auto at_sweep = [&](const point& p) { return same(p.pressure, sweep_pressure); };
        cost_row("Figs. 2-3 (" + reference + ", every P)", [&](const point& p) { return p.geometry == reference; });
        cost_row("Fig. 4 (rho)", [&](const point& p) {
            return at_sweep(p) && same(p.s.silo.silo_diameter, rs.silo.silo_diameter) && same(p.s.silo.orifice_diameter, rs.silo.orifice_diameter);
        });
        cost_row("Fig. 5 (D_o)", [&](const point& p) {
            return at_sweep(p) && same(p.s.silo.silo_diameter, rs.silo.silo_diameter) && same(p.s.grains.material_density, rs.grains.material_density);
        });
        cost_row("Fig. 6 (D_s)", [&](const point& p) {
            return at_sweep(p) && same(p.s.silo.orifice_diameter, rs.silo.orifice_diameter) && same(p.s.grains.material_density, rs.grains.material_density);
        });
        cost_row("all points", [](const point&) { return true; });
        f << "\n";
        if (!left_out.empty()) {
            f << "## Left out\n\nThese finished points are in no table, figure or fit: ";
            for (std::size_t i = 0; i < left_out.size(); ++i) f << (i ? "; " : "") << left_out[i];
            f << ".\n\n";
        }
        if (!clogs.empty()) f << clogging_markdown(clogs, pts);
        f << "## Points\n\n"
          << "Q_ini, Q_end: the exponential fit's at windows of " << fmt(o.window) << " s"
          << (o.min_windows > 0 ? " (shorter where fewer than " + std::to_string(o.min_windows) +
                                      " would fit in a point's discharge: the column window)"
                                : std::string())
          << ", weighted for shot noise (source `exponential`; analysis::fit_discharge_log), or the mean rate over M >= "
          << fmt(o.plateau_fraction) << " M0 (source `mean`: a free discharge, or a forced one whose rise the fit does not resolve). "
          << (o.window_spread > 0
                  ? "+- window: half the spread of Q_end over the windows " + fmt(1 - o.window_spread) + ", 1 and " +
                        fmt(1 + o.window_spread) +
                        " times the point's, over those the point's sampling allows and whose fits converge (k/n: k of n "
                        "windows' fits converge; '-': no spread); not in the interval. "
                  : std::string("No spread over windows (--window-spread 0). "))
          << "Theory: Eq. (eq-q-asint-inf) at M0 and Eq. (eq-q-inf) for the same scene with the measured bulk density.\n\n"
          << "| point | P (kPa) | rho (kg/m^3) | D_o (mm) | D_s (mm) | outcome | window (s) | source | Q_ini (g/s) | Q_end (g/s) | +- window (g/s) | M_decay (g) | theory Q_ini | theory Q_end | Eq. (eq:scaling) |\n"
          << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        auto with_interval = [](const interval& v) {
            return fmt(v.value * 1e3) + " [" + fmt(v.lower * 1e3) + ", " + fmt(v.upper * 1e3) + "]";
        };
        for (const auto& p : pts) {
            f << "| " << p.id << " | " << fmt(p.pressure / 1e3) << " | " << fmt(p.s.grains.material_density) << " | "
              << fmt(p.s.silo.orifice_diameter * 1e3) << " | " << fmt(p.s.silo.silo_diameter * 1e3) << " | " << p.outcome << " | "
              << fmt(p.window) << " | "
              << p.source << " | " << with_interval(p.q_ini) << " | " << with_interval(p.q_end) << " | "
              << (std::isfinite(p.q_end_window_half_range)
                      ? fmt(p.q_end_window_half_range * 1e3) + " (" + std::to_string(p.window_fits_converged) + "/" +
                            std::to_string(p.window_fits) + ")"
                      : std::string("-"))
              << " | "
              << (p.fit.estimates && p.source == "exponential" ? fmt(p.fit.estimates->decay_mass.value * 1e3) : std::string("-"))
              << " | " << fmt(p.theory_ini * 1e3) << " | " << (p.pressure > 0 ? fmt(p.theory_end * 1e3) : std::string("-")) << " | "
              << (p.pressure > 0 ? fmt(p.theory_empirical * 1e3) : std::string("-")) << " |\n";
        }
        f << "\n" << scenes_markdown(scenes);
        if (rq.twin) f << "\n" << twin_markdown({owned_points, exponents, scenes}, *rq.twin, rq.twin_dir);
        f.commit();
    }

    {
        auto f = open_out(out / "fits.json");
        f << fits.str() << '\n';
        f.commit();
    }
    if (!rq.print) return {owned_points, exponents, scenes};
    std::printf("grandis report: %zu points of %s; Q_free = %.5g kg/s (95 %% [%.5g, %.5g], %zu seed(s)); files in %s\n", pts.size(),
                study_dir.c_str(), q_free_i.value, q_free_i.lower, q_free_i.upper, free_ref.size(), out_dir.c_str());
    std::printf("%-24s %9s %-11s %12s %12s %12s %12s\n", "point", "P (Pa)", "source", "Q_ini/Qfree", "Q_end/Qfree", "theory ini", "theory end");
    for (const auto& p : pts)
        std::printf("%-24s %9.3g %-11s %12.4g %12.4g %12.4g %12s\n", p.id.c_str(), p.pressure, p.source.c_str(), p.q_ini.value / q_free,
                    p.q_end.value / q_free, p.theory_ini / q_free, p.pressure > 0 ? fmt(p.theory_end / q_free, 4).c_str() : "-");
    return {owned_points, exponents, scenes};
}

std::string twin_markdown(const report_output& mine, const report_output& twin, const std::string& twin_dir) {
    std::ostringstream f;
    f << "## Against the twin study (`" << twin_dir << "`)\n\n"
      << "The same scenes (geometry and pressure) in both studies: the ratio of this study's seed mean to the twin's, with "
         "a 95 % Welch interval (analysis::welch_ratio: the scatter between seeds of each study, unequal allowed). A ratio "
         "whose interval excludes 1 is a difference the seeds resolve.\n\n"
      << "| geometry | P (kPa) | seeds (this, twin) | Q_ini | Q_end | M_decay | Q_fast3 |";
    for (double h : heights) f << " Q(" << fmt(h) << " D_s) |";
    f << "\n|---|---|---|---|---|---|---|";
    for (std::size_t k = 0; k < heights.size(); ++k) f << "---|";
    f << "\n";
    auto ratio = [](const std::vector<double>& a, const std::vector<double>& b) {
        if (a.size() < 2 || b.size() < 2) return std::string("-");
        try {
            const auto r = analysis::welch_ratio(a, b);
            return fmt(r.value) + " [" + fmt(r.lower) + ", " + fmt(r.upper) + "]";
        } catch (const invalid_parameter&) {
            return std::string("-");
        }
    };
    auto values = [](const scene_group& g, const std::function<double(const point&)>& v, bool fitted_only) {
        std::vector<double> out;
        for (const auto* p : g.seeds)
            if ((!fitted_only || p->source == "exponential") && std::isfinite(v(*p))) out.push_back(v(*p));
        return out;
    };
    for (const auto& a : mine.scenes)
        for (const auto& b : twin.scenes) {
            if (a.geometry != b.geometry || !same(a.pressure, b.pressure)) continue;
            const bool forced = a.pressure > 0;
            f << "| " << a.geometry << " | " << fmt(a.pressure / 1e3) << " | " << a.seeds.size() << ", " << b.seeds.size() << " | "
              << ratio(values(a, [](const point& p) { return p.q_ini.value; }, forced), values(b, [](const point& p) { return p.q_ini.value; }, forced))
              << " | "
              << (forced ? ratio(values(a, [](const point& p) { return p.q_end.value; }, true), values(b, [](const point& p) { return p.q_end.value; }, true))
                         : std::string("-"))
              << " | "
              << (forced ? ratio(values(a, [](const point& p) { return p.fit.estimates->decay_mass.value; }, true),
                                 values(b, [](const point& p) { return p.fit.estimates->decay_mass.value; }, true))
                         : std::string("-"))
              << " | " << ratio(values(a, [](const point& p) { return p.q_fast3; }, false), values(b, [](const point& p) { return p.q_fast3; }, false))
              << " |";
            for (std::size_t k = 0; k < heights.size(); ++k)
                f << " " << ratio(values(a, [k](const point& p) { return p.q_at_height[k]; }, false),
                                  values(b, [k](const point& p) { return p.q_at_height[k]; }, false))
                  << " |";
            f << "\n";
        }
    f << "\nThe exponents of both studies, and this one's minus the twin's with a 95 % interval (the two fits' standard "
         "errors in quadrature, Student t at the smaller fit's degrees of freedom):\n\n"
      << "| sweep | quantity | this study | twin | difference |\n|---|---|---|---|---|\n";
    for (const auto& e : mine.exponents)
        for (const auto& t : twin.exponents) {
            if (e.figure != t.figure || e.quantity != t.quantity) continue;
            auto cell = [](const exponent_row& r) {
                if (!r.fit.estimates) return std::string(analysis::name(r.fit.outcome));
                return fmt(r.fit.estimates->exponent.value) + " [" + fmt(r.fit.estimates->exponent.lower) + ", " +
                       fmt(r.fit.estimates->exponent.upper) + "]";
            };
            f << "| " << e.figure << " | " << e.quantity << " | " << cell(e) << " | " << cell(t) << " | ";
            if (e.fit.estimates && t.fit.estimates && std::min(e.fit.samples, t.fit.samples) > 2) {
                const auto& a = e.fit.estimates->exponent;
                const auto& b = t.fit.estimates->exponent;
                const double d = a.value - b.value;
                const double half = analysis::student_t_95(std::min(e.fit.samples, t.fit.samples) - 2) *
                                    std::hypot(a.standard_error, b.standard_error);
                f << fmt(d) << " [" << fmt(d - half) << ", " << fmt(d + half) << "]";
            } else {
                f << "-";
            }
            f << " |\n";
        }
    return f.str();
}

int run_report(int argc, char** argv) {
    return cli::guarded("grandis report", [&]() -> int {
        std::string study_dir, out_dir, reference = "g12";
        settings o;
        double sweep_pressure = 4e4, high_pressure = 1e4, low_pressure = 7e3;
        cli::options opt("grandis report",
                         "The validation study's results (docs/validation.md): every finished point of a grandis study folder\n"
                         "fitted by the paper's exponential Q(M) (arXiv:2509.04368, Fig. 2), the sweeps of Figs. 3-6 as power\n"
                         "laws with 95 % intervals, chi of Eq. (eq:scaling) (Fig. 7), and the theory for the same scenes. Writes\n"
                         "CSV files, fits.json and results.md into --out; docs/figures/study/study.gp draws them.");
        opt.add("study", study_dir, "DIR", "the study's folder (grandis study --out): its points/ are read");
        opt.add("out", out_dir, "DIR", "where the CSV files and fits.json go (created if missing)");
        opt.add("reference", reference, "NAME", "the geometry whose free discharge gives Q_free and whose pressures form Fig. 3");
        opt.add("window", o.window, "s", "window of each least-squares slope of the discharged mass");
        opt.add("skip", o.skip, "s", "leave out the first seconds after the unplug (the start-up)");
        opt.add("min-windows", o.min_windows, "count",
                "shorten a point's window so that at least this many fit in its discharge (not below 3 sample intervals; 0: off)");
        opt.add("window-spread", o.window_spread, "1",
                "refit each point with windows (1 -+ this) x --window; points.csv gives half the spread of Q_ini and Q_end");
        opt.add("plateau-fraction", o.plateau_fraction, "1", "the mean rate uses the windows with M >= this fraction of M0");
        opt.add("sweep-pressure", sweep_pressure, "Pa", "the pressure of the density, orifice and silo sweeps (Figs. 4-6)");
        opt.add("high-pressure", high_pressure, "Pa", "Fig. 3's high-pressure power law uses P >= this");
        opt.add("low-pressure", low_pressure, "Pa", "Peng et al.'s linear law is fitted on 0 < P <= this");
        std::string twin_dir;
        opt.add("twin", twin_dir, "DIR",
                "a second study of the same scenes (another material or code): results.md compares the two (ratios of the "
                "seed means with Welch intervals, differences of the exponents)");
        if (!opt.parse(argc, argv)) return 0;
        if (study_dir.empty()) throw cli::usage_error("flag --study: a study folder is required");
        if (out_dir.empty()) throw cli::usage_error("flag --out: an output folder is required");
        if (!(o.window > 0 && std::isfinite(o.window))) throw cli::usage_error("flag --window: " + cli::options::format(o.window) + " is not in (0, inf) s");
        if (o.min_windows < 0) throw cli::usage_error("flag --min-windows: " + std::to_string(o.min_windows) + " is not in [0, inf)");
        if (!(o.window_spread >= 0 && o.window_spread < 1))
            throw cli::usage_error("flag --window-spread: " + cli::options::format(o.window_spread) + " is not in [0, 1)");
        if (!(o.skip >= 0 && std::isfinite(o.skip))) throw cli::usage_error("flag --skip: " + cli::options::format(o.skip) + " is not in [0, inf) s");
        if (!(o.plateau_fraction >= 0 && o.plateau_fraction < 1))
            throw cli::usage_error("flag --plateau-fraction: " + cli::options::format(o.plateau_fraction) + " is not in [0, 1)");
        for (auto [name, v] : {std::pair{"sweep-pressure", sweep_pressure}, {"high-pressure", high_pressure}, {"low-pressure", low_pressure}})
            if (!(v > 0 && std::isfinite(v))) throw cli::usage_error(std::string("flag --") + name + ": " + cli::options::format(v) + " is not in (0, inf) Pa");
        report_request rq;
        rq.study_dir = study_dir;
        rq.out_dir = out_dir;
        rq.reference = reference;
        rq.o = o;
        rq.sweep_pressure = sweep_pressure;
        rq.high_pressure = high_pressure;
        rq.low_pressure = low_pressure;
        if (twin_dir.empty()) {
            write_report(rq);
            return 0;
        }
        // the twin first, its own files in a scratch folder (its study has its own report);
        // a refused main study leaves nothing the run made
        std::error_code ec;
        const bool out_existed = fs::exists(out_dir, ec);
        report_request tq = rq;
        tq.study_dir = twin_dir;
        tq.out_dir = (fs::temp_directory_path() / ("grandis-report-twin-" + std::to_string(::getpid()))).string();
        tq.print = false;
        try {
            const report_output twin = write_report(tq);
            fs::remove_all(tq.out_dir, ec);
            rq.twin = &twin;
            rq.twin_dir = twin_dir;
            write_report(rq);
        } catch (...) {
            fs::remove_all(tq.out_dir, ec);
            if (!out_existed) fs::remove_all(out_dir, ec);
            throw;
        }
        return 0;
    });
}

cli::registrar reg{{"report", "the validation study's figures and fits from a grandis study folder", &run_report}};

}  // namespace
