// The version macros of <grandis/core/version.hpp> against the CMake project version
// (passed in as GRANDIS_CMAKE_VERSION), and `grandis --version` against both.
#include <doctest/doctest.h>

#include "run_program.hpp"

#include <string>

#include <grandis/grandis.hpp>

TEST_CASE("GRANDIS_VERSION_MAJOR/MINOR/PATCH equal the CMake project version") {
    const std::string cmake_version = GRANDIS_CMAKE_VERSION;
    const std::string from_macros = std::to_string(GRANDIS_VERSION_MAJOR) + "." +
                                    std::to_string(GRANDIS_VERSION_MINOR) + "." +
                                    std::to_string(GRANDIS_VERSION_PATCH);
    CHECK(from_macros == cmake_version);
    CHECK(std::string(GRANDIS_VERSION_STRING) == cmake_version);
    static_assert(grandis::version.major == GRANDIS_VERSION_MAJOR && grandis::version.minor == GRANDIS_VERSION_MINOR &&
                  grandis::version.patch == GRANDIS_VERSION_PATCH);
}

TEST_CASE("grandis --version prints 'grandis MAJOR.MINOR.PATCH' on stdout and exits 0") {
    const auto r = grandis_test::run_program(GRANDIS_CLI, "--version");
    CHECK(r.status == 0);
    CHECK(r.out == std::string("grandis ") + GRANDIS_CMAKE_VERSION + "\n");
    CHECK(r.err.empty());
    // and --help mentions it
    const auto h = grandis_test::run_program(GRANDIS_CLI, "--help");
    CHECK(h.status == 0);
    CHECK(h.out.find("--version") != std::string::npos);
}
