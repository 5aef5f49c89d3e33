// final_stage_dem (examples/final_stage_dem.cpp) on synthetic points whose Q_end is a
// variant's own at a known constant: the fit on one half recovers it, so the variant then
// matches every point of both halves and of a held-out set of wider silos (D_s 25-35 mm,
// outside the fitted range), which does not move the fitted constant; bad input exits 2
// with nothing on stdout.
//
// Synthetic scenes (seeded): D_s 8-16 mm, D_o/D_s 0.4-0.75, d = 1 mm, rho 2500 kg/m^3,
// packing 0.6, P 16-100 kPa (all above 10 g rho_b D_s), 95 % intervals +-10 %; lambda 0.2-0.9,
// theta 0.5-5. 8 points a run, and one whose fit gave no Q_end.
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/energy/final_stage.hpp>

using namespace grandis;

namespace {

const std::string program = GRANDIS_FINAL_STAGE_DEM;

// Writes the points file: Q_end given by q_of(scene), the power columns plausible constants.
struct geometry {
    double silo_diameter, orifice_diameter, pressure;
};

template <class Q>
std::string write_points(const std::string& name, std::mt19937_64& rng, Q q_of, const std::vector<geometry>& fixed = {},
                         double silo_scale = 1) {
    std::uniform_real_distribution<double> u(0, 1);
    const std::string path = "/tmp/grandis-final-stage-" + name + ".csv";
    std::ofstream f(path);
    f << "id,Ds_m,Do_m,d_m,rho_kg_per_m3,packing_fraction_relative,Mp_kg,g_m_per_s2,M0_kg,Q_end_kg_per_s,Q_end_lower_95_kg_per_s,"
         "Q_end_upper_95_kg_per_s,Q_ini_kg_per_s,Q_ini_lower_95_kg_per_s,Q_ini_upper_95_kg_per_s,W_out_over_W_p_end,"
         "W_d_over_W_p_end,dEel_dt_over_W_p_end,dK_dt_over_W_p_end,base_pressure_end_Pa,wall_pressure_end_Pa,W_out_end_J,"
         "Q3_end_kg3_per_s3,W_out_start_J,Q3_start_kg3_per_s3,P_Pa\n";
    f.precision(17);
    const int n = fixed.empty() ? 8 : static_cast<int>(fixed.size());
    for (int i = 0; i < n; ++i) {
        scene<double> s;
        s.silo.silo_diameter = silo_scale * (0.008 + 0.008 * u(rng));
        s.silo.orifice_diameter = s.silo.silo_diameter * (0.4 + 0.35 * u(rng));
        double p = 16000 + 84000 * u(rng);
        if (!fixed.empty()) {
            s.silo.silo_diameter = fixed[static_cast<std::size_t>(i)].silo_diameter;
            s.silo.orifice_diameter = fixed[static_cast<std::size_t>(i)].orifice_diameter;
            p = fixed[static_cast<std::size_t>(i)].pressure;
        }
        s.grains.diameter = 0.001;
        s.grains.material_density = 2500;
        s.grains.packing_fraction = 0.6;
        s.piston_mass = p * silo_area(s) / s.gravity;
        const double q = q_of(s);
        f << "p" << i << ',' << s.silo.silo_diameter << ',' << s.silo.orifice_diameter << ",0.001,2500,0.6," << s.piston_mass
          << ',' << s.gravity << ",0.01," << q << ',' << 0.9 * q << ',' << 1.1 * q << ",0.003,0.0027,0.0033,0.008,1,0,0,"
          << 0.7 * p << ',' << 0.5 * p << ",1e-3,1,1e-4,1," << p << '\n';
    }
    // a point whose DEM fit did not converge (`grandis fit` writes null): left out, named
    f << "pnull,0.012,0.006,0.001,2500,0.6,0,9.81,0.01,null,null,null,null,null,null,inf,inf,-inf,-inf,29,12,0.004,2e-6,0.008,5e-6,0\n";
    return path;
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
    std::ifstream f(path);
    std::vector<std::vector<std::string>> rows;
    std::string line;
    while (std::getline(f, line)) {
        std::vector<std::string> row;
        std::stringstream ss(line);
        std::string cell;
        while (std::getline(ss, cell, ',')) row.push_back(cell);
        rows.push_back(row);
    }
    return rows;
}

int column(const std::vector<std::string>& header, const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == name) return static_cast<int>(i);
    FAIL("no column " << name);
    return -1;
}

}  // namespace

TEST_CASE("final_stage_dem recovers a variant's constant from points it generated") {
    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 2; ++trial) {
        const double lambda = 0.2 + 0.7 * u(rng), theta = 0.5 + 4.5 * u(rng);
        auto flat = [&](const scene<double>& s) {
            const auto w = stress::make_walters(s);
            return energy::make_flat_base_balance(s, w, lambda, rheology::stagnant_cone_height(s, w)).flow_rate(0.0);
        };
        auto temperature = [&](const scene<double>& s) {
            return energy::make_granular_temperature_balance(s, stress::make_walters(s), theta).flow_rate(0.0);
        };
        for (int which = 0; which < 2; ++which) {
            const std::string points = which == 0 ? write_points("flat", rng, flat) : write_points("temperature", rng, temperature);
            const std::string out = "/tmp/grandis-final-stage-out";
            std::remove((out + "/final_stage.csv").c_str());
            (void)std::system(("mkdir -p " + out).c_str());
            const auto r = grandis_test::run_program(program, points + " " + out);
            REQUIRE(r.status == 0);
            CHECK(r.out.find("| C: flat base |") != std::string::npos);
            CHECK(r.out.find("Left out (the DEM fit gave no Q_end): pnull") != std::string::npos);
            const auto rows = read_csv(out + "/final_stage.csv");
            REQUIRE(rows.size() == 9);  // header + 8 points
            const int dem = column(rows[0], "Q_end_dem_kg_per_s");
            const int model = column(rows[0], which == 0 ? "Q_end_flat_base_kg_per_s" : "Q_end_temperature_kg_per_s");
            const int half = column(rows[0], "half");
            int fit = 0;
            for (std::size_t i = 1; i < rows.size(); ++i) {
                fit += rows[i][static_cast<std::size_t>(half)] == "fit";
                // fitted on the fit half, it reproduces every point of both halves
                CHECK(std::stod(rows[i][static_cast<std::size_t>(model)]) ==
                      rel(std::stod(rows[i][static_cast<std::size_t>(dem)])).epsilon(1e-5));
            }
            CHECK(fit == 4);
            const std::string key = which == 0 ? "lambda (C) = " : "theta (B) = ";
            const auto at = r.out.find(key);
            REQUIRE(at != std::string::npos);
            CHECK(std::stod(r.out.substr(at + key.size())) == rel(which == 0 ? lambda : theta).epsilon(6e-3));  // 3 digits
        }
    }
}

TEST_CASE("final_stage_dem: held-out points are predicted with the constants of the fit, which they do not move") {
    std::mt19937_64 rng(20261222);
    const double lambda = 0.6;
    auto flat = [&](const scene<double>& s) {
        const auto w = stress::make_walters(s);
        return energy::make_flat_base_balance(s, w, lambda, rheology::stagnant_cone_height(s, w)).flow_rate(0.0);
    };
    const std::string points = write_points("fit-set", rng, flat);
    const std::string held = write_points("held-out", rng, flat, {}, 2.2);  // D_s 17.6-35 mm
    const std::string out = "/tmp/grandis-final-stage-held";
    (void)std::system(("mkdir -p " + out).c_str());
    std::remove((out + "/final_stage_held_out.csv").c_str());
    const auto plain = grandis_test::run_program(program, points + " " + out);
    const auto r = grandis_test::run_program(program, points + " " + out + " " + held);
    REQUIRE(plain.status == 0);
    REQUIRE(r.status == 0);
    // The same fit, and the tables of the plain run come first, unchanged.
    CHECK(r.out.substr(0, plain.out.find("\nThe final stage")) == plain.out.substr(0, plain.out.find("\nThe final stage")));
    CHECK(r.out.find("Held out (" + held) != std::string::npos);
    const auto rows = read_csv(out + "/final_stage_held_out.csv");
    // header and the 8 forced points; the free one (pnull, M_p = 0) has no final stage and is named
    REQUIRE(rows.size() == 9);
    CHECK(r.out.find("Left out (a free discharge, M_p = 0: no final stage): pnull") != std::string::npos);
    const int dem = column(rows[0], "Q_end_dem_kg_per_s"), c = column(rows[0], "Q_end_flat_base_kg_per_s");
    const int ds = column(rows[0], "Ds_m");
    int wide = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) {
        REQUIRE(rows[i][0] != "pnull");
        wide += std::stod(rows[i][static_cast<std::size_t>(ds)]) > 0.02;
        // C with the fitted lambda matches the wider silos it did not see, as it matches
        // the points it was fitted on
        CHECK(std::stod(rows[i][static_cast<std::size_t>(c)]) == rel(std::stod(rows[i][static_cast<std::size_t>(dem)])).epsilon(1e-5));
    }
    CHECK(wide >= 4);
}

TEST_CASE("final_stage_dem: the study's D_o sweep gives the exponent of the points, 3 for a flat base at full strength") {
    // D_s = 12 mm, 40 kPa, D_o = 5, 6, 7.5, 9 mm (the study's sweep); Q_end of variant C at
    // lambda = 1, which under the library's constants (the Hagen relations) is exactly ~ D_e^3
    std::mt19937_64 rng(5);
    auto full = [](const scene<double>& s) {
        const auto w = stress::make_walters(s);
        return energy::make_flat_base_balance(s, w, 1.0, rheology::stagnant_cone_height(s, w)).flow_rate(0.0);
    };
    const std::vector<geometry> sweep{{0.012, 0.005, 40000}, {0.012, 0.006, 40000}, {0.012, 0.0075, 40000}, {0.012, 0.009, 40000}};
    const std::string points = write_points("sweep", rng, full, sweep);
    const auto r = grandis_test::run_program(program, points + " /tmp");
    REQUIRE(r.status == 0);
    const auto at = r.out.find("| D_e (D_s = 12 mm, 40 kPa) | 4 | ");
    REQUIRE(at != std::string::npos);
    const std::string row = r.out.substr(at, r.out.find('\n', at) - at);
    // DEM column: 3 [3, 3]; the paper's 2.5 outside, C at lambda = 1 inside (its own values)
    CHECK(row.find("| 4 | 3 [3, 3] | 2.5 |") != std::string::npos);
    CHECK(row.find("| 3 ✓ |") != std::string::npos);
}

TEST_CASE("final_stage_dem: bad input exits 2 with nothing on stdout") {
    const auto missing = grandis_test::run_program(program, "/tmp/grandis-no-such-points.csv /tmp");
    CHECK(missing.status == 2);
    CHECK(missing.out.empty());
    CHECK(missing.err.find("points") != std::string::npos);
    {
        std::ofstream f("/tmp/grandis-final-stage-short.csv");
        f << "id,Ds_m\np0,0.012\n";
    }
    const auto short_rows = grandis_test::run_program(program, "/tmp/grandis-final-stage-short.csv /tmp");
    CHECK(short_rows.status == 2);
    CHECK(short_rows.out.empty());
    const auto usage = grandis_test::run_program(program, "");
    CHECK(usage.status == 2);
    CHECK(usage.out.empty());
}
