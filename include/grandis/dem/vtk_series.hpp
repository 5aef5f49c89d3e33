#pragma once
// VTK time series for ParaView, written by hand: a ParaView Data collection (.pvd, XML)
// listing each frame's file with its simulation time, rewritten atomically after every
// frame (an interrupted or failed run leaves a valid collection and no temporary file), and the silo's geometry per frame
// as a legacy VTK PolyData file: the side wall (a cylinder of quads), the base (an
// annulus around the orifice), the plug while the orifice is closed and the piston at its
// height (discs). Cell data "part": 0 wall, 1 base, 2 plug, 3 piston (docs/dem.md,
// "Output files").

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <grandis/core/files.hpp>

namespace grandis::dem {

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

/// Writes the geometry as legacy VTK ASCII PolyData with `segments` points per ring:
/// POLYGONS of the wall (segments quads), the base (segments quads between the orifice
/// and the wall), the plug and the piston (one polygon each, when present).
/// A failed write is an io_error naming the file.
inline void write_geometry_vtk(const silo_geometry& g, const std::string& path, double time, int segments = 48) {
    errno = 0;
    std::ofstream f(path);
    if (!f) throw io_error("cannot write VTK geometry " + path + ": " + io_reason(errno), path);
    f.precision(9);
    const int n = segments;
    std::vector<std::array<double, 3>> pts;
    auto ring = [&](double r, double z) {
        const auto first = static_cast<int>(pts.size());
        for (int k = 0; k < n; ++k) {
            const double a = 2 * std::numbers::pi * k / n;
            pts.push_back({r * std::cos(a), r * std::sin(a), z});
        }
        return first;
    };
    std::vector<std::vector<int>> cells;
    std::vector<int> part;
    auto band = [&](int lo, int hi, int p) { // quads between two rings
        for (int k = 0; k < n; ++k) {
            cells.push_back({lo + k, lo + (k + 1) % n, hi + (k + 1) % n, hi + k});
            part.push_back(p);
        }
    };
    auto disc = [&](int first, int p) {
        std::vector<int> c(static_cast<std::size_t>(n));
        for (int k = 0; k < n; ++k) c[static_cast<std::size_t>(k)] = first + k;
        cells.push_back(c);
        part.push_back(p);
    };
    const int wall_lo = ring(g.silo_radius, 0), wall_hi = ring(g.silo_radius, g.height);
    band(wall_lo, wall_hi, 0);
    const int hole = ring(g.orifice_radius, 0);
    band(hole, wall_lo, 1);
    if (g.plugged) disc(hole, 2);
    if (g.piston) disc(ring(g.piston_radius, g.piston_z), 3);
    std::size_t size = 0;
    for (const auto& c : cells) size += c.size() + 1;
    f << "# vtk DataFile Version 3.0\ngrandis dem geometry t=" << time << "\nASCII\nDATASET POLYDATA\nPOINTS "
      << pts.size() << " double\n";
    for (const auto& p : pts) f << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    f << "POLYGONS " << cells.size() << ' ' << size << '\n';
    for (const auto& c : cells) {
        f << c.size();
        for (int i : c) f << ' ' << i;
        f << '\n';
    }
    f << "CELL_DATA " << cells.size() << "\nSCALARS part int 1\nLOOKUP_TABLE default\n";
    for (int p : part) f << p << '\n';
    close_output(f, path);
}

} // namespace grandis::dem
