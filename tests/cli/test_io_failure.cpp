// Output that cannot be written is exit status 3, with the file named on stderr and no
// partial file left under its name: `grandis discharge --csv FILE` on a full disk (a
// file-size limit, tests/support/file_limit.hpp) leaves neither FILE nor FILE.json nor a
// temporary, and an earlier complete pair as it was; a FILE.json that cannot be written
// takes FILE with it; `grandis fit --csv` the same; `grandis liggghts` leaves no partial deck file; results that
// stdout cannot take (/dev/full) are exit 3.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <grandis/flow/empirical.hpp>

#include "file_limit.hpp"
#include "run_program.hpp"
#include "synthetic_discharge.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;

namespace fs = std::filesystem;
using grandis_test::run_program;
using grandis_test::run_with_file_limit;

fs::path fresh_dir(const std::string& tag) {
    const fs::path d = fs::temp_directory_path() / ("grandis_cli_io_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

bool nothing_but(const fs::path& dir, std::size_t count) {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
    return n == count;
}

}  // namespace

TEST_CASE("grandis discharge --csv on a full disk: exit 3, the file named, no FILE, FILE.json or temporary") {
    const fs::path dir = fresh_dir("discharge");
    const fs::path csv = dir / "discharge.csv";
    // 2000 rows (about 300 kB) against 16 kB per file.
    const auto r = run_with_file_limit(GRANDIS_CLI, "discharge --points 2000 --csv " + csv.string(), 16'000);
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    CHECK(r.err.find("grandis discharge: cannot write " + csv.string() + ": File too large") != std::string::npos);
    CHECK(nothing_but(dir, 0));
    // The same over an earlier complete pair: it stays as it was.
    const auto ok = run_program(GRANDIS_CLI, "discharge --points 20 --csv " + csv.string());
    REQUIRE(ok.status == 0);
    const std::string before = read_bytes(csv), before_json = read_bytes(csv.string() + ".json");
    REQUIRE(before.size() > 100);
    const auto again = run_with_file_limit(GRANDIS_CLI, "discharge --points 2000 --csv " + csv.string(), 16'000);
    CHECK(again.status == 3);
    CHECK(read_bytes(csv) == before);
    CHECK(read_bytes(csv.string() + ".json") == before_json);
    CHECK(nothing_but(dir, 2));
    fs::remove_all(dir);
}

TEST_CASE("grandis discharge: a FILE.json that cannot be written leaves no FILE either") {
    const fs::path dir = fresh_dir("discharge_json");
    const fs::path csv = dir / "discharge.csv";
    fs::create_directories(csv.string() + ".json/in_the_way"); // a folder of that name: the rename fails
    const auto r = run_program(GRANDIS_CLI, "discharge --points 50 --csv " + csv.string());
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    CHECK(r.err.find("cannot write " + csv.string() + ".json") != std::string::npos);
    CHECK(!fs::exists(csv));
    CHECK(nothing_but(dir, 1)); // the folder in the way only
    fs::remove_all(dir);
}

TEST_CASE("grandis fit --csv: a full disk or a FILE.json that cannot be written leaves neither file") {
    const fs::path dir = fresh_dir("fit");
    // A series.csv whose discharge follows a known exponential Q(M) (as test_fit's).
    const grandis::flow::exponential_rate<double> law{2e-3, 4e-3, 0.05};
    const auto s = grandis_test::integrate_discharge(law, 0.3, 100);
    {
        std::ofstream f(dir / "series.csv");
        f.precision(17);
        f << "t_s,phase,grains_in_silo_count,M_kg,discharged_mass_kg,Q_kg_per_s\n";
        for (std::size_t i = 0; i < s.t.size(); ++i)
            f << 0.5 + s.t[i] << ",discharging,100," << s.M[i] << ',' << 0.3 - s.M[i] << ",0\n";
    }
    const fs::path out = fresh_dir("fit_out"), csv = out / "fit.csv";
    const std::string args = "fit --log " + dir.string() + " --window 0.2 --M-min 0.002 --Ds 0.02 --Do 0.006 --d 0.001 --Mp 1 "
                             "--M0 0.3 --csv " + csv.string();
    REQUIRE(run_program(GRANDIS_CLI, args).status == 0); // the log fits
    fs::remove_all(out);
    fs::create_directories(out);
    const auto r = run_with_file_limit(GRANDIS_CLI, args, 4'000);
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.err.find("grandis fit: cannot write " + csv.string() + ": File too large") != std::string::npos);
    CHECK(nothing_but(out, 0));
    fs::create_directories(csv.string() + ".json/in_the_way");
    const auto j = run_program(GRANDIS_CLI, args);
    INFO(j.err);
    CHECK(j.status == 3);
    CHECK(!fs::exists(csv));
    CHECK(nothing_but(out, 1));
    fs::remove_all(dir);
    fs::remove_all(out);
}

TEST_CASE("grandis liggghts on a full disk: exit 3 naming the file, no partial deck file") {
    const fs::path dir = fresh_dir("liggghts");
    // data.grains of 500 grains (about 40 kB) against 8 kB per file.
    const auto r = run_with_file_limit(GRANDIS_CLI, "liggghts --grains 500 --Ds 0.006 --Do 0.004 --t-max 0.05 --out " + dir.string(),
                                       8'000);
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    CHECK(r.err.find("cannot write " + (dir / "data.grains").string() + ": File too large") != std::string::npos);
    CHECK(nothing_but(dir, 0));
    fs::remove_all(dir);
}

TEST_CASE("results that stdout cannot take are exit 3; --help lists the exit statuses") {
    for (const char* args : {"predict --json", "predict", "discharge --json"}) {
        const auto r = run_program(GRANDIS_CLI, std::string(args) + " >/dev/full");
        INFO(args << ": " << r.err);
        CHECK(r.status == 3);
        CHECK(r.err.find("cannot write the output to stdout") != std::string::npos);
    }
    const auto help = run_program(GRANDIS_CLI, "--help");
    CHECK(help.status == 0);
    CHECK(help.out.find("3 a file or stdout could not be written") != std::string::npos);
}
