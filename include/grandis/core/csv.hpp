#pragma once
// The CSV tables grandis writes (docs/dem_runs.md, docs/guide.md: a header line of column names,
// then one row per line, cells separated by ',', no quoting), read back by one reader: the
// grandis program's subcommands (fit, report, fields, plot, study) and the Python module
// read series.csv and a study point's CSV through it. It splits the text and keeps each
// row's line number; what a row must hold (its cell count, its numbers) is the caller's to
// check, so that each can name the file, the line and the column in its own terms.

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/files.hpp>

namespace grandis {

/// A CSV text split into its header and rows.
struct csv_table {
    std::vector<std::string> header;             ///< the column names
    std::vector<std::vector<std::string>> rows;  ///< the cells of each row, as written
    std::vector<std::size_t> lines;              ///< each row's line in the text (1 = the first line)

    /// The index of the column `name`, or nothing.
    [[nodiscard]] std::optional<std::size_t> column(std::string_view name) const {
        for (std::size_t k = 0; k < header.size(); ++k)
            if (header[k] == name) return k;
        return std::nullopt;
    }
    /// Whether the table has the column `name`.
    [[nodiscard]] bool has(std::string_view name) const { return column(name).has_value(); }
};

/// How csv_split reads a text.
struct csv_format {
    /// Lines starting with '#' are comments (before the header too); off: such a line is a row.
    bool comments{false};
};

/// The cells of one line: split at every ',' (a trailing ',' gives an empty last cell).
[[nodiscard]] inline std::vector<std::string> csv_cells(std::string_view line) {
    std::vector<std::string> out;
    std::size_t b = 0;
    for (;;) {
        const std::size_t e = std::min(line.find(',', b), line.size());
        out.emplace_back(line.substr(b, e - b));
        if (e == line.size()) return out;
        b = e + 1;
    }
}

/// Splits a CSV text: the first line (that is not a comment) is the header, every later
/// non-empty line a row; a carriage return before a line's end is dropped. A text without a header
/// line gives an empty header.
[[nodiscard]] inline csv_table csv_split(std::string_view text, csv_format format = {}) {
    csv_table t;
    std::size_t pos = 0, line = 0;
    bool have_header = false;
    while (pos < text.size()) {
        const std::size_t end = std::min(text.find('\n', pos), text.size());
        std::string_view l = text.substr(pos, end - pos);
        pos = end + 1;
        ++line;
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        if (format.comments && !l.empty() && l.front() == '#') continue;
        if (!have_header) {
            t.header = csv_cells(l);
            have_header = true;
            continue;
        }
        if (l.empty()) continue;
        t.rows.push_back(csv_cells(l));
        t.lines.push_back(line);
    }
    return t;
}

/// The file at `path` split as csv_split does; io_error naming it if it cannot be read.
[[nodiscard]] inline csv_table csv_read(const std::string& path, csv_format format = {}) {
    errno = 0;
    std::ifstream f(path, std::ios::binary);
    if (!f) throw io_error("cannot read " + path + ": " + io_reason(errno), path);
    const std::string text{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
    return csv_split(text, format);
}

/// The number a cell holds: the whole cell a decimal or scientific number (std::from_chars,
/// so no leading '+' or spaces), finite unless `allow_nan` (then "nan" and "inf" too);
/// nothing for an empty cell, text or a number out of range.
[[nodiscard]] inline std::optional<double> csv_number(std::string_view cell, bool allow_nan = false) {
    double v = 0;
    const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size()) return std::nullopt;
    if (!allow_nan && !std::isfinite(v)) return std::nullopt;
    return v;
}

} // namespace grandis
