// Theory checks on the DEM runs of theory_runs.sh: Janssen saturation of the static base
// pressure (fit of K mu_w), Beverloo over D_o (fit of C and k), and the forced discharge
// of Fig. 2 (fit of the exponential Q(M): Q_end > Q_ini). Writes the data files the
// gnuplot script plots and prints a summary.
//
//   dem_analyze --runs THEORY_DIR [--out DIR]
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <boost/math/tools/minima.hpp>

#include <grandis/analysis/fits.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/empirical.hpp>
#include <grandis/stress/janssen.hpp>

#include "program_support.hpp"

namespace {

double field(const std::string& line, const std::string& key) {
    const auto p = line.find("\"" + key + "\": ");
    if (p == std::string::npos) return std::nan("");
    return std::stod(line.substr(p + key.size() + 4));
}
std::string sfield(const std::string& line, const std::string& key) {
    const auto p = line.find("\"" + key + "\": \"");
    if (p == std::string::npos) return "";
    const auto q = p + key.size() + 5;
    return line.substr(q, line.find('"', q) - q);
}

struct series_row { double t, M, Q, Qs, piston_z; std::string phase; };

std::vector<series_row> read_series(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    std::vector<series_row> out;
    while (std::getline(f, line)) {
        std::stringstream ss(line);
        std::vector<std::string> c;
        std::string cell;
        while (std::getline(ss, cell, ',')) c.push_back(cell);
        if (c.size() < 13) continue;
        out.push_back({std::stod(c[0]), std::stod(c[3]), std::stod(c[5]), std::stod(c[6]), std::stod(c[11]), c[1]});
    }
    return out;
}

} // namespace

// The program, run by main() under the parser's error contract (exit 2 naming the flag).
static int run(int argc, char** argv) {
    namespace cli = grandis::cli;
    std::string dir = ".", out = ".";
    cli::options opts("dem_analyze",
                      "Theory checks on the DEM runs of theory_runs.sh (docs/dem.md): Janssen fit of K mu_w,\n"
                      "Beverloo fit of C and k, exponential fit of the forced discharge. Reads --runs, writes the\n"
                      "gnuplot data files (janssen.dat, beverloo.dat, forced.dat, ...) into --out, prints a summary.");
    opts.add("runs", dir, "DIR", "folder of theory_runs.sh: results.jsonl and the runs' series.csv");
    opts.add("out", out, "DIR", "folder for the .dat files (created if missing)");
    if (!opts.parse(argc, argv)) return 0;
    out = cli::prepare_output_folder(out).string();
    std::ifstream in(dir + "/results.jsonl");
    if (!in) throw cli::usage_error("flag --runs: no readable " + dir + "/results.jsonl (run theory_runs.sh first)");
    std::map<std::string, std::vector<std::string>> runs;
    std::string line;
    std::vector<std::string> janssen, beverloo;
    std::string forced, free_run;
    // theory_runs.sh order: Janssen fills (discharge_time 0.001), the forced run, its free
    // twin, then the Beverloo runs (re-insertion, t_max; a clogged one has Q_mean 0).
    bool after_forced = false;
    while (std::getline(in, line)) {
        if (line.find("\"grains\"") == std::string::npos) continue;
        if (field(line, "discharge_time") < 0.0015 && sfield(line, "outcome") == "t_max") janssen.push_back(line);
        else if (field(line, "Mp") > 0) { forced = line; after_forced = true; }
        else if (after_forced && free_run.empty()) free_run = line;
        else beverloo.push_back(line);
    }
    std::vector<std::string> flowing;
    for (const auto& l : beverloo) {
        if (field(l, "Q_mean") > 0) flowing.push_back(l);
        else std::printf("Beverloo run D_o = %.3g m: %s, left out of the fit\n", field(l, "Do"), sfield(l, "outcome").c_str());
    }
    beverloo = flowing;
    grandis::scene<double> sc{{0.012, 0.004}, {}, 0.0};
    const double d = sc.grains.diameter, g = sc.gravity, As = grandis::silo_area(sc), m = grandis::grain_mass(sc);

    // ---- Janssen: sigma(h) = rho_b g lambda (1 - e^{-h/lambda}), lambda = D_s / (4 K mu_w) --
    if (!janssen.empty()) {
        // rho_b of the tallest column (its slab is farthest from base and surface).
        double rho_b = 0, nmax = 0;
        for (const auto& l : janssen)
            if (field(l, "grains") > nmax) { nmax = field(l, "grains"); rho_b = field(l, "bulk_density"); }
        std::vector<double> h, p;
        for (const auto& l : janssen) {
            h.push_back(field(l, "grains") * m / (rho_b * As));
            p.push_back(field(l, "base_pressure_static"));
        }
        auto sse = [&](double Kmu) {
            grandis::stress::janssen_parameters<double> jp{rho_b, sc.silo.silo_diameter, Kmu, 1.0, g, 0.0};
            double s = 0;
            for (std::size_t i = 0; i < h.size(); ++i) {
                const double r = grandis::stress::janssen_vertical_stress(jp, h[i]) - p[i];
                s += r * r;
            }
            return s;
        };
        const auto [Kmu, f] = boost::math::tools::brent_find_minima(sse, 1e-3, 2.0, 50);
        grandis::stress::janssen_parameters<double> jp{rho_b, sc.silo.silo_diameter, Kmu, 1.0, g, 0.0};
        std::ofstream o(out + "/janssen.dat");
        o << "# h(m) p_base(Pa) janssen(Pa) hydrostatic(Pa)\n";
        double worst = 0;
        for (std::size_t i = 0; i < h.size(); ++i) {
            const double pj = grandis::stress::janssen_vertical_stress(jp, h[i]);
            worst = std::max(worst, std::abs(pj - p[i]) / p[i]);
            o << h[i] << ' ' << p[i] << ' ' << pj << ' ' << rho_b * g * h[i] << '\n';
        }
        std::ofstream c(out + "/janssen_curve.dat");
        for (int k = 0; k <= 100; ++k) {
            const double hh = 0.08 * k / 100;
            c << hh << ' ' << grandis::stress::janssen_vertical_stress(jp, hh) << ' ' << rho_b * g * hh << '\n';
        }
        std::printf("Janssen: rho_b = %.1f kg/m^3, fitted K mu_w = %.4f (lambda = %.2f mm = %.2f D_s), "
                    "saturation %.1f Pa, worst relative misfit %.1f %% over %zu fills (h = %.1f..%.1f mm); rms %.2f Pa\n",
                    rho_b, Kmu, 1e3 * grandis::stress::janssen_length(jp),
                    grandis::stress::janssen_length(jp) / sc.silo.silo_diameter,
                    grandis::stress::janssen_saturation_stress(jp), 100 * worst, h.size(), 1e3 * h.front(),
                    1e3 * h.back(), std::sqrt(f / static_cast<double>(h.size())));
    }

    // ---- Beverloo: Q^(2/5) = (C rho_b sqrt g)^(2/5) (D_o - k d), linear in D_o ----
    if (beverloo.size() >= 2) {
        double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0, rho_b = 0;
        for (const auto& l : beverloo) {
            const double x = field(l, "Do"), y = std::pow(field(l, "Q_mean"), 0.4);
            sx += x; sy += y; sxx += x * x; sxy += x * y; n += 1;
            rho_b += field(l, "bulk_density") / static_cast<double>(beverloo.size());
        }
        const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), icpt = (sy - slope * sx) / n;
        const double k = -icpt / slope / d;
        const double C = std::pow(slope, 2.5) / (rho_b * std::sqrt(g));
        std::ofstream o(out + "/beverloo.dat");
        o << "# Do/d Q(kg/s) beverloo_fit(kg/s) beverloo_paper_k1.72_C0.58\n";
        double worst = 0;
        for (const auto& l : beverloo) {
            const double Do = field(l, "Do"), Q = field(l, "Q_mean");
            const double fit = grandis::flow::beverloo_rate(C, rho_b, g, Do, k, d);
            worst = std::max(worst, std::abs(fit - Q) / Q);
            o << Do / d << ' ' << Q << ' ' << fit << ' ' << grandis::flow::beverloo_rate(0.58, rho_b, g, Do, 1.72, d) << '\n';
        }
        std::printf("Beverloo: %zu orifices, rho_b = %.1f kg/m^3: fitted C = %.3f, k = %.2f (paper: k = 1.72; C = 0.58 "
                    "experimental); worst relative misfit %.1f %%\n",
                    beverloo.size(), rho_b, C, k, 100 * worst);
    }

    // ---- forced discharge: Q(M) rises at the end (Fig. 2) ----
    if (!forced.empty()) {
        const auto s = read_series(dir + "/forced_5/series.csv");
        std::vector<double> M, Q;
        double Mmax = 0;
        for (const auto& r : s)
            if (r.phase == "discharging") Mmax = std::max(Mmax, r.M);
        std::ofstream o(out + "/forced.dat");
        o << "# t(s) M(kg) Q(kg/s) Q_smooth(kg/s) piston_z(m)\n";
        // Q from M(t) by centred differences over 0.1 s (10 samples): the per-interval
        // rate counts ~15 grains and is too noisy to fit.
        std::vector<series_row> dis;
        for (const auto& r : s)
            if (r.phase == "discharging") dis.push_back(r);
        const std::size_t w = 5;
        for (std::size_t i = w; i + w < dis.size(); ++i) {
            const double q = (dis[i - w].M - dis[i + w].M) / (dis[i + w].t - dis[i - w].t);
            o << dis[i].t << ' ' << dis[i].M << ' ' << q << ' ' << dis[i].Qs << ' ' << dis[i].piston_z << '\n';
            // Fit Q(M) leaving out the start (first 5 % of the mass) and the final drop.
            if (dis[i].M < 0.95 * Mmax && dis[i].M > 0.05 * Mmax) { M.push_back(dis[i].M); Q.push_back(q); }
        }
        std::vector<double> Mf, Qf;
        if (!free_run.empty()) {
            std::vector<series_row> fr;
            for (const auto& r : read_series(dir + "/free_5/series.csv"))
                if (r.phase == "discharging") fr.push_back(r);
            for (std::size_t i = w; i + w < fr.size(); ++i) {
                Mf.push_back(fr[i].M);
                Qf.push_back((fr[i - w].M - fr[i + w].M) / (fr[i + w].t - fr[i - w].t));
            }
        }
        // Robust summary: mean rate while the column is tall and near the end.
        auto band = [](const std::vector<double>& m, const std::vector<double>& q, double lo, double hi) {
            double sum = 0, n = 0;
            for (std::size_t i = 0; i < m.size(); ++i)
                if (m[i] >= lo && m[i] <= hi) { sum += q[i]; n += 1; }
            return n > 0 ? sum / n : std::nan("");
        };
        std::printf("Forced: mean Q at M in [60, 95] %% of M_0: %.4g kg/s; in [5, 25] %%: %.4g kg/s (ratio %.2f)\n",
                    band(M, Q, 0.6 * Mmax, 0.95 * Mmax), band(M, Q, 0.05 * Mmax, 0.25 * Mmax),
                    band(M, Q, 0.05 * Mmax, 0.25 * Mmax) / band(M, Q, 0.6 * Mmax, 0.95 * Mmax));
        std::printf("Free:   mean Q at M in [60, 95] %% of M_0: %.4g kg/s; in [5, 25] %%: %.4g kg/s (ratio %.2f)\n",
                    band(Mf, Qf, 0.6 * Mmax, 0.95 * Mmax), band(Mf, Qf, 0.05 * Mmax, 0.25 * Mmax),
                    band(Mf, Qf, 0.05 * Mmax, 0.25 * Mmax) / band(Mf, Qf, 0.6 * Mmax, 0.95 * Mmax));
        if (M.size() >= 4) {
            const auto fit = grandis::analysis::fit_exponential_rate_lm(M, Q);
            if (!fit.converged()) {
                std::printf("Forced (D_o = 5 d, M_p = %.3g kg): outcome %s; exponential fit %s: %s\n", field(forced, "Mp"),
                            sfield(forced, "outcome").c_str(), grandis::analysis::name(fit.outcome).data(), fit.reason.c_str());
            } else {
                const auto law = fit.estimates->law();
                std::ofstream c(out + "/forced_fit.dat");
                for (int k = 0; k <= 100; ++k) c << Mmax * k / 100 << ' ' << law(Mmax * k / 100) << '\n';
                std::printf("Forced (D_o = 5 d, M_p = %.3g kg): outcome %s, Q_ini = %.4g kg/s, Q_end = %.4g kg/s "
                            "(Q_end/Q_ini = %.2f), M_decay = %.3g kg, residual sd %.2g kg/s over %zu samples\n",
                            field(forced, "Mp"), sfield(forced, "outcome").c_str(), law.initial_rate, law.final_rate,
                            law.final_rate / law.initial_rate, law.decay_mass, fit.residual_standard_deviation, fit.samples);
            }
        }
        if (!free_run.empty())
            std::printf("Free (D_o = 5 d): outcome %s, Q_mean = %.4g kg/s\n", sfield(free_run, "outcome").c_str(),
                        field(free_run, "Q_mean"));
        std::ofstream fo(out + "/free.dat");
        for (std::size_t i = 0; i < Mf.size(); ++i) fo << Mf[i] << ' ' << Qf[i] << '\n';
    }
    return 0;
}

int main(int argc, char** argv) {
    return grandis::cli::guarded("dem_analyze", [&] { return run(argc, argv); });
}
