// `grandis fit` on synthetic discharge logs: a series.csv whose discharge follows a known
// exponential Q(M) (integrated by RK4 from M0, sampled every 10 ms, with settling rows
// before and rows after the flow stopped), the same discharge as the LIGGGHTS deck's
// fix-print file, and a flat one. The theory's numbers are checked against grandis
// predict for the same scene flags (an independent program path).
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"
#include "synthetic_discharge.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/flow/empirical.hpp>

namespace {

namespace fs = std::filesystem;
using grandis_test::json_number;

// The scene of the logs that have no summary (without one, fit requires these flags).
const std::string scene_flags = " --Ds 0.02 --Do 0.006 --d 0.001 --Mp 1";

grandis_test::program_result run(const std::string& args) { return grandis_test::run_program(GRANDIS_CLI, args); }

using sampled = grandis_test::sampled_discharge;

sampled integrate(const grandis::flow::exponential_rate<double>& law, double m0, double t_end) {
    return grandis_test::integrate_discharge(law, m0, t_end);
}

// A grandis dem --out folder: settling rows, the discharge, then 20 rows without flow.
fs::path write_series(const std::string& name, const sampled& s, double t_unplug) {
    const fs::path dir = fs::temp_directory_path() / name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream f(dir / "series.csv");
    f.precision(17);
    f << "t_s,phase,grains_in_silo_count,M_kg,discharged_mass_kg,Q_kg_per_s\n";
    const double m0 = s.M.front();
    for (int i = 0; i < 5; ++i) f << 0.01 * i << ",settling,100," << m0 << ",0,0\n";
    for (std::size_t i = 0; i < s.t.size(); ++i) f << t_unplug + s.t[i] << ",discharging,100," << s.M[i] << ',' << m0 - s.M[i] << ",0\n";
    for (int i = 1; i <= 20; ++i)
        f << t_unplug + s.t.back() + 0.01 * i << ",discharging,0," << s.M.back() << ',' << m0 - s.M.back() << ",0\n";
    return dir;
}

double field(const std::string& json, const std::string& object, const std::string& key) {
    const auto pos = json.find("\"" + object + "\": {");
    REQUIRE(pos != std::string::npos);
    return json_number(json.substr(pos), key);
}

}  // namespace

TEST_CASE("fit: a log following a known exponential Q(M) gives its parameters back") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto s = integrate(law, 0.3, 100);
    const auto dir = write_series("grandis-fit-known", s, 0.5);
    const std::string scene = " --Ds 0.02 --Do 0.006 --d 0.001 --Mp 1 --M0 0.3";
    const auto r = run("fit --log " + dir.string() + " --window 0.2 --M-min 0.002 --json" + scene);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.empty());
    CHECK(r.out.find("\"outcome\": \"converged\"") != std::string::npos);
    const auto fit = r.out.substr(r.out.find("\"fit\": {"));
    // windowed slopes of an exact discharge: the rate averaged over 0.2 s (about 1 g of
    // mass), so within a few 1e-3 of the law
    CHECK(field(fit, "Q_ini_kg_per_s", "value") == rel(law.initial_rate).epsilon(5e-3));
    CHECK(field(fit, "Q_end_kg_per_s", "value") == rel(law.final_rate).epsilon(5e-3));
    CHECK(field(fit, "M_decay_kg", "value") == rel(law.decay_mass).epsilon(1e-2));
    CHECK(field(fit, "M_decay_kg", "lower_95") < field(fit, "M_decay_kg", "upper_95"));
    // the windows 0.2, 0.12 and 0.28 s all converge on an exact log, and they move the
    // estimates by about their bias (a few 1e-3 at most)
    const auto spread = r.out.substr(r.out.find("\"window_spread\": {"));
    {
        const auto list = spread.substr(spread.find('[') + 1, spread.find(']') - spread.find('[') - 1);
        double w[3] = {0, 0, 0};
        REQUIRE(std::sscanf(list.c_str(), "%lf, %lf, %lf", &w[0], &w[1], &w[2]) == 3);
        CHECK(w[0] == rel(0.2).epsilon(1e-15));
        CHECK(w[1] == rel(0.12).epsilon(1e-15));
        CHECK(w[2] == rel(0.28).epsilon(1e-15));
    }
    CHECK(json_number(spread, "converged") == 3);
    CHECK(json_number(spread, "Q_end_half_range_kg_per_s") > 0);
    CHECK(json_number(spread, "Q_end_half_range_kg_per_s") < 5e-3 * law.final_rate);
    CHECK(json_number(spread, "Q_ini_half_range_kg_per_s") < 5e-3 * law.initial_rate);
    {
        const auto one = run("fit --log " + dir.string() + " --window 0.2 --M-min 0.002 --window-spread 0 --json" + scene);
        REQUIRE(one.status == 0);
        const auto s1 = one.out.substr(one.out.find("\"window_spread\": {"));
        CHECK(json_number(s1, "converged") == 1);
        CHECK(json_number(s1, "Q_end_half_range_kg_per_s") == 0);
        // the nominal fit does not depend on the other windows
        const auto f1 = one.out.substr(one.out.find("\"fit\": {"));
        CHECK(field(f1, "Q_end_kg_per_s", "value") == rel(field(fit, "Q_end_kg_per_s", "value")).epsilon(1e-15));
    }
    // the theory is grandis predict's for the same scene flags
    const auto p = run("predict --json" + scene);
    REQUIRE(p.status == 0);
    const auto theory = r.out.substr(r.out.find("\"theory\": {"));
    CHECK(json_number(theory, "Q_beverloo_kg_per_s") == rel(json_number(p.out, "Q_beverloo")).epsilon(1e-14));
    CHECK(json_number(theory, "Q_ini_kg_per_s") == rel(json_number(p.out, "Q_ini")).epsilon(1e-14));
    CHECK(json_number(theory, "Q_end_kg_per_s") == rel(json_number(p.out, "Q_end")).epsilon(1e-14));
    CHECK(json_number(theory, "Q_end_empirical_kg_per_s") == rel(json_number(p.out, "Q_end_empirical")).epsilon(1e-14));
    CHECK(json_number(r.out, "M0") == rel(0.3).epsilon(1e-15));

    SUBCASE("the same discharge as the LIGGGHTS fix-print file gives the same fit") {
        const fs::path ldir = fs::temp_directory_path() / "grandis-fit-liggghts";
        fs::remove_all(ldir);
        fs::create_directories(ldir);
        {
            std::ofstream f(ldir / "out_discharge.txt");
            f.precision(17);
            for (std::size_t i = 0; i < s.t.size(); ++i) f << 0.5 + s.t[i] << " 100 100 " << s.M[i] << " 0.1 0.01\n";
        }
        const auto l = run("fit --log " + ldir.string() + " --window 0.2 --M-min 0.002 --json" + scene);
        REQUIRE(l.status == 0);
        CHECK(l.out.find("\"format\": \"liggghts\"") != std::string::npos);
        const auto lfit = l.out.substr(l.out.find("\"fit\": {"));
        CHECK(field(lfit, "M_decay_kg", "value") == rel(field(fit, "M_decay_kg", "value")).epsilon(1e-9));
        CHECK(field(lfit, "Q_end_kg_per_s", "value") == rel(field(fit, "Q_end_kg_per_s", "value")).epsilon(1e-9));
    }
    SUBCASE("the summary beside series.csv sets the scene; flags win over it") {
        {
            std::ofstream j(dir / "summary.json");
            j << "{\"grains\": 100, \"bulk_density\": 1500, \"packing_fraction\": 0.6, \"outcome\": \"emptied\", \"Ds\": 0.03}\n";
        }
        const auto a = run("fit --log " + dir.string() + " --window 0.2 --json --Do 0.006 --Mp 1");
        REQUIRE(a.status == 0);
        CHECK(json_number(a.out, "packing_fraction") == rel(0.6).epsilon(1e-15));
        CHECK(json_number(a.out, "Ds") == rel(0.03).epsilon(1e-15));
        const auto b = run("fit --log " + dir.string() + " --window 0.2 --json --Do 0.006 --Mp 1 --Ds 0.025");
        REQUIRE(b.status == 0);
        CHECK(json_number(b.out, "Ds") == rel(0.025).epsilon(1e-15));
        fs::remove(dir / "summary.json");
    }
    SUBCASE("--csv writes the windowed Q(M), header first, and the fit in FILE.json") {
        const auto csv = dir / "q.csv";
        const auto c = run("fit --log " + dir.string() + " --window 0.2 --csv " + csv.string() + scene);
        REQUIRE(c.status == 0);
        std::ifstream f(csv);
        std::string header, line;
        std::getline(f, header);
        CHECK(header == "t_s,M_kg,Q_kg_per_s,Q_standard_error_kg_per_s,samples_count,fitted_flag,Q_quasi_static_kg_per_s,Q_fit_kg_per_s");
        int rows = 0;
        while (std::getline(f, line)) {
            if (line.empty()) continue;
            ++rows;
            CHECK(std::count(line.begin(), line.end(), ',') == 7);  // every cell filled
            CHECK(line.find(",,") == std::string::npos);
            CHECK(line.back() != ',');
        }
        CHECK(rows > 100);
        CHECK(fs::exists(csv.string() + ".json"));
        CHECK(c.out.find("M_decay") != std::string::npos);  // the table on stdout
    }
}

TEST_CASE("fit: a flat discharge is reported not identifiable, without numbers") {
    const grandis::flow::exponential_rate<double> flat{3e-3, 3e-3, 0.05};
    const auto dir = write_series("grandis-fit-flat", integrate(flat, 0.2, 100), 0.5);
    const auto r = run("fit --log " + dir.string() + " --window 0.2 --json" + scene_flags);
    REQUIRE(r.status == 0);
    const auto fit = r.out.substr(r.out.find("\"fit\": {"), r.out.find("\"theory\": {") - r.out.find("\"fit\": {"));
    CHECK(fit.find("\"outcome\": \"not_identifiable\"") != std::string::npos);
    CHECK(fit.find("Q_ini_kg_per_s") == std::string::npos);
    const auto table = run("fit --log " + dir.string() + " --window 0.2" + scene_flags);
    CHECK(table.out.find("no estimates:") != std::string::npos);
}

TEST_CASE("fit: bad input is exit 2 with one line on stderr naming the flag, nothing on stdout") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto dir = write_series("grandis-fit-bad", integrate(law, 0.05, 30), 0.5);
    const std::string log = "fit" + scene_flags + " --log " + dir.string();
    const std::pair<std::string, std::string> cases[] = {
        {"fit", "--log"},
        {"fit --log /nonexistent/grandis-fit", "--log"},
        {log + " --window 0.001", "--window"},
        {log + " --stride -1", "--stride"},
        {log + " --skip -1", "--skip"},
        {log + " --Do -1", "--Do"},
        {log + " --summary /nonexistent/s.json", "--summary"},
        {log + " --window-spread 1", "--window-spread"},
        {log + " --window-spread -0.1", "--window-spread"},
        {log + " --M-min -1", "--M-min"},
        {log + " --min-windows -2", "--min-windows"},
        {log + " --window -1", "--window"},
    };
    for (const auto& [args, flag] : cases) {
        CAPTURE(args);
        const auto r = run(args);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(flag) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    }
    const auto h = run("fit --help");
    CHECK(h.status == 0);
    for (const char* flag : {"--log", "--window", "--stride", "--skip", "--M-min", "--summary", "--csv", "--json", "--closure"})
        CHECK(h.out.find(flag) != std::string::npos);
}

TEST_CASE("fit: a damaged, incomplete or foreign --summary is refused naming what is wrong, never read as defaults") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto dir = write_series("grandis-fit-summary", integrate(law, 0.05, 30), 0.5);
    const fs::path json = dir / "given.json";
    auto with = [&](const std::string& text) {
        std::ofstream(json) << text;
        return run("fit --log " + dir.string() + " --window 0.2 --summary " + json.string());
    };
    const std::pair<std::string, std::string> cases[] = {
        {"{\"Ds\": 0.03, \"Do\": 0.0", "not one whole JSON object"},   // truncated
        {"garbage\n", "not one whole JSON object"},
        {"", "not one whole JSON object"},
        {"{\"Ds\": 0.03, \"Mp\": NaN}\n", "Mp = NaN"},                   // a number field that holds none
        {"{\"Ds_m\": 0.03, \"Mp_kg\": \"abc\"}\n", "Mp_kg = \"abc\""},
        {"{\"Ds\": null}\n", "Ds = null"},                               // null only where a value may be unmeasured
        {"{\"outcome\": \"emptied\", \"grains\": 100}\n", "names none of the scene's numbers"},
        {"{\"Ds_m\": 0.03, \"check\": \"0123456789abcdef\"}\n", "does not match its check"},
        // a study point's bulk density over its rho: a packing fraction of 2
        {"{\"rho_kg_per_m3\": 2500, \"bulk_density_kg_per_m3\": 5000}\n", "bulk_density_kg_per_m3 = 5000"},
        {"{\"Ds\": -0.03}\n", "Ds = -0.03"},
    };
    for (const auto& [text, why] : cases) {
        CAPTURE(text);
        const auto r = with(text);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find("--summary") != std::string::npos);
        CHECK(r.err.find(why) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    }
    // what a grandis dem summary may hold: a packing fraction not measured (null), strings
    const auto ok = with("{\"Ds\": 0.03, \"Do\": 0.006, \"packing_fraction\": null, \"bulk_density\": null, \"outcome\": \"emptied\"}\n");
    REQUIRE(ok.status == 0);
    // a flag overrides a good field; a bad field is refused even where a flag overrides it
    const auto over = run("fit --log " + dir.string() + " --window 0.2 --Mp 1 --summary " + json.string());
    CHECK(over.status == 0);
    std::ofstream(json) << "{\"Ds\": 0.03, \"Mp\": NaN}\n";
    const auto bad = run("fit --log " + dir.string() + " --window 0.2 --Mp 1 --summary " + json.string());
    CHECK(bad.status == 2);
    CHECK(bad.err.find("Mp = NaN") != std::string::npos);
}

TEST_CASE("fit: the window spread is '-' when the nominal fit has no converged neighbour, and null in the JSON") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto dir = write_series("grandis-fit-spread", integrate(law, 0.05, 30), 0.5);
    // --window-spread 0 leaves the nominal fit alone: one converged fit, no spread
    const auto j = run("fit --log " + dir.string() + " --window 0.2 --window-spread 0 --json" + scene_flags);
    REQUIRE(j.status == 0);
    const auto spread = j.out.substr(j.out.find("\"window_spread\": {"));
    CHECK(spread.find("\"Q_end_half_range_kg_per_s\": null") != std::string::npos);
    const auto both = run("fit --log " + dir.string() + " --window 0.2 --json" + scene_flags);
    REQUIRE(both.status == 0);
    CHECK(field(both.out, "window_spread", "Q_end_half_range_kg_per_s") >= 0);
}

namespace {

// A log of `name` in a fresh folder: the lines as given (one per entry).
fs::path write_log(const std::string& folder, const std::string& name, const std::vector<std::string>& lines) {
    const fs::path dir = fs::temp_directory_path() / folder;
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream f(dir / name);
    for (const auto& l : lines) f << l << '\n';
    return dir;
}

// The refusal of a bad log: exit 2, nothing on stdout, one line naming --log, the file and
// line (FILE:LINE:) and what is wrong.
void check_refused(const std::string& args, const std::string& where, const std::string& why) {
    CAPTURE(args);
    const auto r = grandis_test::run_program(GRANDIS_CLI, args);
    CAPTURE(r.err);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find("--log") != std::string::npos);
    CHECK(r.err.find(where) != std::string::npos);
    CHECK(r.err.find(why) != std::string::npos);
}

}  // namespace

TEST_CASE("fit: a damaged LIGGGHTS fix-print file is refused at its line, never read around") {
    // 200 rows of a steady discharge (t, atoms, grains in the silo, mass in the silo, base force, slab mass)
    std::vector<std::string> good;
    for (int i = 0; i < 200; ++i) {
        std::ostringstream row;
        row.precision(12);
        row << 0.5 + 0.01 * i << " 100 100 " << 0.05 - 3e-5 * i << " -0.1 0.01";
        good.push_back(row.str());
    }
    const std::string flags = " --window 0.2" + scene_flags;
    {
        auto lines = good;
        lines.insert(lines.begin(), "# a title line");
        lines.insert(lines.begin() + 5, "");
        const auto dir = write_log("grandis-fit-lg-ok", "out_discharge.txt", lines);
        const auto r = run("fit --log " + dir.string() + flags + " --json");
        CAPTURE(r.err);
        CHECK(r.status == 0);  // comments and empty lines are no rows
    }
    auto refused = [&](const std::string& name, std::vector<std::string> lines, int line, const std::string& why) {
        const auto dir = write_log("grandis-fit-" + name, "out_discharge.txt", lines);
        check_refused("fit --log " + dir.string() + flags, "out_discharge.txt:" + std::to_string(line) + ": ", why);
    };
    {
        auto lines = good;
        lines[9] = "0.59 100 100 nan -0.1 0.01";
        refused("lg-nan", lines, 10, "mass_in_silo = 'nan' is not a finite number");
    }
    {
        auto lines = good;  // every other line cut short (a damaged copy)
        for (std::size_t i = 1; i < lines.size(); i += 2) lines[i] = lines[i].substr(0, 9);
        refused("lg-half", lines, 2, "columns: a row has 6");
    }
    {
        std::vector<std::string> lines;  // random numbers: no count of atoms
        unsigned x = 12345;
        for (int i = 0; i < 100; ++i) {
            std::ostringstream row;
            for (int k = 0; k < 6; ++k) {
                x = x * 1103515245u + 12345u;
                row << (k ? " " : "") << (x % 100000) / 1e5;
            }
            lines.push_back(row.str());
        }
        refused("lg-random", lines, 1, "is not a count");
    }
    {
        auto lines = good;
        lines[50] = "0.2 100 100 0.0485 -0.1 0.01";
        refused("lg-back", lines, 51, "the time t = 0.2 s does not increase (the row before has t = 0.99 s)");
    }
    {
        auto lines = good;
        lines[30] = "0.8 100 100 -1 -0.1 0.01";
        refused("lg-negative", lines, 31, "mass_in_silo = -1 kg is invalid: valid range is [0, inf) kg");
    }
    {
        auto lines = good;
        lines[7] += " 0.01 0 1.5";  // nine columns amid six
        refused("lg-mixed", lines, 8, "9 columns where the rows before have 6");
    }
    {
        const auto dir = write_log("grandis-fit-lg-comments", "out_discharge.txt", {"# nothing but comments", ""});
        check_refused("fit --log " + dir.string() + flags, "out_discharge.txt: no row", "6 or 9 numbers");
    }
}

TEST_CASE("fit: a damaged series.csv is refused at its line") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto dir = write_series("grandis-fit-series-bad", integrate(law, 0.05, 30), 0.5);
    std::vector<std::string> lines;
    {
        std::ifstream f(dir / "series.csv");
        for (std::string l; std::getline(f, l);) lines.push_back(l);
    }
    REQUIRE(lines.size() > 40);
    auto refused = [&](const std::string& name, int line, const std::string& text, const std::string& why) {
        auto copy = lines;
        copy[static_cast<std::size_t>(line - 1)] = text;
        const auto d = write_log("grandis-fit-" + name, "series.csv", copy);
        check_refused("fit --log " + d.string() + " --window 0.2" + scene_flags, "series.csv:" + std::to_string(line) + ": ", why);
    };
    refused("series-negative", 20, "0.65,discharging,100,-1,0.05,0", "M_kg = -1 is invalid: valid range is [0, inf) kg");
    refused("series-back", 20, "0.3,discharging,100,0.04,0.01,0", "the time t_s = 0.3 s does not increase");
    refused("series-nan", 20, "nan,discharging,100,0.04,0.01,0", "t_s = 'nan' is not a finite number");
    refused("series-phase", 20, "0.65,dischargin,100,0.04,0.01,0", "phase = 'dischargin' is not one of");
    refused("series-short", 20, "0.65,discharging,100", "3 cells where the header has 6");
}

TEST_CASE("fit: without a summary the scene's geometry and piston are flags, never grandis dem's defaults") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto dir = write_series("grandis-fit-no-summary", integrate(law, 0.05, 30), 0.5);
    const auto r = run("fit --log " + dir.string() + " --window 0.2 --Ds 0.02 --Mp 1");
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find("flag --summary: no summary of the run's scene") != std::string::npos);
    CHECK(r.err.find("(missing: --Do, --d)") != std::string::npos);
    const auto ok = run("fit --log " + dir.string() + " --window 0.2 --json" + scene_flags);
    CHECK(ok.status == 0);
    CHECK(json_number(ok.out, "Ds") == rel(0.02).epsilon(1e-15));
}

TEST_CASE("fit: a summary with a key twice, or a value that is not JSON, is refused naming the key") {
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto dir = write_series("grandis-fit-summary-keys", integrate(law, 0.05, 30), 0.5);
    const fs::path json = dir / "given.json";
    const std::pair<std::string, std::string> cases[] = {
        {"{\"Ds\": 0.03, \"Do\": 0.006, \"Ds\": 0.04}\n", "the key \"Ds\" occurs twice in one object"},
        {"{\"Ds\": 0x10, \"Do\": 0.006}\n", "Ds = 0x10 is invalid: valid range is a finite JSON number"},
        {"{\"Ds\": +0.03, \"Do\": 0.006}\n", "Ds = +0.03 is invalid"},
        {"{\"Ds\": 1e999, \"Do\": 0.006}\n", "Ds = 1e999 is invalid"},
        {"{\"Ds\": 0.03, \"outcome\": emptied}\n", "outcome = emptied is not a JSON value"},
        {"{\"Ds\": 0.03, \"Ds_m\": 0.02}\n", "Ds = 0.03 and Ds_m = 0.02 disagree"},
        {"{\"Ds\": 0.03, \"run\": {\"Ds\": 0.02}}\n", "the key Ds occurs 2 times"},
        {"{\"Ds\": 0.03} {\"Do\": 0.006}\n", "not valid JSON"},
    };
    {
        // a silo narrower than the summary's orifice, from the flag: the flag is named, not the summary's Do
        std::ofstream(json) << "{\"Ds\": 0.02, \"Do\": 0.006, \"d\": 0.001, \"Mp\": 1}\n";
        const auto r = run("fit --log " + dir.string() + " --window 0.2 --Ds 1e-320 --summary " + json.string());
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find("grandis fit: --Ds = ") != std::string::npos);
        CHECK(r.err.find("(orifice_diameter, inf) = (0.006, inf) m") != std::string::npos);
        CHECK(r.err.find("--summary") == std::string::npos);
    }
    for (const auto& [text, why] : cases) {
        CAPTURE(text);
        std::ofstream(json) << text;
        const auto r = run("fit --log " + dir.string() + " --window 0.2 --summary " + json.string());
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find("--summary") != std::string::npos);
        CHECK(r.err.find(why) != std::string::npos);
    }
}
