// final_stage_judge (examples/final_stage_judge.cpp) on a synthetic study whose seeds follow
// variant C (the flat base) at a known lambda: every seed's Q(M) is C's, integrated in time
// (dM/dt = -Q(M), steps of 1e-4 s, sampled every 0.01 s) and multiplied by a seed factor
// e^{-0.03}, 1 or e^{0.03}, and its Q_end is C's times the same factor. Then C's constant,
// fitted without each sweep, is lambda again, so every held-out prediction is C's own and
// lies in its scene's interval; its Q(M) residual is the seed factors' RMS, 0.0245
// (sqrt(2/3) 0.03), and the DEM's own (each seed against the mean log of the other two)
// sqrt(2/3) 0.045 = 0.0367, each up to the windows' own bias (bounds below); the paper's balance, at least 18 % above C at these scenes (1/sqrt(1 - lambda (1 - D_e/D_s)) under the Hagen closure), misses
// every scene. Bad input exits 2 with nothing on stdout.
//
// Scenes (seeded): the reference (D_s = 12 mm, D_o = 6 mm, 2500 kg/m^3, 40 kPa), two
// pressures in 16-100 kPa, orifices in 5-5.5 and 7.5-8 mm, silos in 8-10 and 14-16 mm; lambda in 0.7-0.95.
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/core/csv.hpp>
#include <grandis/energy/final_stage.hpp>

using namespace grandis;
namespace fs = std::filesystem;

namespace {

const std::string program = GRANDIS_FINAL_STAGE_JUDGE;

double flat_rate(const scene<double>& s, double lambda, double mass) {
    const auto w = stress::make_walters(s);
    return energy::make_flat_base_balance(s, w, lambda, rheology::stagnant_cone_height(s, w)).flow_rate(mass);
}

// One seed's discharge log: 0.1 s closed, then dM/dt = -factor Q_C(M) until 2 % is left.
void write_log(const fs::path& path, const scene<double>& s, double lambda, double factor, double mass0) {
    std::ofstream f(path);
    f.precision(12);
    f << "t_s,M_kg,discharged_mass_kg\n";
    double t = 0, m = mass0;
    const double dt = 1e-4;
    int step = 0;
    for (; t < 0.1; t += 0.01) f << t << ',' << m << ",0\n";
    double next = t;
    while (m > 0.02 * mass0) {
        if (t >= next - 1e-12) {
            f << t << ',' << m << ',' << mass0 - m << '\n';
            next += 0.01;
        }
        // midpoint step
        const double k1 = factor * flat_rate(s, lambda, m);
        const double k2 = factor * flat_rate(s, lambda, std::max(0.0, m - 0.5 * dt * k1));
        m -= dt * k2;
        t = 0.1 + (++step) * dt;
    }
    // the flow has stopped: the rows after it carry no rate
    for (int i = 0; i < 3; ++i) f << next + 0.01 * i << ',' << m << ',' << mass0 - m << '\n';
}

struct study_files {
    std::string points_csv, points_dir;
};

study_files write_study(const std::string& name, std::mt19937_64& rng, double lambda) {
    std::uniform_real_distribution<double> u(0, 1);
    std::string folder = "grandis-judge-";
    folder += name;
    const fs::path dir = fs::temp_directory_path() / folder;
    fs::remove_all(dir);
    fs::create_directories(dir / "points");
    std::ofstream f(dir / "points.csv");
    f.precision(12);
    f << "id,geometry,P_Pa,Ds_m,Do_m,De_m,rho_kg_per_m3,bulk_density_kg_per_m3,M0_kg,fit_outcome,Q_end_kg_per_s\n";
    struct g {
        std::string name;
        double ds, d_o, p;
    };
    const double lo = 16000 + 14000 * u(rng), hi = 60000 + 40000 * u(rng);
    const std::vector<g> geometries{{"ref", 0.012, 0.006, 40000},
                                    {"ref", 0.012, 0.006, lo},
                                    {"ref", 0.012, 0.006, hi},
                                    {"o1", 0.012, 0.005 + 0.0005 * u(rng), 40000},
                                    {"o2", 0.012, 0.0075 + 0.0005 * u(rng), 40000},
                                    {"s1", 0.008 + 0.002 * u(rng), 0.006, 40000},
                                    {"s2", 0.014 + 0.002 * u(rng), 0.006, 40000}};
    const double factors[] = {std::exp(-0.03), 1.0, std::exp(0.03)};
    for (const auto& geo : geometries) {
        scene<double> s;
        s.silo.silo_diameter = geo.ds;
        s.silo.orifice_diameter = geo.d_o;
        s.grains.diameter = 0.001;
        s.grains.material_density = 2500;
        s.grains.packing_fraction = 0.6;
        s.piston_mass = geo.p * silo_area(s) / s.gravity;
        const double mass0 = 4.5 * geo.ds * bulk_density(s) * silo_area(s);  // a column 4.5 D_s high
        for (int k = 0; k < 3; ++k) {
            const std::string id = geo.name + "_P" + std::to_string(static_cast<int>(geo.p)) + "_s" + std::to_string(k + 1);
            write_log(dir / "points" / (id + ".csv"), s, lambda, factors[k], mass0);
            f << id << ',' << geo.name << ',' << geo.p << ',' << geo.ds << ',' << geo.d_o << ','
              << geo.d_o - s.constants.k * s.grains.diameter << ",2500," << bulk_density(s) << ',' << mass0 << ",converged,"
              << factors[k] * flat_rate(s, lambda, 0.0) << '\n';
        }
    }
    // a free point: left out, named
    f << "free_s1,ref,0,0.012,0.006,0.00428,2500,1500,0.009,converged,0.0035\n";
    return {(dir / "points.csv").string(), (dir / "points").string()};
}

}  // namespace

TEST_CASE("final_stage_judge recovers the flat base's lambda on held-out sweeps of its own discharges") {
    std::mt19937_64 rng(20261225);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 2; ++trial) {
        const double lambda = 0.7 + 0.25 * u(rng);
        std::string name = "t";
        name += std::to_string(trial);  // (not "t" + ...: GCC 12's -Wrestrict misfires on it)
        const auto files = write_study(name, rng, lambda);
        const std::string out = fs::path(files.points_dir).parent_path().string();
        const auto r = grandis_test::run_program(program, files.points_csv + " " + files.points_dir + " " + out);
        REQUIRE(r.status == 0);
        CHECK(r.out.find("Scenes: 7 (orifice 2, pressure 2, reference 1, silo 2)") != std::string::npos);
        CHECK(r.out.find("Left out (free, P <= 10 g rho_b D_s, or fewer than 2 fitted seeds): free_s1") != std::string::npos);
        const csv_table t = csv_read(out + "/final_stage_judge.csv");
        REQUIRE(t.rows.size() == 7);
        auto num = [&](const std::vector<std::string>& row, const char* name) {
            const auto k = t.column(name);
            REQUIRE(k.has_value());
            return csv_number(row[*k], true).value_or(std::nan(""));
        };
        for (const auto& row : t.rows) {
            const double mean = num(row, "Q_end_mean_kg_per_s");
            const double c = num(row, "Q_end_c_flat_base_sweep_out_kg_per_s");
            const double paper = num(row, "Q_end_paper_eq_diff_sweep_out_kg_per_s");
            // the geometric mean of the seeds is C's; the arithmetic mean is above it by cosh(0.03) - 1 / 3 of it
            CHECK(c == rel(mean / ((std::exp(-0.03) + 1 + std::exp(0.03)) / 3)).epsilon(1e-4));
            CHECK(c >= num(row, "Q_end_prediction_lower_kg_per_s"));
            CHECK(c <= num(row, "Q_end_prediction_upper_kg_per_s"));
            CHECK(paper > num(row, "Q_end_prediction_upper_kg_per_s"));
            // the curves: C's residual is the seed factors', the DEM's the seeds' against each other
            // (the factors' RMS is the floor; the model's M(t) through each window's mean mass is
            // the seed's only to first order in the window, so up to 20 % above it)
            const double c_curve = num(row, "c_flat_base_curve_rms_log_relative"), floor = std::sqrt(2.0 / 3) * 0.03;
            CHECK(c_curve >= 0.99 * floor);
            CHECK(c_curve <= 1.2 * floor);
            // (each seed against the others interpolated between their windows in M: above the
            // factors' sqrt(2/3) 0.045 where Q changes fast across a window, as in the 8-10 mm silo)
            const double dem_curve = num(row, "dem_curve_rms_log_relative");
            CHECK(dem_curve >= 0.97 * std::sqrt(2.0 / 3) * 0.045);
            CHECK(dem_curve <= 1.5 * std::sqrt(2.0 / 3) * 0.045);
            CHECK(num(row, "paper_eq_diff_curve_rms_log_relative") > c_curve);
            CHECK(num(row, "paper_eq_diff_curve_end_rms_log_relative") > 1.5 * num(row, "c_flat_base_curve_end_rms_log_relative"));
        }
        CHECK(r.out.find("| C: flat base | lambda = ") != std::string::npos);
        CHECK(r.out.find("| 7 of 7 | 7 of 7 | 7 of 7 |") != std::string::npos);
    }
}

TEST_CASE("final_stage_judge: bad input exits 2 with nothing on stdout") {
    const auto missing = grandis_test::run_program(program, "/nonexistent/points.csv /nonexistent /tmp");
    CHECK(missing.status == 2);
    CHECK(missing.out.empty());
    const auto usage = grandis_test::run_program(program, "only-one-argument");
    CHECK(usage.status == 2);
    CHECK(usage.out.empty());
}
