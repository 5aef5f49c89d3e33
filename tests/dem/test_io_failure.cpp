// A `grandis dem` whose disk fills up stops with exit status 3, the file named on stderr,
// nothing on stdout and no summary.json, and leaves no temporary file behind; once the
// disk has room, the restart from its last checkpoint writes the files of the
// uninterrupted run byte for byte (series.csv, wall_profile.csv, discharged.csv, every
// VTK frame and both .pvd collections; summary.json but for the measured speed). A
// run with no checkpoint says it cannot be continued. `grandis study` exits 3 the same
// way and its rerun finishes the points as an uninterrupted study. The library's atomic
// files keep the previous file and remove their temporary when a write fails.
//
// The full disk is a file-size limit (tests/support/file_limit.hpp: RLIMIT_FSIZE with
// SIGXFSZ ignored, writes beyond it fail with EFBIG). Scene: 80 grains, D_s = 6 mm,
// D_o = 4 mm, 0.15 s of discharge, a row every 1 ms (series.csv grows to 83 kB,
// wall_profile.csv to 57 kB), checkpoints (20 to 29 kB) and frames (9 kB) every 20 ms.
// A limit of 40 kB stops it in series.csv during the discharge; one of 22 kB in the
// checkpoint written at 20 ms (the grains still falling, the neighbour list long).
#include <doctest/doctest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>

#include <grandis/core/files.hpp>
#include <grandis/dem/vtk_series.hpp>

#include "file_limit.hpp"
#include "run_program.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;
constexpr auto names = &grandis_test::file_names;
using grandis_test::without_speed;

namespace fs = std::filesystem;
using grandis_test::run_program;
using grandis_test::run_with_file_limit;

const std::string scene = "dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.15 --sample-interval 0.001 --json";
const std::string files = " --checkpoint-every 0.02 --vtk-every 0.02";

fs::path fresh_dir(const std::string& tag) { return grandis_test::fresh_dir("io", tag); }

bool has_temporary(const fs::path& dir) {
    for (const auto& name : names(dir))
        if (name.ends_with(".tmp")) return true;
    return false;
}

// The uninterrupted run's folder, made once.
const fs::path& reference() {
    static const fs::path dir = [] {
        const fs::path d = fresh_dir("reference");
        const auto r = run_program(GRANDIS_CLI, scene + files + " --out " + d.string());
        INFO(r.err);
        REQUIRE(r.status == 0);
        return d;
    }();
    return dir;
}

// A run under `limit` bytes per file: exit 3 naming `file`, then the restart equals the reference.
void stopped_and_continued(std::uint64_t limit, const std::string& file) {
    const fs::path ref = reference(), dir = fresh_dir("limited_" + std::to_string(limit));
    const auto r = run_with_file_limit(GRANDIS_CLI, scene + files + " --out " + dir.string(), limit);
    INFO("limit " << limit << " B; stderr: " << r.err);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    CHECK(r.err.rfind("grandis dem: cannot write ", 0) == 0);
    CHECK(r.err.find((dir / file).string() + ": File too large") != std::string::npos);
    CHECK(r.err.find("--restart " + (dir / "checkpoint.bin").string()) != std::string::npos);
    CHECK(!fs::exists(dir / "summary.json"));
    CHECK(!has_temporary(dir));
    const auto again = run_program(GRANDIS_CLI, scene + files + " --out " + dir.string() + " --restart " +
                                                    (dir / "checkpoint.bin").string());
    INFO("restart: " << again.err);
    REQUIRE(again.status == 0);
    CHECK(names(dir) == names(ref));
    for (const auto& name : names(ref)) {
        if (name == "checkpoint.bin") continue; // the state at the last checkpoint, of a restarted run (speed counters)
        INFO(name);
        if (name == "summary.json") CHECK(without_speed(read_bytes(dir / name)) == without_speed(read_bytes(ref / name)));
        else CHECK(read_bytes(dir / name) == read_bytes(ref / name));
    }
    CHECK(without_speed(again.out) == without_speed(read_bytes(ref / "summary.json")));
    fs::remove_all(dir);
}

}  // namespace

TEST_CASE("a full disk during the discharge stops the run (exit 3, series.csv named); the restart writes the uninterrupted files") {
    stopped_and_continued(40'000, "series.csv");
}

TEST_CASE("a checkpoint that cannot be written stops the run; the previous one is kept and continues it") {
    stopped_and_continued(22'000, "checkpoint.bin");
}

TEST_CASE("a run without checkpoints whose disk fills up exits 3 and says it cannot be continued") {
    const fs::path dir = fresh_dir("no_checkpoint");
    const auto r = run_with_file_limit(GRANDIS_CLI, scene + " --out " + dir.string(), 40'000);
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    CHECK(r.err.find("cannot write " + (dir / "series.csv").string()) != std::string::npos);
    CHECK(r.err.find("no checkpoint to continue from") != std::string::npos);
    CHECK(!fs::exists(dir / "summary.json"));
    fs::remove_all(dir);
}

TEST_CASE("an --out whose disk is already full is exit 3 (an I/O failure), not 2 (bad input)") {
    const fs::path dir = fresh_dir("full_from_the_start");
    fs::create_directories(dir);
    // No byte fits (stderr neither): only the status can be checked.
    const auto r = run_with_file_limit(GRANDIS_CLI, "dem --grains 30 --t-max 0.01 --out " + dir.string(), 0);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    fs::remove_all(dir);
}

TEST_CASE("a summary.json that cannot be written is exit 3, with no temporary left") {
    const fs::path dir = fresh_dir("summary");
    fs::create_directories(dir / "summary.json" / "in_the_way"); // a folder of that name: the rename fails
    const auto r = run_program(GRANDIS_CLI, "dem --grains 30 --t-max 0.01 --out " + dir.string());
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.out.empty());
    CHECK(r.err.find("cannot write " + (dir / "summary.json").string()) != std::string::npos);
    CHECK(!has_temporary(dir));
    fs::remove_all(dir);
}

namespace {

// Runs `body` in a child whose files are limited to `max_bytes`; returns its exit status.
template <class Body>
int in_limited_child(std::uint64_t max_bytes, Body body) {
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const rlimit limit{static_cast<rlim_t>(max_bytes), static_cast<rlim_t>(max_bytes)};
        if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(97);
        std::signal(SIGXFSZ, SIG_IGN);
        try {
            body();
        } catch (const grandis::io_error&) {
            _exit(3);
        } catch (...) {
            _exit(4);
        }
        _exit(0);
    }
    int st = 0;
    REQUIRE(waitpid(pid, &st, 0) == pid);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace

TEST_CASE("an atomic file whose write fails keeps the previous file and removes its temporary") {
    const fs::path dir = fresh_dir("atomic");
    fs::create_directories(dir);
    const std::string path = (dir / "table.csv").string();
    {
        grandis::atomic_output f(path);
        f << "the previous, complete file\n";
        f.commit();
    }
    CHECK(in_limited_child(1000, [&] {
              grandis::atomic_output f(path);
              for (int k = 0; k < 1000; ++k) f << "row " << k << '\n';
              f.commit();
          }) == 3);
    CHECK(read_bytes(path) == "the previous, complete file\n");
    CHECK(!fs::exists(path + ".tmp"));
    // Abandoned (an exception before commit): the temporary goes too.
    CHECK_THROWS([&] {
        grandis::atomic_output f(path);
        f << "half";
        throw std::runtime_error("on the way");
    }());
    CHECK(read_bytes(path) == "the previous, complete file\n");
    CHECK(!fs::exists(path + ".tmp"));
    // The VTK collection: a frame that does not fit leaves the collection of the frames before.
    const std::string pvd = (dir / "dem.pvd").string();
    grandis::dem::pvd_collection c(pvd);
    for (int k = 0; k < 3; ++k) c.add(0.01 * k, "dem_00000" + std::to_string(k) + ".vtp");
    const std::string three = read_bytes(pvd);
    CHECK(in_limited_child(three.size() + 10, [&] { c.add(0.03, "dem_000003.vtp"); }) == 3);
    CHECK(read_bytes(pvd) == three);
    CHECK(!fs::exists(pvd + ".tmp"));
    CHECK(grandis::dem::pvd_collection::read(pvd).size() == 3);
    fs::remove_all(dir);
}

TEST_CASE("grandis study on a full disk: exit 3 naming the file, no temporary; the rerun finishes the points") {
    const fs::path root = fresh_dir("study");
    fs::create_directories(root);
    const fs::path study = root / "tiny.study";
    std::ofstream(study) << "defaults d=0.001 rho=2500 grains=40 dt=5e-6 t_max=0.05 sample_interval=0.002 ke_threshold=1e-9 "
                            "stall_time=0.05 seeds=1\ngeometry a Ds=0.008 Do=0.005\nmasses 0 0.005\n";
    const std::string run = "study --jobs 1 --json --file " + study.string() + " --out ";
    const auto full = run_program(GRANDIS_CLI, run + (root / "full").string());
    REQUIRE(full.status == 0);
    // The column's series.csv grows to 35 kB: a limit of 30 kB stops it.
    const auto r = run_with_file_limit(GRANDIS_CLI, run + (root / "limited").string(), 30'000);
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.err.find("a_s1 failed: cannot write " + (root / "limited" / "columns" / "a_s1" / "series.csv").string()) !=
          std::string::npos);
    for (const auto& e : fs::recursive_directory_iterator(root / "limited")) CHECK(!e.path().string().ends_with(".tmp"));
    const auto again = run_program(GRANDIS_CLI, run + (root / "limited").string());
    INFO(again.err);
    CHECK(again.status == 0);
    for (const char* p : {"a_Mp0_s1.csv", "a_Mp0.005_s1.csv"})
        CHECK(read_bytes(root / "limited" / "points" / p) == read_bytes(root / "full" / "points" / p));
    fs::remove_all(root);
}
