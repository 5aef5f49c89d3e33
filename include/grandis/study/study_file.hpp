#pragma once
// The study file (docs/validation.md, "Study files"): plain text, one statement a line,
// `#` starts a comment; `defaults key=value ...`, `geometry NAME key=value ...`,
// `pressures P ...` (Pa) and `masses M ...` (kg). parse_study_file reads it into the
// geometries of the study, each with its scene (a dem::silo_config without piston), its
// seeds and its piston masses; every error is a study_file_error naming the file, the
// line, the field, its value and the valid range.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <grandis/dem/silo.hpp>
#include <grandis/study/json.hpp>

namespace grandis::study {

/// A study file that cannot be read or holds bad input: what() is "FILE:LINE: what is
/// wrong", naming the field, its value and the valid range where a field is wrong.
class study_file_error : public std::invalid_argument {
public:
    /// The file, the line (0: the whole file), the field (or empty), the message, and whether the file could not be read.
    study_file_error(std::string file, int line, std::string field, const std::string& message, bool unreadable = false)
        : std::invalid_argument(message), file_(std::move(file)), field_(std::move(field)), line_(line), unreadable_(unreadable) {}
    /// The study file.
    [[nodiscard]] const std::string& file() const noexcept { return file_; }
    /// The line (1 = the first); 0 for the file as a whole.
    [[nodiscard]] int line() const noexcept { return line_; }
    /// The field whose value is out of its range ("Ds", "grains", ...), or empty.
    [[nodiscard]] const std::string& field() const noexcept { return field_; }
    /// The file could not be opened (what() is "cannot read the study file 'FILE'").
    [[nodiscard]] bool unreadable() const noexcept { return unreadable_; }

private:
    std::string file_, field_;
    int line_;
    bool unreadable_;
};

/// One geometry of a study file: its scene, seeds and piston masses.
struct geometry_spec {
    std::string name;                  ///< letters, digits, '_', '-', '.'
    int line{0};                       ///< of the geometry line
    dem::silo_config cfg;              ///< the scene without piston
    std::vector<std::uint64_t> seeds;  ///< fill seeds, one column each
    std::vector<double> masses;        ///< kg
    std::vector<double> pressures;     ///< Pa as given (NaN: given as a mass)
    std::vector<int> mass_lines;       ///< the line of each mass
    int seeds_line{0};                 ///< the line that set the seeds (0: the defaults')
};

/// The shortest text that reads back to the same double (std::to_chars).
inline std::string shortest(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

/// A token of the study file as an error message echoes it: at most 60 characters.
inline std::string shown(const std::string& token) { return token.size() <= 60 ? token : token.substr(0, 57) + "..."; }

/// A piston mass in a point id and in messages: 6 significant digits.
inline std::string label(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

namespace detail {

// Reads a study file line by line (parse_study_file).
class study_parser {
public:
    explicit study_parser(std::string file) : file_(std::move(file)) {}

    std::vector<geometry_spec> parse() {
        std::ifstream in(file_);
        if (!in) throw study_file_error(file_, 0, "", "cannot read the study file '" + file_ + "'", true);
        std::string raw;
        geometry_spec defaults;
        defaults.cfg.progress = false;
        defaults.seeds = {1, 2, 3};
        std::vector<geometry_spec> out;
        while (std::getline(in, raw)) {
            ++line_;
            if (const auto hash = raw.find('#'); hash != std::string::npos) raw.erase(hash);
            std::istringstream ws(raw);
            std::vector<std::string> tok;
            for (std::string t; ws >> t;) tok.push_back(t);
            if (tok.empty()) continue;
            const std::string& kw = tok[0];
            line_keys_.clear();
            if (kw == "defaults") {
                for (std::size_t k = 1; k < tok.size(); ++k) field(defaults, tok[k]);
            } else if (kw == "geometry") {
                if (tok.size() < 2 || tok[1].find('=') != std::string::npos)
                    fail("'geometry' needs a name first (letters, digits, '_', '-', '.')");
                geometry_spec g = defaults;
                g.name = tok[1];
                g.line = line_;
                g.masses.clear();
                g.pressures.clear();
                g.mass_lines.clear();
                for (char ch : g.name)
                    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
                        fail("geometry name '" + shown(g.name) + "': only letters, digits, '_', '-', '.'");
                for (const auto& o : out)
                    if (o.name == g.name)
                        fail("geometry name '" + shown(g.name) + "' is already used on line " + std::to_string(o.line));
                for (std::size_t k = 2; k < tok.size(); ++k) field(g, tok[k]);
                out.push_back(std::move(g));
            } else if (kw == "pressures" || kw == "masses") {
                if (out.empty()) fail("'" + kw + "' before the first 'geometry' line");
                if (tok.size() < 2) fail("'" + kw + "' lists no value");
                auto& g = out.back();
                const bool p = kw == "pressures";
                for (std::size_t k = 1; k < tok.size(); ++k) {
                    const double v = number(kw, tok[k]);
                    if (!(v >= 0)) range(kw, v, p ? "[0, inf) Pa (0: free discharge)" : "[0, inf) kg (0: free discharge)");
                    const double As = std::numbers::pi / 4 * g.cfg.physics.silo.silo_diameter * g.cfg.physics.silo.silo_diameter;
                    const double m = p ? v * As / g.cfg.physics.gravity : v; // P = M_p g / A_s
                    for (std::size_t j = 0; j < g.masses.size(); ++j)
                        if (label(g.masses[j]) == label(m))
                            fail(kw + " " + shown(tok[k]) + ": the piston mass " + label(m) + " kg of geometry '" + g.name +
                                 "' is already listed on line " + std::to_string(g.mass_lines[j]));
                    g.masses.push_back(m);
                    g.pressures.push_back(p ? v : std::numeric_limits<double>::quiet_NaN());
                    g.mass_lines.push_back(line_);
                }
            } else {
                fail("unknown keyword '" + shown(kw) + "' (one of defaults, geometry, pressures, masses)");
            }
        }
        if (out.empty()) throw study_file_error(file_, 0, "", file_ + ": no 'geometry' line: the study has no point");
        for (const auto& g : out)
            if (g.masses.empty())
                throw study_file_error(file_, g.line, "", where(g.line) + "geometry '" + shown(g.name) + "' has no 'pressures' or 'masses' line");
        return out;
    }

    [[nodiscard]] std::string where(int line) const { return file_ + ":" + std::to_string(line) + ": "; }

private:
    std::string file_;
    int line_{0};
    std::vector<std::string> line_keys_;  ///< the fields given on the current line

    [[noreturn]] void fail(const std::string& what, const std::string& field = "") const {
        throw study_file_error(file_, line_, field, where(line_) + what);
    }
    [[noreturn]] void range(const std::string& key, double v, const std::string& valid) const {
        fail("field " + key + " = " + format_value(v) + " is invalid: valid range is " + valid, key);
    }

    double number(const std::string& key, const std::string& text) const {
        double v = 0;
        const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
            fail("field " + shown(key) + " = '" + shown(text) + "' is not a finite number", key);
        return v;
    }

    void field(geometry_spec& g, const std::string& tok) {
        const auto eq = tok.find('=');
        if (eq == std::string::npos || eq == 0) fail("'" + shown(tok) + "' is not key=value");
        const std::string key = tok.substr(0, eq), text = tok.substr(eq + 1);
        // a field twice on one line: which one is meant? (a geometry line may override the defaults' field)
        if (std::find(line_keys_.begin(), line_keys_.end(), key) != line_keys_.end())
            fail("field " + shown(key) + " is given twice on this line (" + shown(key) + "=" + shown(text) + " again)");
        line_keys_.push_back(key);
        auto& c = g.cfg;
        if (key == "seeds") {
            g.seeds.clear();
            std::size_t b = 0;
            for (;;) {
                const std::size_t e = std::min(text.find(',', b), text.size());
                const std::string item = text.substr(b, e - b);
                std::uint64_t s = 0;
                const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), s);
                if (item.empty() || ec != std::errc() || ptr != item.data() + item.size())
                    fail("field seeds: '" + shown(item) + "' in '" + shown(text) +
                         "' is not a non-negative integer: valid range is [0, 2^64 - 1], as grandis dem --seed");
                if (std::find(g.seeds.begin(), g.seeds.end(), s) != g.seeds.end())
                    fail("field seeds: seed " + shown(item) + " is listed twice");
                g.seeds.push_back(s);
                if (e == text.size()) break;
                b = e + 1;
            }
            g.seeds_line = line_;
            return;
        }
        if (key == "energy_balance") { // the trajectory is the same either way: not part of the scene key
            if (text == "on") g.cfg.energy_balance = true;
            else if (text == "off") g.cfg.energy_balance = false;
            else fail("field energy_balance = '" + shown(text) + "' is invalid: valid values are on, off");
            return;
        }
        // the scene's DEM parameters by their keys (core/scene_parameters.hpp), but the piston's
        // mass, which the pressures and masses lines set; then the run's settings
        static const char* const run_fields[] = {"grains", "polydispersity", "dt", "t_max", "sample_interval",
                                                 "ke_threshold", "stall_time", "settle_max_time",
                                                 "load_overlap_fraction", "piston_end_height"};
        const auto scene_key = [](const scene_parameter& p) { return (p.use & used_by_dem) && p.name != "piston_mass"; };
        bool is_scene_key = false;
        for (const auto& p : scene_parameters) is_scene_key = is_scene_key || (scene_key(p) && p.key == key);
        if (!is_scene_key && std::find(std::begin(run_fields), std::end(run_fields), key) == std::end(run_fields)) {
            std::string all;
            for (const auto& p : scene_parameters)
                if (scene_key(p)) (all += p.key) += ", ";
            all += "grains, seeds";
            for (const char* f : run_fields)
                if (std::string_view(f) != "grains") (all += ", ") += f;
            all += ", energy_balance";
            fail("unknown field '" + shown(key) + "' (" + all + ")");
        }
        const double v = number(key, text);
        if (is_scene_key) {
            // a positive length, density or modulus is checked here; the kernel checks the rest per point
            for_each_scene_parameter(c.physics, [&](const scene_parameter& p, double& field) {
                if (!scene_key(p) || p.key != key) return;
                if (p.lower == 0 && !p.lower_closed && std::isinf(p.upper) && !(v > 0)) range(key, v, p.range_text());
                field = v;
            });
            return;
        }
        auto positive = [&](double& target, const char* unit) {
            if (!(v > 0)) range(key, v, std::string("(0, inf) ") + unit);
            target = v;
        };
        auto non_negative = [&](double& target, const char* unit, const char* zero) {
            if (!(v >= 0)) range(key, v, std::string("[0, inf) ") + unit + zero);
            target = v;
        };
        if (key == "polydispersity") c.polydispersity = v;
        else if (key == "dt") non_negative(c.dt, "s", " (0: the recommended step of the heaviest piston)");
        else if (key == "t_max") non_negative(c.t_max, "s", " (0: until emptied or clogged, at most 600 s)");
        else if (key == "sample_interval") positive(c.sample_interval, "s");
        else if (key == "ke_threshold") positive(c.ke_threshold, "J");
        else if (key == "stall_time") positive(c.stall_time, "s");
        else if (key == "settle_max_time") positive(c.settle_max_time, "s");
        else if (key == "load_overlap_fraction") positive(c.load_overlap_fraction, "(fraction of d)");
        else if (key == "piston_end_height") non_negative(c.piston_end_height, "m", " (0: off)");
        else if (key == "grains") {
            if (!(v >= 1 && v <= 5e7 && v == std::floor(v))) range(key, v, "integers in [1, 5e7]");
            c.grains = static_cast<std::size_t>(v);
        }
    }
};

}  // namespace detail

/// The study file's field for a kernel parameter (invalid_parameter::parameter()).
inline std::string study_field(const std::string& parameter) {
    if (parameter == "piston_mass") return "piston mass (from pressures/masses)";
    if (const auto* p = find_scene_parameter(parameter)) return std::string(p->key);
    return parameter;
}

/// A study file's geometries, in the order written.
struct study_file {
    std::string path;                       ///< the file
    std::vector<geometry_spec> geometries;  ///< its geometries
    /// "FILE:LINE: ", the start of a message about a line.
    [[nodiscard]] std::string where(int line) const { return path + ":" + std::to_string(line) + ": "; }
};

/// Reads and checks a study file (study_file_error naming its line and field).
[[nodiscard]] inline study_file parse_study_file(const std::string& path) {
    detail::study_parser p(path);
    return {path, p.parse()};
}

}  // namespace grandis::study
