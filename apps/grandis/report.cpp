// `grandis report`: the validation study's figures from its finished points
// (docs/validation.md, "The study's results"): study::make_report (study/report.hpp)
// reads, fits and groups them; this writes its CSV files, fits.json and results.md
// (docs/figures/study/study.gp draws them; benchmarks/study/make_figures.sh runs both).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/core/files.hpp>
#include <grandis/study/report_files.hpp>

#include "cli.hpp"

namespace {

using namespace grandis;
using study::fmt;
using study::interval;
namespace fs = std::filesystem;

/// The summary on stdout.
void print_summary(const study::study_report& rep, const std::string& out_dir) {
    const auto& pts = *rep.points;
    const double q_free = rep.q_free.value;
    const interval& q_free_i = rep.q_free;
    const auto& free_ref = rep.free_reference;
    const std::string& study_dir = rep.study_dir;
    std::printf("grandis report: %zu points of %s; Q_free = %.5g kg/s (95 %% [%.5g, %.5g], %zu seed(s)); files in %s\n", pts.size(),
                study_dir.c_str(), q_free_i.value, q_free_i.lower, q_free_i.upper, free_ref.size(), out_dir.c_str());
    std::printf("%-24s %9s %-11s %12s %12s %12s %12s\n", "point", "P (Pa)", "source", "Q_ini/Qfree", "Q_end/Qfree", "theory ini", "theory end");
    for (const auto& p : pts)
        std::printf("%-24s %9.3g %-11s %12.4g %12.4g %12.4g %12s\n", p.id.c_str(), p.pressure, p.source.c_str(), p.q_ini.value / q_free,
                    p.q_end.value / q_free, p.theory_ini / q_free, p.pressure > 0 ? fmt(p.theory_end / q_free, 4).c_str() : "-");
}

int run_report(int argc, char** argv) {
    return cli::guarded("grandis report", [&]() -> int {
        std::string study_dir, out_dir, reference = "g12";
        study::report_settings o;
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
        study::report_settings rs;
        rs.window = o.window;
        rs.skip = o.skip;
        rs.plateau_fraction = o.plateau_fraction;
        rs.window_spread = o.window_spread;
        rs.min_windows = o.min_windows;
        rs.reference = reference;
        rs.sweep_pressure = sweep_pressure;
        rs.high_pressure = high_pressure;
        rs.low_pressure = low_pressure;
        // a refused study (or twin) leaves nothing behind: the files only once both are read
        try {
            if (twin_dir.empty()) {
                const auto rep = study::make_report(study_dir, rs);
                for (const auto& f : rep.not_points) std::cerr << "grandis report: " << f << " is not a study point; left out\n";
                study::write_report_files(rep, out_dir);
                print_summary(rep, out_dir);
                return 0;
            }
            // the twin first (its study has its own report)
            const auto twin = study::make_report(twin_dir, rs);
            const auto rep = study::make_report(study_dir, rs);
            for (const auto& f : rep.not_points) std::cerr << "grandis report: " << f << " is not a study point; left out\n";
            const auto cmp = study::compare_twin(rep, twin);
            study::write_report_files(rep, out_dir, &cmp, twin_dir);
            print_summary(rep, out_dir);
            return 0;
        } catch (const study::report_error& e) {
            static const std::map<std::string, std::string> flags = {{"study", "study"},   {"out", "out"},   {"reference", "reference"},
                                                                     {"window", "window"}, {"skip", "skip"}, {"plateau_fraction", "plateau-fraction"}};
            throw cli::usage_error("flag --" + flags.at(e.setting()) + ": " + e.what());
        }
    });
}

cli::registrar reg{{"report", "the validation study's figures and fits from a grandis study folder", &run_report}};

}  // namespace
