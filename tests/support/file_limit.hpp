#pragma once
// A full disk, for the tests of what a program does when its files cannot be written:
// the program runs with every file it writes limited to a number of bytes
// (RLIMIT_FSIZE, with SIGXFSZ ignored), so that a write beyond the limit fails with
// EFBIG as a write to a full disk fails with ENOSPC (the part up to the limit is
// written, the rest is not). Running the program again without the limit is the disk
// freed. Needs no privileges (a tmpfs of a fixed size would need root).
#include <doctest/doctest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "run_program.hpp"

namespace grandis_test {

/// Runs `program args` (through /bin/sh, so `args` may hold redirections and the program
/// environment assignments) with each file it writes limited to `max_bytes`; stdout and
/// stderr captured (they are files too: keep them under the limit).
inline program_result run_with_file_limit(const std::string& program, const std::string& args, std::uint64_t max_bytes) {
    char out_name[] = "/tmp/grandis-limit-out-XXXXXX";
    char err_name[] = "/tmp/grandis-limit-err-XXXXXX";
    const int fo = mkstemp(out_name), fe = mkstemp(err_name);
    REQUIRE(fo >= 0);
    REQUIRE(fe >= 0);
    close(fo);
    close(fe);
    const std::string cmd = program + " " + args + " >" + out_name + " 2>" + err_name;
    std::fflush(stdout); // the child must not write the parent's buffered output again
    std::fflush(stderr);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const rlimit limit{static_cast<rlim_t>(max_bytes), static_cast<rlim_t>(max_bytes)};
        if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(97);
        std::signal(SIGXFSZ, SIG_IGN); // inherited across exec: writes fail with EFBIG instead
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(98);
    }
    int st = 0;
    REQUIRE(waitpid(pid, &st, 0) == pid);
    program_result r{};
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    auto slurp = [](const char* name) {
        std::ifstream f(name);
        std::stringstream ss;
        ss << f.rdbuf();
        return ss.str();
    };
    r.out = slurp(out_name);
    r.err = slurp(err_name);
    std::remove(out_name);
    std::remove(err_name);
    return r;
}

}  // namespace grandis_test
