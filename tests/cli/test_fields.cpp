// `grandis fields` on synthetic study points made from the theory itself: the inertial
// discharge of grandis::dynamics (CVODE, rtol 1e-10, started on the quasi-static rate),
// sampled like a study point, with the exact power terms of Eq. (energy-balance) and the
// Walters stresses as its "DEM" columns. Seeded scenes over D_s 10-30 mm, D_o/D_s
// 0.25-0.45, d = D_o/(4-8), rho 1000-8000 kg/m^3, phi 0.55-0.64, P 5-100 kPa, beta 0.3-0.7,
// mu_wall 0.2-1, a column of 20-30 D_s (the rest the paper's constants, which the program
// uses). Checked: (1) the theory's residual from the program's smoothed Q and dQ/dt is small
// next to the largest term (an identity of the ODE and the term sum), and the smoothed
// terms are the solver's exact ones (a different method: the ODE's own Q, dQ/dt against
// local quadratic fits of M(t)); (2) the stresses at M = 0 and M = M0 are the closed-form
// limits of Eqs. (eq-asint-0) and (eq-asint-inf), and the least-squares beta of stresses
// made with a beta is that beta; (3) bad input exits 2, nothing on stdout.
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/stress/walters.hpp>
#include <grandis/study/point_file.hpp>

namespace {

namespace fs = std::filesystem;
using namespace grandis;

grandis_test::program_result run(const std::string& args) { return grandis_test::run_program(GRANDIS_CLI, args); }

struct synthetic {
    scene<double> s;
    double bulk_density, m0, z0;
    fs::path stem;  ///< the point without extension
    std::vector<double> t, M, Q, dQ;
};

#ifdef GRANDIS_SANITIZE_BUILD
constexpr int scene_count = 2;
#else
constexpr int scene_count = 6;
#endif

scene<double> draw_scene(std::mt19937_64& rng, double& z_over_ds) {
    std::uniform_real_distribution<double> u(0, 1);
    auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
    scene<double> s;
    s.silo.silo_diameter = in(0.010, 0.030);
    s.silo.orifice_diameter = s.silo.silo_diameter * in(0.25, 0.45);
    s.grains.diameter = s.silo.orifice_diameter / in(4, 8);
    s.grains.material_density = in(1000, 8000);
    s.grains.packing_fraction = in(0.55, 0.64);
    s.grains.wall_friction = in(0.2, 1);
    // the paper's gamma = 1.5 is the Hagen condition gamma = (1 - beta)/mu_o for beta = 0.7:
    // with a larger beta the piston's head is negative and a tall column arrests at once
    s.constants.beta = in(0.3, 0.7);
    s = with_piston_pressure(s, in(5e3, 1e5));
    z_over_ds = in(20, 30);
    return s;
}

// Seals a point's JSON object text (without its closing brace) as grandis study does:
// the hash of the CSV beside it named, the whole sealed (study/point_file.hpp).
void write_sealed(const fs::path& stem, const std::string& open_object) {
    std::ifstream in(stem.string() + ".csv", std::ios::binary);
    const std::string csv((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(stem.string() + ".json", std::ios::binary)
        << study::seal(open_object + ", \"csv_fnv1a64\": \"" + study::hex64(dem::fnv1a64(csv.data(), csv.size())) + "\"}");
}

// The point's files, as grandis study writes them (the columns fields reads and the rest).
synthetic write_point(const std::string& name, std::mt19937_64& rng, int rows = 1000) {
    synthetic p;
    double z_over_ds = 0;
    p.s = draw_scene(rng, z_over_ds);
    p.bulk_density = bulk_density(p.s);
    p.s.grains.packing_fraction = p.bulk_density / p.s.grains.material_density;  // as the program rebuilds it
    p.z0 = z_over_ds * p.s.silo.silo_diameter;
    p.m0 = p.bulk_density * silo_area(p.s) * p.z0;
    dynamics::discharge_options o;
    o.chosen = dynamics::model::inertial;
    o.from = dynamics::start::quasi_static;
    o.rtol = 1e-10;
    const auto first = dynamics::solve_discharge(p.s, p.m0, o);
    CAPTURE(dynamics::to_string(first.end));
    CAPTURE(first.discharge_time);
    CAPTURE(p.s.constants.beta);
    CAPTURE(p.s.piston_mass);
    REQUIRE(first.end == dynamics::outcome::emptied);
    const double dt = first.discharge_time / rows;
    for (int i = 0; i < rows; ++i) o.grid.push_back(dt * i);
    const auto r = dynamics::solve_discharge(p.s, p.m0, o);
    REQUIRE(r.mass.size() == o.grid.size());

    const fs::path dir = fs::temp_directory_path() / "grandis-fields-test";
    fs::create_directories(dir);
    p.stem = dir / name;
    const auto w = stress::make_walters(p.s);
    std::ofstream csv(p.stem.string() + ".csv");
    csv.precision(17);
    csv << "t_s,M_kg,discharged_mass_kg,Q_kg_per_s,Q_smooth_kg_per_s,base_pressure_Pa,wall_pressure_mean_Pa,piston_z_m,"
           "piston_v_m_per_s,W_g_W,W_p_W,W_out_W,W_d_W,dK_dt_W,dE_el_dt_W,K_in_J,E_el_J\n";
    for (std::size_t i = 0; i < r.mass.size(); ++i) {
        const double z = column_height(p.s, r.mass[i]);
        const auto c = stress::column_stresses(w, z);
        const discharge_state<double> x{r.mass[i], -r.flow_rate[i], -r.flow_rate_rate[i]};
        const auto b = energy::evaluate_balance(p.s, w, x);
        csv << r.time[i] << ',' << r.mass[i] << ',' << p.m0 - r.mass[i] << ',' << r.flow_rate[i] << ',' << r.flow_rate[i] << ','
            << c.base_sigma_zz << ',' << c.mean_sigma_rr << ',' << z << ",0," << b.gravity << ',' << b.piston << ',' << b.outflow
            << ',' << b.dissipation() << ',' << b.kinetic_rate << ",0," << energy::kinetic_energy(p.s, x) << ",0\n";
        p.t.push_back(r.time[i]);
        p.M.push_back(r.mass[i]);
        p.Q.push_back(r.flow_rate[i]);
        p.dQ.push_back(r.flow_rate_rate[i]);
    }
    csv.close();
    std::ostringstream json;
    json.precision(17);
    json << "{\"format\": \"grandis-study-point 1\", \"id\": \"" << name << "\", \"scene\": {\"Ds_m\": " << p.s.silo.silo_diameter
         << ", \"Do_m\": " << p.s.silo.orifice_diameter << ", \"d_m\": " << p.s.grains.diameter
         << ", \"rho_kg_per_m3\": " << p.s.grains.material_density << ", \"Mp_kg\": " << p.s.piston_mass
         << ", \"mu_wall\": " << p.s.grains.wall_friction << ", \"g_m_per_s2\": " << p.s.gravity
         << "}, \"outcome\": \"synthetic\", \"bulk_density_kg_per_m3\": " << p.bulk_density;
    write_sealed(p.stem, json.str());
    return p;
}

// A CSV with a header line: the columns by name.
std::map<std::string, std::vector<double>> read_csv(const fs::path& path) {
    std::ifstream f(path);
    REQUIRE(f);
    std::string line;
    std::getline(f, line);
    std::vector<std::string> header;
    std::stringstream hs(line);
    for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
    std::map<std::string, std::vector<double>> out;
    while (std::getline(f, line)) {
        std::stringstream ss(line);
        std::size_t k = 0;
        for (std::string c; std::getline(ss, c, ','); ++k) out[header.at(k)].push_back(std::stod(c));
        REQUIRE(k == header.size());
    }
    return out;
}

std::string fields_args(const synthetic& p, const fs::path& out, double half_width_s) {
    char smooth[64];
    std::snprintf(smooth, sizeof smooth, "%.17g", half_width_s);
    char beta[64];
    std::snprintf(beta, sizeof beta, "%.17g", p.s.constants.beta);
    return "fields --point " + p.stem.string() + " --out " + out.string() + " --no-png --smooth " + smooth + " --beta " + beta;
}

}  // namespace

TEST_CASE("fields: on the theory's own inertial discharge the theory's balance closes and its terms are the solver's") {
    std::mt19937_64 rng(20261218);
    for (int k = 0; k < scene_count; ++k) {
        const std::string name = "fields-synthetic-" + std::to_string(k);
        const auto p = write_point(name, rng);
        CAPTURE(k);
        const double dt = p.t[1] - p.t[0];
        struct measured {
            double worst_all, worst_full, worst_upper, worst_dem, worst_q;
        };
        // the window of the local quadratic fits: 5 and 10 sample intervals each side
        auto measure = [&](int half_width) {
            const fs::path out = fs::temp_directory_path() / "grandis-fields-test" / ("out-" + std::to_string(k));
            fs::remove_all(out);
            const auto r = run(fields_args(p, out, half_width * dt));
            CAPTURE(r.err);
            REQUIRE(r.status == 0);
            const auto pw = read_csv(out / (name + "_powers.csv"));
            const auto& res = pw.at("theory_residual_W");
            REQUIRE(res.size() == p.t.size());
            double largest = 0;
            measured m{0, 0, 0, 0, 0};
            for (std::size_t i = 0; i < res.size(); ++i) {
                for (const char* term : {"theory_W_g_W", "theory_W_p_W", "theory_W_out_W", "theory_W_d_W", "theory_dK_dt_W"})
                    largest = std::max(largest, std::abs(pw.at(term)[i]));
                m.worst_all = std::max(m.worst_all, std::abs(res[i]));
                if (pw.at("window_full_flag")[i] == 1) m.worst_full = std::max(m.worst_full, std::abs(res[i]));
                if (p.M[i] > p.m0 / 2) m.worst_upper = std::max(m.worst_upper, std::abs(res[i]));
                m.worst_dem = std::max(m.worst_dem, std::abs(pw.at("dem_residual_W")[i]));
                m.worst_q = std::max(m.worst_q, std::abs(pw.at("Q_fit_kg_per_s")[i] / p.Q[i] - 1));
            }
            m.worst_all /= largest;
            m.worst_full /= largest;
            m.worst_upper /= largest;
            m.worst_dem /= largest;
            return m;
        };
        const auto fine = measure(5), coarse = measure(10);
        INFO("residual / largest term: all rows " << fine.worst_all << ", full windows " << fine.worst_full << " (window x2: "
             << coarse.worst_full << "), M > M0/2 " << fine.worst_upper << "; DEM columns " << fine.worst_dem << "; |Q_fit/Q - 1| "
             << fine.worst_q);
        // measured over the seeded scenes (max |residual| / max |term|): all rows 0.8-4.7e-3
        // (the last rows, whose window is one-sided: first order in the window), full windows
        // 1.7-4.2e-4, M > M0/2 0.6-3.1e-7; |Q_fit/Q - 1| <= 7.9e-4
        CHECK(fine.worst_all < 1e-2);
        CHECK(fine.worst_full < 1e-3);
        CHECK(fine.worst_upper < 1e-6);
        // the residual is the smoothing's error, which shrinks with the window (twice the
        // window: 2.8-3.3 times the residual on the full windows; w^2 would be 4)
        CHECK(coarse.worst_full > 2.5 * fine.worst_full);
        CHECK(coarse.worst_full < 4.5 * fine.worst_full);
        // the "DEM" columns are the solver's exact terms, whose balance closes to rounding
        // (measured <= 4e-16)
        CHECK(fine.worst_dem < 1e-12);
        // the smoothed M(t) gives the solver's Q
        CHECK(fine.worst_q < 2e-3);
    }
}

TEST_CASE("fields: the stresses at M = 0 and M = M0 are the closed-form limits, and the DEM's z is the theory's") {
    std::mt19937_64 rng(7);
    for (int k = 0; k < scene_count; ++k) {
        const auto p = write_point("fields-limits-" + std::to_string(k), rng);
        const fs::path out = fs::temp_directory_path() / "grandis-fields-test" / ("limits-" + std::to_string(k));
        fs::remove_all(out);
        const auto r = run(fields_args(p, out, 5 * (p.t[1] - p.t[0])));
        CAPTURE(k);
        CAPTURE(r.err);
        REQUIRE(r.status == 0);
        const auto th = read_csv(out / ("fields-limits-" + std::to_string(k) + "_stresses_theory.csv"));
        const auto wf = stress::make_walters(p.s);
        auto s1 = p.s;
        s1.constants.beta = 1;
        const auto w1 = stress::make_walters(s1);
        // M = 0: beta P and (B/tan phi) beta P, Eq. (eq-asint-0)
        CHECK(th.at("M_kg").front() == 0.0);
        CHECK(th.at("walters_base_sigma_zz_betafit_Pa").front() == rel(stress::base_sigma_zz_empty(wf)).epsilon(1e-10));
        CHECK(th.at("walters_base_sigma_zz_beta1_Pa").front() == rel(stress::base_sigma_zz_empty(w1)).epsilon(1e-10));
        CHECK(th.at("walters_mean_sigma_rr_betafit_Pa").front() == rel(stress::mean_sigma_rr_empty(wf)).epsilon(1e-10));
        CHECK(th.at("janssen_base_sigma_zz_Pa").front() == rel(piston_pressure(p.s)).epsilon(1e-10));
        // M = M0, a column of 20-30 D_s: the tall limits, Eq. (eq-asint-inf), to within their
        // exponential gap e^{-4 B z / D_s} (beta P - the tall value), here below 1e-7
        CHECK(th.at("M_kg").back() == rel(p.m0).epsilon(1e-11));
        const double x0 = 4 * wf.B * p.z0 / p.s.silo.silo_diameter;
        const double tall = stress::base_sigma_zz_tall(wf);
        REQUIRE(std::exp(-x0) * std::abs(wf.beta * wf.piston_pressure - tall) < 1e-7 * tall);
        CHECK(th.at("walters_base_sigma_zz_betafit_Pa").back() == rel(tall).epsilon(2e-7));
        CHECK(th.at("walters_base_sigma_zz_beta1_Pa").back() == rel(stress::base_sigma_zz_tall(w1)).epsilon(2e-7));
        CHECK(th.at("walters_mean_sigma_rr_betafit_Pa").back() == rel(stress::mean_sigma_rr_tall(wf, p.z0)).epsilon(2e-7));
        CHECK(th.at("walters_mean_sigma_rr_beta1_Pa").back() == rel(stress::mean_sigma_rr_tall(w1, p.z0)).epsilon(2e-7));
        // the "DEM" stresses are Walters' for the scene's beta: the least-squares beta is it
        {
            std::ifstream jf(out / ("fields-limits-" + std::to_string(k) + "_fields.json"));
            std::stringstream js;
            js << jf.rdbuf();
            CHECK(grandis_test::json_number(js.str(), "beta_base_pressure") == rel(p.s.constants.beta).epsilon(1e-8));
            CHECK(grandis_test::json_number(js.str(), "beta_wall_pressure_mean") == rel(p.s.constants.beta).epsilon(1e-8));
        }
        // the "DEM" columns are Walters' at the solver's z: the program's z = M / (rho_b A_s)
        // from the measured bulk density is the same
        const auto st = read_csv(out / ("fields-limits-" + std::to_string(k) + "_stresses.csv"));
        for (std::size_t i = 0; i < st.at("M_kg").size(); i += 37) {
            CHECK(st.at("z_m")[i] == rel(st.at("piston_z_m")[i]).epsilon(1e-10));
            CHECK(st.at("walters_base_sigma_zz_betafit_Pa")[i] == rel(st.at("dem_base_pressure_Pa")[i]).epsilon(1e-10));
            CHECK(st.at("walters_mean_sigma_rr_betafit_Pa")[i] == rel(st.at("dem_wall_pressure_mean_Pa")[i]).epsilon(1e-10));
        }
    }
}

TEST_CASE("fields: bad input is exit 2 with one line on stderr naming the flag, nothing on stdout") {
    std::mt19937_64 rng(3);
    const auto p = write_point("fields-bad", rng);
    const fs::path dir = p.stem.parent_path();
    const fs::path out = dir / "bad-out";
    auto expect_usage = [&](const std::string& args, const std::string& needle) {
        const auto r = run(args);
        CAPTURE(args);
        CAPTURE(r.err);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(needle) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    };
    const std::string base = " --out " + out.string() + " --no-png";
    expect_usage("fields" + base, "--point");
    expect_usage("fields --point " + (dir / "no-such-point").string() + base, "--point");
    expect_usage("fields --point " + p.stem.string() + base + " --smooth 0", "--smooth");
    expect_usage("fields --point " + p.stem.string() + base + " --smooth 1e-9", "--smooth");
    expect_usage("fields --point " + p.stem.string() + base + " --beta -1", "--beta");
    expect_usage("fields --point " + p.stem.string() + base + " --grid 1", "--grid");

    // damaged copies of the CSV: a short row, a cell that is not a number, a column missing
    std::ifstream in(p.stem.string() + ".csv");
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    auto damaged = [&](const std::string& name, auto&& edit) {
        auto copy = lines;
        edit(copy);
        const fs::path stem = dir / name;
        std::ofstream f(stem.string() + ".csv");
        for (const auto& l : copy) f << l << '\n';
        f.close();
        // sealed anew over the damaged CSV: the CSV's own checks are what is tested here
        std::ifstream js(p.stem.string() + ".json");
        std::string text((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
        write_sealed(stem, text.substr(0, text.find(", \"csv_fnv1a64\"")));
        return stem.string();
    };
    expect_usage("fields --point " + damaged("fields-short", [](auto& c) { c[5] = c[5].substr(0, c[5].rfind(',')); }) + base,
                 "line 6");
    expect_usage("fields --point " + damaged("fields-text", [](auto& c) { c[7].replace(0, c[7].find(','), "abc"); }) + base,
                 "not a finite number");
    expect_usage("fields --point " + damaged("fields-nocol", [](auto& c) { c[0].replace(c[0].find("W_d_W"), 5, "W_x_W"); }) + base,
                 "W_d_W");
    // the JSON without the measured bulk density
    {
        const fs::path stem = dir / "fields-nobulk";
        fs::copy_file(p.stem.string() + ".csv", stem.string() + ".csv", fs::copy_options::overwrite_existing);
        write_sealed(stem, "{\"scene\": {\"Ds_m\": 0.012, \"Do_m\": 0.006, \"d_m\": 0.001, \"rho_kg_per_m3\": 2500, \"Mp_kg\": 0.4}");
        expect_usage("fields --point " + stem.string() + base, "bulk_density_kg_per_m3");
    }
    // a point whose JSON is not sealed, or whose CSV is not the one its JSON names: refused
    // by the one reader of points, naming why
    {
        const fs::path stem = dir / "fields-unsealed";
        fs::copy_file(p.stem.string() + ".csv", stem.string() + ".csv", fs::copy_options::overwrite_existing);
        std::ofstream(stem.string() + ".json") << "{\"scene\": {\"Ds_m\": 0.012}, \"bulk_density_kg_per_m3\": 1500}\n";
        expect_usage("fields --point " + stem.string() + base, "its JSON is incomplete");
        fs::copy_file(p.stem.string() + ".json", stem.string() + ".json", fs::copy_options::overwrite_existing);
        std::ofstream(stem.string() + ".csv", std::ios::app) << "1,2,3\n";
        expect_usage("fields --point " + stem.string() + base, "its CSV is missing or damaged");
    }
    // --help: usage on stdout, exit 0
    const auto h = run("fields --help");
    CHECK(h.status == 0);
    CHECK(h.out.find("--point") != std::string::npos);
}
