// The contract of the example and benchmark programs that write files (scaling_laws,
// fig2_discharge, bench_dynamics_work_precision, dem_sweep, dem_compare, dem_analyze; and
// bench_closed_form's --help and flag errors: it writes no file) and
// of the CSV files the project writes (`grandis discharge --csv`, `grandis dem --out`):
//   * --help: the usage on stdout, exit status 0, nothing on stderr;
//   * an unknown flag, a bad value, an --out that cannot be a folder: exit status 2, one
//     line on stderr naming the flag, nothing on stdout;
//   * --out DIR: the files land in DIR (created if missing), nothing in the working
//     directory;
//   * every CSV starts with its header line (no comment line), every row has as many
//     cells as the header, and every numeric column names its unit (`t_s`, `M_kg`,
//     `Q_kg_per_s`, ...; dimensionless ones end in _count, _index, _flag, _relative or
//     are a ratio `a_over_b`); text columns (model, solver, phase) hold labels. Where
//     /usr/bin/python3 exists, csv.DictReader reads every row with every field (and
//     numpy.genfromtxt(names=True) the same names and rows, where numpy is installed);
//   * the CSV files committed in docs/figures pass the same check.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "relative.hpp"
#include "run_program.hpp"

namespace {

namespace fs = std::filesystem;
using grandis_test::program_result;

// A fresh empty folder under /tmp, removed with its contents at the end of the scope.
struct temp_folder {
    fs::path path;
    temp_folder() {
        char tmpl[] = "/tmp/grandis-examples-XXXXXX";
        REQUIRE(mkdtemp(tmpl) != nullptr);
        path = tmpl;
    }
    ~temp_folder() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    temp_folder(const temp_folder&) = delete;
    temp_folder& operator=(const temp_folder&) = delete;
};

// Runs the program with the working directory `cwd`.
program_result run_in(const fs::path& cwd, const std::string& program, const std::string& args) {
    return grandis_test::run_program("cd '" + cwd.string() + "' && '" + program + "'", args);
}

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
}

bool is_number(const std::string& s) {
    if (s.empty()) return false;
    char* end = nullptr;
    std::strtod(s.c_str(), &end);
    return end == s.c_str() + s.size();
}

bool ends_with(const std::string& s, const std::string& tail) {
    return s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Whether a numeric column's name carries its unit (SI, as the project writes them) or
// says it is dimensionless.
bool names_unit(const std::string& column) {
    static const std::vector<std::string> units = {
        "_s", "_us", "_kg", "_m", "_N", "_Pa", "_J", "_W", "_kg_per_s", "_m_per_s", "_m_per_s2", "_kg_per_m3", "_per_s",
        "_kg3_per_s3",
        "_count", "_index", "_flag", "_relative"};
    if (column.find("_over_") != std::string::npos) return true;
    return std::any_of(units.begin(), units.end(), [&](const std::string& u) { return ends_with(column, u); });
}

// Checks one CSV file: header first, a unit in every numeric column, rows as wide as the
// header (blank lines, gnuplot's block separators, are allowed). Returns the header.
std::vector<std::string> check_csv(const fs::path& path) {
    CAPTURE(path.string());
    std::ifstream in(path);
    REQUIRE(in.good());
    std::string line;
    REQUIRE(std::getline(in, line));
    CHECK(line.rfind('#', 0) != 0);
    const auto header = split(line);
    REQUIRE(header.size() >= 2);
    CHECK(std::set<std::string>(header.begin(), header.end()).size() == header.size());
    std::vector<bool> numeric(header.size(), true);
    std::size_t rows = 0;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        CAPTURE(line);
        CHECK(line[0] != '#');
        const auto cells = split(line);
        REQUIRE(cells.size() == header.size());
        for (std::size_t k = 0; k < cells.size(); ++k)
            if (!is_number(cells[k])) numeric[k] = false;
        ++rows;
    }
    CHECK(rows > 0);
    for (std::size_t k = 0; k < header.size(); ++k) {
        CAPTURE(header[k]);
        if (numeric[k]) CHECK(names_unit(header[k]));
    }
    if (fs::exists("/usr/bin/python3")) {
        const std::string cmd =
            "/usr/bin/python3 -c \"import csv, sys; rows = list(csv.DictReader(open(sys.argv[1]))); "
            "assert rows; assert all(None not in r and all(v is not None and v != '' for v in r.values()) for r in rows); "
            "import importlib.util; np = importlib.util.find_spec('numpy') and __import__('numpy'); "
            "a = np.atleast_1d(np.genfromtxt(sys.argv[1], names=True, delimiter=',', dtype=None, encoding='utf-8')) "
            "if np else None; assert a is None or (a.dtype.names == tuple(rows[0]) and len(a) == len(rows))\" '" +
            path.string() + "'";
        CHECK(std::system(cmd.c_str()) == 0);
    }
    return header;
}

bool folder_is_empty(const fs::path& p) { return fs::is_empty(p); }

// --help, a bad flag, a bad value and an --out that cannot be a folder.
void check_flags(const std::string& program, const std::string& bad_value_args, const std::string& bad_value_flag) {
    CAPTURE(program);
    temp_folder cwd;
    const auto help = run_in(cwd.path, program, "--help");
    CHECK(help.status == 0);
    CHECK(help.out.find("usage: ") == 0);
    CHECK(help.out.find("--out") != std::string::npos);
    CHECK(help.err.empty());

    for (const auto& [args, flag] : std::vector<std::pair<std::string, std::string>>{
             {"--no-such-flag 1", "--no-such-flag"},
             {"positional", "positional"},
             {bad_value_args, bad_value_flag},
             {"--out /proc/no-such-folder", "--out"},
             {"--out /dev/null", "--out"}}) {
        CAPTURE(args);
        const auto r = run_in(cwd.path, program, args);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(flag) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    }
    CHECK(folder_is_empty(cwd.path));
}

// Runs the program with --out into a folder that does not exist yet, from another working
// directory; returns the output folder's files.
std::set<std::string> run_with_out(const std::string& program, const std::string& args, const temp_folder& base) {
    temp_folder cwd;
    const fs::path out = base.path / "new" / "out";
    const auto r = run_in(cwd.path, program, "--out '" + out.string() + "' " + args);
    CAPTURE(program);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(folder_is_empty(cwd.path));
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(out)) names.insert(e.path().filename().string());
    return names;
}

}  // namespace

TEST_CASE("scaling_laws: flags, --out and the CSV headers") {
    check_flags(GRANDIS_SCALING_LAWS, "--points 1", "--points");
    check_flags(GRANDIS_SCALING_LAWS, "--pressure-max 50", "--pressure-max");
    temp_folder base;
    const auto names = run_with_out(GRANDIS_SCALING_LAWS, "--points 7 --pressure-min 1e3 --pressure-max 1e5", base);
    CHECK(names == std::set<std::string>{"scaling_density.csv", "scaling_laws.json", "scaling_orifice.csv",
                                         "scaling_pressure.csv", "scaling_silo.csv"});
    const fs::path out = base.path / "new" / "out";
    for (const char* f : {"scaling_density.csv", "scaling_orifice.csv", "scaling_pressure.csv", "scaling_silo.csv"})
        check_csv(out / f);
    // The sweep range is the one asked for: 7 rows from 1e3 to 1e5 Pa.
    std::ifstream in(out / "scaling_pressure.csv");
    std::string line;
    std::vector<double> p;
    std::getline(in, line);
    CHECK(line.rfind("P_Pa,", 0) == 0);
    while (std::getline(in, line)) p.push_back(std::strtod(line.c_str(), nullptr));
    REQUIRE(p.size() == 7);
    CHECK(p.front() == rel(1e3).epsilon(1e-9));
    CHECK(p.back() == rel(1e5).epsilon(1e-9));
}

#ifdef GRANDIS_FIG2_DISCHARGE
TEST_CASE("fig2_discharge: flags, --out, one header line and the JSON beside it") {
    check_flags(GRANDIS_FIG2_DISCHARGE, "--piston-masses 1,-2", "--piston-masses");
    check_flags(GRANDIS_FIG2_DISCHARGE, "--closure jenike", "--closure");
    temp_folder base;
    const auto names = run_with_out(GRANDIS_FIG2_DISCHARGE, "--piston-masses 0,3 --points 21", base);
    CHECK(names == std::set<std::string>{"fig2_theory.csv", "fig2_theory.json"});
    const fs::path out = base.path / "new" / "out";
    const auto header = check_csv(out / "fig2_theory.csv");
    CHECK(header == std::vector<std::string>{"model", "Mp_kg", "t_s", "M_kg", "Q_kg_per_s", "Q_over_Q_free"});
    // 2 models x 2 piston masses x 21 points.
    std::ifstream in(out / "fig2_theory.csv");
    std::string line;
    int rows = -1;
    while (std::getline(in, line))
        if (!line.empty()) ++rows;
    CHECK(rows == 2 * 2 * 21);
    std::ifstream js(out / "fig2_theory.json");
    std::stringstream ss;
    ss << js.rdbuf();
    CHECK(ss.str().find("\"Q_free_kg_per_s\": ") != std::string::npos);
}
#endif

#if defined(GRANDIS_FIG2_DISCHARGE) && defined(GRANDIS_CLI)
TEST_CASE("grandis discharge --csv: header first, units in the names, metadata in <csv>.json") {
    temp_folder out;
    const auto csv = out.path / "discharge.csv";
    const auto r = grandis_test::run_program(GRANDIS_CLI, "discharge --Mp 2 --points 31 --csv '" + csv.string() + "'");
    REQUIRE(r.status == 0);
    const auto header = check_csv(csv);
    CHECK(header[0] == "t_s");
    CHECK(fs::exists(out.path / "discharge.csv.json"));
}
#endif

#ifdef GRANDIS_CLI
TEST_CASE("grandis dem --out: series.csv, wall_profile.csv and discharged.csv name their units") {
    temp_folder out;
    const auto r = grandis_test::run_program(
        GRANDIS_CLI, "dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.05 --json --out '" + out.path.string() + "'");
    REQUIRE(r.status == 0);
    const auto series = check_csv(out.path / "series.csv");
    CHECK(series[0] == "t_s");
    CHECK(std::find(series.begin(), series.end(), "M_kg") != series.end());
    CHECK(std::find(series.begin(), series.end(), "Q_kg_per_s") != series.end());
    check_csv(out.path / "wall_profile.csv");
    check_csv(out.path / "discharged.csv");
    // summary.json beside them: the printed summary plus the scene, which grandis fit reads
    std::ifstream summary(out.path / "summary.json");
    REQUIRE(summary.good());
    std::stringstream ss;
    ss << summary.rdbuf();
    CHECK(ss.str() == r.out);
    CHECK(grandis_test::json_number(r.out, "Ds") == rel(0.006).epsilon(1e-15));
    CHECK(grandis_test::json_number(r.out, "Do") == rel(0.004).epsilon(1e-15));
    // An --out that cannot be a folder is a usage error naming it (exit 2), not a failure.
    for (const char* bad : {"/dev/null", "/proc/no-such-folder"}) {
        const auto b = grandis_test::run_program(GRANDIS_CLI, std::string("dem --grains 80 --out ") + bad);
        CHECK(b.status == 2);
        CHECK(b.out.empty());
        CHECK(b.err.find("--out") != std::string::npos);
    }
}
#endif

#ifdef GRANDIS_BENCH_CLOSED_FORM
TEST_CASE("bench_closed_form: --help and its one flag (it writes no file)") {
    temp_folder cwd;
    const auto help = run_in(cwd.path, GRANDIS_BENCH_CLOSED_FORM, "--help");
    CHECK(help.status == 0);
    CHECK(help.out.find("usage: ") == 0);
    for (const auto& [args, flag] : std::vector<std::pair<std::string, std::string>>{
             {"--calls 10", "--calls"}, {"--calls x", "--calls"}, {"100", "100"}, {"--out .", "--out"}}) {
        CAPTURE(args);
        const auto r = run_in(cwd.path, GRANDIS_BENCH_CLOSED_FORM, args);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(flag) != std::string::npos);
    }
    CHECK(folder_is_empty(cwd.path));
}
#endif

#ifdef GRANDIS_WORK_PRECISION
TEST_CASE("bench_dynamics_work_precision: flags") {
    check_flags(GRANDIS_WORK_PRECISION, "--out", "--out");
}
#endif

#ifdef GRANDIS_DEM_SWEEP
TEST_CASE("dem_sweep: flags, --out and the CSV headers") {
    check_flags(GRANDIS_DEM_SWEEP, "--grains 0", "--grains");
    temp_folder base;
    const auto names = run_with_out(GRANDIS_DEM_SWEEP, "--grains 60 --Ds 0.006 --Do 0.004 --static-only", base);
    CHECK(names.count("series.csv") == 1);
    check_csv(base.path / "new" / "out" / "series.csv");
}

TEST_CASE("dem_compare and dem_analyze: flags") {
    check_flags(GRANDIS_DEM_COMPARE, "--threads 1,x", "--threads");
    check_flags(GRANDIS_DEM_ANALYZE, "--runs /proc/no-such-folder", "--runs");
}
#endif

#ifdef GRANDIS_SOURCE_DIR
TEST_CASE("the CSV files committed in docs/figures (and its folders): header first, units in the names") {
    int files = 0;
    for (const auto& e : fs::recursive_directory_iterator(fs::path(GRANDIS_SOURCE_DIR) / "docs" / "figures"))
        if (e.path().extension() == ".csv") {
            check_csv(e.path());
            ++files;
        }
    CHECK(files >= 7);
}
#endif
