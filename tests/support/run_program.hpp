#pragma once
// Runs the grandis program with arguments and captures stdout, stderr and the exit
// status, for the CLI contract tests (a test defines GRANDIS_CLI, the program's path).
#include <doctest/doctest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace grandis_test {

struct program_result {
    int status;       ///< exit status; -1 if the program did not exit normally
    std::string out;  ///< stdout
    std::string err;  ///< stderr
};

inline program_result run_program(const std::string& program, const std::string& args) {
    char tmpl[] = "/tmp/grandis-cli-XXXXXX";
    const int fd = mkstemp(tmpl);
    REQUIRE(fd >= 0);
    close(fd);
    const std::string cmd = program + " " + args + " 2>" + tmpl;
    FILE* p = popen(cmd.c_str(), "r");
    REQUIRE(p != nullptr);
    program_result r{};
    char buf[4096];
    std::size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::ifstream e(tmpl);
    std::stringstream ss;
    ss << e.rdbuf();
    r.err = ss.str();
    std::remove(tmpl);
    return r;
}

/// The number after "key": in a flat JSON object (keys are unique in grandis' output).
inline double json_number(const std::string& json, const std::string& key) {
    const std::string pattern = "\"" + key + "\": ";
    const auto pos = json.find(pattern);
    if (pos == std::string::npos) FAIL("no key " << key << " in " << json);
    return std::strtod(json.c_str() + pos + pattern.size(), nullptr);
}

}  // namespace grandis_test
