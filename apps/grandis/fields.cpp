// `grandis fields`: the stresses and the powers of one forced DEM discharge (a study point,
// `grandis study`, points/ID.json and ID.csv) next to the theory's for the same scene
// (arXiv:2509.04368, Figs. szz, srr and energies).
//
// Stresses: the DEM's base pressure (base force / A_s) and column-mean wall pressure
// (side-wall force / (2 pi R_s z), z = M / (rho_b A_s)) against the mass M in the silo, with
// Walters' base sigma^0_zz, Eq. (eq-walters2), and column-mean sigma_rr, Eq. (eq-walters3),
// for beta = 1 (Eq. eq-walterszz) and the fitted beta, and a static Janssen column, at the
// column height z = M / (rho_b A_s) of the measured bulk density.
// Powers: the DEM's W_g, W_p, W_out, W_d, dK/dt, dE_el/dt against the terms of
// Eq. (energy-balance) evaluated at the measured M(t) with its rate and acceleration (local
// quadratic least squares over a window), and both balances' residuals.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <grandis/core/validation.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/stress/janssen.hpp>
#include <grandis/stress/walters.hpp>

#include "cli.hpp"
#include <grandis/core/csv.hpp>

#include <grandis/study/point_file.hpp>

namespace {

using namespace grandis;
namespace fs = std::filesystem;

/// A study point: its files, its scene (with the measured bulk density) and its columns.
struct study_point {
    std::string id, json_path, csv_path, outcome;
    scene<double> s;              ///< the theory's scene: the point's geometry, the paper's constants
    double bulk_density{0};       ///< rho_b measured after the fill (kg/m^3)
    std::vector<std::string> header;
    std::map<std::string, std::vector<double>> column;
    [[nodiscard]] std::size_t rows() const { return column.at("t_s").size(); }
};

// --point: points/ID (both files), ID.json or ID.csv (the other beside it), read by
// study::read_point (the seal and the CSV's hash checked).
study_point read_point(const std::string& given) {
    if (given.empty()) throw cli::usage_error("flag --point: a study point is required (benchmarks/study/results/points/ID, its .json or .csv)");
    fs::path stem(given);
    if (stem.extension() == ".json" || stem.extension() == ".csv") stem.replace_extension();
    study_point p;
    p.json_path = stem.string() + ".json";
    p.csv_path = stem.string() + ".csv";
    p.id = stem.filename().string();

    study::point_file file;
    try {
        file = study::read_point(p.json_path);
    } catch (const study::damaged_point& e) {
        std::error_code ec;
        if (!fs::is_regular_file(p.json_path, ec)) throw cli::usage_error("flag --point: cannot read '" + p.json_path + "'");
        throw cli::usage_error("flag --point: '" + p.id + "': " + e.why());
    }
    auto need = [&](const char* key, const char* what) {
        const auto v = file.number(key);
        if (!v) throw cli::usage_error("flag --point: '" + p.json_path + "' has no number " + key + " (" + what + ")");
        return *v;
    };
    p.s.silo.silo_diameter = need("Ds_m", "the silo diameter");
    p.s.silo.orifice_diameter = need("Do_m", "the orifice diameter");
    p.s.grains.diameter = need("d_m", "the grain diameter");
    p.s.grains.material_density = need("rho_kg_per_m3", "the grain material density");
    p.s.piston_mass = need("Mp_kg", "the piston mass");
    p.bulk_density = need("bulk_density_kg_per_m3", "the bulk density measured after the fill");
    if (const auto g = file.number("g_m_per_s2")) p.s.gravity = *g;
    if (const auto mw = file.number("mu_wall")) p.s.grains.wall_friction = *mw;
    if (const auto mu = file.number("mu")) p.s.grains.friction = *mu;
    p.s.grains.packing_fraction = p.bulk_density / p.s.grains.material_density;
    p.outcome = file.string("outcome").value_or("");
    // the id names the output files: taken from the JSON only if it is a plain file name
    if (const auto id = file.string("id").value_or("");
        !id.empty() && id.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-") == std::string::npos)
        p.id = id;

    if (!(p.s.piston_mass > 0))
        throw cli::usage_error("flag --point: '" + p.json_path + "' is a free discharge (Mp_kg = 0): grandis fields compares a forced one");
    const csv_table table = file.table();
    if (table.header.empty() || (table.header.size() == 1 && table.header[0].empty()))
        throw cli::usage_error("flag --point: '" + p.csv_path + "' is empty");
    p.header = table.header;
    static const std::array<const char*, 10> required = {"t_s",     "M_kg",    "base_pressure_Pa", "wall_pressure_mean_Pa",
                                                         "W_g_W",   "W_p_W",   "W_out_W",          "W_d_W",
                                                         "dK_dt_W", "dE_el_dt_W"};
    for (const char* name : required)
        if (!table.has(name))
            throw cli::usage_error("flag --point: '" + p.csv_path + "' has no column " + name + " (a study point's CSV has)");
    for (const auto& h : p.header) p.column[h];
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& cells = table.rows[r];
        const std::size_t row = table.lines[r];
        if (cells.size() != p.header.size())
            throw cli::usage_error("flag --point: '" + p.csv_path + "' line " + std::to_string(row) + " has " +
                                   std::to_string(cells.size()) + " columns, the header " + std::to_string(p.header.size()));
        for (std::size_t c = 0; c < cells.size(); ++c) {
            const auto v = csv_number(cells[c]);
            if (!v)
                throw cli::usage_error("flag --point: '" + p.csv_path + "' line " + std::to_string(row) + " " + p.header[c] +
                                       ": '" + cells[c] + "' is not a finite number");
            p.column[p.header[c]].push_back(*v);
        }
    }
    const auto& t = p.column["t_s"];
    const auto& M = p.column["M_kg"];
    if (t.size() < 5)
        throw cli::usage_error("flag --point: '" + p.csv_path + "' has " + std::to_string(t.size()) + " rows; at least 5 are needed");
    for (std::size_t i = 0; i < t.size(); ++i) {
        if (i > 0 && !(t[i] > t[i - 1]))
            throw cli::usage_error("flag --point: '" + p.csv_path + "' line " + std::to_string(i + 2) + ": t_s = " +
                                   cli::options::format(t[i]) + " does not increase");
        if (!(M[i] >= 0))
            throw cli::usage_error("flag --point: '" + p.csv_path + "' line " + std::to_string(i + 2) + ": M_kg = " +
                                   cli::options::format(M[i]) + " is not in [0, inf) kg");
    }
    return p;
}

/// A local least-squares quadratic y ~ a0 + a1 u + a2 u^2, u = t - t_i, over |u| <= w.
struct local_fit {
    double value, slope, curvature;  ///< a0, a1, 2 a2: y, dy/dt, d^2y/dt^2 at t_i
    std::size_t samples;
    bool full;  ///< the window lies inside the data (symmetric about t_i)
};

/// The rows j with |t_j - t_i| <= w (t ascending), as [first, last).
std::pair<std::size_t, std::size_t> window_rows(const std::vector<double>& t, std::size_t i, double w) {
    const double reach = w * (1 + 1e-8);
    const auto first = std::lower_bound(t.begin(), t.end(), t[i] - reach);
    const auto last = std::upper_bound(t.begin(), t.end(), t[i] + reach);
    return {static_cast<std::size_t>(first - t.begin()), static_cast<std::size_t>(last - t.begin())};
}

local_fit local_quadratic(const std::vector<double>& t, const std::vector<double>& y, std::size_t i, double w) {
    // normal equations in the scaled abscissa s = u / w (conditioned for any w)
    double S[5] = {0, 0, 0, 0, 0}, b[3] = {0, 0, 0};
    std::size_t n = 0;
    const auto [first, last] = window_rows(t, i, w);
    for (std::size_t j = first; j < last; ++j) {
        const double s = (t[j] - t[i]) / w;
        if (std::abs(s) > 1 + 1e-9) continue;
        double pw = 1;
        for (int k = 0; k < 5; ++k) {
            S[k] += pw;
            if (k < 3) b[k] += pw * y[j];
            pw *= s;
        }
        ++n;
    }
    // [S0 S1 S2; S1 S2 S3; S2 S3 S4] a = b by Cramer's rule (3 x 3)
    auto det3 = [](double a, double bb, double c, double d, double e, double f, double g, double h, double k) {
        return a * (e * k - f * h) - bb * (d * k - f * g) + c * (d * h - e * g);
    };
    const double D = det3(S[0], S[1], S[2], S[1], S[2], S[3], S[2], S[3], S[4]);
    const double a0 = det3(b[0], S[1], S[2], b[1], S[2], S[3], b[2], S[3], S[4]) / D;
    const double a1 = det3(S[0], b[0], S[2], S[1], b[1], S[3], S[2], b[2], S[4]) / D;
    const double a2 = det3(S[0], S[1], b[0], S[1], S[2], b[1], S[2], S[3], b[2]) / D;
    const bool full = t[i] - w >= t.front() - 1e-9 * w && t[i] + w <= t.back() + 1e-9 * w;
    return {a0, a1 / w, 2 * a2 / (w * w), n, full};
}

/// The mean of y over |t - t_i| <= w (the display smoothing of the noisy DEM columns).
double window_mean(const std::vector<double>& t, const std::vector<double>& y, std::size_t i, double w) {
    double sum = 0;
    std::size_t n = 0;
    const auto [first, last] = window_rows(t, i, w);
    for (std::size_t j = first; j < last; ++j)
        if (std::abs(t[j] - t[i]) <= w * (1 + 1e-9)) {
            sum += y[j];
            ++n;
        }
    return sum / static_cast<double>(n);
}

// Each output file is written as FILE.tmp and renamed by close_out() once complete; a
// failure removes the temporary and is an io_error naming the file (exit status 3).
atomic_output open_out(const fs::path& path) {
    atomic_output f(path.string());
    f.precision(12);
    return f;
}

void close_out(atomic_output& f, const fs::path&) { f.commit(); }

double rms(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

double mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

int run_fields(int argc, char** argv) {
    return cli::guarded("grandis fields", [&]() -> int {
        std::string point_path, out_dir = "docs/figures/study";
        double smooth = 0.05, beta = model_constants<double>{}.beta;
        int grid = 200;
        bool no_png = false;
        cli::options o("grandis fields",
                       "The stresses and powers of one forced DEM discharge of grandis study (arXiv:2509.04368, Figs. szz, srr,\n"
                       "energies) next to the theory for the same scene: the point's geometry and measured bulk density, the\n"
                       "paper's constants. Writes into --out: ID_stresses.csv (DEM rows), ID_stresses_theory.csv (a grid of M),\n"
                       "ID_powers.csv, ID_fields.json (the scene, the smoothing and summary numbers), ID_stresses.gp,\n"
                       "ID_powers.gp and their PNGs (gnuplot). Q and dQ/dt: a least-squares quadratic in t fitted to M(t)\n"
                       "over |t - t_i| <= --smooth at every sample; the DEM's noisy columns are shown as window means.");
        o.add("point", point_path, "PATH", "a study point: benchmarks/study/results/points/ID, or its .json or .csv");
        o.add("out", out_dir, "DIR", "output folder (created)");
        o.add("smooth", smooth, "s", "half-width of the local quadratic fit of M(t) and of the window means");
        o.add("beta", beta, "1", "the fitted orifice correction of Eq. (eq-walters2), shown next to beta = 1 and used in the powers");
        o.add("grid", grid, "count", "masses of the theory's stress curves from 0 to M0");
        o.add_switch("no-png", no_png, "write the gnuplot scripts without running gnuplot");
        if (!o.parse(argc, argv)) return 0;
        if (!(smooth > 0)) throw cli::usage_error("flag --smooth: " + cli::options::format(smooth) + " is not in (0, inf) s");
        if (grid < 2 || grid > 1000000) throw cli::usage_error("flag --grid: " + std::to_string(grid) + " is not in [2, 1000000]");
        if (out_dir.empty() || out_dir.find_first_of("\"'\n\\`$") != std::string::npos)
            throw cli::usage_error("flag --out: '" + out_dir + "' is empty or holds a quote, backslash, backquote, $ or newline (it goes into gnuplot scripts)");

        study_point p = read_point(point_path);
        scene<double>& s = p.s;
        s.constants.beta = beta;
        try {
            validate(s);
        } catch (const invalid_parameter& e) {
            if (e.parameter() == "beta") throw;  // the flag's: reported as --beta
            throw cli::usage_error("flag --point: '" + p.json_path + "': the scene's " + e.parameter() + " = " +
                                   cli::options::format(e.value()) + " is invalid: valid range is " + e.valid_range() +
                                   (e.parameter() == "packing_fraction" ? " (bulk_density_kg_per_m3 / rho_kg_per_m3)" : ""));
        }
        const auto& t = p.column.at("t_s");
        const auto& M = p.column.at("M_kg");
        const std::size_t n = p.rows();
        // every window must hold enough samples for a quadratic (5: two intervals each side)
        for (std::size_t i = 0; i < n; ++i)
            if (const auto f = local_quadratic(t, M, i, smooth); f.samples < 5)
                throw cli::usage_error("flag --smooth: " + cli::options::format(smooth) + " s holds " + std::to_string(f.samples) +
                                       " samples at t = " + cli::options::format(t[i]) +
                                       " s; at least 5 are needed (a half-width of four sample intervals at the ends)");

        // the theory's scene: rho_b measured, so z = M / (rho_b A_s) is the DEM's column height
        // (the DEM's wall_pressure_mean divides by 2 pi R_s of the same z), Eq. (equiv)
        const scene<double> s1 = [&] {
            auto c = s;
            c.constants.beta = 1;  // Eq. (eq-walterszz): no orifice correction
            return c;
        }();
        const auto walters_fit = stress::make_walters(s);
        const auto walters_one = stress::make_walters(s1);
        const auto walters_zero = stress::make_walters([&] {
            auto c = s;
            c.constants.beta = 0;  // the column's own weight only
            return c;
        }());
        const double P = piston_pressure(s);
        // a static Janssen column under the piston: Jaky's K = 1 - sin(delta) for the internal
        // friction of the Walters model and the wall friction tan(phi) of Jenike's rule,
        // Eq. (ec-jenike) (Walters' B/tan(phi) with the same tan(phi) is Walters' beta = 1)
        const double sin_delta = s.constants.tan_delta / std::sqrt(1 + s.constants.tan_delta * s.constants.tan_delta);
        const stress::janssen_parameters<double> janssen{p.bulk_density, s.silo.silo_diameter, 1 - sin_delta,
                                                         walters_fit.tan_phi, s.gravity, P};
        const double As = silo_area(s);
        const double Ao_geometric = std::numbers::pi * s.silo.orifice_diameter * s.silo.orifice_diameter / 4;
        const double annulus_factor = As / (As - Ao_geometric);  // base force over the annulus, not A_s

        std::error_code ec;
        fs::create_directories(out_dir, ec);
        if (!fs::is_directory(out_dir, ec)) throw cli::usage_error("flag --out: cannot create the folder '" + out_dir + "'");
        const fs::path out(out_dir);
        const std::string id = p.id;

        // ---- stresses against M: the DEM rows ----
        const auto& base = p.column.at("base_pressure_Pa");
        const auto& wall = p.column.at("wall_pressure_mean_Pa");
        const bool has_piston_z = p.column.count("piston_z_m") != 0;
        std::vector<double> base_mean(n), wall_mean(n), zz_one(n), zz_fit(n), rr_one(n), rr_fit(n), zz_janssen(n);
        {
            const fs::path path = out / (id + "_stresses.csv");
            auto f = open_out(path);
            f << "t_s,M_kg,z_m,piston_z_m,dem_base_pressure_Pa,dem_base_pressure_window_mean_Pa,dem_base_pressure_annulus_Pa,"
                 "dem_wall_pressure_mean_Pa,dem_wall_pressure_mean_window_mean_Pa,walters_base_sigma_zz_beta1_Pa,"
                 "walters_base_sigma_zz_betafit_Pa,walters_mean_sigma_rr_beta1_Pa,walters_mean_sigma_rr_betafit_Pa,"
                 "janssen_base_sigma_zz_Pa,piston_pressure_Pa\n";
            for (std::size_t i = 0; i < n; ++i) {
                const double z = column_height(s, M[i]);  // Eq. (equiv)
                const auto c1 = stress::column_stresses(walters_one, z);  // Eqs. (eq-walterszz), (eq-walters3)
                const auto cf = stress::column_stresses(walters_fit, z);  // Eqs. (eq-walters2), (eq-walters3)
                base_mean[i] = window_mean(t, base, i, smooth);
                wall_mean[i] = window_mean(t, wall, i, smooth);
                zz_one[i] = c1.base_sigma_zz;
                zz_fit[i] = cf.base_sigma_zz;
                rr_one[i] = c1.mean_sigma_rr;
                rr_fit[i] = cf.mean_sigma_rr;
                zz_janssen[i] = stress::janssen_vertical_stress(janssen, z);
                f << t[i] << ',' << M[i] << ',' << z << ',' << (has_piston_z ? p.column.at("piston_z_m")[i] : z) << ','
                  << base[i] << ',' << base_mean[i] << ',' << base[i] * annulus_factor << ',' << wall[i] << ',' << wall_mean[i]
                  << ',' << zz_one[i] << ',' << zz_fit[i] << ',' << rr_one[i] << ',' << rr_fit[i] << ',' << zz_janssen[i]
                  << ',' << P << '\n';
            }
            close_out(f, path);
        }
        const double M0 = M.front();
        {
            const fs::path path = out / (id + "_stresses_theory.csv");
            auto f = open_out(path);
            f << "M_kg,z_m,walters_base_sigma_zz_beta1_Pa,walters_base_sigma_zz_betafit_Pa,walters_mean_sigma_rr_beta1_Pa,"
                 "walters_mean_sigma_rr_betafit_Pa,janssen_base_sigma_zz_Pa,piston_pressure_Pa\n";
            for (int k = 0; k <= grid; ++k) {
                const double m = k == grid ? M0 : M0 * k / grid;
                const double z = column_height(s, m);
                const auto c1 = stress::column_stresses(walters_one, z);
                const auto cf = stress::column_stresses(walters_fit, z);
                f << m << ',' << z << ',' << c1.base_sigma_zz << ',' << cf.base_sigma_zz << ',' << c1.mean_sigma_rr << ','
                  << cf.mean_sigma_rr << ',' << stress::janssen_vertical_stress(janssen, z) << ',' << P << '\n';
            }
            close_out(f, path);
        }

        // ---- powers against t ----
        static const std::array<const char*, 6> dem_terms = {"W_g_W", "W_p_W", "W_out_W", "W_d_W", "dK_dt_W", "dE_el_dt_W"};
        std::array<std::vector<double>, 6> dem_mean;
        for (auto& v : dem_mean) v.resize(n);
        std::vector<double> dem_residual(n), dem_residual_mean(n), theory_residual(n), dem_scale(n), theory_scale(n);
        std::array<std::vector<double>, 6> theory;  // W_g, W_p, W_out, W_d, dK/dt, W_el (0)
        std::vector<bool> full(n);
        std::vector<double> m_fit(n), q_fit(n), dq_fit(n);
        {
            const fs::path path = out / (id + "_powers.csv");
            auto f = open_out(path);
            f << "t_s,M_kg,M_fit_kg,Q_fit_kg_per_s,dQ_dt_fit_kg_per_s_per_s,window_full_flag";
            // dem_W_g_W and its window mean dem_W_g_window_mean_W, ... (the unit last)
            for (const char* name : dem_terms) {
                const std::string term(name);
                f << ",dem_" << term << ",dem_" << term.substr(0, term.size() - 2) << "_window_mean_W";
            }
            f << ",dem_residual_W,dem_residual_window_mean_W,theory_W_g_W,theory_W_p_W,theory_W_out_W,theory_W_d_W,"
                 "theory_W_d_side_wall_W,theory_W_d_cone_W,theory_W_d_piston_W,theory_dK_dt_W,theory_dE_el_dt_W,"
                 "theory_residual_W,theory_K_cm_J\n";
            for (std::size_t i = 0; i < n; ++i) {
                const auto fit = local_quadratic(t, M, i, smooth);
                full[i] = fit.full;
                m_fit[i] = fit.value;
                q_fit[i] = -fit.slope;
                dq_fit[i] = -fit.curvature;
                // Eq. (energy-balance) at the measured state: M, dM/dt = -Q, d^2M/dt^2 = -dQ/dt
                const discharge_state<double> x{std::max(0.0, fit.value), fit.slope, fit.curvature};
                const auto b = energy::evaluate_balance(s, walters_fit, x);
                theory[0].push_back(b.gravity);      // Eq. (wg)
                theory[1].push_back(b.piston);       // Eq. (eq:wp1), sign-corrected
                theory[2].push_back(b.outflow);      // Eq. (wout)
                theory[3].push_back(b.dissipation());  // Eq. (wd)
                theory[4].push_back(b.kinetic_rate);  // Eq. (k-in)
                theory[5].push_back(b.elastic);      // neglected by the model
                theory_residual[i] = b.residual();
                // the DEM's balance with the same signs: W_g + W_p - W_out - dE_el/dt - W_d - dK/dt
                const double wg = p.column.at("W_g_W")[i], wp = p.column.at("W_p_W")[i], wo = p.column.at("W_out_W")[i],
                             wd = p.column.at("W_d_W")[i], dk = p.column.at("dK_dt_W")[i], de = p.column.at("dE_el_dt_W")[i];
                dem_residual[i] = wg + wp - wo - de - wd - dk;
                dem_scale[i] = std::max({std::abs(wg), std::abs(wp), std::abs(wo), std::abs(wd), std::abs(dk), std::abs(de)});
                theory_scale[i] = 0;
                for (const auto& term : theory) theory_scale[i] = std::max(theory_scale[i], std::abs(term.back()));
                for (std::size_t k = 0; k < dem_terms.size(); ++k) dem_mean[k][i] = window_mean(t, p.column.at(dem_terms[k]), i, smooth);
            }
            for (std::size_t i = 0; i < n; ++i) dem_residual_mean[i] = window_mean(t, dem_residual, i, smooth);
            for (std::size_t i = 0; i < n; ++i) {
                const discharge_state<double> x{std::max(0.0, m_fit[i]), -q_fit[i], -dq_fit[i]};
                f << t[i] << ',' << M[i] << ',' << m_fit[i] << ',' << q_fit[i] << ',' << dq_fit[i] << ',' << (full[i] ? 1 : 0);
                for (std::size_t k = 0; k < dem_terms.size(); ++k) f << ',' << p.column.at(dem_terms[k])[i] << ',' << dem_mean[k][i];
                f << ',' << dem_residual[i] << ',' << dem_residual_mean[i] << ',' << theory[0][i] << ',' << theory[1][i] << ','
                  << theory[2][i] << ',' << theory[3][i] << ',' << rheology::side_wall_dissipation(s, walters_fit, x) << ','
                  << rheology::cone_dissipation(s, walters_fit, x) << ',' << rheology::piston_dissipation(s, x) << ','
                  << theory[4][i] << ',' << theory[5][i] << ',' << theory_residual[i] << ','
                  << energy::kinetic_energy(s, x) << '\n';  // Eq. (kinetic-cm2)
            }
            close_out(f, path);
        }

        // ---- summary numbers ----
        // mid-discharge: the row whose mass is nearest M0/2
        std::size_t mid = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (std::abs(M[i] - M0 / 2) < std::abs(M[mid] - M0 / 2)) mid = i;
        // means over the rows whose window lies inside the data
        auto full_mean = [&](const std::vector<double>& v) {
            std::vector<double> kept;
            for (std::size_t i = 0; i < n; ++i)
                if (full[i]) kept.push_back(v[i]);
            return mean(kept);
        };
        auto full_ratio = [&](const std::vector<double>& num, const std::vector<double>& den) {
            std::vector<double> r;
            for (std::size_t i = 0; i < n; ++i)
                if (full[i] && den[i] != 0) r.push_back(num[i] / den[i]);
            return mean(r);
        };
        auto full_rms = [&](const std::vector<double>& v) {
            std::vector<double> kept;
            for (std::size_t i = 0; i < n; ++i)
                if (full[i]) kept.push_back(v[i]);
            return rms(kept);
        };
        std::size_t full_rows = 0;
        double theory_res_max = 0, theory_scale_max = 0;
        for (std::size_t i = 0; i < n; ++i) {
            full_rows += full[i] ? 1 : 0;
            theory_res_max = std::max(theory_res_max, std::abs(theory_residual[i]));
            theory_scale_max = std::max(theory_scale_max, theory_scale[i]);
        }
        cli::json_object stresses_mid;
        stresses_mid.add("t_s", t[mid]).add("M_kg", M[mid]).add("z_m", column_height(s, M[mid]))
            .add("dem_base_pressure_window_mean_Pa", base_mean[mid]).add("dem_base_pressure_annulus_window_mean_Pa", base_mean[mid] * annulus_factor)
            .add("walters_base_sigma_zz_beta1_Pa", zz_one[mid]).add("walters_base_sigma_zz_betafit_Pa", zz_fit[mid])
            .add("janssen_base_sigma_zz_Pa", zz_janssen[mid])
            .add("dem_wall_pressure_mean_window_mean_Pa", wall_mean[mid])
            .add("walters_mean_sigma_rr_beta1_Pa", rr_one[mid]).add("walters_mean_sigma_rr_betafit_Pa", rr_fit[mid]);
        // beta enters Eqs. (eq-walters2) and (eq-walters3) linearly, sigma = sigma_0 + beta
        // (sigma_1 - sigma_0) (sigma_b the stress for that beta): the least-squares beta of the
        // DEM's samples on the full-window rows, each weighted by 1/sigma_1^2 (relative misfits)
        auto least_squares_beta = [&](const std::vector<double>& dem, bool base_stress) {
            double num = 0, den = 0;
            for (std::size_t i = 0; i < n; ++i) {
                if (!full[i]) continue;
                const double z = column_height(s, M[i]);
                const auto c0 = stress::column_stresses(walters_zero, z);
                const double s0 = base_stress ? c0.base_sigma_zz : c0.mean_sigma_rr;
                const double s1v = base_stress ? zz_one[i] : rr_one[i];
                const double c = s1v - s0, weight = 1 / (s1v * s1v);
                num += weight * c * (dem[i] - s0);
                den += weight * c * c;
            }
            return den > 0 ? num / den : std::numeric_limits<double>::quiet_NaN();
        };
        const double beta_base = least_squares_beta(base, true), beta_wall = least_squares_beta(wall, false);
        const double beta_annulus = least_squares_beta([&] {
            auto a = base;
            for (double& v : a) v *= annulus_factor;
            return a;
        }(), true);
        cli::json_object betas_json;
        betas_json.add("beta_base_pressure", beta_base).add("beta_base_pressure_annulus", beta_annulus).add("beta_wall_pressure_mean", beta_wall)
            .add("method", "least squares of sigma_0 + beta (sigma_1 - sigma_0) to the DEM's samples on the full-window rows, weights 1/sigma_1^2; null without a piston");
        cli::json_object ratios;
        ratios.add("dem_base_over_walters_beta1", full_ratio(base, zz_one)).add("dem_base_over_walters_betafit", full_ratio(base, zz_fit))
            .add("dem_wall_over_walters_beta1", full_ratio(wall, rr_one)).add("dem_wall_over_walters_betafit", full_ratio(wall, rr_fit));
        cli::json_object dem_powers, theory_powers;
        static const std::array<const char*, 6> theory_names = {"W_g_W", "W_p_W", "W_out_W", "W_d_W", "dK_dt_W", "dE_el_dt_W"};
        for (std::size_t k = 0; k < 6; ++k) {
            dem_powers.add(dem_terms[k], full_mean(p.column.at(dem_terms[k])));
            theory_powers.add(theory_names[k], full_mean(theory[k]));
        }
        dem_powers.add("residual_W", full_mean(dem_residual)).add("residual_rms_W", full_rms(dem_residual))
            .add("residual_rms_over_largest_term_rms", full_rms(dem_residual) / full_rms(dem_scale));
        theory_powers.add("residual_W", full_mean(theory_residual)).add("residual_rms_W", full_rms(theory_residual))
            .add("residual_rms_over_largest_term_rms", full_rms(theory_residual) / full_rms(theory_scale))
            .add("residual_max_over_largest_term_max", theory_res_max / theory_scale_max);
        cli::json_object scene_json;
        scene_json.add("Ds_m", s.silo.silo_diameter).add("Do_m", s.silo.orifice_diameter).add("d_m", s.grains.diameter)
            .add("rho_kg_per_m3", s.grains.material_density).add("bulk_density_kg_per_m3", p.bulk_density)
            .add("Mp_kg", s.piston_mass).add("P_Pa", P).add("g_m_per_s2", s.gravity).add("mu_wall", s.grains.wall_friction)
            .add("M0_kg", M0).add("z0_m", column_height(s, M0));
        cli::json_object constants;
        constants.add("beta_fit", beta).add("tan_delta", s.constants.tan_delta).add("tan_phi", walters_fit.tan_phi)
            .add("B", walters_fit.B).add("stress_ratio", walters_fit.stress_ratio).add("mu_o", s.constants.mu_o)
            .add("alpha", s.constants.alpha).add("gamma", s.constants.gamma).add("k", s.constants.k)
            .add("outlet_density_ratio", s.constants.outlet_density_ratio)
            .add("decay_height_m", s.silo.silo_diameter / (4 * walters_fit.B))
            .add("janssen_K", janssen.K).add("janssen_wall_friction", janssen.wall_friction);
        cli::json_object result;
        result.add("point", p.json_path).add("csv", p.csv_path).add("id", id).add("outcome", p.outcome).add("rows", static_cast<long long>(n))
            .add("full_window_rows", static_cast<long long>(full_rows)).add("smooth_half_width_s", smooth)
            .add("smoothing", "M(t): least-squares quadratic in t over |t - t_i| <= smooth_half_width_s at each sample (value, "
                              "slope -Q, curvature -dQ/dt); DEM columns: the mean over the same window")
            .add("base_pressure_definition", "DEM: base force / A_s (the orifice carries none; the annulus mean is annulus_factor times it)")
            .add("annulus_factor", annulus_factor)
            .add("wall_pressure_definition", "DEM: side-wall force / (2 pi R_s z), z = M / (rho_b A_s); theory: the column mean of sigma_rr, Eq. (eq-walters3)")
            .add("residual_definition", "W_g + W_p - W_out - W_el - W_d - dK/dt (W_el = dE_el/dt in the DEM, 0 in the theory)")
            .add("scene", scene_json).add("constants", constants).add("mid_discharge", stresses_mid).add("mean_ratios", ratios)
            .add("walters_beta_least_squares", betas_json)
            .add("dem_power_means", dem_powers).add("theory_power_means", theory_powers);
        {
            const fs::path path = out / (id + "_fields.json");
            auto f = open_out(path);
            f << result.str() << "\n";
            close_out(f, path);
        }

        // ---- gnuplot scripts ----
        const std::string dir = out.generic_string();
        // the id in gnuplot's enhanced text: an underscore would start a subscript
        std::string id_text;
        for (char ch : id) id_text += ch == '_' ? std::string("\\\\_") : std::string(1, ch);
        char title[512];
        std::snprintf(title, sizeof title, "%s: D_s = %g mm, D_o = %g mm, d = %g mm, P = %.3g kPa, rho_b = %.0f kg/m^3 (DEM, measured)",
                      id_text.c_str(), s.silo.silo_diameter * 1e3, s.silo.orifice_diameter * 1e3, s.grains.diameter * 1e3, P / 1e3,
                      p.bulk_density);
        const std::string stresses = dir + "/" + id + "_stresses.csv", theory_grid = dir + "/" + id + "_stresses_theory.csv",
                          powers = dir + "/" + id + "_powers.csv";
        char betas[64];
        std::snprintf(betas, sizeof betas, "%g", beta);
        {
            const fs::path path = out / (id + "_stresses.gp");
            auto f = open_out(path);
            f << "# Renders " << dir << "/" << id << "_stresses.png (arXiv:2509.04368, Figs. szz and srr) from the CSVs of\n"
              << "# grandis fields. Run from the folder grandis fields ran in (the repository root):\n"
              << "#   grandis fields --point " << p.json_path.substr(0, p.json_path.size() - 5) << " --out " << dir << "\n"
              << "set terminal pngcairo size 1400,560 font \",11\"\n"
              << "set output \"" << dir << "/" << id << "_stresses.png\"\n"
              << "set datafile separator \",\"\n"
              << "set multiplot layout 1,2 title \"" << title << "\"\n"
              << "set xlabel \"M (kg), mass in the silo\"\nset logscale y\nset format y \"10^{%T}\"\nset grid\n"
              << "set key bottom left spacing 1.1 font \",10\"\n"
              << "set title \"(a) base: DEM base force / A_s; Walters sigma^0_{zz}, Eq. (eq-walters2)\"\n"
              << "set ylabel \"pressure (Pa)\"\n"
              << "plot \"" << stresses << "\" skip 1 using 2:5 with points pt 7 ps 0.4 lc rgb \"#aaaaaa\" title \"DEM, every 10 ms\", \\\n"
              << "     \"" << stresses << "\" skip 1 using 2:6 with lines lw 2 lc rgb \"black\" title \"DEM, window mean\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:3 with lines lw 2 lc rgb \"#1f77b4\" title \"Walters, {/Symbol b} = 1\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:4 with lines lw 2 lc rgb \"#d62728\" title \"Walters, {/Symbol b} = " << betas << "\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:7 with lines lw 1.5 dt 2 lc rgb \"#2ca02c\" title \"Janssen (static, Jaky K)\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:8 with lines lw 1 dt 3 lc rgb \"#555555\" title \"P = g M_p / A_s\"\n"
              << "set title \"(b) side wall: DEM wall force / (2{/Symbol p} R_s z); Walters <{/Symbol s}_{rr}>, Eq. (eq-walters3)\"\n"
              << "plot \"" << stresses << "\" skip 1 using 2:8 with points pt 7 ps 0.4 lc rgb \"#aaaaaa\" title \"DEM, every 10 ms\", \\\n"
              << "     \"" << stresses << "\" skip 1 using 2:9 with lines lw 2 lc rgb \"black\" title \"DEM, window mean\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:5 with lines lw 2 lc rgb \"#1f77b4\" title \"Walters, {/Symbol b} = 1\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:6 with lines lw 2 lc rgb \"#d62728\" title \"Walters, {/Symbol b} = " << betas << "\", \\\n"
              << "     \"" << theory_grid << "\" skip 1 using 1:8 with lines lw 1 dt 3 lc rgb \"#555555\" title \"P\"\n"
              << "unset multiplot\n";
            close_out(f, path);
        }
        {
            const fs::path path = out / (id + "_powers.gp");
            auto f = open_out(path);
            // columns of ID_powers.csv: 1 t, 7 + 2k DEM term k, 8 + 2k its window mean (k = 0..5),
            // 19/20 DEM residual and its mean, 21.. theory W_g W_p W_out W_d side cone piston dK dE res
            f << "# Renders " << dir << "/" << id << "_powers.png (arXiv:2509.04368, Fig. energies) from the CSVs of\n"
              << "# grandis fields. Run from the folder grandis fields ran in (the repository root):\n"
              << "#   grandis fields --point " << p.json_path.substr(0, p.json_path.size() - 5) << " --out " << dir << "\n"
              << "set terminal pngcairo size 1800,900 font \",10\"\n"
              << "set output \"" << dir << "/" << id << "_powers.png\"\n"
              << "set datafile separator \",\"\n"
              << "set multiplot layout 2,4 title \"" << title
              << "\\nDEM (grey: every 10 ms; black: window mean) and Eq. (energy-balance) at the measured M(t), Q, dQ/dt (red)\"\n"
              << "set xlabel \"t (s) from the unplug\"\nset grid\nset key top left font \",9\"\nset ylabel \"W\"\n"
              << "f = \"" << powers << "\"\n";
            struct panel {
                const char* title;
                int dem;     // column of the DEM term (0: none)
                int theory;  // column of the theory's term
            };
            const std::array<panel, 6> panels = {{{"(a) W_g, Eq. (wg)", 7, 21},
                                                  {"(b) W_p, Eq. (eq:wp1)", 9, 22},
                                                  {"(c) W_{out}, Eq. (wout)", 11, 23},
                                                  {"(d) W_d, Eq. (wd)", 13, 24},
                                                  {"(e) dK/dt, Eq. (k-in) (DEM: translation + rotation)", 15, 28},
                                                  {"(f) dE_{el}/dt (theory: neglected)", 17, 29}}};
            for (const auto& pn : panels) {
                f << "set title \"" << pn.title << "\"\n"
                  << "plot f skip 1 using 1:" << pn.dem << " with points pt 7 ps 0.3 lc rgb \"#aaaaaa\" notitle, \\\n"
                  << "     f skip 1 using 1:" << pn.dem + 1 << " with lines lw 2 lc rgb \"black\" title \"DEM\", \\\n"
                  << "     f skip 1 using 1:" << pn.theory << " with lines lw 2 lc rgb \"#d62728\" title \"theory\"\n";
            }
            f << "set title \"(g) residual W_g + W_p - W_{out} - W_{el} - W_d - dK/dt\"\n"
              << "plot f skip 1 using 1:19 with points pt 7 ps 0.3 lc rgb \"#aaaaaa\" notitle, \\\n"
              << "     f skip 1 using 1:20 with lines lw 2 lc rgb \"black\" title \"DEM\", \\\n"
              << "     f skip 1 using 1:30 with lines lw 2 lc rgb \"#d62728\" title \"theory\"\n"
              << "set title \"(h) W_d: DEM; theory's terms (eq:wd1), (wd), (eq:wd3)\"\n"
              << "plot f skip 1 using 1:14 with lines lw 2 lc rgb \"black\" title \"DEM W_d\", \\\n"
              << "     f skip 1 using 1:25 with lines lw 2 lc rgb \"#1f77b4\" title \"side wall\", \\\n"
              << "     f skip 1 using 1:26 with lines lw 2 lc rgb \"#2ca02c\" title \"cone\", \\\n"
              << "     f skip 1 using 1:27 with lines lw 2 lc rgb \"#ff7f0e\" title \"piston\"\n"
              << "unset multiplot\n";
            close_out(f, path);
        }
        bool rendered = false;
        if (!no_png) {
            for (const char* which : {"_stresses.gp", "_powers.gp"}) {
                const std::string cmd = "gnuplot '" + (out / (id + which)).string() + "'";
                const int rc = std::system(cmd.c_str());
                if (rc != 0) {
                    std::cerr << "grandis fields: '" << cmd << "' failed (status " << rc
                              << "); the CSVs and the scripts are written (--no-png skips gnuplot)\n";
                    return 1;
                }
            }
            rendered = true;
        }

        std::printf("grandis fields: %s (%zu rows, %s), P = %.4g Pa, rho_b = %.5g kg/m^3, M0 = %.5g kg, z0 = %.4g m\n",
                    id.c_str(), n, p.outcome.c_str(), P, p.bulk_density, M0, column_height(s, M0));
        std::printf("mid-discharge (M = %.4g kg): base: DEM %.4g Pa (annulus %.4g), Walters beta = 1 %.4g, beta = %g %.4g, Janssen %.4g\n",
                    M[mid], base_mean[mid], base_mean[mid] * annulus_factor, zz_one[mid], beta, zz_fit[mid], zz_janssen[mid]);
        std::printf("                          wall: DEM %.4g Pa, Walters beta = 1 %.4g, beta = %g %.4g\n", wall_mean[mid], rr_one[mid],
                    beta, rr_fit[mid]);
        if (std::isfinite(beta_base))
            std::printf("least-squares beta of Walters' model: base %.3g (annulus %.3g), wall %.3g\n", beta_base, beta_annulus, beta_wall);
        else
            std::printf("least-squares beta of Walters' model: none (no piston: beta does not enter)\n");
        std::printf("mean powers (W) over %zu full-window rows:  ", full_rows);
        for (std::size_t k = 0; k < 6; ++k) std::printf("%s DEM %.3g theory %.3g;  ", theory_names[k], full_mean(p.column.at(dem_terms[k])), full_mean(theory[k]));
        std::printf("\nresidual rms / largest term rms: DEM %.3g, theory %.3g\n", full_rms(dem_residual) / full_rms(dem_scale),
                    full_rms(theory_residual) / full_rms(theory_scale));
        std::printf("wrote %s/%s_{stresses,stresses_theory,powers}.csv, %s_fields.json, %s_{stresses,powers}.gp%s\n", dir.c_str(), id.c_str(),
                    id.c_str(), id.c_str(), rendered ? " and .png" : "");
        return 0;
    });
}

cli::registrar reg{{"fields", "stresses and powers of a study point (DEM) against the theory's (Figs. szz, srr, energies)", &run_fields}};

}  // namespace
