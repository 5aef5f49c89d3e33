// Confronts the final-stage variants of the balance (energy/final_stage.hpp) with DEM points:
// each point's Q_end with its 95 % interval (from `grandis fit --json`), the final-stage power
// ratio W_out/W_p measured in the DEM, and the scene. Fits each variant's free constant on
// one half of the points (sorted by D_s, D_e, P, id: every other one) and tests it on the
// other; writes final_stage.csv (one row per point) into the output folder and prints the
// tables of docs/reports/final_stage.md (markdown) on stdout. docs/figures/final_stage.sh runs it.
// HELD_OUT.csv (the same columns): points predicted with the constants fitted on POINTS.csv
// and not used for the fit (e.g. a scene outside the study's range), in
// final_stage_held_out.csv and a table of their own.
//
//   final_stage_dem POINTS.csv OUT_DIR [HELD_OUT.csv]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <boost/math/tools/minima.hpp>

#include <grandis/analysis/fits.hpp>
#include <grandis/energy/final_stage.hpp>
#include <grandis/flow/asymptotic.hpp>
#include <grandis/flow/empirical.hpp>

using namespace grandis;

namespace {

struct point {
    std::string id;
    scene<double> s;
    double q_end, q_lo, q_hi, q_ini, q_ini_lo, q_ini_hi, mass0, eps_dem, dissipated, elastic, kinetic, base_pressure, wall_pressure, wout_end, q3_end, wout_start, q3_start;
    bool fit_half = false;
    double x() const { return effective_orifice_diameter(s) / s.silo.silo_diameter; }
};

std::vector<point> read_points(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw invalid_parameter("points", 0, "a readable CSV file (" + path + ")");
    std::string line;
    std::getline(f, line);  // header
    std::vector<point> out;
    while (std::getline(f, line)) {
        if (line.empty()) continue;
        std::stringstream ss(line);
        std::string cell;
        std::vector<std::string> c;
        while (std::getline(ss, cell, ',')) c.push_back(cell);
        if (c.size() != 26) throw invalid_parameter("points", static_cast<double>(c.size()), "26 columns a row");
        // a cell that is not a number (`null` where the DEM fit did not converge) reads as NaN
        auto num = [&](int i) {
            try {
                return std::stod(c[static_cast<std::size_t>(i)]);
            } catch (const std::exception&) {
                return std::nan("");
            }
        };
        point p;
        p.id = c[0];
        p.s.silo.silo_diameter = num(1);
        p.s.silo.orifice_diameter = num(2);
        p.s.grains.diameter = num(3);
        p.s.grains.material_density = num(4);
        p.s.grains.packing_fraction = num(5);
        p.s.piston_mass = num(6);
        p.s.gravity = num(7);
        p.mass0 = num(8);
        p.q_end = num(9);
        p.q_lo = num(10);
        p.q_hi = num(11);
        p.q_ini = num(12);
        p.q_ini_lo = num(13);
        p.q_ini_hi = num(14);
        p.eps_dem = num(15);
        p.dissipated = num(16);
        p.elastic = num(17);
        p.kinetic = num(18);
        p.base_pressure = num(19);
        p.wall_pressure = num(20);
        p.wout_end = num(21);
        p.q3_end = num(22);
        p.wout_start = num(23);
        p.q3_start = num(24);
        (void)num(25);  // P (Pa), as the study states it; P = g M_p / A_s is recomputed
        out.push_back(p);
    }
    return out;
}

// The variants' Q_end (M = 0) and Q_ini (M = M0) for a scene and the constants.
struct model {
    double theta = 0, lambda = 0;
    static double paper(const point& p, double m) { return energy::make_quasi_static_balance(p.s).flow_rate(m); }
    static double plug(const point& p, double m) {
        return energy::make_plug_flow_balance(p.s, stress::make_walters(p.s), 1.0).flow_rate(m);
    }
    double temperature(const point& p, double m) const {
        return energy::make_granular_temperature_balance(p.s, stress::make_walters(p.s), theta).flow_rate(m);
    }
    double flat(const point& p, double m) const {
        const auto w = stress::make_walters(p.s);
        return energy::make_flat_base_balance(p.s, w, lambda, rheology::stagnant_cone_height(p.s, w)).flow_rate(m);
    }
};

// Q_ini of the four balances (paper, A, B, C): the rate of a tall column (z = 40 max(D_s, ell))
// under the Hagen closure, where the paper's balance gives Hagen's rate, Eq. (eq-q-asint2).
std::array<double, 4> tall_column_rates(const point& p, const model& m) {
    const scene<double> s = flow::with_closure(p.s, flow::hagen_closure(p.s.constants.mu_o, p.s.constants.beta));
    const auto w = stress::make_walters(s, s.constants.mu_o, 0.25);
    const double ell = rheology::stagnant_cone_height(s, w);
    const double mass = 40 * std::max(s.silo.silo_diameter, ell) * bulk_density(s) * silo_area(s);
    return {energy::make_quasi_static_balance(s, w).flow_rate(mass), energy::make_plug_flow_balance(s, w, 1.0).flow_rate(mass),
            energy::make_granular_temperature_balance(s, w, m.theta).flow_rate(mass),
            energy::make_flat_base_balance(s, w, m.lambda, ell).flow_rate(mass)};
}

// eps = H(0) g rho_b / P of a balance: the share of the piston's power that reaches the outflow.
template <class B>
double end_share(const B& b, const point& p) {
    return b.head(0.0).value * p.s.gravity * bulk_density(p.s) / piston_pressure(p.s);
}

std::string fmt(double v, int digits = 3) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

}  // namespace

int main(int argc, char** argv) try {
    if (argc != 3 && argc != 4) {
        std::cerr << "usage: final_stage_dem POINTS.csv OUT_DIR [HELD_OUT.csv]\n";
        return 2;
    }
    // Eq. (eq:scaling)'s range, P > 10 g rho_b D_s: below it the final rate levels off at the free
    // discharge's (the paper's Fig. 3), which no variant here describes.
    std::vector<point> pts, excluded, unfitted;
    for (auto& p : read_points(argv[1])) {
        if (!(std::isfinite(p.q_end) && std::isfinite(p.q_lo) && std::isfinite(p.q_hi) && p.q_end > 0)) unfitted.push_back(p);
        else (piston_pressure(p.s) > 10 * p.s.gravity * bulk_density(p.s) * p.s.silo.silo_diameter ? pts : excluded).push_back(p);
    }
    if (pts.size() < 2) throw invalid_parameter("points", static_cast<double>(pts.size()), "at least 2 rows");
    std::sort(pts.begin(), pts.end(), [](const point& a, const point& b) {
        const auto ka = std::make_tuple(a.s.silo.silo_diameter, a.s.silo.orifice_diameter, piston_pressure(a.s), a.id);
        const auto kb = std::make_tuple(b.s.silo.silo_diameter, b.s.silo.orifice_diameter, piston_pressure(b.s), b.id);
        return ka < kb;
    });
    for (std::size_t i = 0; i < pts.size(); ++i) pts[i].fit_half = (i % 2 == 0);

    // B: ln Q_B = ln Q_paper - ln(1 + theta)/2, so the least-squares theta on the fit half is
    // exp(2 mean(ln Q_paper - ln Q_dem)) - 1 (0 where that is negative: theta >= 0).
    model fitted;
    {
        double sum = 0;
        int n = 0;
        for (const auto& p : pts)
            if (p.fit_half) {
                sum += std::log(model::paper(p, 0) / p.q_end);
                ++n;
            }
        fitted.theta = std::max(0.0, std::exp(2 * sum / n) - 1);
    }
    // C: lambda by Brent's minimisation of the squared log errors on the fit half, below the
    // smallest lambda at which a fit point arrests at the end.
    {
        double lambda_max = 1e6;
        for (const auto& p : pts)
            if (p.fit_half) {
                const auto w = stress::make_walters(p.s);
                const auto b0 = energy::make_quasi_static_balance(p.s, w);
                const auto b1 = energy::make_flat_base_balance(p.s, w, 1.0, rheology::stagnant_cone_height(p.s, w));
                const double e0 = end_share(b0, p), de = e0 - end_share(b1, p);  // eps falls linearly in lambda
                if (de > 0) lambda_max = std::min(lambda_max, e0 / de);
            }
        auto sse = [&](double l) {
            model m;
            m.lambda = l;
            double s = 0;
            for (const auto& p : pts)
                if (p.fit_half) {
                    const double q = m.flat(p, 0);
                    s += q > 0 ? std::pow(std::log(q / p.q_end), 2) : 1e6;
                }
            return s;
        };
        fitted.lambda = boost::math::tools::brent_find_minima(sse, 0.0, lambda_max * (1 - 1e-9), 50).first;
    }

    const std::string out_dir = argv[2];
    std::ofstream csv(out_dir + "/final_stage.csv");
    if (!csv) throw invalid_parameter("OUT_DIR", 0, "a writable folder (" + out_dir + ")");
    csv << "id,half,Ds_m,De_m,P_Pa,De_over_Ds,Q_end_dem_kg_per_s,Q_end_dem_lower_95_kg_per_s,Q_end_dem_upper_95_kg_per_s,"
           "Q_end_paper_kg_per_s,Q_end_plug_kg_per_s,Q_end_temperature_kg_per_s,Q_end_flat_base_kg_per_s,Q_end_flat_base_full_kg_per_s,"
           "Q_end_empirical_kg_per_s,eps_dem_relative,eps_paper_relative,eps_flat_base_relative,rho_b_kg_per_m3\n";
    constexpr int models = 6;
    const std::string names[models] = {"paper (eq-q-inf)", "A: plug-flow K_in", "B: temperature", "C: flat base",
                                       "C, lambda = 1", "Eq. (eq:scaling)"};
    int inside[models][2] = {};
    int count[2] = {};
    std::vector<double> de_sweep_x, ds_sweep_x, p_x, rho_x;
    std::vector<std::vector<double>> de_sweep_y(models + 1), ds_sweep_y(models + 1), p_y(models + 1), rho_y(models + 1);
    std::vector<double> de_sd, ds_sd, p_sd, rho_sd;
    std::ostringstream rows, shares;
    shares << "| point | W_out/W_p | W_d/W_p | dE_el/dt / W_p | dK/dt / W_p | base / P | wall / P | kappa start | kappa end | DEM Q_ini (g/s), 95 % | paper | A | B | C |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    rows << "| point | half | D_e/D_s | P (kPa) | DEM Q_end (g/s), 95 % | paper | A | B | C | C, lambda = 1 | eq:scaling |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n";
    // Each model's Q_end at a point, with the fitted constants.
    auto predictions = [&fitted](const point& p) {
        model full;
        full.lambda = 1;
        return std::array<double, models>{model::paper(p, 0), model::plug(p, 0), fitted.temperature(p, 0), fitted.flat(p, 0),
                                          full.flat(p, 0), flow::final_rate_empirical(p.s).flow_rate};
    };
    for (const auto& p : pts) {
        const auto w = stress::make_walters(p.s);
        const auto q = predictions(p);
        const int h = p.fit_half ? 0 : 1;
        ++count[h];
        for (int k = 0; k < models; ++k) inside[k][h] += (q[k] >= p.q_lo && q[k] <= p.q_hi);
        const double eps_paper = end_share(energy::make_quasi_static_balance(p.s, w), p);
        const double eps_flat =
            end_share(energy::make_flat_base_balance(p.s, w, fitted.lambda, rheology::stagnant_cone_height(p.s, w)), p);
        csv << p.id << ',' << (p.fit_half ? "fit" : "test") << ',' << p.s.silo.silo_diameter << ','
            << effective_orifice_diameter(p.s) << ',' << piston_pressure(p.s) << ',' << p.x() << ',' << p.q_end << ','
            << p.q_lo << ',' << p.q_hi;
        for (double v : q) csv << ',' << v;
        csv << ',' << p.eps_dem << ',' << eps_paper << ',' << eps_flat << ',' << bulk_density(p.s) << '\n';
        const auto qi = tall_column_rates(p, fitted);
        // the DEM's W_out over the model's c_out Q^3, Eq. (wout), summed over a stage's rows
        const double c_out = energy::make_quasi_static_balance(p.s).term<energy::outflow_term<double>>().rate_cubed();
        auto kappa = [&](double wout, double q3) { return wout / (c_out * q3); };
        shares << "| " << p.id << " | " << fmt(p.eps_dem, 2) << " | " << fmt(p.dissipated) << " | " << fmt(p.elastic, 2) << " | "
               << fmt(p.kinetic, 2) << " | " << fmt(p.base_pressure / piston_pressure(p.s), 2) << " | "
               << fmt(p.wall_pressure / piston_pressure(p.s), 2) << " | " << fmt(kappa(p.wout_start, p.q3_start), 2) << " | "
               << fmt(kappa(p.wout_end, p.q3_end), 2) << " | " << fmt(1000 * p.q_ini) << " [" << fmt(1000 * p.q_ini_lo) << ", "
               << fmt(1000 * p.q_ini_hi) << "] |";
        for (double v : qi) shares << ' ' << fmt(1000 * v) << " |";
        shares << '\n';
        rows << "| " << p.id << " | " << (p.fit_half ? "fit" : "test") << " | " << fmt(p.x()) << " | "
             << fmt(piston_pressure(p.s) / 1000) << " | " << fmt(1000 * p.q_end) << " [" << fmt(1000 * p.q_lo) << ", "
             << fmt(1000 * p.q_hi) << "] |";
        for (double v : q) rows << ' ' << fmt(1000 * v) << ((v >= p.q_lo && v <= p.q_hi) ? " ✓" : "") << " |";
        rows << '\n';
        const double sd = (p.q_hi - p.q_lo) / (2 * 1.96);
        const bool at40 = std::abs(piston_pressure(p.s) - 40000) < 400;
        auto add = [&](std::vector<double>& xs, std::vector<std::vector<double>>& ys, std::vector<double>& sds, double xv) {
            xs.push_back(xv);
            sds.push_back(sd);
            ys[0].push_back(p.q_end);
            for (int k = 0; k < models; ++k) ys[static_cast<std::size_t>(k + 1)].push_back(q[k]);
        };
        // the study's sweeps around its reference point (D_s = 12 mm, D_o = 6 mm, rho = 2500 kg/m^3, 40 kPa)
        const bool ref_ds = std::abs(p.s.silo.silo_diameter - 0.012) < 1e-9;
        const bool ref_do = std::abs(p.s.silo.orifice_diameter - 0.006) < 1e-9;
        const bool ref_rho = std::abs(p.s.grains.material_density - 2500) < 1e-6;
        if (at40 && ref_ds && ref_rho) add(de_sweep_x, de_sweep_y, de_sd, effective_orifice_diameter(p.s));
        if (at40 && ref_do && ref_rho) add(ds_sweep_x, ds_sweep_y, ds_sd, p.s.silo.silo_diameter);
        if (ref_ds && ref_do && ref_rho) add(p_x, p_y, p_sd, piston_pressure(p.s));
        if (at40 && ref_ds && ref_do) add(rho_x, rho_y, rho_sd, bulk_density(p.s));
    }
    std::cout << "Fitted on the fit half: theta (B) = " << fmt(fitted.theta) << ", lambda (C) = " << fmt(fitted.lambda)
              << "; A and the paper have no free constant, Eq. (eq:scaling) uses chi = 0.25.\n\n"
              << rows.str();
    if (!excluded.empty()) {
        std::cout << "\nLeft out (P <= 10 g rho_b D_s, outside Eq. (eq:scaling)'s range):";
        for (const auto& p : excluded) std::cout << ' ' << p.id;
        std::cout << '\n';
    }
    if (!unfitted.empty()) {
        std::cout << "\nLeft out (the DEM fit gave no Q_end):";
        for (const auto& p : unfitted) std::cout << ' ' << p.id;
        std::cout << '\n';
    }
    std::cout << "\nPoints inside the DEM's 95 % interval (fit half / test half):\n\n| model | fit | test |\n|---|---|---|\n";
    for (int k = 0; k < models; ++k)
        std::cout << "| " << names[k] << " | " << inside[k][0] << " of " << count[0] << " | " << inside[k][1] << " of " << count[1]
                  << " |\n";
    if (argc == 4) {
        // Held out: predicted with the constants fitted above, not part of the fit.
        std::ofstream held(out_dir + "/final_stage_held_out.csv");
        held << "id,Ds_m,De_m,P_Pa,De_over_Ds,Q_end_dem_kg_per_s,Q_end_dem_lower_95_kg_per_s,Q_end_dem_upper_95_kg_per_s,"
                "Q_end_paper_kg_per_s,Q_end_plug_kg_per_s,Q_end_temperature_kg_per_s,Q_end_flat_base_kg_per_s,"
                "Q_end_flat_base_full_kg_per_s,Q_end_empirical_kg_per_s\n";
        held.precision(10);
        std::cout << "\nHeld out (" << argv[3] << ", not in the fit: the constants above):\n\n"
                     "| point | D_s (mm) | D_e/D_s | P (kPa) | DEM Q_end (g/s), 95 % | paper | A | B | C | C, lambda = 1 | eq:scaling |\n"
                     "|---|---|---|---|---|---|---|---|---|---|---|\n";
        std::vector<std::string> free_held;
        for (const auto& p : read_points(argv[3])) {
            // a free discharge has no final stage: no variant predicts its rate (Beverloo's is flat)
            if (!(p.s.piston_mass > 0)) {
                free_held.push_back(p.id);
                continue;
            }
            const auto q = predictions(p);
            const bool fitted_dem = std::isfinite(p.q_end) && std::isfinite(p.q_lo) && std::isfinite(p.q_hi);
            held << p.id << ',' << p.s.silo.silo_diameter << ',' << effective_orifice_diameter(p.s) << ',' << piston_pressure(p.s) << ','
                 << p.x() << ',' << p.q_end << ',' << p.q_lo << ',' << p.q_hi;
            for (double v : q) held << ',' << v;
            held << '\n';
            std::cout << "| " << p.id << " | " << fmt(1000 * p.s.silo.silo_diameter) << " | " << fmt(p.x()) << " | "
                      << fmt(piston_pressure(p.s) / 1000) << " | "
                      << (fitted_dem ? fmt(1000 * p.q_end) + " [" + fmt(1000 * p.q_lo) + ", " + fmt(1000 * p.q_hi) + "]" : std::string("no fit"))
                      << " |";
            for (double v : q) std::cout << ' ' << fmt(1000 * v) << ((fitted_dem && v >= p.q_lo && v <= p.q_hi) ? " ✓" : "") << " |";
            std::cout << '\n';
        }
        if (!free_held.empty()) {
            std::cout << "\nLeft out (a free discharge, M_p = 0: no final stage):";
            for (const auto& id : free_held) std::cout << ' ' << id;
            std::cout << '\n';
        }
    }
    std::cout << "\nThe final stage (M < 0.2 M0) in the DEM's power terms, kappa = W_out / (c_out Q^3) of the DEM's outflow over Eq. (wout)'s (c_out = 1/(2 rho_o^2 A_o^2), rho_o = rho_b/2, D_e) at the start (0.5-0.9 M0) and at the end, and Q_ini: the DEM's from the fit, the models' "
                 "that of a tall column (z = 40 max(D_s, ell)) under the Hagen closure (the paper's is then Hagen's rate):\n\n"
              << shares.str();
    std::cout << "\nExponents fitted over the sweeps (power law, 95 % interval for the DEM; the models' over their own "
                 "values at the same points; ✓: inside the DEM's interval):\n\n| sweep | points | DEM | paper | A | B | C | C, lambda = 1 | eq:scaling |\n|---|---|---|---|---|---|---|---|---|\n";
    auto exponents = [&](const char* label, const std::vector<double>& xs, const std::vector<std::vector<double>>& ys,
                         const std::vector<double>& sds) {
        std::cout << "| " << label << " | " << xs.size() << " |";
        std::optional<analysis::fitted_parameter> dem;
        for (std::size_t k = 0; k <= models; ++k) {
            const auto f = analysis::fit_power_law(xs, ys[k], k == 0 ? std::span<const double>(sds) : std::span<const double>{});
            if (!f.converged()) {
                std::cout << " " << std::string(analysis::name(f.outcome)) << " |";
                continue;
            }
            const auto& e = f.estimates->exponent;
            std::cout << ' ' << fmt(e.value);
            if (k == 0) {
                dem = e;
                std::cout << " [" << fmt(e.lower) << ", " << fmt(e.upper) << "]";
            } else if (dem && dem->covers(e.value)) {
                std::cout << " ✓";
            }
            std::cout << " |";
        }
        std::cout << '\n';
    };
    exponents("D_e (D_s = 12 mm, 40 kPa)", de_sweep_x, de_sweep_y, de_sd);
    exponents("D_s (D_o = 6 mm, 40 kPa)", ds_sweep_x, ds_sweep_y, ds_sd);
    exponents("P (D_s = 12 mm, D_o = 6 mm)", p_x, p_y, p_sd);
    exponents("rho_b (D_s = 12 mm, D_o = 6 mm, 40 kPa)", rho_x, rho_y, rho_sd);
    // The collapse: at fixed rho_b and P, Q_end / (sqrt(rho_b P) D_e^2) is a function of
    // x = D_e/D_s alone (for every model here and for Eq. eq:scaling, chi x); D_o varied on
    // the reference point's scene (the 40 kPa point with D_s = 12 mm, D_o = 6 mm, or the first).
    point ref = pts.front();
    for (const auto& p : pts)
        if (std::abs(piston_pressure(p.s) - 40000) < 400 && std::abs(p.s.silo.silo_diameter - 0.012) < 1e-9 &&
            std::abs(p.s.silo.orifice_diameter - 0.006) < 1e-9)
            ref = p;
    std::ofstream curves(out_dir + "/final_stage_curves.csv");
    model full;
    full.lambda = 1;
    curves << "De_over_Ds,F_paper_relative,F_plug_relative,F_temperature_relative,F_flat_base_relative,F_flat_base_full_relative,F_empirical_relative\n";
    for (int i = 0; i <= 60; ++i) {
        const double x = 0.15 * std::pow(0.75 / 0.15, i / 60.0);
        point p = ref;
        p.s.silo.orifice_diameter = x * p.s.silo.silo_diameter + p.s.constants.k * p.s.grains.diameter;
        const double norm = std::sqrt(bulk_density(p.s) * piston_pressure(p.s)) * std::pow(effective_orifice_diameter(p.s), 2);
        curves << x << ',' << model::paper(p, 0) / norm << ',' << model::plug(p, 0) / norm << ',' << fitted.temperature(p, 0) / norm
               << ',' << fitted.flat(p, 0) / norm << ',' << full.flat(p, 0) / norm << ',' << flow::final_rate_empirical(p.s).flow_rate / norm << '\n';
    }
    return 0;
} catch (const std::exception& e) {
    std::cerr << "final_stage_dem: " << e.what() << '\n';
    return 2;
}
