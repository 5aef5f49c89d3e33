// A run records the threads that ran it, not the ones asked for, and a restart on
// another count is refused: the trajectory depends on the thread count (the order of the
// force sums), so such a restart would match neither run.
//
// Under OMP_THREAD_LIMIT=1, `grandis dem --threads 2` runs one thread: it says so on
// stderr, records "threads": 1 (stdout and summary.json) and writes the files of
// --threads 1. Its checkpoint restarted without the limit on --threads 2 is refused
// (exit 2, --threads and the saved count named, nothing on stdout, the files untouched);
// on --threads 1 it continues to the uninterrupted files. Under OMP_DYNAMIC=true,
// --threads 2 runs and records 2 and writes the files of --threads 2 (run() turns the
// dynamic adjustment off). In the library the checkpoint (format 4) holds the team that
// ran; a file of format 3 holds none (saved_threads() 0).
// Scene: 80 grains, D_s = 6 mm, D_o = 4 mm, 0.1 s of discharge, checkpoints every 50 ms.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <grandis/dem/dem.hpp>

#include "run_program.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;

namespace fs = std::filesystem;
using grandis_test::run_program;

const std::string scene =
    "dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.1 --sample-interval 0.005 --checkpoint-every 0.05 --json";

fs::path fresh_dir(const std::string& tag) { return grandis_test::fresh_dir("threads", tag); }

// `grandis dem` with the environment assignments `env` (e.g. "OMP_THREAD_LIMIT=1").
grandis_test::program_result dem(const std::string& env, const std::string& args) {
    return run_program(env + " " + GRANDIS_CLI, scene + " " + args);
}

}  // namespace

TEST_CASE("under OMP_THREAD_LIMIT=1, --threads 2 records 1 thread and a restart on 2 is refused") {
    const fs::path one = fresh_dir("one"), limited = fresh_dir("limited");
    const auto r1 = dem("", "--threads 1 --out " + one.string());
    REQUIRE(r1.status == 0);
    const auto r = dem("OMP_THREAD_LIMIT=1", "--threads 2 --out " + limited.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.out.find("\"threads\": 1}") != std::string::npos);
    CHECK(read_bytes(limited / "summary.json").find("\"threads\": 1}") != std::string::npos);
    CHECK(r.err.find("--threads 2: OpenMP starts 1 thread(s) here") != std::string::npos);
    CHECK(read_bytes(limited / "series.csv") == read_bytes(one / "series.csv"));
    const std::string ckpt = (limited / "checkpoint.bin").string();
    const std::string before = read_bytes(limited / "series.csv");
#ifdef _OPENMP
    // The same --threads without the limit: 2 threads, not the 1 that ran.
    const auto refused = dem("", "--threads 2 --out " + limited.string() + " --restart " + ckpt);
    INFO(refused.err);
    CHECK(refused.status == 2);
    CHECK(refused.out.empty());
    CHECK(refused.err.find("--threads = 2 runs 2 thread(s) here, but the run saved in " + ckpt + " ran on 1") != std::string::npos);
    CHECK(refused.err.find("give --threads 1") != std::string::npos);
    CHECK(read_bytes(limited / "series.csv") == before);
#endif
    const auto again = dem("", "--threads 1 --out " + limited.string() + " --restart " + ckpt);
    INFO(again.err);
    CHECK(again.status == 0);
    CHECK(again.out.find("\"threads\": 1}") != std::string::npos);
    for (const char* f : {"series.csv", "wall_profile.csv", "discharged.csv"}) CHECK(read_bytes(limited / f) == read_bytes(one / f));
    fs::remove_all(one);
    fs::remove_all(limited);
}

TEST_CASE("under OMP_DYNAMIC=true, --threads 2 runs and records 2 threads: the files of --threads 2") {
    const fs::path fixed = fresh_dir("fixed"), dynamic = fresh_dir("dynamic");
    const auto a = dem("", "--threads 2 --out " + fixed.string());
    const auto b = dem("OMP_DYNAMIC=true", "--threads 2 --out " + dynamic.string());
    INFO(b.err);
    REQUIRE(a.status == 0);
    REQUIRE(b.status == 0);
#ifdef _OPENMP
    CHECK(b.out.find("\"threads\": 2}") != std::string::npos);
    CHECK(b.err.find("OpenMP starts") == std::string::npos);
#endif
    CHECK(read_bytes(dynamic / "series.csv") == read_bytes(fixed / "series.csv"));
    fs::remove_all(fixed);
    fs::remove_all(dynamic);
}

TEST_CASE("the checkpoint holds the team that ran; a file of format 3 holds none") {
    using namespace grandis::dem;
    silo_config c;
    c.physics.silo.silo_diameter = 6e-3;
    c.physics.silo.orifice_diameter = 4e-3;
    c.grains = 40;
    c.dt = 5e-6;
    c.threads = 2;
    c.t_max = 0.01;
    c.ke_threshold = 1e-8;
    c.progress = false;
    const fs::path dir = fresh_dir("library");
    fs::create_directories(dir);
    const std::string v4 = (dir / "v4.bin").string(), v3 = (dir / "v3.bin").string();
    silo_simulation s(c);
    CHECK(s.sys.team() == 0); // no force evaluation yet
    for (int k = 0; k < 200; ++k) s.advance();
    const int team = openmp_team(2);
    CHECK(s.sys.team() == team);
#ifdef _OPENMP
    CHECK(team == 2);
#else
    CHECK(team == 1);
#endif
    s.save(v4);
    s.save(v3, 3);
    CHECK(silo_simulation::restart(v4, c).saved_threads() == team);
    CHECK(silo_simulation::restart(v3, c).saved_threads() == 0);
    silo_simulation fresh(c);
    CHECK(fresh.saved_threads() == 0);
    CHECK(fresh.run().threads == team);
    fs::remove_all(dir);
}

TEST_CASE("a study point records the threads that ran it") {
    const fs::path root = fresh_dir("study");
    fs::create_directories(root);
    const fs::path study = root / "tiny.study";
    std::ofstream(study) << "defaults d=0.001 rho=2500 grains=40 dt=5e-6 t_max=0.02 sample_interval=0.002 ke_threshold=1e-9 "
                            "stall_time=0.05 seeds=1\ngeometry a Ds=0.008 Do=0.005\nmasses 0\n";
    const auto r = run_program("OMP_THREAD_LIMIT=1 " + std::string(GRANDIS_CLI),
                               "study --jobs 1 --threads 2 --file " + study.string() + " --out " + (root / "out").string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(read_bytes(root / "out" / "points" / "a_Mp0_s1.json").find("\"threads\": 1,") != std::string::npos);
    fs::remove_all(root);
}
