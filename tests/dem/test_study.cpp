// `grandis study` runs a study file's points, resumes after a kill or a signal to the
// results of an uninterrupted run (byte for byte, whatever the worker count), skips what
// is finished, runs again a point whose files are damaged, and refuses a bad study file
// naming its line, field, value and valid range (exit 2, nothing on stdout), and gives a
// resumed study an ETA from the points an earlier run finished; and checks the committed
// study files against the committed points.
//
// Scene: one geometry (D_s = 8 mm, D_o = 5 mm, d = 1 mm, 40 grains; 30 under the
// sanitizers), 3 seeds, pistons 0 and 5 g, discharges of 0.05 s (0.03 s); checkpoints
// every 0.02 s of wall time (0.005 s in the interrupted runs). The kill comes once a point
// has written its first checkpoint.
#include <doctest/doctest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_program.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;
using grandis_test::write_bytes;

namespace fs = std::filesystem;
using grandis_test::run_program;

#ifdef GRANDIS_SANITIZE_BUILD
const std::string grains = "30", t_max = "0.03";
#else
const std::string grains = "40", t_max = "0.05";
#endif

fs::path write_study(const fs::path& root) {
    const fs::path f = root / "tiny.study";
    write_bytes(f, "# a tiny study\n"
                   "defaults d=0.001 rho=2500 grains=" + grains + " dt=5e-6 t_max=" + t_max +
                       " sample_interval=0.002 ke_threshold=1e-9 stall_time=0.05 seeds=1,2,3\n"
                       "geometry a Ds=0.008 Do=0.005   # 8 mm silo\n"
                       "masses 0 0.005\n");
    return f;
}

// The points' files without what depends on the wall clock (times, whether resumed, the
// seal over them).
std::map<std::string, std::string> results(const fs::path& out) {
    std::map<std::string, std::string> r;
    for (const auto& e : fs::directory_iterator(out / "points")) {
        std::string s = read_bytes(e.path());
        if (e.path().extension() == ".json")
            for (const char* key : {"\"wall_time_s\"", "\"resumed\"", "\"column_wall_time_s\"", "\"check\""}) {
                const auto p = s.find(key);
                if (p != std::string::npos) s.erase(p, s.find_first_of(",}", p) - p);
            }
        r[e.path().filename().string()] = s;
    }
    return r;
}

pid_t spawn(const std::string& args, const fs::path& log) {
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const std::string cmd = std::string("exec ") + GRANDIS_CLI + " " + args + " >" + log.string() + ".out 2>" + log.string() + ".err";
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(98);
    }
    return pid;
}

int wait_for(pid_t pid) {
    int st = 0;
    REQUIRE(waitpid(pid, &st, 0) == pid);
    return WIFEXITED(st) ? WEXITSTATUS(st) : (WIFSIGNALED(st) ? -WTERMSIG(st) : -1000);
}

// The points' (not the columns') checkpoints in work/ and their inodes (each atomic
// write renames a new file over the last).
std::map<std::string, ino_t> point_checkpoints(const fs::path& out) {
    std::map<std::string, ino_t> r;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out / "work", ec)) {
        struct stat st {};
        if (stat((e.path() / "checkpoint.bin").c_str(), &st) == 0) r[e.path().string()] = st.st_ino;
    }
    return r;
}

// Runs the study in `out` and sends `signo` once a point that had no checkpoint before
// this run has written its first one: such a point has run only one checkpoint interval
// (5 ms of wall time), far from its end, so it is surely still running when the signal
// comes. (A point resumed from an earlier checkpoint may be writing its last one, and end
// between the check and the signal: a stop that finds no point running saves nothing.)
// The exit status (negative: killed by that signal).
int run_and_stop(const std::string& args, const fs::path& out, const fs::path& log, int signo) {
    const auto before = point_checkpoints(out);
    const pid_t pid = spawn(args, log);
    const auto start = std::chrono::steady_clock::now();
    for (;;) {
        bool fresh = false;
        for (const auto& [path, inode] : point_checkpoints(out))
            if (!before.count(path)) fresh = true;
        if (fresh) break;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        int st = 0;
        if (waitpid(pid, &st, WNOHANG) == pid) FAIL("the study ended before a point wrote a checkpoint");
        if (std::chrono::steady_clock::now() - start > std::chrono::seconds(120)) {
            kill(pid, SIGKILL);
            FAIL("no point checkpoint within 120 s");
        }
    }
    kill(pid, signo);
    return wait_for(pid);
}

} // namespace

TEST_CASE("a study killed, stopped and resumed ends with the uninterrupted study's results; finished points are skipped") {
    const fs::path root = fs::temp_directory_path() / ("grandis_study_" + std::to_string(getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const fs::path study = write_study(root), ref = root / "ref", cut = root / "cut";
    const std::string common = "study --file " + study.string() + " --json --checkpoint-wall 0.02 --out ";
    // The interrupted runs write checkpoints more often (the results do not depend on it).
    const std::string often = "study --file " + study.string() + " --json --checkpoint-wall 0.005 --out ";
    const auto r0 = run_program(GRANDIS_CLI, common + ref.string() + " --jobs 1");
    INFO("stderr: " << r0.err);
    REQUIRE(r0.status == 0);
    CHECK(r0.out.find("\"points\": 6, \"ran\": 6, \"skipped\": 0") != std::string::npos);
    // Plain progress lines (stderr is not a terminal): one per finished point, and the last
    // with every point counted and nothing left.
    CHECK(r0.err.find("grandis study: finished a_Mp0.005_s3 (") != std::string::npos);
    CHECK(r0.err.find("grandis study: 6/6 points finished (0 earlier), 0 running, 0 failed; elapsed ") != std::string::npos);
    CHECK(r0.err.find(", ETA 0:00:00\n") != std::string::npos);
    const auto want = results(ref);
    REQUIRE(want.size() == 12);
    // each point names the threads it ran on (the default: 1), for its cores' time
    for (const auto& [name, text] : want)
        if (name.ends_with(".json")) CHECK(text.find("\"threads\": 1,") != std::string::npos);

    // SIGKILL, then SIGTERM, then to the end; two workers this time.
    CHECK(run_and_stop(often + cut.string() + " --jobs 2", cut, root / "kill", SIGKILL) == -SIGKILL);
    const int st = run_and_stop(often + cut.string() + " --jobs 2", cut, root / "term", SIGTERM);
    CHECK(st == 128 + SIGTERM);
    CHECK(read_bytes(root / "term.out").empty());
    CHECK(read_bytes(root / "term.err").find("rerun the same command to go on") != std::string::npos);
    CHECK(!point_checkpoints(cut).empty()); // the stopped point is saved
    const auto r1 = run_program(GRANDIS_CLI, common + cut.string() + " --jobs 2");
    INFO("resume stderr: " << r1.err);
    REQUIRE(r1.status == 0);
    const auto got = results(cut);
    CHECK(got.size() == want.size());
    for (const auto& [name, text] : want) {
        INFO(name);
        CHECK(got.count(name) == 1);
        if (got.count(name)) CHECK(got.at(name) == text);
    }
    bool resumed = false;
    for (const auto& e : fs::directory_iterator(cut / "points"))
        resumed = resumed || read_bytes(e.path()).find("\"resumed\": true") != std::string::npos;
    CHECK(resumed); // at least one point went on from its checkpoint

    // A rerun skips every finished point.
    const auto r2 = run_program(GRANDIS_CLI, common + cut.string());
    CHECK(r2.status == 0);
    CHECK(r2.out.find("\"points\": 6, \"ran\": 0, \"skipped\": 6, \"rerun_damaged\": 0") != std::string::npos);

    // Damaged files: a flipped byte in a CSV, a truncated JSON, an edited value in a JSON.
    const fs::path pts = cut / "points";
    std::string csv = read_bytes(pts / "a_Mp0.005_s2.csv");
    csv[csv.size() / 2] ^= 0x01;
    write_bytes(pts / "a_Mp0.005_s2.csv", csv);
    const std::string js = read_bytes(pts / "a_Mp0_s1.json");
    write_bytes(pts / "a_Mp0_s1.json", js.substr(0, js.size() / 2));
    std::string edited = read_bytes(pts / "a_Mp0_s3.json");
    const auto p = edited.find("\"discharged_grains\": ") + 21;
    edited[p] = edited[p] == '9' ? '8' : '9';
    write_bytes(pts / "a_Mp0_s3.json", edited);
    const auto r3 = run_program(GRANDIS_CLI, common + cut.string());
    INFO("damage stderr: " << r3.err);
    CHECK(r3.status == 0);
    CHECK(r3.out.find("\"points\": 6, \"ran\": 3, \"skipped\": 3, \"rerun_damaged\": 3") != std::string::npos);
    CHECK(r3.err.find("a_Mp0.005_s2: its CSV is missing or damaged; running it again") != std::string::npos);
    CHECK(r3.err.find("a_Mp0_s1: its JSON is incomplete; running it again") != std::string::npos);
    CHECK(r3.err.find("a_Mp0_s3: its JSON does not match its check (damaged); running it again") != std::string::npos);
    CHECK(results(cut) == want);

    // A study whose scene changed runs the changed points again (stale results are not trusted).
    write_bytes(study, read_bytes(study) + "geometry b Ds=0.008 Do=0.005 seeds=1\nmasses 0\n");
    const auto r4 = run_program(GRANDIS_CLI, common + cut.string());
    CHECK(r4.out.find("\"points\": 7, \"ran\": 1, \"skipped\": 6") != std::string::npos);
    fs::remove_all(root);
}

// energy_balance=off skips the DEM's energy tally (docs/dem_runs.md, Sec. 1): the same
// trajectory, so every point's series equals the booked study's outside the three energy
// columns, which are nan; the point's JSON says which it was.
TEST_CASE("a study with energy_balance=off gives the booked study's points, its energy columns nan") {
    const fs::path root = fs::temp_directory_path() / ("grandis_study_energy_" + std::to_string(getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const std::string body = "defaults d=0.001 rho=2500 grains=" + grains + " dt=5e-6 t_max=" + t_max +
                             " sample_interval=0.002 ke_threshold=1e-9 stall_time=0.05 seeds=1,2";
    write_bytes(root / "on.study", body + "\ngeometry a Ds=0.008 Do=0.005\nmasses 0 0.005\n");
    write_bytes(root / "off.study", body + " energy_balance=off\ngeometry a Ds=0.008 Do=0.005\nmasses 0 0.005\n");
    for (const char* name : {"on", "off"}) {
        const auto r = run_program(GRANDIS_CLI, "study --file " + (root / (std::string(name) + ".study")).string() + " --jobs 1 --out " +
                                                    (root / name).string());
        INFO(name << " stderr: " << r.err);
        REQUIRE(r.status == 0);
    }
    const auto on = results(root / "on"), off = results(root / "off");
    REQUIRE(on.size() == 8);
    REQUIRE(off.size() == on.size());
    auto split = [](const std::string& line) {
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
        return cells;
    };
    std::size_t energy_cells = 0, compared_rows = 0;
    for (const auto& [name, text] : on) {
        INFO(name);
        REQUIRE(off.count(name) == 1);
        const std::string& other = off.at(name);
        if (fs::path(name).extension() == ".json") {
            CHECK(text.find("\"energy_balance\": true") != std::string::npos);
            CHECK(other.find("\"energy_balance\": false") != std::string::npos);
            continue;
        }
        std::stringstream a(text), b(other);
        std::string la, lb;
        REQUIRE(std::getline(a, la));
        REQUIRE(std::getline(b, lb));
        CHECK(la == lb);
        const auto header = split(la);
        while (std::getline(a, la)) {
            REQUIRE(std::getline(b, lb));
            const auto ca = split(la), cb = split(lb);
            REQUIRE(ca.size() == header.size());
            REQUIRE(cb.size() == header.size());
            ++compared_rows;
            for (std::size_t k = 0; k < header.size(); ++k) {
                INFO(header[k] << " at " << ca[0]);
                if (header[k] == "W_d_W" || header[k] == "dE_el_dt_W" || header[k] == "E_el_J") {
                    CHECK(cb[k] == "nan");
                    CHECK(ca[k] != "nan");
                    ++energy_cells;
                } else {
                    CHECK(ca[k] == cb[k]);
                }
            }
        }
        CHECK(!std::getline(b, lb));
    }
    CHECK(compared_rows >= 4 * 5);
    CHECK(energy_cells == 3 * compared_rows);
    fs::remove_all(root);
}

TEST_CASE("a study resumed in pieces has an ETA from its first progress line: points finished earlier give the rate") {
    // A third piston on a verified column: no task of this run of the program has finished
    // while it runs, so only the two points of the earlier run can give the rate.
    const fs::path root = fs::temp_directory_path() / ("grandis_study_eta_" + std::to_string(getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const fs::path f = root / "eta.study", out = root / "out";
#ifdef GRANDIS_SANITIZE_BUILD
    const std::string g = "100", t = "0.1";
#else
    const std::string g = "200", t = "0.3";
#endif
    auto study = [&](const std::string& masses) {
        write_bytes(f, "defaults d=0.001 rho=2500 dt=5e-6 sample_interval=0.002 ke_threshold=1e-9 stall_time=0.05 seeds=1\n"
                       "geometry c Ds=0.008 Do=0.005 grains=" + g + " t_max=" + t + "\nmasses " + masses + "\n");
        return run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + out.string() + " --jobs 1 --progress-every 0.01");
    };
    const auto first = study("0 0.005");
    INFO("first stderr: " << first.err);
    REQUIRE(first.status == 0);
    const auto again = study("0 0.005 0.01");
    INFO("second stderr: " << again.err);
    REQUIRE(again.status == 0);
    CHECK(again.err.find("3/3 points finished (2 earlier)") != std::string::npos);
    std::size_t while_running = 0;
    std::istringstream lines(again.err);
    for (std::string line; std::getline(lines, line);) {
        if (line.find(" running, ") == std::string::npos) continue;
        CHECK(line.find("ETA ?") == std::string::npos);
        if (line.find(" 1 running, ") != std::string::npos) ++while_running;
    }
    CHECK(while_running >= 1); // lines printed while the point ran (~1 s; a line every 0.2 s)
    fs::remove_all(root);
}

TEST_CASE("a bad study file is refused naming the line, the field, the value and the valid range") {
    const fs::path root = fs::temp_directory_path() / ("grandis_study_bad_" + std::to_string(getpid()));
    fs::create_directories(root);
    const fs::path f = root / "bad.study";
    const std::string head = "defaults grains=40 t_max=0.01\n";
    auto refused = [&](const std::string& body, const std::string& message) {
        write_bytes(f, head + body);
        const auto r = run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + (root / "out").string());
        INFO(body << "-> " << r.err);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(message) != std::string::npos);
    };
    const std::string at2 = "grandis study: " + f.string() + ":2: ", at3 = "grandis study: " + f.string() + ":3: ";
    refused("geometry a Ds=-0.01\nmasses 0\n", at2 + "field Ds = -0.01 is invalid: valid range is (0, inf) m");
    refused("geometry a Ds=abc\nmasses 0\n", at2 + "field Ds = 'abc' is not a finite number");
    refused("geometry a grains=2.5\nmasses 0\n", at2 + "field grains = 2.5 is invalid: valid range is integers in [1, 5e7]");
    refused("geometry a Ds=0.008 Do=0.005\nmasses 0 -1\n", at3 + "field masses = -1 is invalid: valid range is [0, inf) kg");
    refused("geometry a Ds=0.008 Do=0.005\npressures 1e3 1000\n", at3 + "pressures 1000: the piston mass 0.0051239 kg of geometry 'a' is already listed on line 3");
    refused("geometry a Ds=0.008 Do=0.005 seeds=1,x\nmasses 0\n", at2 + "field seeds: 'x' in '1,x' is not a non-negative integer");
    refused("geometry a Ds=0.008 Do=0.005 colour=red\nmasses 0\n", at2 + "unknown field 'colour'");
    refused("geometry a Ds=0.008 Do=0.005 energy_balance=1\nmasses 0\n", at2 + "field energy_balance = '1' is invalid: valid values are on, off");
    refused("masses 0\n", at2 + "'masses' before the first 'geometry' line");
    refused("geometry a Ds=0.008 Do=0.005\nmasses 0\ngeometry a\n", "grandis study: " + f.string() + ":4: geometry name 'a' is already used on line 2");
    refused("geometry a Ds=0.008 Do=0.005\n", at2 + "geometry 'a' has no 'pressures' or 'masses' line");
    refused("piston 1\n", at2 + "unknown keyword 'piston'");
    // a field twice on one line (the last would win unseen); a geometry may override the defaults'
    refused("geometry a Ds=0.008 Do=0.005 Ds=0.01\nmasses 0\n", at2 + "field Ds is given twice on this line (Ds=0.01 again)");
    refused("defaults seeds=1 seeds=2\ngeometry a Ds=0.008 Do=0.005\nmasses 0\n", at2 + "field seeds is given twice on this line");
    // seeds: grandis dem --seed's range, [0, 2^64 - 1]
    refused("geometry a Ds=0.008 Do=0.005 seeds=18446744073709551616\nmasses 0\n",
            at2 + "field seeds: '18446744073709551616' in '18446744073709551616' is not a non-negative integer: valid range is [0, 2^64 - 1]");
    refused("geometry a Ds=0.008 Do=0.005 seeds=-1\nmasses 0\n", at2 + "field seeds: '-1' in '-1' is not a non-negative integer");
    {
        // a 200 kB token is echoed cut to 60 characters
        const std::string huge(200000, 'x');
        write_bytes(f, head + "geometry a Ds=0.008 Do=0.005 " + huge + "=1\nmasses 0\n");
        const auto r = run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + (root / "out").string());
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(at2 + "unknown field '" + std::string(57, 'x') + "...'") != std::string::npos);
        CHECK(r.err.size() < 1000);
        write_bytes(f, head + "geometry a Ds=" + huge + "\nmasses 0\n");
        const auto n = run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + (root / "out").string());
        CHECK(n.status == 2);
        CHECK(n.err.find(at2 + "field Ds = '" + std::string(57, 'x') + "...' is not a finite number") != std::string::npos);
        CHECK(n.err.size() < 1000);
    }
    // Checked by the kernel, placed on the study file's line: a restitution beyond 1, a
    // piston the grains cannot carry (on its masses line).
    refused("geometry a Ds=0.008 Do=0.005 e=1.5\nmasses 0\n", at2 + "geometry 'a', piston mass 0 kg: e = 1.5 is invalid: valid range is");
    refused("geometry a Ds=0.008 Do=0.005\nmasses 0\nmasses 50\n",
            "grandis study: " + f.string() + ":4: geometry 'a', piston mass 50 kg: piston mass (from pressures/masses) = 50 is invalid: valid range is [0, ");
    const auto r = run_program(GRANDIS_CLI, "study --file " + (root / "none.study").string() + " --out " + (root / "out").string());
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find("cannot read the study file") != std::string::npos);
    fs::remove_all(root);
}

TEST_CASE("--plan creates and removes nothing: no folder, no lock, a damaged point left as it is") {
    const fs::path root = fs::temp_directory_path() / ("grandis_study_plan_" + std::to_string(getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const fs::path f = write_study(root), out = root / "out";
    const auto r = run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + out.string() + " --plan");
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.out.find("6 points, 0 finished, 6 to run") != std::string::npos);
    CHECK(!fs::exists(out));
    // a folder with a damaged point: listed to run again, its files and the folder untouched
    fs::create_directories(out / "points");
    write_bytes(out / "points" / "a_Mp0_s1.json", "{\"id\": \"a_Mp0_s1\", \"check\": \"0000000000000000\"}\n");
    write_bytes(out / "points" / "a_Mp0_s1.csv", "t_s\n");
    const auto d = run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + out.string() + " --plan");
    REQUIRE(d.status == 0);
    CHECK(d.out.find("a_Mp0_s1 to run (again: its JSON does not match its check (damaged))") != std::string::npos);
    CHECK(fs::exists(out / "points" / "a_Mp0_s1.json"));
    CHECK(fs::exists(out / "points" / "a_Mp0_s1.csv"));
    CHECK(!fs::exists(out / ".lock"));
    std::size_t entries = 0;
    for ([[maybe_unused]] const auto& e : fs::recursive_directory_iterator(out)) ++entries;
    CHECK(entries == 3);  // points/ and its two files
    fs::remove_all(root);
}

TEST_CASE("a study's seeds take grandis dem's range: 2^64 - 1 runs and is written as it is") {
    const fs::path root = fs::temp_directory_path() / ("grandis_study_seed_" + std::to_string(getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const fs::path f = root / "seed.study", out = root / "out";
    write_bytes(f, "defaults d=0.001 rho=2500 grains=" + grains + " dt=5e-6 t_max=0.01 sample_interval=0.002 "
                   "ke_threshold=1e-9 stall_time=0.05 seeds=18446744073709551615,2147483648\n"
                   "geometry a Ds=0.008 Do=0.005\nmasses 0\n");
    const auto r = run_program(GRANDIS_CLI, "study --file " + f.string() + " --out " + out.string() + " --jobs 2");
    INFO(r.err);
    REQUIRE(r.status == 0);
    const std::string big = read_bytes(out / "points" / "a_Mp0_s18446744073709551615.json");
    CHECK(big.find("\"seed\": 18446744073709551615,") != std::string::npos);
    CHECK(read_bytes(out / "points" / "a_Mp0_s2147483648.json").find("\"seed\": 2147483648,") != std::string::npos);
    // grandis dem takes the same seeds (its flag is refused beyond 2^64 - 1)
    const auto bad = run_program(GRANDIS_CLI, "dem --seed 18446744073709551616");
    CHECK(bad.status == 2);
    CHECK(bad.err.find("--seed") != std::string::npos);
    CHECK(bad.err.find("[0, 2^64 - 1]") != std::string::npos);
    fs::remove_all(root);
}

// The committed study: every file in benchmarks/study parses, and every point it lists
// whose files are committed (benchmarks/study/results/points, or stiffness/points for the
// stiffness check) is intact and of the file's scene: `--plan` calls it finished. A study
// file whose scene drifted from the committed results (a changed dt, grain count or
// material) would list that point "to run" and fail here. The plan runs on a copy, so a
// study running in the committed folder does not matter.
TEST_CASE("the committed study files parse, and the committed points are finished points of their scenes") {
    const fs::path source = GRANDIS_SOURCE_DIR, studies = source / "benchmarks" / "study";
    const fs::path root = fs::temp_directory_path() / ("grandis_study_committed_" + std::to_string(getpid()));
    fs::remove_all(root);
    int files = 0, committed_listed = 0;
    std::map<std::string, bool> listed; // committed point -> listed by some file
    for (const auto& e : fs::directory_iterator(studies)) {
        if (e.path().extension() != ".study") continue;
        ++files;
        // a study file's points: its own folder where it has one (paper_material, paper_silo),
        // stiffness_check's in stiffness/, the figure files' in results/
        const std::string stem = e.path().stem().string();
        const fs::path own = studies / stem / "points";
        const fs::path committed = fs::is_directory(own)                ? own
                                   : stem == "stiffness_check"           ? studies / "stiffness" / "points"
                                                                         : studies / "results" / "points";
        const fs::path out = root / e.path().stem();
        fs::create_directories(out / "points");
        for (const auto& p : fs::directory_iterator(committed)) {
            fs::copy_file(p.path(), out / "points" / p.path().filename());
            if (p.path().extension() == ".json") listed.emplace((committed / p.path().stem()).string(), false);
        }
        const auto r = run_program(GRANDIS_CLI, "study --file " + e.path().string() + " --out " + out.string() + " --plan");
        INFO(e.path().filename().string() << ": " << r.err);
        REQUIRE(r.status == 0);
        std::istringstream lines(r.out);
        std::string id, state;
        int points = 0;
        for (std::string line; std::getline(lines, line);) {
            const auto sp = line.find(' ');
            if (sp == std::string::npos || line.find(" points, ") != std::string::npos) continue;
            id = line.substr(0, sp);
            state = line.substr(sp + 1);
            ++points;
            if (fs::exists(committed / (id + ".json"))) {
                INFO(id);
                CHECK(state == "finished");
                listed[(committed / id).string()] = true;
                ++committed_listed;
            }
        }
        CHECK(points > 0);
    }
    CHECK(files >= 8);
    CHECK(committed_listed > 0);
    for (const auto& [id, seen] : listed) {
        INFO(id << " is committed but no study file lists it");
        CHECK(seen);
    }
    fs::remove_all(root);
}
