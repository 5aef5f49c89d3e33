// Judges the final-stage variants of the balance (energy/final_stage.hpp) by prediction:
// each model's one constant (at most) is fitted on some of a study's scenes and predicts
// the others (analysis/holdout.hpp). docs/reports/final_stage.md, "Judged by prediction",
// shows its tables; docs/figures/final_stage_judge.sh runs it.
//
//   final_stage_judge REPORT_POINTS.csv POINTS_DIR OUT_DIR
//
// REPORT_POINTS.csv: `grandis report`'s points.csv of the study (each seed's Q_end with
// its fit's outcome, the scene); POINTS_DIR: the study's points/ (each seed's discharge
// log ID.csv, for the measured Q(M)). The scenes are the piston points with
// P > 10 g rho_b D_s (Eq. eq:scaling's range) and at least two seeds whose exponential fit
// converged. Each scene is assigned to the sweep that moves it from the reference point
// (D_s = 12 mm, D_o = 6 mm, rho = 2500 kg/m^3, 40 kPa): pressure, orifice, silo or
// density; the reference point is a group of its own and always in the fit.
//
// The judging:
// - leave one sweep out: each sweep predicted by a fit on the others; leave one scene out;
//   and the fit on every scene (in sample);
// - a prediction passes where it lies in its scene's 95 % prediction interval for a new
//   seed (the seeds' scatter included); the bar is the fraction of the DEM's own seeds that
//   lie in the interval of their scene's other seeds;
// - the measured rates: each seed's Q(M) in 0.05 s windows (0.1 s after the first grain
//   left, until the flow stops), against the model's rate measured the same way (its own
//   M(t) through the window's mean mass, dM/dt = -Q(M), and the least-squares slope over
//   the window), as an RMS log residual; the DEM's own is each seed against the mean log Q of its scene's other
//   seeds at the same mass;
// - the local exponents over each sweep, the models' against the DEM's 95 % interval.
// The constants are fitted by least squares in ln Q_end on the seeds of the training scenes
// (they are constants of the final stage); the measured Q(M) then tests the whole curve.
// Writes OUT_DIR/final_stage_judge.csv (one row per scene) and the tables (markdown) on stdout.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <boost/math/tools/minima.hpp>

#include <grandis/analysis/fits.hpp>
#include <grandis/analysis/holdout.hpp>
#include <grandis/core/csv.hpp>
#include <grandis/energy/final_stage.hpp>
#include <grandis/flow/empirical.hpp>
#include <grandis/rheology/friction_hill.hpp>

using namespace grandis;

namespace {

struct window {
    double mass, rate, length;  // kg, kg/s, s
};

// A model's rate as windowed_flow_rate measures it on a window of this length whose mean
// mass is `mass`: its M(t) through that mass at the window's middle (midpoint steps, 16 a
// half), sampled at 9 times across the window, and the least-squares slope of the
// discharged mass.
template <class Rate>
double windowed_model_rate(Rate&& q, double mass, double length) {
    constexpr int half = 8, steps = 2;
    std::vector<double> t(2 * half + 1), m(2 * half + 1);
    const double h = 0.5 * length / half;
    m[half] = mass;
    for (int dir : {1, -1})
        for (int i = 0; i < half; ++i) {
            double M = m[static_cast<std::size_t>(half + dir * i)];
            for (int k = 0; k < steps; ++k) {
                const double dt = h / steps;
                const double mid = std::max(0.0, M - dir * 0.5 * dt * q(std::max(0.0, M)));
                M = std::max(0.0, M - dir * dt * q(mid));
            }
            m[static_cast<std::size_t>(half + dir * (i + 1))] = M;
        }
    double st = 0, sm = 0, stt = 0, stm = 0;
    for (int i = 0; i <= 2 * half; ++i) {
        const double ti = (i - half) * h, dm = -m[static_cast<std::size_t>(i)];  // discharged mass, up to a constant
        st += ti, sm += dm, stt += ti * ti, stm += ti * dm;
    }
    const double n = 2 * half + 1;
    return (stm - st * sm / n) / (stt - st * st / n);
}

struct seed_data {
    std::string id;
    double q_end = std::nan("");  // the exponential fit's Q_end (kg/s); NaN where it did not converge
    std::vector<window> windows;
    std::vector<double> base_mass, base_pressure;  // each discharge row's M (kg) and the DEM's base force / A_s (Pa)
    // the DEM's powers summed over the rows of a stage (W): the final stage M < M0/5, the start 0.5 M0 <= M < 0.9 M0
    struct stage {
        double piston = 0, outflow = 0, dissipated = 0, elastic = 0, kinetic = 0, q_cubed = 0;
    } end, start;
};

struct scene_data {
    std::string name, sweep;
    scene<double> s;
    double mass0 = 0;        // the column's initial mass (kg), the first seed's  // the swept quantity: P (Pa), D_e (m), D_s (m), rho_b (kg/m^3)
    std::vector<seed_data> seeds;
    std::vector<double> q_ends() const {
        std::vector<double> v;
        for (const auto& sd : seeds)
            if (std::isfinite(sd.q_end) && sd.q_end > 0) v.push_back(sd.q_end);
        return v;
    }
};

std::string fmt(double v, int digits = 3) {
    if (!std::isfinite(v)) return "-";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

double cell(const csv_table& t, const std::vector<std::string>& row, const char* name) {
    const auto k = t.column(name);
    if (!k) throw invalid_parameter(std::string("column ") + name, 0, "present in the report's points.csv");
    return csv_number((*k < row.size()) ? row[*k] : std::string(), true).value_or(std::nan(""));
}

std::string text_cell(const csv_table& t, const std::vector<std::string>& row, const char* name) {
    const auto k = t.column(name);
    if (!k || *k >= row.size()) throw invalid_parameter(std::string("column ") + name, 0, "present in the report's points.csv");
    return row[*k];
}

// The measured Q(M) of one seed: 0.05 s windows from 0.1 s after the first grain left to
// the last sample whose discharged mass grew.
std::vector<window> measured_windows(const std::filesystem::path& log) {
    const csv_table t = csv_read(log.string());
    const auto ct = t.column("t_s"), cm = t.column("discharged_mass_kg"), cM = t.column("M_kg");
    if (!ct || !cm || !cM) throw invalid_parameter("discharge log " + log.string(), 0, "columns t_s, discharged_mass_kg, M_kg");
    std::vector<double> time, out, in;
    for (const auto& r : t.rows) {
        time.push_back(csv_number(r[*ct]).value_or(std::nan("")));
        out.push_back(csv_number(r[*cm]).value_or(std::nan("")));
        in.push_back(csv_number(r[*cM]).value_or(std::nan("")));
    }
    std::size_t first = 0, last = 0;
    while (first < out.size() && !(out[first] > 0)) ++first;
    for (std::size_t i = 1; i < out.size(); ++i)
        if (out[i] > out[i - 1]) last = i;
    if (first >= out.size() || last <= first) return {};
    std::size_t begin = first;
    while (begin < last && time[begin] < time[first] + 0.1) ++begin;
    if (last < begin + 8) return {};
    const auto span = [&](const std::vector<double>& v) {
        return std::span<const double>(v.data() + begin, last + 1 - begin);
    };
    std::vector<window> w;
    for (const auto& r : analysis::windowed_flow_rate(span(time), span(out), span(in), 0.05))
        if (r.flow_rate > 0 && r.mass > 0) w.push_back({r.mass, r.flow_rate, 0.05});
    return w;
}

// The DEM's base pressure (base force / A_s) on the rows of the discharge (the first grain
// gone, grains left).
// and its powers in the final stage and at the start (the rows' interval averages, summed).
void read_base_pressure(const std::filesystem::path& log, seed_data& sd, double mass0) {
    const csv_table t = csv_read(log.string());
    const auto cp = t.column("base_pressure_Pa"), cm = t.column("discharged_mass_kg"), cM = t.column("M_kg");
    if (!cp || !cm || !cM) return;
    auto value = [&](const std::vector<std::string>& r, const char* name) {
        const auto k = t.column(name);
        return k ? csv_number(r[*k], true).value_or(std::nan("")) : std::nan("");
    };
    for (const auto& r : t.rows) {
        const double p = csv_number(r[*cp]).value_or(std::nan("")), out = csv_number(r[*cm]).value_or(0), in = csv_number(r[*cM]).value_or(0);
        if (out > 0 && in > 0 && std::isfinite(p)) sd.base_mass.push_back(in), sd.base_pressure.push_back(p);
        if (!(out > 0)) continue;
        seed_data::stage* st = in < 0.2 * mass0 ? &sd.end : (in >= 0.5 * mass0 && in < 0.9 * mass0) ? &sd.start : nullptr;
        const double q = value(r, "Q_smooth_kg_per_s");
        if (!st || !(q > 0)) continue;
        st->piston += value(r, "W_p_W");
        st->outflow += value(r, "W_out_W");
        st->dissipated += value(r, "W_d_W");
        st->elastic += value(r, "dE_el_dt_W");
        st->kinetic += value(r, "dK_dt_W");
        st->q_cubed += q * q * q;
    }
}

std::vector<scene_data> read_scenes(const std::string& report_points, const std::filesystem::path& points_dir,
                                    std::vector<std::string>& left_out) {
    const csv_table t = csv_read(report_points);
    std::map<std::string, scene_data> by_name;
    std::vector<std::string> order;
    for (const auto& r : t.rows) {
        const std::string id = text_cell(t, r, "id"), geometry = text_cell(t, r, "geometry");
        const double pressure = cell(t, r, "P_Pa");
        scene<double> s;
        s.silo.silo_diameter = cell(t, r, "Ds_m");
        s.silo.orifice_diameter = cell(t, r, "Do_m");
        s.grains.diameter = (s.silo.orifice_diameter - cell(t, r, "De_m")) / s.constants.k;
        s.grains.material_density = cell(t, r, "rho_kg_per_m3");
        s.grains.packing_fraction = cell(t, r, "bulk_density_kg_per_m3") / s.grains.material_density;
        s.piston_mass = pressure * silo_area(s) / s.gravity;
        if (!(pressure > 10 * s.gravity * bulk_density(s) * s.silo.silo_diameter)) {
            left_out.push_back(id);
            continue;
        }
        const std::string name = geometry + " " + fmt(pressure / 1000, 3) + " kPa";
        if (!by_name.count(name)) {
            order.push_back(name);
            scene_data sc;
            sc.name = name;
            sc.s = s;
            const bool ref_ds = std::abs(s.silo.silo_diameter - 0.012) < 1e-9, ref_do = std::abs(s.silo.orifice_diameter - 0.006) < 1e-9;
            const bool ref_rho = std::abs(s.grains.material_density - 2500) < 1e-6, ref_p = std::abs(pressure - 40000) < 400;
            const int moved = !ref_ds + !ref_do + !ref_rho + !ref_p;
            sc.sweep = moved == 0 ? "reference" : moved > 1 ? "other" : !ref_p ? "pressure" : !ref_do ? "orifice" : !ref_ds ? "silo" : "density";
            sc.mass0 = cell(t, r, "M0_kg");
            by_name[name] = sc;
        }
        seed_data sd;
        sd.id = id;
        if (text_cell(t, r, "fit_outcome") == "converged") sd.q_end = cell(t, r, "Q_end_kg_per_s");
        sd.windows = measured_windows(points_dir / (id + ".csv"));
        read_base_pressure(points_dir / (id + ".csv"), sd, cell(t, r, "M0_kg"));
        auto& sc = by_name[name];
        // the scene's bulk density: the mean over its seeds
        const double n = static_cast<double>(sc.seeds.size());
        sc.s.grains.packing_fraction = (n * sc.s.grains.packing_fraction + s.grains.packing_fraction) / (n + 1);
        sc.s.piston_mass = pressure * silo_area(sc.s) / sc.s.gravity;
        sc.seeds.push_back(sd);
    }
    std::vector<scene_data> out;
    for (const auto& name : order) {
        auto& sc = by_name[name];
        if (sc.q_ends().size() < 2) {
            for (const auto& sd : sc.seeds) left_out.push_back(sd.id);
            continue;
        }
        out.push_back(sc);
    }
    return out;
}

// A model: its name, whether it has a Q(M) (a balance) or only Q_end (a rate law), its
// constant's name and range (none: no constant), and its rate Q(M) for a scene and constant.
struct model {
    std::string name, constant;
    double lo = 0, hi = 0;  // the constant's search range
    bool has_curve = true;
    std::function<double(const scene<double>&, double constant, double mass)> rate;
    bool fitted() const { return !constant.empty(); }
};

std::vector<model> models() {
    auto cone = [](const scene<double>& s) {
        const auto w = stress::make_walters(s);
        return rheology::stagnant_cone_height(s, w);
    };
    std::vector<model> m;
    m.push_back({"paper, Eq. (diff)", "", 0, 0, true,
                 [](const scene<double>& s, double, double M) { return energy::make_quasi_static_balance(s).flow_rate(M); }});
    m.push_back({"A: plug-flow K_in", "", 0, 0, true, [](const scene<double>& s, double, double M) {
                     return energy::make_plug_flow_balance(s, stress::make_walters(s), 1.0).flow_rate(M);
                 }});
    m.push_back({"B: temperature", "theta", 0, 50, true, [](const scene<double>& s, double theta, double M) {
                     return energy::make_granular_temperature_balance(s, stress::make_walters(s), theta).flow_rate(M);
                 }});
    m.push_back({"C: flat base", "lambda", 0, 3, true, [cone](const scene<double>& s, double lambda, double M) {
                     const double q = energy::make_flat_base_balance(s, stress::make_walters(s), lambda, cone(s)).flow_rate(M);
                     return std::isfinite(q) ? q : 0.0;
                 }});
    m.push_back({"C, lambda = 1", "", 0, 0, true, [cone](const scene<double>& s, double, double M) {
                     return energy::make_flat_base_balance(s, stress::make_walters(s), 1.0, cone(s)).flow_rate(M);
                 }});
    // D: the friction hill of a layer h0 thick that stays between piston and base (Q_end only)
    m.push_back({"D: friction hill", "h0 (m)", 1e-4, 0.02, false, [](const scene<double>& s, double h0, double) {
                     const double share = rheology::friction_hill_pressure_ratio(0.5 * s.silo.silo_diameter, 0.5 * s.silo.orifice_diameter,
                                                                                 h0, s.constants.mu_o);
                     const double outlet = energy::make_quasi_static_balance(s).term<energy::outflow_term<double>>().outlet_mass_per_length;
                     return outlet * std::sqrt(2 * piston_pressure(s) * share / bulk_density(s));  // Eq. (eq-q-inf) with eps = p_o / P
                 }});
    m.push_back({"Eq. (eq:scaling), chi = 0.25", "", 0, 0, false,
                 [](const scene<double>& s, double, double) { return flow::final_rate_empirical(s).flow_rate; }});
    m.push_back({"Eq. (eq:scaling), chi fitted", "chi", 0.01, 2, false, [](const scene<double>& s, double chi, double) {
                     return chi / s.constants.chi * flow::final_rate_empirical(s).flow_rate;
                 }});
    return m;
}

// Sum of squared log residuals of a model's Q_end against every seed's Q_end on the
// training scenes. A rate that is not positive (an arrested flow) costs as a factor e^5.
double misfit(const model& m, const std::vector<scene_data>& scenes, const std::vector<std::size_t>& training, double c) {
    double sum = 0;
    for (std::size_t i : training) {
        const double q = m.rate(scenes[i].s, c, 0);
        for (double measured : scenes[i].q_ends()) {
            const double r = q > 0 && std::isfinite(q) ? std::log(q / measured) : 5.0;
            sum += r * r;
        }
    }
    return sum;
}

double fit_constant(const model& m, const std::vector<scene_data>& scenes, const std::vector<std::size_t>& training) {
    if (!m.fitted()) return std::nan("");
    // a coarse scan first (the misfit of C has a cliff where a scene arrests), then Brent
    const int n = 60;
    double best = m.lo, best_f = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= n; ++k) {
        const double c = m.lo + (m.hi - m.lo) * k / n, f = misfit(m, scenes, training, c);
        if (f < best_f) best_f = f, best = c;
    }
    const double step = (m.hi - m.lo) / n;
    return boost::math::tools::brent_find_minima([&](double c) { return misfit(m, scenes, training, c); },
                                                 std::max(m.lo, best - step), std::min(m.hi, best + step), 40)
        .first;
}

// The RMS log residual of Q(M) over a scene's seeds' windows against `reference(seed, mass)`.
// Windows with M >= mass_max do not count.
template <class Reference>
double curve_residual(const scene_data& sc, Reference&& reference, double mass_max = std::numeric_limits<double>::infinity()) {
    std::vector<double> p, m;
    for (std::size_t k = 0; k < sc.seeds.size(); ++k)
        for (const auto& w : sc.seeds[k].windows) {
            if (w.mass >= mass_max) continue;
            const double q = reference(k, w);
            if (std::isfinite(q) && q > 0) p.push_back(q), m.push_back(w.rate);
        }
    return analysis::rms_log_residual(p, m);
}

// The mean log rate of a seed's windows at a mass, by linear interpolation in M (NaN
// outside its windows' masses).
double seed_log_rate(const seed_data& sd, double mass) {
    const auto& w = sd.windows;
    for (std::size_t i = 1; i < w.size(); ++i) {
        const double a = w[i - 1].mass, b = w[i].mass;
        if ((mass <= a && mass >= b) || (mass >= a && mass <= b)) {
            const double f = a == b ? 0 : (mass - a) / (b - a);
            return (1 - f) * std::log(w[i - 1].rate) + f * std::log(w[i].rate);
        }
    }
    return std::nan("");
}

}  // namespace

int main(int argc, char** argv) try {
    if (argc != 4) {
        std::cerr << "usage: final_stage_judge REPORT_POINTS.csv POINTS_DIR OUT_DIR\n";
        return 2;
    }
    std::vector<std::string> left_out;
    const std::vector<scene_data> scenes = read_scenes(argv[1], argv[2], left_out);
    if (scenes.size() < 3) throw invalid_parameter("scenes", static_cast<double>(scenes.size()), "at least 3 with 2 fitted seeds");
    std::vector<analysis::replicate_scene> reps;
    for (const auto& sc : scenes) reps.push_back({sc.name, sc.sweep, sc.q_ends()});
    const auto ms = models();
    const std::size_t nm = ms.size();

    std::map<std::string, int> per_sweep;
    for (const auto& sc : scenes) ++per_sweep[sc.sweep];
    std::vector<std::size_t> all(scenes.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    struct judged {
        double constant;                          // on every scene
        std::vector<double> in_sample, by_sweep, by_scene;  // Q_end per scene
        std::vector<double> curve_by_sweep;       // RMS log residual per scene, constant without its sweep
        std::vector<double> curve_end_by_sweep;   // the same over the windows with M < M0 / 3
        std::vector<double> sweep_constants;      // per sweep held out
        std::map<std::string, double> without;    // the constant fitted without each sweep
    };
    std::vector<judged> J(nm);
    for (std::size_t k = 0; k < nm; ++k) {
        const auto& m = ms[k];
        std::map<std::vector<std::size_t>, double> fits;  // the constant of each training set, fitted once
        auto fit = [&](const std::vector<std::size_t>& training) {
            const auto it = fits.find(training);
            return it != fits.end() ? it->second : fits[training] = fit_constant(m, scenes, training);
        };
        auto predict = [&](double c, std::size_t i) { return m.rate(scenes[i].s, c, 0); };
        J[k].constant = fit(all);
        for (std::size_t i = 0; i < scenes.size(); ++i) J[k].in_sample.push_back(predict(J[k].constant, i));
        J[k].by_sweep = analysis::leave_one_group_out(reps, fit, predict);
        J[k].by_scene = analysis::leave_one_scene_out(reps, fit, predict);
        for (const auto& [sweep, n] : per_sweep) {
            std::vector<std::size_t> training;
            for (std::size_t i = 0; i < scenes.size(); ++i)
                if (scenes[i].sweep != sweep) training.push_back(i);
            J[k].without[sweep] = fit(training);
            if (sweep != "reference") J[k].sweep_constants.push_back(J[k].without[sweep]);
        }
        for (const auto& sc : scenes) {
            const double c = J[k].without[sc.sweep];
            auto q = [&](std::size_t, const window& w) {
                return windowed_model_rate([&](double M) { return m.rate(sc.s, c, M); }, w.mass, w.length);
            };
            J[k].curve_by_sweep.push_back(m.has_curve ? curve_residual(sc, q) : std::nan(""));
            J[k].curve_end_by_sweep.push_back(m.has_curve ? curve_residual(sc, q, sc.mass0 / 3) : std::nan(""));
        }
    }
    // the DEM's own: each seed against its scene's other seeds
    std::vector<double> dem_curve, dem_curve_end;
    for (const auto& sc : scenes) {
        auto others = [&](std::size_t seed, const window& w) {
            const double M = w.mass;
            double sum = 0;
            int n = 0;
            for (std::size_t j = 0; j < sc.seeds.size(); ++j) {
                if (j == seed) continue;
                const double l = seed_log_rate(sc.seeds[j], M);
                if (std::isfinite(l)) sum += l, ++n;
            }
            return n > 0 ? std::exp(sum / n) : std::nan("");
        };
        dem_curve.push_back(curve_residual(sc, others));
        dem_curve_end.push_back(curve_residual(sc, others, sc.mass0 / 3));
    }
    const auto bar = analysis::replicate_coverage(reps);

    // The summary.
    auto frac = [](const analysis::coverage& c) { return std::to_string(c.inside) + " of " + std::to_string(c.total); };
    std::cout << "Scenes: " << scenes.size() << " (";
    bool first = true;
    for (const auto& [sweep, n] : per_sweep) std::cout << (first ? "" : ", ") << sweep << ' ' << n, first = false;
    std::cout << "). The DEM's own seeds inside their scene's other seeds' 95 % prediction interval: " << frac(bar) << " ("
              << fmt(100 * bar.fraction.value) << " %, 95 % [" << fmt(100 * bar.fraction.lower) << ", " << fmt(100 * bar.fraction.upper)
              << "]).\n\n";
    std::cout << "| model | constant, all scenes [range without one sweep] | Q_end inside, in sample | leave one scene out | leave one "
                 "sweep out | Q(M) RMS log residual, sweeps held out: whole curve, median [max] | M < M0/3 |\n|---|---|---|---|---|---|---|\n";
    auto median_max = [](std::vector<double> v) {
        v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
        if (v.empty()) return std::string("-");
        std::sort(v.begin(), v.end());
        return fmt(v[v.size() / 2], 2) + " [" + fmt(v.back(), 2) + "]";
    };
    for (std::size_t k = 0; k < nm; ++k) {
        std::string constant = "none";
        if (ms[k].fitted()) {
            const auto [lo, hi] = std::minmax_element(J[k].sweep_constants.begin(), J[k].sweep_constants.end());
            constant = ms[k].constant + " = " + fmt(J[k].constant) + " [" + fmt(*lo) + ", " + fmt(*hi) + "]";
        }
        std::cout << "| " << ms[k].name << " | " << constant << " | " << frac(analysis::prediction_coverage(reps, J[k].in_sample)) << " | "
                  << frac(analysis::prediction_coverage(reps, J[k].by_scene)) << " | "
                  << frac(analysis::prediction_coverage(reps, J[k].by_sweep)) << " | " << median_max(J[k].curve_by_sweep) << " | "
                  << median_max(J[k].curve_end_by_sweep) << " |\n";
    }
    std::cout << "| DEM, another seed | - | " << frac(bar) << " | | | " << median_max(dem_curve) << " | " << median_max(dem_curve_end)
              << " |\n";

    // Per sweep held out: Q_end inside and the curves' residual.
    std::cout << "\nEach sweep predicted by the fit on the others (Q_end inside its scenes' intervals; Q(M) RMS log residual, median over "
                 "the sweep's scenes):\n\n| sweep | scenes |";
    for (const auto& m : ms) std::cout << ' ' << m.name << " |";
    std::cout << " DEM, another seed |\n|---|---|";
    for (std::size_t k = 0; k <= nm; ++k) std::cout << "---|";
    std::cout << '\n';
    for (const auto& [sweep, n] : per_sweep) {
        std::vector<analysis::replicate_scene> sub;
        std::vector<std::size_t> idx;
        for (std::size_t i = 0; i < scenes.size(); ++i)
            if (scenes[i].sweep == sweep) sub.push_back(reps[i]), idx.push_back(i);
        std::cout << "| " << sweep << " | " << n << " |";
        for (std::size_t k = 0; k < nm; ++k) {
            std::vector<double> q, r;
            for (std::size_t i : idx) q.push_back(J[k].by_sweep[i]), r.push_back(J[k].curve_by_sweep[i]);
            std::cout << ' ' << frac(analysis::prediction_coverage(sub, q)) << ", " << median_max(r) << " |";
        }
        std::vector<double> r;
        for (std::size_t i : idx) r.push_back(dem_curve[i]);
        std::cout << ' ' << frac(analysis::replicate_coverage(sub)) << ", " << median_max(r) << " |\n";
    }

    // Exponents over each sweep (the reference point included): the DEM's from every
    // seed's Q_end, the models' from their predictions without the sweep.
    std::cout << "\nLocal exponents of Q_end over each sweep (the reference point included; the DEM's power-law fit over every "
                 "seed, 95 % interval; the models' over their predictions with the sweep held out; ✓ inside):\n\n| sweep |  DEM |";
    for (const auto& m : ms) std::cout << ' ' << m.name << " |";
    std::cout << "\n|---|---|";
    for (std::size_t k = 0; k < nm; ++k) std::cout << "---|";
    std::cout << '\n';
    for (const auto& [sweep, n] : per_sweep) {
        if (sweep == "reference" || sweep == "other") continue;
        std::vector<double> x, y, per_model_x;
        std::vector<std::vector<double>> ym(nm);
        for (std::size_t i = 0; i < scenes.size(); ++i) {
            if (scenes[i].sweep != sweep && scenes[i].sweep != "reference") continue;
            const double xv = sweep == "pressure" ? piston_pressure(scenes[i].s) : sweep == "orifice" ? effective_orifice_diameter(scenes[i].s)
                              : sweep == "silo" ? scenes[i].s.silo.silo_diameter : bulk_density(scenes[i].s);
            for (double q : reps[i].values) x.push_back(xv), y.push_back(q);
            per_model_x.push_back(xv);
            for (std::size_t k = 0; k < nm; ++k)
                ym[k].push_back(ms[k].rate(scenes[i].s, J[k].without[sweep], 0));
        }
        std::cout << "| " << sweep << " (" << per_model_x.size() << " scenes) |";
        const auto dem = analysis::fit_power_law(x, y);
        if (!dem.converged() || per_model_x.size() < 3) {
            std::cout << " too few scenes |\n";
            continue;
        }
        const auto& e = dem.estimates->exponent;
        std::cout << ' ' << fmt(e.value) << " [" << fmt(e.lower) << ", " << fmt(e.upper) << "] |";
        for (std::size_t k = 0; k < nm; ++k) {
            bool ok = true;
            for (double v : ym[k]) ok = ok && std::isfinite(v) && v > 0;
            const auto f = ok ? analysis::fit_power_law(per_model_x, ym[k]) : analysis::power_law_fit{};
            if (!ok || !f.converged()) {
                std::cout << " arrests |";
                continue;
            }
            const double v = f.estimates->exponent.value;
            std::cout << ' ' << fmt(v) << (e.covers(v) ? " ✓" : "") << " |";
        }
        std::cout << '\n';
    }
    // Where the stresses stand: the DEM's base pressure against Walters' sigma^0_zz(z) at the
    // same column height z = M / (rho_b A_s).
    std::cout << "\nThe DEM's base pressure (base force / A_s) over Walters' sigma^0_zz(z), Eq. (diff)'s base stress, at "
                 "z = M / (rho_b A_s): the median over the discharge's rows of each seed (range over the seeds), the column's "
                 "upper two thirds (M > M0/3) and its last third:\n\n| scene | M > M0/3 | M < M0/3 |\n|---|---|---|\n";
    for (const auto& sc : scenes) {
        const stress::walters_stress<double> walters(stress::make_walters(sc.s));
        std::vector<double> upper, lower;
        for (const auto& sd : sc.seeds) {
            std::vector<double> hi, lo;
            for (std::size_t i = 0; i < sd.base_mass.size(); ++i) {
                const double z = sd.base_mass[i] / (bulk_density(sc.s) * silo_area(sc.s));
                const double r = sd.base_pressure[i] / walters.column(z).base_sigma_zz;
                (sd.base_mass[i] > sc.mass0 / 3 ? hi : lo).push_back(r);
            }
            auto median = [](std::vector<double> v) {
                if (v.empty()) return std::nan("");
                std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
                return v[v.size() / 2];
            };
            upper.push_back(median(hi));
            lower.push_back(median(lo));
        }
        auto range = [](const std::vector<double>& v) {
            const auto [a, b] = std::minmax_element(v.begin(), v.end());
            return fmt(*a, 2) + "-" + fmt(*b, 2);
        };
        std::cout << "| " << sc.name << " | " << range(upper) << " | " << range(lower) << " |\n";
    }
    // Where the piston's power goes in the final stage, and the outflow's kinetic coefficient.
    std::cout << "\nThe DEM's powers in the final stage (M < M0/5), as shares of the piston's (the sums over the rows; range over "
                 "the seeds), beside the share eps = H(0) g rho_b / P that reaches the outflow in the paper's balance and in C at "
                 "its fitted lambda; kappa = W_out / (c_out Q^3), the DEM's outflow power over Eq. (wout)'s at the same Q_smooth "
                 "(c_out = 1/(2 (rho_o A_o)^2), the library's rho_o and D_e), at the start (0.5-0.9 M0) and in the final stage:\n\n"
                 "| scene | W_out / W_p | W_d / W_p | dE_el/dt / W_p | dK/dt / W_p | eps, paper | eps, C | kappa, start | kappa, end |\n"
                 "|---|---|---|---|---|---|---|---|---|\n";
    std::size_t flat_index = 0;
    for (std::size_t k = 0; k < nm; ++k)
        if (ms[k].name == "C: flat base") flat_index = k;
    for (const auto& sc : scenes) {
        const auto w = stress::make_walters(sc.s);
        const auto paper = energy::make_quasi_static_balance(sc.s, w);
        const auto flat = energy::make_flat_base_balance(sc.s, w, J[flat_index].constant, rheology::stagnant_cone_height(sc.s, w));
        const double to_share = sc.s.gravity * bulk_density(sc.s) / piston_pressure(sc.s);
        const double c_out = paper.term<energy::outflow_term<double>>().rate_cubed();
        std::vector<double> out, dis, el, kin, k0, k1;
        for (const auto& sd : sc.seeds) {
            if (!(sd.end.piston > 0)) continue;
            out.push_back(sd.end.outflow / sd.end.piston);
            dis.push_back(sd.end.dissipated / sd.end.piston);
            el.push_back(sd.end.elastic / sd.end.piston);
            kin.push_back(sd.end.kinetic / sd.end.piston);
            if (sd.start.q_cubed > 0) k0.push_back(sd.start.outflow / (c_out * sd.start.q_cubed));
            if (sd.end.q_cubed > 0) k1.push_back(sd.end.outflow / (c_out * sd.end.q_cubed));
        }
        auto range = [](const std::vector<double>& v, int digits) {
            if (v.empty()) return std::string("-");
            const auto [a, b] = std::minmax_element(v.begin(), v.end());
            return fmt(*a, digits) + " to " + fmt(*b, digits);
        };
        std::cout << "| " << sc.name << " | " << range(out, 2) << " | " << range(dis, 3) << " | " << range(el, 2) << " | " << range(kin, 2)
                  << " | " << fmt(paper.head(0.0).value * to_share, 2) << " | " << fmt(flat.head(0.0).value * to_share, 2) << " | "
                  << range(k0, 2) << " | " << range(k1, 2) << " |\n";
    }
    if (!left_out.empty()) {
        std::cout << "\nLeft out (free, P <= 10 g rho_b D_s, or fewer than 2 fitted seeds):";
        for (const auto& id : left_out) std::cout << ' ' << id;
        std::cout << '\n';
    }

    // One row per scene.
    const std::filesystem::path out_dir = argv[3];
    std::ostringstream csv;
    csv.precision(10);
    csv << "scene,sweep,Ds_m,De_m,rho_b_kg_per_m3,P_Pa,seeds_count,Q_end_mean_kg_per_s,Q_end_prediction_lower_kg_per_s,"
           "Q_end_prediction_upper_kg_per_s,dem_curve_rms_log_relative,dem_curve_end_rms_log_relative";
    auto slug = [](std::string s) {
        std::string o;
        for (char ch : s)
            if (std::isalnum(static_cast<unsigned char>(ch))) o += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
            else if (!o.empty() && o.back() != '_') o += '_';
        while (!o.empty() && o.back() == '_') o.pop_back();
        return o;
    };
    for (const auto& m : ms)
        csv << ",Q_end_" << slug(m.name) << "_sweep_out_kg_per_s," << slug(m.name) << "_curve_rms_log_relative," << slug(m.name)
            << "_curve_end_rms_log_relative";
    csv << '\n';
    for (std::size_t i = 0; i < scenes.size(); ++i) {
        const auto iv = analysis::replicate_prediction_interval(reps[i].values);
        double mean = 0;
        for (double v : reps[i].values) mean += v / static_cast<double>(reps[i].values.size());
        csv << '"' << scenes[i].name << "\"," << scenes[i].sweep << ',' << scenes[i].s.silo.silo_diameter << ','
            << effective_orifice_diameter(scenes[i].s) << ',' << bulk_density(scenes[i].s) << ',' << piston_pressure(scenes[i].s) << ','
            << reps[i].values.size() << ',' << mean << ',' << iv.lower << ',' << iv.upper << ',' << dem_curve[i] << ',' << dem_curve_end[i];
        for (std::size_t k = 0; k < nm; ++k) csv << ',' << J[k].by_sweep[i] << ',' << J[k].curve_by_sweep[i] << ',' << J[k].curve_end_by_sweep[i];
        csv << '\n';
    }
    write_durably((out_dir / "final_stage_judge.csv").string(), {csv.str()});
    return 0;
} catch (const std::exception& e) {
    std::cerr << "final_stage_judge: " << e.what() << '\n';
    return 2;
}
