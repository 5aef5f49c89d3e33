// `grandis plot RUN_DIR`: the quick-look PNG of a DEM run. A tiny run (80 grains, D_s = 6 mm,
// D_o = 4 mm, a 10 g piston, 0.05 s of discharge) is drawn: exit 0, the figure's path on
// stdout, a PNG of 1400 x 1000 pixels, no temporary file left; --out elsewhere; a run
// without the energy tally (its works are nan) is drawn too. Bad input: no folder, a
// folder without series.csv, a series.csv lacking a column or holding no rows, --out a
// folder: exit 2, nothing on stdout, one line naming the problem.
#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <unistd.h>

#include "run_program.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;

namespace fs = std::filesystem;
using grandis_test::run_program;

fs::path fresh_dir(const std::string& tag) { return grandis_test::fresh_dir("plot", tag); }

const fs::path& tiny_run(bool energy) {
    static const fs::path with = fresh_dir("run"), without = fresh_dir("run_no_energy");
    static bool made[2] = {false, false};
    const fs::path& d = energy ? with : without;
    if (!made[energy]) {
        const auto r = run_program(GRANDIS_CLI, std::string("dem --grains 80 --Ds 0.006 --Do 0.004 --Mp 0.01 --Y 2e8 --seed 7 "
                                                            "--fill lattice --t-max 0.05 --sample-interval 0.005 --out ") +
                                                    d.string() + (energy ? "" : " --no-energy-balance"));
        INFO(r.err);
        REQUIRE(r.status == 0);
        made[energy] = true;
    }
    return d;
}

// The PNG's width and height from its IHDR chunk (bytes 16-23, big-endian).
std::pair<std::uint32_t, std::uint32_t> png_size(const std::string& png) {
    REQUIRE(png.size() > 24);
    REQUIRE(png.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
    auto be = [&](std::size_t at) {
        std::uint32_t v = 0;
        for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(png[at + k]);
        return v;
    };
    return {be(16), be(20)};
}

void refused(const std::string& args, const std::string& message) {
    const auto r = run_program(GRANDIS_CLI, "plot " + args);
    INFO(args << ": " << r.err);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.rfind("grandis plot: ", 0) == 0);
    CHECK(r.err.find(message) != std::string::npos);
}

}  // namespace

TEST_CASE("grandis plot draws a run's four panels into one PNG") {
    for (bool energy : {true, false}) {
        INFO("energy tally " << energy);
        const fs::path run = tiny_run(energy);
        const auto r = run_program(GRANDIS_CLI, "plot " + run.string());
        INFO(r.err);
        REQUIRE(r.status == 0);
        CHECK(r.out == (run / "quicklook.png").string() + "\n");
        const std::string png = read_bytes(run / "quicklook.png");
        CHECK(png_size(png) == std::pair<std::uint32_t, std::uint32_t>{1400, 1000});
        CHECK(png.size() > 20000);  // four panels of curves, not an empty canvas
        CHECK(!fs::exists(run / "quicklook.png.tmp.png"));
        CHECK(!fs::exists(run / "quicklook.png.gp.tmp"));
    }
    const fs::path elsewhere = fresh_dir("out");
    fs::create_directories(elsewhere);
    const auto r = run_program(GRANDIS_CLI, "plot --run " + tiny_run(true).string() + " --out " + (elsewhere / "q.png").string());
    CHECK(r.status == 0);
    CHECK(png_size(read_bytes(elsewhere / "q.png")).first == 1400);
    fs::remove_all(elsewhere);
}

TEST_CASE("grandis plot refuses what is not a run, naming it") {
    refused("", "no run folder given");
    refused("/nonexistent/grandis_run", "'/nonexistent/grandis_run' is not a folder");
    const fs::path empty = fresh_dir("empty");
    fs::create_directories(empty);
    refused(empty.string(), "cannot read " + (empty / "series.csv").string() + ": ");
    {
        std::ofstream f(empty / "series.csv");
        f << "t_s,phase,M_kg,Q_kg_per_s\n0,settling,1,0\n";
    }
    refused(empty.string(), "has no column Q_smooth_kg_per_s");
    {
        std::ofstream f(empty / "series.csv");
        f << read_bytes(tiny_run(true) / "series.csv").substr(0, read_bytes(tiny_run(true) / "series.csv").find('\n') + 1);
    }
    refused(empty.string(), "has a header but no rows");
    refused(tiny_run(true).string() + " --out " + empty.string(), "is a folder");
    fs::remove_all(empty);
}
