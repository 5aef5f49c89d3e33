// The `grandis discharge` contract: the JSON keys and values (against the library),
// the CSV, the outcomes, and bad input: exit status 2, one line on stderr naming the
// flag, nothing on stdout.
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dynamics/discharge.hpp>

namespace {

using result = grandis_test::program_result;

result run(const std::string& args) { return grandis_test::run_program(GRANDIS_CLI, "discharge " + args); }

bool has_key(const std::string& json, const std::string& key) {
    return json.find("\"" + key + "\": ") != std::string::npos;
}
double number(const std::string& json, const std::string& key) { return grandis_test::json_number(json, key); }
std::string text(const std::string& json, const std::string& key) {
    const std::string pattern = "\"" + key + "\": \"";
    const auto pos = json.find(pattern);
    if (pos == std::string::npos) return "";
    const auto start = pos + pattern.size();
    return json.substr(start, json.find('"', start) - start);
}

void expect_usage_error(const std::string& args, const std::string& mention) {
    CAPTURE(args);
    const auto r = run(args);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(mention) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

} // namespace

TEST_CASE("grandis discharge --json: every key, and the library's numbers") {
    using namespace grandis::dynamics;
    grandis::scene<double> s;
    s.piston_mass = 6;
    discharge_solver lib;
    for (const std::string solver : {"quadrature", "cvode-bdf", "cvode-adams", "dopri5", "rk4"}) {
        const auto r = run("--json --Mp 6 --M0 1 --model quasi-static --rtol 1e-8 --solver " + solver);
        CAPTURE(solver);
        REQUIRE(r.status == 0);
        for (const char* key : {"model", "solver", "outcome", "discharge_time", "mass_left", "Q_start", "Q_end",
                                "rhs_evaluations", "steps"})
            CHECK(has_key(r.out, key));
        CHECK(text(r.out, "model") == "quasi-static");
        CHECK(text(r.out, "solver") == solver);
        CHECK(text(r.out, "outcome") == "emptied");
        discharge_options o;
        o.chosen = model::quasi_static;
        o.method = solver::quadrature;
        const auto ref = lib.solve(s, 1.0, o);
        CHECK(number(r.out, "discharge_time") == rel(ref.discharge_time).epsilon(1e-7));
        CHECK(number(r.out, "mass_left") == 0.0);
        CHECK(number(r.out, "Q_start") == rel(ref.flow_rate_start).epsilon(1e-12));
        CHECK(number(r.out, "Q_end") == rel(ref.flow_rate_end).epsilon(1e-6));
    }
    const auto in = run("--json --Mp 6 --M0 1 --model inertial --start quasi-static");
    REQUIRE(in.status == 0);
    CHECK(text(in.out, "model") == "inertial");
    CHECK(number(in.out, "rhs_evaluations") > 0);
    CHECK(number(in.out, "steps") > 0);
    // auto: a wide silo with a heavy piston needs no inertia at 1 %.
    const auto a = run("--json --Ds 0.06 --Mp 20 --M0 0.5 --model auto --rtol 1e-2");
    REQUIRE(a.status == 0);
    CHECK(text(a.out, "model") == "quasi-static");
    CHECK(number(a.out, "model_error_estimate") < 1e-2);
}

TEST_CASE("grandis discharge: the outcomes") {
    auto r = run("--json --t-max 10 --model quasi-static");
    REQUIRE(r.status == 0);
    CHECK(text(r.out, "outcome") == "unfinished");
    CHECK(number(r.out, "discharge_time") == rel(10));
    CHECK(number(r.out, "mass_left") > 0);
    r = run("--json --mu-o 0.5 --M0 2 --model quasi-static --solver cvode-bdf");
    REQUIRE(r.status == 0);
    CHECK(text(r.out, "outcome") == "arrested");
    CHECK(number(r.out, "mass_left") == 2.0);
    r = run("--json --Mp 0 --model inertial --M0 0.1");
    REQUIRE(r.status == 0);
    CHECK(text(r.out, "outcome") == "emptied");
    CHECK(number(r.out, "Q_end") == 0.0);
}

TEST_CASE("grandis discharge --csv: the time grid with stresses and power terms") {
    char tmpl[] = "/tmp/grandis-discharge-csv-XXXXXX";
    const int fd = mkstemp(tmpl);
    REQUIRE(fd >= 0);
    close(fd);
    const auto r = run(std::string("--model quasi-static --solver quadrature --Mp 0 --M0 1 --points 11 --csv ") + tmpl);
    REQUIRE(r.status == 0);
    std::ifstream in(tmpl);
    std::string line;
    std::vector<std::vector<double>> rows;
    std::string header;
    // The header is the first line (no comment line before it: csv readers take the first
    // line as the names), and every row after it is data.
    REQUIRE(std::getline(in, header));
    CHECK(header.rfind("t_s,M_kg,Q_kg_per_s,", 0) == 0);
    while (std::getline(in, line)) {
        std::vector<double> v;
        std::stringstream ss(line);
        std::string cell;
        while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
        rows.push_back(v);
    }
    std::remove(tmpl);
    // The metadata that used to be a comment line is in <csv>.json.
    std::ifstream meta(std::string(tmpl) + ".json");
    std::stringstream js;
    js << meta.rdbuf();
    CHECK(js.str().find("\"model\": \"quasi-static\"") != std::string::npos);
    CHECK(js.str().find("\"outcome\": \"emptied\"") != std::string::npos);
    std::remove((std::string(tmpl) + ".json").c_str());
    CHECK(header.find("sigma_zz_base") != std::string::npos);
    CHECK(header.find("mean_sigma_rr") != std::string::npos);
    CHECK(header.find("W_out") != std::string::npos);
    REQUIRE(rows.size() == 11);
    CHECK(rows.front()[0] == 0.0);
    CHECK(rows.front()[1] == rel(1.0));
    CHECK(rows.back()[1] < 1e-6);
    for (const auto& v : rows) {
        REQUIRE(v.size() == 10);
        CHECK(v[1] >= 0);
        // Quasi-static, no piston (so no piston-acceleration power): W_g - W_out - W_d = 0.
        if (v[2] > 0) CHECK(std::abs(v[5] + v[6] - v[7] - v[8]) < 1e-9 * (std::abs(v[5]) + std::abs(v[6])));
    }
}

TEST_CASE("grandis discharge: bad input is exit status 2 with the flag named") {
    expect_usage_error("--model inertial --solver quadrature", "quadrature");
    expect_usage_error("--model fast", "--model");
    expect_usage_error("--closure hagen --alpha 3", "--alpha");
    expect_usage_error("--solver euler", "--solver");
    expect_usage_error("--start moving", "--start");
    expect_usage_error("--rtol 0", "--rtol");
    expect_usage_error("--t-max -1", "--t-max");
    expect_usage_error("--points 1 --csv /tmp/x.csv", "--points");
    expect_usage_error("--Do -1", "--Do");
    // An outflow whose (rho_o A_e)^2 underflows: refused naming the flag (it never returned).
    for (const char* solver : {"cvode-bdf", "cvode-adams", "rk4", "dopri5", "quadrature"})
        expect_usage_error(std::string("--outlet-density-ratio 1e-160 --model quasi-static --solver ") + solver,
                           "--outlet-density-ratio = 1e-160 is invalid: valid range is at least");
    expect_usage_error("--M0 0", "--M0");
    expect_usage_error("--closure janssen", "--closure");
    const auto h = run("--help");
    CHECK(h.status == 0);
    for (const char* flag : {"--model", "--solver", "--rtol", "--start", "--t-max", "--csv", "--points", "--json", "--Mp"})
        CHECK(h.out.find(flag) != std::string::npos);
}

TEST_CASE("grandis discharge: extreme accepted input gets a result, or the range rules name the flag") {
    // Each of these once ended in raw CVODE text with exit 1 (a too-small internal
    // tolerance, a first step sized from t_max, a t_max below CVODE's time resolution, a
    // time scale from the vanishing Q(0) of a negligible piston).
    for (const char* args : {"--rtol 1e-14", "--Mp 0 --rtol 0.1", "--t-max 1e50", "--t-max 1e-308", "--Mp 1e-100",
                             "--Mp 0 --model quasi-static --solver cvode-adams --rtol 0.1"}) {
        CAPTURE(args);
        const auto r = run(std::string("--json ") + args);
        CHECK(r.status == 0);
        CHECK(r.err.empty());
        const double t = number(r.out, "discharge_time");
        CHECK(std::isfinite(t));
        CHECK(t > 0);
    }
    const auto tiny = run("--json --t-max 1e-308");
    CHECK(text(tiny.out, "outcome") == "unfinished");
    CHECK(number(tiny.out, "mass_left") == rel(0.5));
    // The paper's silo with M_p = 1e-100 kg empties like the free one, to the tolerance.
    const auto light = run("--json --model quasi-static --Mp 1e-100");
    const auto none = run("--json --model quasi-static --Mp 0");
    CHECK(number(light.out, "discharge_time") == rel(number(none.out, "discharge_time")).epsilon(1e-7));
    // Below one grain, or a column taller than 1e12 m (a vanishing density): refused by name.
    // The input named is the one furthest from the reference scene, with its finite bound
    // given the others: --rho 1e-300 and 1e308 are the density's fault, not M0 = 0.5 kg's.
    expect_usage_error("--M0 1e-200", "--M0 = 1e-200 is invalid: valid range is at least 1.309e-06 kg given the other parameters");
    expect_usage_error("--rho 1e-300", "--rho = 1e-300 is invalid: valid range is at least");
    expect_usage_error("--rho 1e308", "--rho = 1e+308 is invalid: valid range is at most 9.5493e+08 kg/m^3 given the other parameters");
    expect_usage_error("--packing-fraction 1e-320", "valid range is at least 2.82942e-13 given the other parameters");
    for (const char* args : {"--rho 1e308", "--rho 1e-300", "--packing-fraction 1e-320"}) {
        CAPTURE(args);
        const auto r = run(args);
        CHECK(r.err.find("--M0 =") == std::string::npos);
        CHECK(r.err.find("inf") == std::string::npos);  // a finite range, never [inf, inf]
    }
    CHECK(run("--packing-fraction 1e-320").err.find("--packing-fraction = ") != std::string::npos);
}

TEST_CASE("grandis discharge: a solver failure says which solver, why and what to try, exit 1") {
    // (CVODE's failures in the same words: test_solvers, "CVODE failures in the project's words".)
    // RK4 beyond its stability limit (a wide silo, inertial): which solver, why, what to try.
    const auto k = run("--model inertial --solver rk4 --rtol 1e-6 --Ds 0.06 --Do 0.006 --M0 0.2 --start quasi-static");
    CHECK(k.status == 1);
    CHECK(k.out.empty());
    CHECK(k.err.find("rk4: ") != std::string::npos);
    CHECK(k.err.find("stability limit") != std::string::npos);
    CHECK(k.err.find("cvode-bdf") != std::string::npos);
}
