#pragma once
// The files of a finished study point, points/ID.json and points/ID.csv: one type
// (point_file), one reader (read_point) and the writer (point_json, compact_series,
// write_point). The JSON is one line written by json_object and sealed by the FNV-1a 64
// hash of its text ({..., "check": "<hash>"}); it names the FNV-1a 64 hash of its CSV
// (csv_fnv1a64) and every scene value (scene_key). It is written last, after the CSV,
// each atomically and durably (core/files.hpp): a point is finished once its JSON is there
// and intact. The reader always checks the seal and the CSV's hash, so every consumer
// (the scheduler, the report, grandis fields and fit, Python) reads a point the same way.

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <grandis/core/csv.hpp>
#include <grandis/core/files.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/study/json.hpp>

namespace grandis::study {

/// The format tag of a point's JSON ("format": "grandis-study-point 1").
inline constexpr const char* point_format = "grandis-study-point 1";

/// A JSON object sealed by the FNV-1a hash of its text: {..., "check": "<hash of the text before ', "check"'>"}.
inline std::string seal(const std::string& object) {
    const std::string body = object.substr(0, object.size() - 1);
    return body + ", \"check\": \"" + hex64(dem::fnv1a64(body.data(), body.size())) + "\"}\n";
}

/// Whether a text carries a seal (a ', "check": "' member), intact or not.
[[nodiscard]] inline bool has_seal(const std::string& json) { return json.find(", \"check\": \"") != std::string::npos; }

/// The text of a sealed JSON object before its check, or nothing where the check is
/// missing or does not match (a damaged or incomplete file).
inline std::optional<std::string> sealed_body(const std::string& json) {
    const auto cp = json.rfind(", \"check\": \"");
    if (cp == std::string::npos || json.size() < cp + 30) return std::nullopt;
    std::string body = json.substr(0, cp);
    if (json.substr(cp) != ", \"check\": \"" + hex64(dem::fnv1a64(body.data(), body.size())) + "\"}\n") return std::nullopt;
    return body;
}

/// Whether a JSON text is a study point's (its "format" names one), sealed or not.
[[nodiscard]] inline bool is_point_text(const std::string& json) {
    return json.find("\"format\": \"grandis-study-point") != std::string::npos;
}

/// Whether a CSV text is the one a point's JSON body names (csv_fnv1a64) and not empty.
[[nodiscard]] inline bool csv_matches(const std::string& body, const std::string& csv) {
    return !csv.empty() && json_string(body, "csv_fnv1a64") == hex64(dem::fnv1a64(csv.data(), csv.size()));
}

/// Why a point's JSON text is not intact, or nothing where its seal holds: "its JSON is
/// incomplete" (no seal, or cut before its end), "its JSON does not match its check (damaged)".
[[nodiscard]] inline std::optional<std::string> seal_damage(const std::string& json) {
    const auto cp = json.rfind(", \"check\": \"");
    if (cp == std::string::npos || json.size() < cp + 30) return std::string("its JSON is incomplete");
    if (!sealed_body(json)) return std::string("its JSON does not match its check (damaged)");
    return std::nullopt;
}

/// Why the texts of a point's JSON and CSV are not an intact, sealed point, or nothing
/// where they are: seal_damage's reasons, or "its CSV is missing or damaged".
[[nodiscard]] inline std::optional<std::string> point_damage(const std::string& json, const std::string& csv) {
    if (auto why = seal_damage(json)) return why;
    if (!csv_matches(*sealed_body(json), csv)) return std::string("its CSV is missing or damaged");
    return std::nullopt;
}

/// A point's files that are not an intact, sealed point (point_damage says why), or
/// cannot be read: what() is "'<the file at fault>': <why>".
class damaged_point : public std::runtime_error {
public:
    /// `path`: the file at fault; `why`: what is wrong with it.
    damaged_point(std::string path, std::string why)
        : std::runtime_error("'" + path + "': " + why), path_(std::move(path)), why_(std::move(why)) {}
    /// The file at fault: the point's JSON, or its CSV.
    [[nodiscard]] const std::string& path() const noexcept { return path_; }
    /// Why it is refused (point_damage's words, or "its JSON cannot be read").
    [[nodiscard]] const std::string& why() const noexcept { return why_; }

private:
    std::string path_, why_;
};

/// One finished, sealed study point as read from its two files.
struct point_file {
    std::filesystem::path json_path;  ///< points/ID.json
    std::filesystem::path csv_path;   ///< points/ID.csv
    std::string body;   ///< the JSON's text before its check
    std::string csv;    ///< the CSV's text (the one the JSON names by its hash)
    std::map<std::string, double> numbers;  ///< every finite number of the JSON, at any depth (json_numbers)

    /// A top-level string of the JSON ("id", "geometry", "outcome", ...), or nothing.
    [[nodiscard]] std::optional<std::string> string(const std::string& key) const { return json_string(body, key); }
    /// A number of the JSON (any depth), or nothing where it is missing, null or not finite.
    [[nodiscard]] std::optional<double> number(const std::string& key) const {
        const auto it = numbers.find(key);
        if (it == numbers.end()) return std::nullopt;
        return it->second;
    }
    /// Whether the JSON holds `"key": null` (a value the run could not measure).
    [[nodiscard]] bool is_null(const std::string& key) const { return body.find("\"" + key + "\": null") != std::string::npos; }
    /// Whether the JSON holds `"key": true`.
    [[nodiscard]] bool is_true(const std::string& key) const { return body.find("\"" + key + "\": true") != std::string::npos; }
    /// The CSV's header and rows (core/csv.hpp).
    [[nodiscard]] csv_table table() const { return csv_split(csv); }
};

/// The CSV beside a point's JSON (points/ID.json -> points/ID.csv).
[[nodiscard]] inline std::filesystem::path csv_beside(std::filesystem::path json_path) {
    json_path.replace_extension(".csv");
    return json_path;
}

/// Reads a point, points/ID.json and the CSV beside it, checking the seal of the JSON and
/// the CSV's hash: damaged_point where they are not an intact point (or cannot be read).
[[nodiscard]] inline point_file read_point(const std::filesystem::path& json_path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(json_path, ec)) throw damaged_point(json_path.string(), "its JSON cannot be read");
    point_file p;
    p.json_path = json_path;
    p.csv_path = csv_beside(json_path);
    const std::string json = read_file(json_path);
    p.csv = read_file(p.csv_path);
    if (const auto why = seal_damage(json)) throw damaged_point(json_path.string(), *why);
    p.body = *sealed_body(json);
    if (!csv_matches(p.body, p.csv)) throw damaged_point(p.csv_path.string(), "its CSV is missing or damaged");
    p.numbers = json_numbers(p.body);
    return p;
}

/// The point JSON files of a study folder (DIR/points/*.json), sorted by name; empty where
/// there is no points/ folder.
[[nodiscard]] inline std::vector<std::filesystem::path> point_paths(const std::filesystem::path& study_dir) {
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    const auto dir = study_dir / "points";
    if (!std::filesystem::is_directory(dir, ec)) return files;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

// The discharge rows of series.csv reduced to what the fits and figures read: time from
// unplugging, the state columns (the block's last value) and the rate columns (the
// block's mean: equal sample spans, so a block mean of Q is the block's discharged mass
// over its span) in blocks of k rows, k the smallest that keeps at most max_rows rows.
inline std::string compact_series(const std::filesystem::path& series, double t_unplug, std::size_t max_rows, std::size_t& rows_out) {
    const csv_table table = csv_read(series.string());
    if (table.header.empty()) throw std::runtime_error("cannot read " + series.string());
    auto col = [&](const std::string& n) {
        const auto c = table.column(n);
        if (!c) throw std::runtime_error(series.string() + " has no column " + n);
        return *c;
    };
    struct out_col { const char* name; bool rate; };
    static const out_col cols[] = {
        {"M_kg", false}, {"discharged_mass_kg", false}, {"Q_kg_per_s", true}, {"Q_smooth_kg_per_s", true},
        {"base_pressure_Pa", true}, {"wall_pressure_mean_Pa", true}, {"piston_z_m", false},
        {"piston_v_m_per_s", true}, {"W_g_W", true}, {"W_p_W", true}, {"W_out_W", true}, {"W_d_W", true},
        {"dK_dt_W", true}, {"dE_el_dt_W", true}, {"K_in_J", false}, {"E_el_J", false}};
    std::vector<std::size_t> idx;
    for (const auto& c : cols) idx.push_back(col(c.name));
    const std::size_t t_col = col("t_s"), phase_col = col("phase");
    std::vector<std::vector<double>> rows;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& f = table.rows[r];
        const std::string where = series.string() + ":" + std::to_string(table.lines[r]);
        if (f.size() != table.header.size())
            throw std::runtime_error(where + ": a row of " + std::to_string(f.size()) + " fields");
        if (f[phase_col] != "discharging") continue;
        auto value = [&](std::size_t c) {
            const auto v = csv_number(f[c], true);  // the energy columns are nan without the tally
            if (!v) throw std::runtime_error(where + ": " + table.header[c] + " = '" + f[c] + "' is not a number");
            return *v;
        };
        std::vector<double> row{value(t_col) - t_unplug};
        for (auto k : idx) row.push_back(value(k));
        rows.push_back(std::move(row));
    }
    const std::size_t k = std::max<std::size_t>(1, (rows.size() + max_rows - 1) / max_rows);
    std::ostringstream os;
    os.precision(10);
    os << "t_s";
    for (const auto& c : cols) os << ',' << c.name;
    os << '\n';
    rows_out = 0;
    for (std::size_t b = 0; b < rows.size(); b += k) {
        const std::size_t e = std::min(rows.size(), b + k);
        os << rows[e - 1][0];
        for (std::size_t j = 0; j < std::size(cols); ++j) {
            double v = rows[e - 1][j + 1];
            if (cols[j].rate) {
                v = 0;
                for (std::size_t i = b; i < e; ++i) v += rows[i][j + 1];
                v /= static_cast<double>(e - b);
            }
            os << ',' << v;
        }
        os << '\n';
        ++rows_out;
    }
    return os.str();
}

/// A point's JSON (before its seal): the scene, the run's outcome and measurements, its
/// wall times and the CSV it names. `cfg` is the point's run configuration, `seed` its
/// fill seed, `key` its scene_key.
[[nodiscard]] inline json_object point_json(const std::string& id, const std::string& geometry, const dem::silo_config& cfg,
                                            std::uint64_t seed, const std::string& key, const dem::silo_result& r,
                                            double wall, bool resumed, double column_wall, std::size_t rows,
                                            const std::string& csv) {
    const auto& ph = cfg.physics;
    json_object scene;
    scene.add("Ds_m", ph.silo.silo_diameter)
        .add("Do_m", ph.silo.orifice_diameter)
        .add("d_m", ph.grains.diameter)
        .add("rho_kg_per_m3", ph.grains.material_density)
        .add("Mp_kg", ph.piston_mass)
        .add("P_Pa", ph.piston_mass * ph.gravity / (std::numbers::pi / 4 * ph.silo.silo_diameter * ph.silo.silo_diameter))
        .add("grains", static_cast<long long>(cfg.grains))
        .raw("seed", std::to_string(seed)) // [0, 2^64 - 1]: not a long long
        .add("dt_s", cfg.dt)
        .add("t_max_s", cfg.t_max)
        .add("piston_end_height_m", cfg.piston_end_height)
        .add("Y_Pa", ph.grains.young_modulus)
        .add("nu", ph.grains.poisson_ratio)
        .add("e", ph.grains.restitution)
        .add("mu", ph.grains.friction)
        .add("mu_wall", ph.grains.wall_friction)
        .add("polydispersity", cfg.polydispersity)
        .add("g_m_per_s2", ph.gravity);
    json_object j;
    j.add("format", point_format)
        .add("id", id)
        .add("geometry", geometry)
        .add("scene", scene)
        .add("scene_key", key)
        .add("outcome", r.outcome);
    if (!r.end_note.empty()) j.add("end_note", r.end_note);
    j.add("settled", r.settled)
        .add("grains", static_cast<long long>(r.grains))
        .add("discharged_grains", static_cast<long long>(r.discharged_grains))
        .add("remaining_grains", static_cast<long long>(r.remaining_grains))
        .add("discharged_mass_kg", r.discharged_mass)
        .add("discharge_time_s", r.discharge_time)
        .add("Q_mean_kg_per_s", r.Q_mean)
        .add("bulk_density_kg_per_m3", r.bulk_density_measured ? r.bulk_density : std::numeric_limits<double>::quiet_NaN())
        .add("base_pressure_static_Pa", r.base_pressure_static)
        .add("base_pressure_piston_Pa", r.base_pressure_piston)
        .add("t_unplug_s", r.t_unplug)
        .add("wall_time_s", wall)
        .add("threads", static_cast<long long>(r.threads)) // that ran the last piece: wall time x threads is its cores' time
        .add("resumed", resumed)
        .add("energy_balance", r.energy_balance)
        .add("column_wall_time_s", column_wall)
        .add("rows", static_cast<long long>(rows))
        .add("csv", id + ".csv")
        .add("csv_fnv1a64", hex64(dem::fnv1a64(csv.data(), csv.size())));
    return j;
}

/// Writes a finished point into DIR/points/: ID.csv, then ID.json sealed (last: the point
/// is finished once it exists), each atomically and durably; io_error naming a file that
/// cannot be written.
inline void write_point(const std::filesystem::path& study_dir, const std::string& id, const std::string& csv, const json_object& json) {
    const auto points = study_dir / "points";
    std::filesystem::create_directories(points);
    write_durably((points / (id + ".csv")).string(), {csv});
    write_durably((points / (id + ".json")).string(), {seal(json.str())});
}

}  // namespace grandis::study
