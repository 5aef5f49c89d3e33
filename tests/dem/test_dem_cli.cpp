// `grandis dem` refuses before the start what cannot work, with the flag named on stderr,
// exit status 2 and nothing on stdout: a piston that squeezes the grains through the plug,
// grains too soft for their impacts, time steps that overflow or never end, an --out that
// is a file or cannot be written. Small grains get a skin that fits them. `grandis liggghts
// --from-settled` writes a study's settled column (200 grains, D_s = 8 mm, D_o = 4 mm) into
// a deck: the column's grains, inside the silo and packed (a top below the lattice deck's,
// a packing fraction in [0.45, 0.7] over twice their mean height: 0.53 in this narrow silo,
// about 0.33 for the lattice); in LIGGGHTS (when on PATH) the deck runs and keeps
// every grain in the silo until the plug is removed; another scene or a missing file is
// refused naming the flag.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "liggghts_data.hpp"
#include "files.hpp"
#include "run_program.hpp"

using grandis_test::run_program;

namespace {

void refused(const std::string& args, const std::string& flag, const std::string& command = "dem") {
    const auto r = run_program(GRANDIS_CLI, command + " " + args);
    INFO("grandis " << command << " " << args << "\nstderr: " << r.err);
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
    // a density whose grains have no mass; seeds beyond the unsigned 64-bit range or negative
    refused("--rho 1e-320", "--rho = ");
    refused("--seed -1", "--seed = '-1' is invalid: valid range is an integer in [0, 2^64 - 1]");
    refused("--seed 18446744073709551616", "--seed");
}

TEST_CASE("grandis liggghts refuses a deck LIGGGHTS could not run, and writes nothing") {
    const auto dir = std::filesystem::temp_directory_path() / ("grandis-deck-refused-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    refused("--settle-time 1e308 --out " + dir.string(), "--settle-time = 1e+308 is invalid: valid range is [0, ", "liggghts");
    refused("--rho 1e-320 --out " + dir.string(), "--rho = ", "liggghts");
    CHECK(!std::filesystem::exists(dir));
}

TEST_CASE("a seed beyond 2^31 (a study may give one) is accepted") {
    const auto r = run_program(GRANDIS_CLI, "dem --grains 30 --t-max 0.01 --seed 3000000000 --json");
    INFO(r.err);
    CHECK(r.status == 0);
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

namespace {

using deck_grain = grandis_test::data_atom;

// The grains (type 1) of a deck's data.grains.
std::vector<deck_grain> deck_grains(const std::filesystem::path& data) {
    std::vector<deck_grain> g;
    for (const auto& a : grandis_test::read_data_atoms(data))
        if (a.type == 1) g.push_back(a);
    return g;
}

double top_of(const std::vector<deck_grain>& g) {
    double top = 0;
    for (const auto& a : g) top = std::max(top, a.z + a.diameter / 2);
    return top;
}

}  // namespace

TEST_CASE("grandis liggghts --from-settled writes a study's settled column into the deck") {
    namespace fs = std::filesystem;
    const fs::path root = fs::temp_directory_path() / ("grandis_liggghts_settled_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    // Protocol fields grandis liggghts has no flags for (ke_threshold, stall_time,
    // sample_interval): the deck takes them from the column.
    std::ofstream(root / "c.study") << "defaults d=0.001 rho=2500 grains=200 dt=5e-6 t_max=0.01 seeds=1 ke_threshold=1e-9 "
                                       "stall_time=0.05 sample_interval=0.002\n"
                                       "geometry a Ds=0.008 Do=0.004\nmasses 0.005\n";
    const auto st = run_program(GRANDIS_CLI, "study --file " + (root / "c.study").string() + " --jobs 1 --out " + (root / "st").string());
    INFO("study stderr: " << st.err);
    REQUIRE(st.status == 0);
    const fs::path column = root / "st" / "columns" / "a_s1" / "settled.bin";
    REQUIRE(fs::exists(column));
    const std::string scene = "liggghts --Ds 0.008 --Do 0.004 --grains 200 --dt 5e-6 --Mp 0.005 --t-max 0.02 ";
    // The scene flags may be left out (the column's scene), or given with the column's values.
    const auto bare = run_program(GRANDIS_CLI, "liggghts --Mp 0.005 --t-max 0.02 --from-settled " + column.string() + " --out " +
                                                   (root / "bare").string());
    INFO("bare stderr: " << bare.err);
    CHECK(bare.status == 0);
    const auto r = run_program(GRANDIS_CLI, scene + "--from-settled " + column.string() + " --out " + (root / "deck").string());
    INFO("liggghts stderr: " << r.err);
    REQUIRE(r.status == 0);
    CHECK(r.out.find("(200 grains, piston M_p = 0.005 kg") != std::string::npos);
    CHECK(r.out.find("; grains from the settled column " + column.string()) != std::string::npos);
    CHECK(r.out.find("settle 0.02 s") != std::string::npos);
    const auto lattice = run_program(GRANDIS_CLI, scene + "--out " + (root / "lattice").string());
    REQUIRE(lattice.status == 0);
    const auto g = deck_grains(root / "deck" / "data.grains"), l = deck_grains(root / "lattice" / "data.grains");
    REQUIRE(g.size() == 200);
    REQUIRE(l.size() == 200);
    const double Rs = 0.004;
    double volume = 0, mass = 0;
    for (const auto& a : g) {
        const double r = a.diameter / 2;
        CHECK(std::hypot(a.x, a.y) <= Rs - r + 0.05e-3); // an overlap with the wall of at most 0.05 d
        CHECK(a.z >= r - 0.05e-3);
        CHECK(a.density == 2500);
        volume += std::numbers::pi / 6 * a.diameter * a.diameter * a.diameter;
        mass += a.density * std::numbers::pi / 6 * a.diameter * a.diameter * a.diameter;
    }
    // Settled: below the loose lattice, and packed (the fill height twice the grains' mean
    // height, as for a uniform column).
    CHECK(top_of(g) < 0.8 * top_of(l));
    double zsum = 0;
    for (const auto& a : g) zsum += a.z;
    const double phi = volume / (std::numbers::pi * Rs * Rs * 2 * zsum / static_cast<double>(g.size()));
    INFO("packing fraction " << phi << ", top " << top_of(g) << " m against the lattice's " << top_of(l) << " m");
    CHECK(phi > 0.45); // the lattice: about 0.33
    CHECK(phi < 0.7);

    // Another scene than the column's, or no column: refused naming the flag.
    const auto other = run_program(GRANDIS_CLI, "liggghts --Ds 0.009 --Do 0.004 --grains 200 --dt 5e-6 --Mp 0.005 --t-max 0.02 --from-settled " +
                                                    column.string() + " --out " + (root / "x").string());
    CHECK(other.status == 2);
    CHECK(other.out.empty());
    CHECK(other.err.find("--Ds = 0.009 differs from the settled column's 0.008") != std::string::npos);
    const auto seed = run_program(GRANDIS_CLI, scene + "--seed 2 --from-settled " + column.string() + " --out " + (root / "s").string());
    CHECK(seed.status == 2);
    CHECK(seed.out.empty());
    CHECK(seed.err.find("--seed = 2 differs from the settled column's 1") != std::string::npos);
    CHECK(deck_grains(root / "bare" / "data.grains").size() == 200);
    // A point's checkpoint (a piston on the column) is not a settled column; an empty path
    // is no path.
    const auto dem_run = run_program(GRANDIS_CLI, "dem --Ds 0.008 --Do 0.004 --grains 100 --Mp 0.005 --t-max 0.005 --out " +
                                                      (root / "dem").string() + " --checkpoint-every 0.001");
    INFO("dem stderr: " << dem_run.err);
    if (fs::exists(root / "dem" / "checkpoint.bin")) {
        const auto piston = run_program(GRANDIS_CLI, "liggghts --Mp 0.005 --t-max 0.02 --from-settled " + (root / "dem" / "checkpoint.bin").string() +
                                                         " --out " + (root / "p").string());
        CHECK(piston.status == 2);
        CHECK(piston.out.empty());
        CHECK(piston.err.find("is not a settled column: it holds a piston of M_p = 0.005 kg") != std::string::npos);
    } else {
        FAIL("grandis dem --checkpoint-every wrote no checkpoint.bin");
    }
    const auto empty = run_program(GRANDIS_CLI, scene + "--from-settled '' --out " + (root / "e").string());
    CHECK(empty.status == 2);
    CHECK(empty.out.empty());
    CHECK(empty.err.find("flag --from-settled: the path is empty") != std::string::npos);
    const auto none = run_program(GRANDIS_CLI, scene + "--from-settled " + (root / "none.bin").string() + " --out " + (root / "y").string());
    CHECK(none.status == 2);
    CHECK(none.out.empty());
    CHECK(none.err.find("flag --from-settled: checkpoint ") != std::string::npos);

    if (std::system("command -v liggghts > /dev/null 2>&1") != 0) {
        MESSAGE("liggghts is not on PATH: the deck is not run");
    } else {
        const std::string cmd = "cd '" + (root / "deck").string() + "' && liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1";
        REQUIRE(std::system(cmd.c_str()) == 0);
        // out_static.txt: t_s, grains, grains in silo, M_kg, ...: every grain still in the
        // silo, and their mass the deck's.
        std::ifstream f(root / "deck" / "out_static.txt");
        std::string line;
        int rows = 0;
        while (std::getline(f, line)) {
            std::istringstream is(line);
            double t = 0, n = 0, n_in = 0, M = 0;
            if (!(is >> t >> n >> n_in >> M)) continue;
            ++rows;
            CHECK(n == 200);
            CHECK(n_in == 200);
            CHECK(std::abs(M - mass) <= 1e-9 * mass);
        }
        CHECK(rows >= 1);
    }
    fs::remove_all(root);
}

TEST_CASE("--contact-law and --characteristic-velocity: bad values are refused naming the flag, the value, the valid set") {
    refused("--contact-law Hooke", "--contact-law = 'Hooke' is invalid: valid range is one of hertz, hooke");
    refused("--contact-law hooke --characteristic-velocity 0.001",
            "--characteristic-velocity = 0.001 is invalid: valid range is [0.01, inf) m/s");
    refused("--contact-law hooke --characteristic-velocity nan", "--characteristic-velocity");
    refused("--contact-law linear --out " + (std::filesystem::temp_directory_path() / "grandis_cli_law").string(),
            "--contact-law = 'linear' is invalid", "liggghts");
}

TEST_CASE("a hooke run records its law in summary.json; --scene reruns it; grandis liggghts writes its deck") {
    namespace fs = std::filesystem;
    const fs::path root = fs::temp_directory_path() / "grandis_cli_hooke";
    fs::remove_all(root);
    const std::string scene = "--contact-law hooke --characteristic-velocity 0.7 --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.03";
    const auto first = run_program(GRANDIS_CLI, "dem " + scene + " --json --out " + (root / "a").string());
    INFO(first.err);
    REQUIRE(first.status == 0);
    CHECK(first.out.find("\"contact_law\": \"hooke\", \"characteristic_velocity\": 0.7,") != std::string::npos);
    const auto again = run_program(GRANDIS_CLI, "dem --scene " + (root / "a" / "summary.json").string() + " --json --out " +
                                                    (root / "b").string());
    REQUIRE(again.status == 0);
    for (const char* f : {"series.csv", "wall_profile.csv", "discharged.csv"}) {
        INFO(f);
        CHECK(grandis_test::read_bytes(root / "b" / f) == grandis_test::read_bytes(root / "a" / f));
    }
    // The Hertz run of the same scene differs (another law), and records "hertz".
    const auto hertz = run_program(GRANDIS_CLI, "dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.03 --json --out " +
                                                    (root / "h").string());
    REQUIRE(hertz.status == 0);
    CHECK(hertz.out.find("\"contact_law\": \"hertz\"") != std::string::npos);
    CHECK(grandis_test::read_bytes(root / "h" / "series.csv") != grandis_test::read_bytes(root / "a" / "series.csv"));
    const auto deck = run_program(GRANDIS_CLI, "liggghts " + scene + " --out " + (root / "deck").string());
    REQUIRE(deck.status == 0);
    const std::string in = grandis_test::read_bytes(root / "deck" / "in.silo");
    CHECK(in.find("pair_style gran model hooke tangential history") != std::string::npos);
    CHECK(in.find("fix m5 all property/global characteristicVelocity scalar 0.7") != std::string::npos);
    fs::remove_all(root);
}
