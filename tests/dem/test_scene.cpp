// `grandis dem --scene summary.json` reruns the run that wrote the summary: every flag of
// the run is a field of summary.json (and of the --json line), and the rerun from it into
// another folder writes the same series.csv, wall_profile.csv, discharged.csv, frames and
// collections byte for byte, and the same summary but for the measured speed. Flags
// given besides --scene override its fields (another seed, another piston). A summary
// that is missing, damaged (truncated, not an object), incomplete (a field left out) or
// holds a value out of range is refused: exit 2, nothing on stdout, one line on stderr
// naming the field, its value and the valid range.
// Scene: 80 grains, D_s = 6 mm, D_o = 4 mm, a 10 g piston, stiffer grains (Y = 2e8 Pa),
// seed 7, lattice fill, 0.05 s of discharge, frames every 20 ms (about a second a run).
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>

#include <unistd.h>

#include "run_program.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;
constexpr auto names = &grandis_test::file_names;
using grandis_test::without_speed;
using grandis_test::write_bytes;

namespace fs = std::filesystem;
using grandis_test::run_program;

const std::string scene = "dem --grains 80 --Ds 0.006 --Do 0.004 --Mp 0.01 --Y 2e8 --seed 7 --fill lattice "
                          "--polydispersity 0.08 --mu-wall 0.4 --t-max 0.05 --vtk-every 0.02 --sample-interval 0.005";

fs::path fresh_dir(const std::string& tag) { return grandis_test::fresh_dir("scene", tag); }

// The first run, made once.
const fs::path& first_run() {
    static const fs::path dir = [] {
        const fs::path d = fresh_dir("first");
        const auto r = run_program(GRANDIS_CLI, scene + " --json --out " + d.string());
        INFO(r.err);
        REQUIRE(r.status == 0);
        return d;
    }();
    return dir;
}

// The summary with `field`'s value text replaced by `value` (or the field removed when
// `value` is empty), written to a file of its own.
fs::path edited_summary(const std::string& field, const std::string& value) {
    const std::string text = read_bytes(first_run() / "summary.json");
    const std::regex member("\"" + field + "\": (\"[^\"]*\"|[^,}]*)(, )?");
    REQUIRE(std::regex_search(text, member));
    const std::string edited =
        value.empty() ? std::regex_replace(text, member, "") : std::regex_replace(text, member, "\"" + field + "\": " + value + "$2");
    const fs::path p = fs::temp_directory_path() / ("grandis_scene_" + field + "_" + std::to_string(::getpid()) + ".json");
    write_bytes(p, edited);
    return p;
}

void refused(const fs::path& summary, const std::string& extra, const std::string& message) {
    const fs::path out = fresh_dir("refused");
    const auto r = run_program(GRANDIS_CLI, "dem --scene " + summary.string() + " --out " + out.string() + extra);
    INFO(summary.string() << ": " << r.err);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(message) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.rfind("grandis dem: flag --scene: ", 0) == 0);
}

}  // namespace

TEST_CASE("summary.json names every flag of the run and the grandis version") {
    const std::string s = read_bytes(first_run() / "summary.json");
    for (const char* key : {"\"grandis_version\": \"", "\"seed\": 7,", "\"Y\": 200000000.0,", "\"nu\": ", "\"e\": ", "\"mu\": ",
                            "\"mu_wall\": 0.4", "\"polydispersity\": 0.08", "\"rho\": ", "\"d\": ", "\"Ds\": 0.006",
                            "\"Do\": 0.004", "\"Mp\": 0.01", "\"g\": ", "\"dt\": ", "\"ke_threshold\": ", "\"fill\": \"lattice\"",
                            "\"reinsert\": false", "\"limit_force\": false", "\"t_max\": 0.05", "\"sample_interval\": 0.005",
                            "\"piston_end_height\": 0.0,", "\"vtk_every\": 0.02", "\"checkpoint_every\": 0.0,",
                            "\"progress_every\": ", "\"grains\": 80,", "\"energy_balance\": true", "\"threads\": 1}"}) {
        INFO(std::string(key));
        CHECK(s.find(key) != std::string::npos);
    }
    // Every flag of `grandis dem --help` but where to write is a field.
    const auto help = run_program(GRANDIS_CLI, "dem --help");
    REQUIRE(help.status == 0);
    const std::regex flag(R"(\n  --([A-Za-z][A-Za-z_-]*))");
    int flags = 0;
    for (auto it = std::sregex_iterator(help.out.begin(), help.out.end(), flag); it != std::sregex_iterator(); ++it) {
        std::string name = (*it)[1].str();
        if (name == "out" || name == "restart" || name == "json" || name == "scene" || name == "help") continue;
        if (name == "no-energy-balance") name = "energy-balance";
        std::replace(name.begin(), name.end(), '-', '_');
        INFO("flag --" << (*it)[1].str());
        CHECK(s.find("\"" + name + "\": ") != std::string::npos);
        ++flags;
    }
    CHECK(flags >= 25);
}

TEST_CASE("a rerun from summary.json writes the first run's files byte for byte") {
    const fs::path again = fresh_dir("again");
    const auto r = run_program(GRANDIS_CLI, "dem --scene " + (first_run() / "summary.json").string() + " --json --out " +
                                                again.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(names(again) == names(first_run()));
    int frames = 0;
    for (const auto& name : names(first_run())) {
        INFO(name);
        frames += name.ends_with(".vtp");
        if (name == "summary.json") CHECK(without_speed(read_bytes(again / name)) == without_speed(read_bytes(first_run() / name)));
        else CHECK(read_bytes(again / name) == read_bytes(first_run() / name));
    }
    CHECK(frames >= 4);
    CHECK(without_speed(r.out) == without_speed(read_bytes(first_run() / "summary.json")));
    // The --json line is a scene as well.
    const fs::path line = again / "from_stdout.json";
    write_bytes(line, r.out);
    const fs::path third = fresh_dir("third");
    const auto r3 = run_program(GRANDIS_CLI, "dem --scene " + line.string() + " --out " + third.string());
    REQUIRE(r3.status == 0);
    CHECK(read_bytes(third / "series.csv") == read_bytes(first_run() / "series.csv"));
    fs::remove_all(again);
    fs::remove_all(third);
}

TEST_CASE("flags given with --scene override its fields") {
    const fs::path other = fresh_dir("other");
    const auto r = run_program(GRANDIS_CLI, "dem --seed 8 --scene " + (first_run() / "summary.json").string() +
                                                " --Mp 0.02 --vtk-every 0 --json --out " + other.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.out.find("\"seed\": 8,") != std::string::npos);
    CHECK(r.out.find("\"Mp\": 0.02,") != std::string::npos);
    CHECK(r.out.find("\"Y\": 200000000.0,") != std::string::npos);       // the rest from the scene
    CHECK(r.out.find("\"fill\": \"lattice\"") != std::string::npos);
    CHECK(!fs::exists(other / "dem.pvd"));
    CHECK(read_bytes(other / "series.csv") != read_bytes(first_run() / "series.csv"));
    fs::remove_all(other);
}

TEST_CASE("a missing, damaged or incomplete summary is refused naming the field, its value and the valid range") {
    refused(fs::temp_directory_path() / "grandis_scene_no_such_file.json", "", "cannot read '");
    const std::string whole = read_bytes(first_run() / "summary.json");
    const fs::path cut = fs::temp_directory_path() / ("grandis_scene_cut_" + std::to_string(::getpid()) + ".json");
    write_bytes(cut, whole.substr(0, whole.size() / 2));
    refused(cut, "", "is not valid JSON (damaged or truncated");
    write_bytes(cut, "[1, 2]");
    refused(cut, "", "holds a JSON array, not an object");
    fs::remove(cut);
    refused(edited_summary("Y", ""), "", "field \"Y\" is missing: valid range is a finite number in Pa");
    refused(edited_summary("seed", ""), "", "field \"seed\" is missing: valid range is an integer in [0, 2^64 - 1]");
    refused(edited_summary("grandis_version", ""), "", "field \"grandis_version\" is missing");
    refused(edited_summary("mu_wall", "\"high\""), "", "field \"mu_wall\" = \"high\" is invalid: valid range is a finite number");
    refused(edited_summary("grains", "0"), "", "field \"grains\" = 0 is invalid: valid range is an integer in [1, 2147483647]");
    refused(edited_summary("seed", "-1"), "", "field \"seed\" = -1 is invalid: valid range is an integer in [0, 2^64 - 1]");
    refused(edited_summary("fill", "\"heap\""), "", "field \"fill\" = \"heap\" is invalid: valid range is one of \"poured\", \"lattice\"");
    refused(edited_summary("reinsert", "1"), "", "field \"reinsert\" = 1 is invalid: valid range is true or false");
    // Values of the right kind out of the kernel's range: the field named, with its range.
    refused(edited_summary("Y", "-1"), "", "field \"Y\" = -1 is invalid: valid range is (0, inf) Pa");
    refused(edited_summary("dt", "0.001"), "", "field \"dt\" = 0.001 is invalid: valid range is [");
    // Frames need a folder: without --out the scene's vtk_every is named.
    const auto r = run_program(GRANDIS_CLI, "dem --scene " + (first_run() / "summary.json").string());
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find("field \"vtk_every\" = 0.02 needs --out DIR") != std::string::npos);
}
