// `grandis dem` stopped by a signal and restarted writes the files of an uninterrupted
// run, byte for byte: SIGTERM and SIGINT end the run after the current step with a
// checkpoint (exit status 128 + signal, nothing on stdout, a message on stderr);
// SIGKILL leaves the last periodic checkpoint intact (written to a temporary file and
// renamed), and the restart cuts the CSV files back to that checkpoint's rows.
//
// Scene: 200 grains, D_s = 8 mm, D_o = 5 mm, discharge limited to 0.25 s, a checkpoint
// every 0.02 s of simulated time. Each signal comes after a seeded random number (1 to
// 3) of checkpoint writes plus a seeded random delay of 0 to 40 ms, so it lands in
// settling, static measurement or discharge.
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
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "run_program.hpp"
#include "files.hpp"

namespace {

using grandis_test::read_bytes;

namespace fs = std::filesystem;

const std::vector<std::string> scene = {"dem",         "--grains", "200",    "--Ds",     "0.008",
                                        "--Do",        "0.005",    "--t-max", "0.25",    "--sample-interval",
                                        "0.005",       "--checkpoint-every", "0.02", "--json"};

// Starts the program with stdout and stderr into files of `dir`.
pid_t spawn(const std::vector<std::string>& args, const fs::path& dir, const std::string& tag) {
    const std::string out = (dir / (tag + ".out")).string(), err = (dir / (tag + ".err")).string();
    std::fflush(stdout); // the child must not write the parent's buffered output again
    std::fflush(stderr);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        if (!freopen(out.c_str(), "w", stdout) || !freopen(err.c_str(), "w", stderr)) _exit(99);
        std::vector<char*> argv;
        std::string program = GRANDIS_CLI;
        argv.push_back(program.data());
        std::vector<std::string> copy = args;
        for (auto& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
        execv(program.c_str(), argv.data());
        _exit(98);
    }
    return pid;
}

int wait_for(pid_t pid) {
    int st = 0;
    REQUIRE(waitpid(pid, &st, 0) == pid);
    if (WIFEXITED(st)) return WEXITSTATUS(st);
    return WIFSIGNALED(st) ? -WTERMSIG(st) : -1000;
}

// The inode of the checkpoint (each atomic write renames a new file over it), or 0.
ino_t checkpoint_inode(const fs::path& dir) {
    struct stat st {};
    return stat((dir / "checkpoint.bin").c_str(), &st) == 0 ? st.st_ino : 0;
}

// Runs the program (stdout, stderr into `logs`) and stops it with `signo` after `writes`
// checkpoint writes into `dir` and `delay`; returns the exit status (negative: killed by
// that signal).
int run_and_stop(const std::vector<std::string>& args, const fs::path& logs, const fs::path& dir, const std::string& tag,
                 int signo, int writes, std::chrono::milliseconds delay) {
    const pid_t pid = spawn(args, logs, tag);
    ino_t last = checkpoint_inode(dir);
    int seen = 0;
    const auto start = std::chrono::steady_clock::now();
    while (seen < writes) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const ino_t now = checkpoint_inode(dir);
        if (now != 0 && now != last) { ++seen; last = now; }
        int st = 0;
        if (waitpid(pid, &st, WNOHANG) == pid) FAIL("the run ended before it was stopped (" << tag << ")");
        if (std::chrono::steady_clock::now() - start > std::chrono::seconds(120)) {
            kill(pid, SIGKILL);
            FAIL("no checkpoint was written within 120 s (" << tag << ")");
        }
    }
    std::this_thread::sleep_for(delay);
    kill(pid, signo);
    return wait_for(pid);
}

} // namespace

TEST_CASE("a run stopped by SIGTERM, SIGINT and SIGKILL and restarted writes the uninterrupted run's files") {
    const fs::path root = fs::temp_directory_path() / ("grandis_interrupt_" + std::to_string(getpid()));
    fs::remove_all(root);
    const fs::path ref = root / "ref", cut = root / "cut";
    fs::create_directories(ref);
    fs::create_directories(cut);
    std::vector<std::string> ref_args = scene, cut_args = scene;
    ref_args.insert(ref_args.end(), {"--out", ref.string()});
    cut_args.insert(cut_args.end(), {"--out", cut.string()});
    REQUIRE(wait_for(spawn(ref_args, root, "ref")) == 0);

    std::vector<std::string> restart_args = cut_args;
    restart_args.insert(restart_args.end(), {"--restart", (cut / "checkpoint.bin").string()});
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> writes(1, 3), delay_ms(0, 40);
    int k = 0;
    for (const int signo : {SIGTERM, SIGINT, SIGKILL}) {
        const auto& args = k == 0 ? cut_args : restart_args;
        const std::string tag = "stop" + std::to_string(k++);
        const int w = writes(rng);
        const int status = run_and_stop(args, root, cut, tag, signo, w, std::chrono::milliseconds(delay_ms(rng)));
        INFO(tag << " signal " << signo << " after " << w << " checkpoint writes: " << read_bytes(root / (tag + ".err")));
        if (signo == SIGKILL) {
            CHECK(status == -SIGKILL);
        } else {
            CHECK(status == 128 + signo);
            CHECK(read_bytes(root / (tag + ".out")).empty());
            CHECK(read_bytes(root / (tag + ".err")).find("--restart " + (cut / "checkpoint.bin").string()) !=
                  std::string::npos);
        }
    }
    REQUIRE(wait_for(spawn(restart_args, root, "final")) == 0);
    for (const char* file : {"series.csv", "wall_profile.csv", "discharged.csv"}) {
        const std::string a = read_bytes(ref / file), b = read_bytes(cut / file);
        INFO(std::string(file) << ": " << a.size() << " bytes uninterrupted, " << b.size() << " after the stops");
        CHECK(a.size() > 100);
        CHECK(a == b);
    }
    // The summary too, but for the measured speed (wall-clock time).
    auto without_speed = [](std::string json) {
        const auto p = json.find("\"particle_steps_per_second\"");
        if (p != std::string::npos) json.erase(p, json.find(',', p) - p);
        return json;
    };
    const std::string summary = without_speed(read_bytes(root / "ref.out"));
    CHECK(summary.find("\"outcome\": \"t_max\"") != std::string::npos);
    CHECK(summary == without_speed(read_bytes(root / "final.out")));
    fs::remove_all(root);
}

TEST_CASE("grandis dem refuses a bad --restart with exit status 2, naming the flag") {
    const fs::path root = fs::temp_directory_path() / ("grandis_restart_cli_" + std::to_string(getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const std::string flags = " --grains 60 --Ds 0.008 --Do 0.005 --t-max 0.01 --checkpoint-every 0.05 --out " + root.string();
    const std::string ckpt = (root / "checkpoint.bin").string();
    REQUIRE(grandis_test::run_program(GRANDIS_CLI, "dem" + flags).status == 0);
    REQUIRE(fs::exists(ckpt));
    auto refused = [&](const std::string& args, const std::string& message) {
        const auto r = grandis_test::run_program(GRANDIS_CLI, args);
        INFO(args << " -> " << r.err);
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(message) != std::string::npos);
    };
    refused("dem" + flags + " --restart ''", "flag --restart: no checkpoint file name given");
    refused("dem" + flags + " --restart " + (root / "none.bin").string(), "flag --restart: checkpoint " + (root / "none.bin").string() + ": no such file");
    {
        std::ofstream f(root / "short.bin", std::ios::binary);
        f << read_bytes(ckpt).substr(0, 100);
    }
    refused("dem" + flags + " --restart " + (root / "short.bin").string(), "flag --restart: checkpoint " + (root / "short.bin").string() + ": truncated");
    refused("dem --grains 61 --Ds 0.008 --Do 0.005 --restart " + ckpt,
            "--grains = 61 differs from the run given to --restart: 60, the value saved in checkpoint " + ckpt);
    refused("dem --grains 60 --Ds 0.008 --Do 0.004 --restart " + ckpt, "--Do = 0.004 differs from the run given to --restart: 0.005");
    refused("dem" + flags + " --dt 4e-6 --restart " + ckpt, "--dt = 4e-06 differs from the run given to --restart");
    fs::remove_all(root);
}
