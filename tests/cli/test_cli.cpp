// Runs the grandis program and checks its contract (predict; later subcommands add theirs).
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include <grandis/grandis.hpp>

namespace {

using result = grandis_test::program_result;
using grandis_test::json_number;

result run(const std::string& args) { return grandis_test::run_program(GRANDIS_CLI, args); }

void expect_usage_error(const std::string& args, const std::string& flag) {
    CAPTURE(args);
    const auto r = run("predict " + args);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(flag) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

}  // namespace

TEST_CASE("predict --json: every required key, with the reference silo's values") {
    const auto r = run("predict --json");
    REQUIRE(r.status == 0);
    CHECK(r.err.empty());
    const std::string& j = r.out;
    grandis::scene<double> s;
    const double m0 = 0.5;
    const auto w = grandis::stress::make_walters(s);
    const double z0 = grandis::column_height(s, m0);
    // values independent of the program's code path: closed forms written out here
    const double as = M_PI * 0.03 * 0.03 / 4, p = 9.81 * 6 / as, de = 0.006 - 1.72 * 0.001;
    CHECK(json_number(j, "P") == rel(p).epsilon(1e-15));
    CHECK(json_number(j, "Q_hagen") == rel(M_PI * std::sqrt(2.0) / 4 * 750 * std::sqrt(9.81) * std::pow(de, 2.5)).epsilon(1e-14));
    CHECK(json_number(j, "Q_beverloo") == rel(0.58 * 1500 * std::sqrt(9.81) * std::pow(de, 2.5)).epsilon(1e-14));
    CHECK(json_number(j, "Q_end_reduced") == rel(M_PI / 8 * std::sqrt(2 * 1500 * p) * de * de * std::sqrt(0.7 * de / 0.03)).epsilon(1e-14));
    CHECK(json_number(j, "Q_end_empirical") == rel(0.25 * std::sqrt(1500 * p) * de * de * de / 0.03).epsilon(1e-14));
    CHECK(json_number(j, "tan_phi") == rel(0.204 / std::sqrt(1 + 0.204 * 0.204)).epsilon(1e-15));
    // and the library's values for the rest
    CHECK(json_number(j, "B") == rel(w.B).epsilon(1e-15));
    CHECK(json_number(j, "sigma_zz_base") == rel(grandis::stress::base_sigma_zz(w, z0)).epsilon(1e-15));
    CHECK(json_number(j, "sigma_rr_mean") == rel(grandis::stress::mean_sigma_rr(w, z0)).epsilon(1e-15));
    CHECK(json_number(j, "Q_ini") == rel(grandis::flow::initial_rate(s, m0).flow_rate).epsilon(1e-15));
    CHECK(json_number(j, "Q_end") == rel(grandis::flow::final_rate(s).flow_rate).epsilon(1e-15));
    CHECK(json_number(j, "Q_ini_hagen_closure") == rel(json_number(j, "Q_hagen")).epsilon(1e-12));
    CHECK(j.find("\"Q_end_empirical_valid\": true") != std::string::npos);
    CHECK(j.find("\"Q_end_reduced_relations_hold\": true") != std::string::npos);
    CHECK(json_number(j, "Q_end_vs_P") == rel(0.5).epsilon(1e-14));
    CHECK(json_number(j, "Q_beverloo_vs_De") == rel(2.5).epsilon(1e-14));
    // one line, one object
    CHECK(j.front() == '{');
    CHECK(std::count(j.begin(), j.end(), '\n') == 1);
}

TEST_CASE("predict: flags change the scene") {
    const auto r = run("predict --json --Ds 0.05 --Do 0.008 --Mp 10 --rho 7800");
    REQUIRE(r.status == 0);
    grandis::scene<double> s;
    s.silo = {0.05, 0.008};
    s.piston_mass = 10;
    s.grains.material_density = 7800;
    CHECK(json_number(r.out, "Q_end") == rel(grandis::flow::final_rate(s).flow_rate).epsilon(1e-15));
    CHECK(json_number(r.out, "P") == rel(grandis::piston_pressure(s)).epsilon(1e-15));
}

TEST_CASE("predict: bad input is one line on stderr naming the flag, exit 2, nothing on stdout") {
    expect_usage_error("--Do 0.04", "--Do");
    expect_usage_error("--Do 0.0015", "--Do");
    expect_usage_error("--Ds -1", "--Ds");
    expect_usage_error("--Ds nan", "--Ds");
    expect_usage_error("--Ds", "--Ds");
    expect_usage_error("--packing-fraction 0.9", "--packing-fraction");
    expect_usage_error("--Mp -2", "--Mp");
    expect_usage_error("--M0 0", "--M0");
    expect_usage_error("--mu-wall -0.1", "--mu-wall");
    expect_usage_error("--rho abc", "--rho");
    expect_usage_error("--bogus 1", "--bogus");
    expect_usage_error("--json=1", "--json");
    expect_usage_error("--closure foo", "--closure");
    expect_usage_error("--closure hagen --mu-o 0", "--mu-o");
    expect_usage_error("--closure hagen --gamma 3", "--gamma");
    expect_usage_error("--k -1", "--k");
    expect_usage_error("--beta -0.5", "--beta");
    // a 100 kB value (or flag, or argument) is echoed cut to 60 characters
    const std::string huge(100000, '7');
    for (const std::string& args : {"--Ds " + huge + "x", "--" + huge, huge}) {
        const auto r = run("predict " + args);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(std::string(57, '7') + "...") != std::string::npos);
        CHECK(r.err.size() < 400);
    }
}

TEST_CASE("predict --help documents every flag with its unit and default") {
    const auto r = run("predict --help");
    REQUIRE(r.status == 0);
    for (const char* f : {"--Ds <m>", "--Do <m>", "--d <m>", "--rho <kg/m^3>", "--packing-fraction <1>", "--Mp <kg>", "--M0 <kg>",
                          "--k <1>", "--beta <1>", "--mu-o <1>", "--alpha <1>", "--gamma <1>", "--tan-delta <1>", "--mu-wall <1>",
                          "--C <1>", "--chi <1>", "--json"}) {
        CAPTURE(f);
        const auto pos = r.out.find(f);
        REQUIRE(pos != std::string::npos);
        const auto eol = r.out.find('\n', pos);
        CHECK(r.out.substr(pos, eol - pos).find("(default: ") != std::string::npos);
    }
    CHECK(r.out.find("(default: 0.03)") != std::string::npos);
}

TEST_CASE("the program lists its subcommands; an unknown one is exit 2") {
    const auto r = run("--help");
    CHECK(r.status == 0);
    CHECK(r.out.find("predict") != std::string::npos);
    const auto u = run("frobnicate");
    CHECK(u.status == 2);
    CHECK(u.out.empty());
    CHECK(u.err.find("frobnicate") != std::string::npos);
}

TEST_CASE("--scene FILE: predict's JSON is a scene file for predict and discharge; the flags given override it") {
    const std::string dir = std::filesystem::temp_directory_path() / ("grandis_scene_file_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string flags = "--Ds 0.05 --Do 0.008 --mu-o 0.25 --Mp 12 --M0 1.5 --chi 0.3 --closure hagen";
    const auto direct = run("predict --json " + flags);
    REQUIRE(direct.status == 0);
    const std::string file = dir + "/scene.json";
    std::ofstream(file) << direct.out;
    // its own output read back: the same output, with the results' keys noted as left aside
    const auto again = run("predict --json --scene " + file);
    CHECK(again.status == 0);
    CHECK(again.out == direct.out);
    CHECK(again.err.find("left aside: ") != std::string::npos);
    CHECK(again.err.find("Q_ini") != std::string::npos);
    // discharge from the same file equals discharge from the flags
    const auto d1 = run("discharge --json --model quasi-static --scene " + file);
    const auto d2 = run("discharge --json --model quasi-static " + flags);
    CHECK(d1.status == 0);
    CHECK(d1.out == d2.out);
    // a hand-written file with a few keys; a flag on the command line wins over the file
    std::ofstream(dir + "/few.json") << "{\"Ds\": 0.05, \"M0\": 1.5}";
    CHECK(run("predict --json --scene " + dir + "/few.json").out == run("predict --json --Ds 0.05 --M0 1.5").out);
    CHECK(run("predict --json --scene " + dir + "/few.json --Ds 0.04").out == run("predict --json --Ds 0.04 --M0 1.5").out);
    // bad files: exit 2, nothing on stdout, the file and the key named
    std::ofstream(dir + "/bad.json") << "{\"Ds\": \"wide\"}";
    std::ofstream(dir + "/closure.json") << "{\"closure\": \"jenike\"}";
    std::ofstream(dir + "/list.json") << "[1, 2]";
    std::ofstream(dir + "/cut.json") << "{\"Ds\": 0.0";
    for (const auto& [name, needle] : std::vector<std::pair<std::string, std::string>>{
             {"bad.json", "field \"Ds\" = \"wide\" is invalid"}, {"closure.json", "field \"closure\""},
             {"list.json", "not an object"}, {"cut.json", "is not valid JSON"}, {"missing.json", "cannot read"}}) {
        const auto r = run("predict --scene " + dir + "/" + name);
        CAPTURE(name);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(needle) != std::string::npos);
    }
    // an out-of-range value from a file is refused as the flag's would be
    std::ofstream(dir + "/range.json") << "{\"packing_fraction\": 0.9}";
    const auto r = run("predict --scene " + dir + "/range.json");
    CHECK(r.status == 2);
    CHECK(r.err.find("--packing-fraction = 0.9 is invalid: valid range is (0, 0.74]") != std::string::npos);
    std::filesystem::remove_all(dir);
}
