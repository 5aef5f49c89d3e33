#pragma once
// What the example and benchmark programs share beyond the grandis program's flag parser
// (grandis/cli.hpp): the --out folder every program that writes files takes, and a flag
// holding a comma-separated list of numbers. Errors are cli::usage_error naming the flag,
// so cli::guarded turns them into one line on stderr and exit status 2.

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "grandis/cli.hpp"

namespace grandis::cli {

/// The folder given to --out (default: the current directory): created with its parents
/// if missing, then checked by writing and removing a probe file in it.
inline std::filesystem::path prepare_output_folder(const std::string& dir) {
    if (dir.empty()) throw usage_error("flag --out: empty folder name");
    const std::filesystem::path path(dir);
    std::error_code ec;
    std::filesystem::create_directories(path, ec);
    if (ec || !std::filesystem::is_directory(path))
        throw usage_error("flag --out: cannot create the folder '" + dir + "'" + (ec ? " (" + ec.message() + ")" : ""));
    const auto probe = path / ".grandis-write-probe";
    {
        std::ofstream f(probe);
        if (!(f << "probe\n") || !(f.flush()))
            throw usage_error("flag --out: cannot write into the folder '" + dir + "'");
    }
    std::filesystem::remove(probe, ec);
    return path;
}

/// The comma-separated finite numbers of a list flag, e.g. `--piston-masses 0,1,2.5`.
inline std::vector<double> parse_number_list(const std::string& flag, const std::string& text) {
    std::vector<double> values;
    std::size_t begin = 0;
    for (;;) {
        const std::size_t end = std::min(text.find(',', begin), text.size());
        const std::string item = text.substr(begin, end - begin);
        double v = 0;
        const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
        if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() || !std::isfinite(v))
            throw usage_error("flag --" + flag + ": '" + item + "' in '" + text + "' is not a finite number: valid range is a comma-separated list of finite numbers");
        values.push_back(v);
        if (end == text.size()) break;
        begin = end + 1;
    }
    return values;
}

}  // namespace grandis::cli
