#pragma once
// VTK time series for ParaView, written by hand (no VTK dependency): a ParaView Data
// collection (.pvd, XML) listing each frame's file with its simulation time, rewritten
// atomically after every frame (an interrupted or failed run leaves a valid collection
// and no temporary file), and the frames themselves as VTK XML PolyData (.vtp), the
// format ParaView's PVD reader opens: every array binary (base64 of a UInt64 byte count
// and the values in the machine's byte order, which the file names), so the values are
// the doubles of the run, bit for bit, and a frame is the same bytes for the same state.
// The silo's geometry per frame: the side wall (a cylinder of quads), the base (an
// annulus around the orifice), the plug while the orifice is closed and the piston at its
// height (discs). Cell data "part": 0 wall, 1 base, 2 plug, 3 piston (docs/dem_runs.md,
// "What a run writes").

#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>
#include <ostream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <grandis/core/files.hpp>

namespace grandis::dem {

/// Writing VTK XML files (format version 1.0, header_type UInt64): the pieces every
/// frame shares.
namespace vtk_xml {

/// The VTK type name of an array element type (Float64, Int64, Int32, UInt32, UInt8).
template <class T>
[[nodiscard]] constexpr const char* type_name() {
    if constexpr (std::is_same_v<T, double>) return "Float64";
    else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
    else if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
    else if constexpr (std::is_same_v<T, std::uint32_t>) return "UInt32";
    else {
        static_assert(std::is_same_v<T, std::uint8_t>, "VTK XML arrays here hold double, int64, int32, uint32 or uint8");
        return "UInt8";
    }
}

/// The byte order of the values in the file: this machine's.
[[nodiscard]] constexpr const char* byte_order() {
    return std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
}

/// Appends the base64 encoding (RFC 4648, with padding) of `n` bytes.
inline void base64(std::string& out, const unsigned char* p, std::size_t n) {
    static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    out.reserve(out.size() + 4 * ((n + 2) / 3));
    std::size_t k = 0;
    for (; k + 3 <= n; k += 3) {
        const unsigned v = (unsigned{p[k]} << 16) | (unsigned{p[k + 1]} << 8) | unsigned{p[k + 2]};
        for (int s = 18; s >= 0; s -= 6) out += digits[(v >> s) & 63];
    }
    if (k < n) {
        const unsigned v = (unsigned{p[k]} << 16) | (k + 1 < n ? unsigned{p[k + 1]} << 8 : 0U);
        out += digits[(v >> 18) & 63];
        out += digits[(v >> 12) & 63];
        out += k + 1 < n ? digits[(v >> 6) & 63] : '=';
        out += '=';
    }
}

/// Writes one DataArray element of `components` values per tuple, format "binary": the
/// base64 encoding of the array's byte count (UInt64) followed by its values, on one line.
template <class T>
void data_array(std::ostream& f, const std::string& name, int components, const std::vector<T>& v,
                const char* indent = "        ") {
    static_assert(std::is_arithmetic_v<T>);
    const std::uint64_t bytes = v.size() * sizeof(T);
    std::vector<unsigned char> raw(sizeof bytes + bytes);
    std::memcpy(raw.data(), &bytes, sizeof bytes);
    if (bytes > 0) std::memcpy(raw.data() + sizeof bytes, v.data(), bytes);
    std::string text;
    base64(text, raw.data(), raw.size());
    f << indent << "<DataArray type=\"" << type_name<T>() << "\" Name=\"" << name << "\"";
    if (components != 1) f << " NumberOfComponents=\"" << components << "\"";
    f << " format=\"binary\">" << text << "</DataArray>\n";
}

/// The file's opening: the XML declaration, the VTKFile and PolyData elements, and the
/// simulation time as field data TimeValue (s, 17 digits), which ParaView shows for a
/// frame opened alone.
inline void begin_polydata(std::ostream& f, double time) {
    f << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"" << byte_order()
      << "\" header_type=\"UInt64\">\n  <PolyData>\n    <FieldData>\n";
    std::ostringstream t;
    t.precision(17);
    t << time;
    f << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">" << t.str()
      << "</DataArray>\n    </FieldData>\n";
}

/// The file's end: closes the Piece, PolyData and VTKFile elements.
inline void end_polydata(std::ostream& f) { f << "    </Piece>\n  </PolyData>\n</VTKFile>\n"; }

} // namespace vtk_xml

/// A .pvd collection: (time, file name relative to the collection's folder) per frame.
class pvd_collection {
public:
    pvd_collection() = default;
    /// A collection to be written at `path` (nothing is read or written until add(),
    /// resume() or write()).
    explicit pvd_collection(std::string path) : path_(std::move(path)) {}

    /// The frames of an existing collection (none if the file is missing).
    static std::vector<std::pair<double, std::string>> read(const std::string& path) {
        std::vector<std::pair<double, std::string>> frames;
        std::ifstream f(path);
        if (!f) return frames;
        std::stringstream ss;
        ss << f.rdbuf();
        const std::string text = ss.str();
        static const std::regex ds(R"re(<DataSet\s+timestep="([^"]*)"[^>]*\sfile="([^"]*)")re");
        for (auto it = std::sregex_iterator(text.begin(), text.end(), ds); it != std::sregex_iterator(); ++it)
            frames.emplace_back(std::stod((*it)[1].str()), (*it)[2].str());
        return frames;
    }

    /// Continues the collection on disk with its first `keep` frames (a restart drops the
    /// frames written after the checkpoint; they are written again).
    void resume(std::size_t keep) {
        frames_ = read(path_);
        if (frames_.size() > keep) frames_.resize(keep);
        write();
    }

    /// Adds a frame and rewrites the collection.
    void add(double time, const std::string& file) {
        frames_.emplace_back(time, file);
        write();
    }

    /// The frames so far: (simulation time in s, file name), in the order added.
    [[nodiscard]] const std::vector<std::pair<double, std::string>>& frames() const { return frames_; }

    /// Writes PATH.tmp and renames it over PATH. A failure removes PATH.tmp, keeps the
    /// previous PATH and is an io_error naming PATH.
    void write() const {
        atomic_output f(path_);
        f.precision(17);
        f << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
        for (const auto& [t, file] : frames_)
            f << "    <DataSet timestep=\"" << t << "\" part=\"0\" file=\"" << file << "\"/>\n";
        f << "  </Collection>\n</VTKFile>\n";
        f.commit();
    }

private:
    std::string path_;
    std::vector<std::pair<double, std::string>> frames_;
};

/// The silo's walls at one instant (m).
struct silo_geometry {
    /// R_s (m, > 0)
    double silo_radius{0};
    double height{0};          ///< of the drawn side wall
    /// R_o (m, in [0, R_s))
    double orifice_radius{0};
    /// the plug closes the orifice (drawn as part 2)
    bool plugged{false};
    /// a piston is present (drawn as part 3)
    bool piston{false};
    /// height z_p of the piston disc above the base (m)
    double piston_z{0};
    /// radius of the piston disc (m, < R_s)
    double piston_radius{0};
};

/// Writes the geometry as VTK XML PolyData (.vtp) with `segments` points per ring:
/// polygons of the wall (segments quads), the base (segments quads between the orifice
/// and the wall), the plug and the piston (one polygon each, when present), with the cell
/// data "part" (Int32: 0 wall, 1 base, 2 plug, 3 piston) and the field data TimeValue
/// (`time`, s). Written as PATH.tmp and renamed over PATH once complete; a failed write
/// removes PATH.tmp, keeps the previous PATH and is an io_error naming PATH.
inline void write_geometry_vtp(const silo_geometry& g, const std::string& path, double time, int segments = 48) {
    const int n = segments;
    std::vector<double> pts; // x, y, z per point
    auto ring = [&](double r, double z) {
        const auto first = static_cast<std::int64_t>(pts.size() / 3);
        for (int k = 0; k < n; ++k) {
            const double a = 2 * std::numbers::pi * k / n;
            pts.insert(pts.end(), {r * std::cos(a), r * std::sin(a), z});
        }
        return first;
    };
    std::vector<std::int64_t> connectivity, offsets;
    std::vector<std::int32_t> part;
    auto band = [&](std::int64_t lo, std::int64_t hi, int p) { // quads between two rings
        for (int k = 0; k < n; ++k) {
            connectivity.insert(connectivity.end(), {lo + k, lo + (k + 1) % n, hi + (k + 1) % n, hi + k});
            offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
            part.push_back(p);
        }
    };
    auto disc = [&](std::int64_t first, int p) {
        for (int k = 0; k < n; ++k) connectivity.push_back(first + k);
        offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
        part.push_back(p);
    };
    const auto wall_lo = ring(g.silo_radius, 0), wall_hi = ring(g.silo_radius, g.height);
    band(wall_lo, wall_hi, 0);
    const auto hole = ring(g.orifice_radius, 0);
    band(hole, wall_lo, 1);
    if (g.plugged) disc(hole, 2);
    if (g.piston) disc(ring(g.piston_radius, g.piston_z), 3);
    atomic_output f(path);
    vtk_xml::begin_polydata(f, time);
    f << "    <Piece NumberOfPoints=\"" << pts.size() / 3
      << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" << part.size()
      << "\">\n      <CellData Scalars=\"part\">\n";
    vtk_xml::data_array(f, "part", 1, part);
    f << "      </CellData>\n      <Points>\n";
    vtk_xml::data_array(f, "Points", 3, pts);
    f << "      </Points>\n      <Polys>\n";
    vtk_xml::data_array(f, "connectivity", 1, connectivity);
    vtk_xml::data_array(f, "offsets", 1, offsets);
    f << "      </Polys>\n";
    vtk_xml::end_polydata(f);
    f.commit();
}

} // namespace grandis::dem
