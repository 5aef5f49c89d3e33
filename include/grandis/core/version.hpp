#pragma once
// The version of grandis. The top-level CMakeLists.txt reads these three macros and
// uses them as the CMake project version, so the header and the package version
// (find_package(grandis 0.1), grandis.pc, `grandis --version`) cannot disagree.

/// Major version: incremented on incompatible API changes.
#define GRANDIS_VERSION_MAJOR 0
/// Minor version: incremented on compatible additions.
#define GRANDIS_VERSION_MINOR 2
/// Patch version: incremented on fixes.
#define GRANDIS_VERSION_PATCH 0

/// Helper of GRANDIS_VERSION_STRING: two-step stringification.
#define GRANDIS_VERSION_STRINGIFY_(x) #x
/// Helper of GRANDIS_VERSION_STRING: expands its argument before stringifying it.
#define GRANDIS_VERSION_STRINGIFY(x) GRANDIS_VERSION_STRINGIFY_(x)
/// The version as a string literal, "MAJOR.MINOR.PATCH".
#define GRANDIS_VERSION_STRING                                                            \
    GRANDIS_VERSION_STRINGIFY(GRANDIS_VERSION_MAJOR) "." GRANDIS_VERSION_STRINGIFY(          \
        GRANDIS_VERSION_MINOR) "." GRANDIS_VERSION_STRINGIFY(GRANDIS_VERSION_PATCH)

namespace grandis {

/// The version of the headers in use, as numbers (the macros' values).
struct version_info {
    int major;  ///< GRANDIS_VERSION_MAJOR
    int minor;  ///< GRANDIS_VERSION_MINOR
    int patch;  ///< GRANDIS_VERSION_PATCH
};

/// The version of the headers in use.
inline constexpr version_info version{GRANDIS_VERSION_MAJOR, GRANDIS_VERSION_MINOR, GRANDIS_VERSION_PATCH};

}  // namespace grandis
