#pragma once
// Whole files as bytes, for the tests that compare a run's files or damage them on purpose.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace grandis_test {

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

}  // namespace grandis_test
