#pragma once
// Whole files as bytes, for the tests that compare a run's files or damage them on purpose,
// and what those comparisons leave aside.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>

#include <unistd.h>

namespace grandis_test {

/// An empty folder path of the system's temporary folder, "grandis_PREFIX_TAG_PID" (removed
/// if it was there; not created).
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& tag) {
    const auto d = std::filesystem::temp_directory_path() / ("grandis_" + prefix + "_" + tag + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    return d;
}

/// The file's bytes; empty where it cannot be read.
inline std::string read_bytes(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// Replaces the file's content with `bytes`.
inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// The names of the files in a folder.
inline std::set<std::string> file_names(const std::filesystem::path& dir) {
    std::set<std::string> n;
    for (const auto& e : std::filesystem::directory_iterator(dir)) n.insert(e.path().filename().string());
    return n;
}

/// A grandis dem summary without its measured speed (the wall time differs between runs).
inline std::string without_speed(const std::string& json) {
    return std::regex_replace(json, std::regex("\"particle_steps_per_second\": [^,]*, "), "");
}

}  // namespace grandis_test
