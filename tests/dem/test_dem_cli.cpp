// `grandis dem` refuses before the start what cannot work, with the flag named on stderr,
// exit status 2 and nothing on stdout: a piston that squeezes the grains through the plug,
// grains too soft for their impacts, time steps that overflow or never end, an --out that
// is a file or cannot be written. Small grains get a skin that fits them.
#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "run_program.hpp"

using grandis_test::run_program;

namespace {

void refused(const std::string& args, const std::string& flag) {
    const auto r = run_program(GRANDIS_CLI, "dem " + args);
    INFO("grandis dem " << args << "\nstderr: " << r.err);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(flag) != std::string::npos);
}

}  // namespace

TEST_CASE("physically impossible runs are refused naming the flag") {
    refused("--grains 200 --t-max 0.05 --Mp 50 --json", "--Mp = 50 is invalid");
    refused("--Y 1e3", "--Y = 1000 is invalid");
    refused("--dt 5e-23", "--dt = 5e-23 is invalid");
    refused("--dt 1e-20", "--dt = 1e-20 is invalid");
}

TEST_CASE("--out must be a writable folder") {
    const auto file = std::filesystem::temp_directory_path() / "grandis_dem_out_is_a_file";
    std::ofstream(file) << "x";
    refused("--grains 50 --t-max 0.01 --out " + file.string(), "--out");
    std::filesystem::remove(file);
    refused("--grains 50 --t-max 0.01 --out /proc/self", "--out");        // exists, not writable (even as root)
    refused("--grains 50 --t-max 0.01 --out /proc/self/grandis", "--out"); // cannot be created
}

TEST_CASE("--d 0.0001 runs with a skin of 0.1 d (no complaint about a flag that does not exist)") {
    const auto r = run_program(GRANDIS_CLI, "dem --d 0.0001 --Ds 0.0012 --Do 0.0005 --grains 30 --t-max 0.002 --json");
    INFO("stderr: " << r.err);
    CHECK(r.status == 0);
    CHECK(r.err.find("--skin") == std::string::npos);
    CHECK(r.out.find("\"grains\": 30") != std::string::npos);
}
