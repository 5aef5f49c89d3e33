#pragma once
// The files of a study's report (make_report, report.hpp): points.csv, the figures' CSV
// files (fig2_dem, fig2_theory, fig3_pressure, fig3_theory, fig4_density, fig5_orifice,
// fig6_silo with their _theory, fig7_scaling), scenes.csv, fits.json and results.md
// (with the twin's comparison where given), each written atomically (core/files.hpp);
// docs/figures/study/study.gp draws them.

#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/core/files.hpp>
#include <grandis/study/report.hpp>

namespace grandis::study {

using point = report_point;

// Each output file is written as FILE.tmp and renamed once complete (commit()); a
// failure removes the temporary and is an io_error naming the file (exit status 3).
inline atomic_output open_out(const std::filesystem::path& path) {
    atomic_output f(path.string());
    f.precision(10);
    return f;
}

/// The clogged points, and each scene's clog fraction with Clopper and Pearson's 95 %
/// interval over its runs (seeds); a clog with at least 5 % of M0 discharged is mid-flow.
inline std::string clogging_markdown(const study_report& r) {
    const auto& clogs = r.clogs;
    std::ostringstream f;
    f << "## Clogged\n\nThese points clogged (the flow stopped with grains over the orifice); they have no rate and are "
         "left out of every figure and fit: ";
    for (std::size_t i = 0; i < clogs.size(); ++i)
        f << (i ? ", " : "") << clogs[i].id << " (after " << fmt(100 * clogs[i].discharged_fraction, 3) << " % of M0)";
    f << ".\n\nThe clog fraction of each scene with a clog, over its runs (95 %: Clopper-Pearson; mid-flow: at least 5 % "
         "of M0 out before the arch):\n\n| geometry | P (kPa) | runs | clogged | mid-flow | fraction (95 %) |\n"
         "|---|---|---|---|---|---|\n";
    for (const auto& c : r.clog_table) {
        const auto& cp = c.fraction;
        f << "| " << c.geometry << " | " << fmt(c.pressure / 1e3) << " | " << c.runs << " | " << c.clogged << " | "
          << c.mid_flow << " | " << fmt(cp.value, 2) << " [" << fmt(cp.lower, 2) << ", " << fmt(cp.upper, 2) << "] |\n";
    }
    f << "\n";
    return f.str();
}

inline void write_scenes_csv(const std::filesystem::path& path, const std::vector<scene_group>& scenes) {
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

inline std::string scenes_markdown(const std::vector<scene_group>& scenes, const coverage_count& c) {
    std::ostringstream f;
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

inline std::string twin_markdown(const twin_comparison& cmp, const std::string& twin_dir) {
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
    auto ratio = [](const std::optional<analysis::ratio_interval>& r) {
        if (!r) return std::string("-");
        return fmt(r->value) + " [" + fmt(r->lower) + ", " + fmt(r->upper) + "]";
    };
    for (const auto& s : cmp.scenes) {
        const auto& a = *s.mine;
        const auto& b = *s.twin;
        f << "| " << a.geometry << " | " << fmt(a.pressure / 1e3) << " | " << a.seeds.size() << ", " << b.seeds.size() << " | "
          << ratio(s.q_ini) << " | " << ratio(s.q_end) << " | " << ratio(s.decay_mass) << " | " << ratio(s.q_fast3) << " |";
        for (const auto& r : s.q_at_height) f << " " << ratio(r) << " |";
        f << "\n";
    }
    f << "\nThe exponents of both studies, and this one's minus the twin's with a 95 % interval (the two fits' standard "
         "errors in quadrature, Student t at the smaller fit's degrees of freedom):\n\n"
      << "| sweep | quantity | this study | twin | difference |\n|---|---|---|---|---|\n";
    auto cell = [](const exponent_row& r) {
        if (!r.fit.estimates) return std::string(analysis::name(r.fit.outcome));
        return fmt(r.fit.estimates->exponent.value) + " [" + fmt(r.fit.estimates->exponent.lower) + ", " +
               fmt(r.fit.estimates->exponent.upper) + "]";
    };
    for (const auto& e : cmp.exponents) {
        f << "| " << e.mine->figure << " | " << e.mine->quantity << " | " << cell(*e.mine) << " | " << cell(*e.twin) << " | ";
        if (e.difference) f << fmt(e.difference->value) << " [" << fmt(e.difference->lower) << ", " << fmt(e.difference->upper) << "]";
        else f << "-";
        f << " |\n";
    }
    return f.str();
}

/// Writes the report's files into `out_dir` (created): points.csv, the figures' CSV files,
/// scenes.csv, fits.json and results.md (with the twin's comparison where given).
inline void write_report_files(const study_report& rep, const std::string& out_dir, const twin_comparison* twin = nullptr,
                        const std::string& twin_dir = "") {
    namespace fs = std::filesystem;
    const std::string& study_dir = rep.study_dir;
    const auto& o = rep.settings;
    const std::string& reference = o.reference;
    const auto& pts = *rep.points;
    const fs::path points_dir = fs::path(study_dir) / "points";
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir, ec)) throw report_error("out", "cannot create the folder '" + out_dir + "'");
    const fs::path out(out_dir);
    const double q_free = rep.q_free.value;
    const interval& q_free_i = rep.q_free;
    const auto& free_ref = rep.free_reference;
    const point* ref = rep.reference;
    const scene<double>& rs = ref->s;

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

    // ---- Fig. 2: Q(t) and Q/Q_free against M for the reference geometry, seed of the first point of each P
    {
        auto f = open_out(out / "fig2_dem.csv");
        auto g = open_out(out / "fig2_theory.csv");
        f << "P_Pa,t_s,M_kg,Q_kg_per_s,Q_over_Q_free,Q_fit_kg_per_s\n";
        g << "P_Pa,t_s,M_kg,Q_quasi_static_kg_per_s,Q_inertial_kg_per_s\n";
        bool first = true;
        for (const auto& s : rep.fig2) {
            const double P = s.pressure;
            if (!first) {
                f << "\n\n";
                g << "\n\n";
            }
            first = false;
            for (std::size_t i = 0; i < s.point->rates.size(); ++i) {
                const auto& r = s.point->rates[i];
                f << P << ',' << r.time << ',' << r.mass << ',' << r.flow_rate << ',' << r.flow_rate / q_free << ',' << s.fit_rate[i] << '\n';
            }
            for (std::size_t i = 0; i < s.grid.size(); ++i)
                g << P << ',' << s.grid[i] << ',' << s.quasi_static_mass[i] << ',' << s.quasi_static_rate[i] << ',' << s.inertial_rate[i] << '\n';
        }
        f.commit();
        g.commit();
    }

    // ---- Figs. 3-6: the points of each sweep and the theory's curves
    for (const sweep_result* sw : [&] {
             std::vector<const sweep_result*> all{&rep.fig3};
             for (const auto& s : rep.sweeps) all.push_back(&s);
             return all;
         }()) {
        auto f = open_out(out / (sw->name + ".csv"));
        f << sw->x_column << ",seed_index,Q_ini_over_Q_free,Q_ini_lower_over_Q_free,Q_ini_upper_over_Q_free,Q_end_over_Q_free,"
             "Q_end_lower_over_Q_free,Q_end_upper_over_Q_free,fitted_flag\n";
        for (const auto& [xv, p] : sw->rows)
            f << xv << ',' << p->seed << ',' << p->q_ini.value / q_free << ',' << p->q_ini.lower / q_free << ',' << p->q_ini.upper / q_free
              << ',' << p->q_end.value / q_free << ',' << p->q_end.lower / q_free << ',' << p->q_end.upper / q_free << ','
              << (p->source == "exponential" ? 1 : 0) << '\n';
        f.commit();
        const bool pressure = sw == &rep.fig3;
        auto g = open_out(out / (pressure ? std::string("fig3_theory.csv") : sw->name + "_theory.csv"));
        if (pressure)
            g << "P_Pa,theory_Q_ini_over_Q_free,theory_Q_end_over_Q_free,empirical_Q_end_over_Q_free,peng_over_Q_free,"
                 "high_pressure_fit_over_Q_free\n";
        else
            g << sw->x_column << ",theory_Q_ini_over_Q_free,theory_Q_end_over_Q_free,empirical_Q_end_over_Q_free,"
                                 "fit_Q_end_over_Q_free,fit_Q_ini_over_Q_free\n";
        for (const auto& row : sw->theory)
            g << row[0] << ',' << row[1] << ',' << row[2] << ',' << row[3] << ',' << row[4] << ',' << row[5] << '\n';
        g.commit();
    }

    // ---- Fig. 7: every fitted Q_end against Eq. (eq:scaling) with chi = 1
    {
        const auto& all = rep.chi_all;
        auto f = open_out(out / "fig7_scaling.csv");
        f << "id,scaling_chi1_kg_per_s,Q_end_kg_per_s,Q_end_lower_kg_per_s,Q_end_upper_kg_per_s,theory_Q_end_kg_per_s,valid_flag,"
             "chi_fitted_law_kg_per_s\n";
        for (const auto& r : rep.fig7)
            f << r.point->id << ',' << r.law_chi1 << ',' << r.point->q_end.value << ',' << r.point->q_end.lower << ','
              << r.point->q_end.upper << ',' << r.point->theory_end << ',' << (r.within_validity ? 1 : 0) << ','
              << (all.chi ? all.chi->value * r.law_chi1 : 0.0) << '\n';
        f.commit();
    }

    const auto& scenes = rep.scenes;
    write_scenes_csv(out / "scenes.csv", scenes);
    const auto& exponents = rep.exponents;
    const auto& chi_all = rep.chi_all;
    const auto& left_out = rep.left_out;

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
        for (const auto& c : rep.costs) {
            const std::string least = c.resumed ? " (at least)" : "";
            f << "| " << c.name << " | " << c.points << " | " << fmt(c.hours, 2) << least << " | "
              << (c.every_thread_count && c.points > 0 ? fmt(c.core_hours, 2) + least : std::string("-")) << " | " << c.resumed << " |\n";
        }
        f << "\n";
        if (!left_out.empty()) {
            f << "## Left out\n\nThese finished points are in no table, figure or fit: ";
            for (std::size_t i = 0; i < left_out.size(); ++i) f << (i ? "; " : "") << left_out[i];
            f << ".\n\n";
        }
        if (!rep.clogs.empty()) f << clogging_markdown(rep);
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
        f << "\n" << scenes_markdown(scenes, rep.coverage);
        if (twin) f << "\n" << twin_markdown(*twin, twin_dir);
        f.commit();
    }

    {
        auto f = open_out(out / "fits.json");
        f << rep.fits.str() << '\n';
        f.commit();
    }
}

}  // namespace grandis::study
