#pragma once
// Files of the DEM kernel, written by hand (no VTK or HDF5 dependency): VTK XML
// PolyData snapshots of the grains for ParaView (vtk_series.hpp writes the format), and a binary checkpoint of the whole system state
// (particles, neighbour list with contact histories, walls, piston), so that a restart
// continues the very same trajectory. A checkpoint carries a format version, a layout
// fingerprint and a checksum, is written atomically, and is validated field by field
// when it is read (docs/reports/dem_kernel.md, "Checkpoints").

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include <grandis/core/error.hpp>
#include <grandis/core/files.hpp>
#include <grandis/dem/system.hpp>
#include <grandis/dem/vtk_series.hpp>

namespace grandis::dem {

/// The contacts of each grain in the current state, counted as the force evaluation
/// finds them (particle_system::pair_forces, wall_forces): a pair touches when
/// |x_i - x_j|^2 < (r_i + r_j)^2; a wall when its overlap is positive (the side wall,
/// the base plane or the plug, the orifice's rim edge, the piston's face). Found from
/// the positions alone with a cell grid of its own: the system is only read, so a
/// snapshot leaves the trajectory as it is.
struct grain_contacts {
    /// grain-grain contacts of grain i (LIGGGHTS' compute contact/atom), in the system's order
    std::vector<std::int32_t> pairs;
    /// wall contacts of grain i: side wall, base (plane, plug or rim edge), piston (0 to 3)
    std::vector<std::int32_t> walls;
};

/// Counts every grain's pair and wall contacts (see grain_contacts).
[[nodiscard]] inline grain_contacts count_contacts(const particle_system& s) {
    const std::size_t n = s.size();
    grain_contacts c{std::vector<std::int32_t>(n, 0), std::vector<std::int32_t>(n, 0)};
    if (n == 0) return c;
    // Cells of edge 2 r_max: a grain's partners lie in its own cell or the 26 around it.
    double rmax = 0, lo[3] = {s.x[0], s.y[0], s.z[0]};
    for (std::size_t i = 0; i < n; ++i) {
        rmax = std::max(rmax, s.radius[i]);
        lo[0] = std::min(lo[0], s.x[i]);
        lo[1] = std::min(lo[1], s.y[i]);
        lo[2] = std::min(lo[2], s.z[i]);
    }
    const double edge = 2 * rmax;
    auto cell = [&](std::size_t i, int axis) {
        const double v = axis == 0 ? s.x[i] : axis == 1 ? s.y[i] : s.z[i];
        return static_cast<std::int64_t>(std::floor((v - lo[axis]) / edge));
    };
    using key = std::array<std::int64_t, 3>;
    std::vector<std::pair<key, std::uint32_t>> sorted(n);
    for (std::size_t i = 0; i < n; ++i) sorted[i] = {{cell(i, 0), cell(i, 1), cell(i, 2)}, static_cast<std::uint32_t>(i)};
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < n; ++i) {
        const key k = {cell(i, 0), cell(i, 1), cell(i, 2)};
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    const key q = {k[0] + dx, k[1] + dy, k[2] + dz};
                    auto it = std::lower_bound(sorted.begin(), sorted.end(), std::pair<key, std::uint32_t>{q, 0});
                    for (; it != sorted.end() && it->first == q; ++it) {
                        const std::size_t j = it->second;
                        if (j <= i) continue; // each pair once
                        const double ex = s.x[i] - s.x[j], ey = s.y[i] - s.y[j], ez = s.z[i] - s.z[j];
                        const double rs = s.radius[i] + s.radius[j];
                        if (ex * ex + ey * ey + ez * ez < rs * rs) {
                            ++c.pairs[i];
                            ++c.pairs[j];
                        }
                    }
                }
    }
    const wall_setup& w = s.walls;
    for (std::size_t i = 0; i < n; ++i) {
        const double ri = s.radius[i], xi = s.x[i], yi = s.y[i], zi = s.z[i];
        const double r2xy = xi * xi + yi * yi, rxy = std::sqrt(r2xy);
        int k = 0;
        const double inner = w.silo_radius - ri; // the kernel's test, far from the wall first
        if (w.side && !(inner > 0 && r2xy < inner * inner) && rxy > 0 && ri - (w.silo_radius - rxy) > 0) ++k;
        if (w.base && zi < ri) {
            if (w.plugged || rxy >= w.orifice_radius) {
                if (std::abs(zi) < ri && (zi > 0 || !w.plugged) && rxy <= w.silo_radius + ri) ++k;
            } else if (rxy > 0) {
                const double ex = xi - w.orifice_radius * xi / rxy, ey = yi - w.orifice_radius * yi / rxy;
                if (ex * ex + ey * ey + zi * zi < ri * ri) ++k;
            }
        }
        if (w.piston && ri - (s.piston_z - zi) > 0) ++k;
        c.walls[i] = k;
    }
    return c;
}

/// Writes the grains as VTK XML PolyData (.vtp): one point and one vertex per grain,
/// with the point data (SI units; the state after the last step, as LAMMPS' dump custom
/// gives it) id (UInt32), radius, diameter (m), mass (kg), velocity (m/s),
/// angular_velocity (rad/s), force (N: the total force, contacts and gravity), torque
/// (N m), contact_count (grain-grain contacts) and wall_contact_count (count_contacts),
/// and the field data TimeValue (s). Written as PATH.tmp and renamed over PATH once
/// complete: a failed write removes PATH.tmp, keeps the previous PATH and is an io_error
/// naming PATH.
inline void write_vtp(const particle_system& s, const std::string& path) {
    const std::size_t n = s.size();
    const grain_contacts contacts = count_contacts(s);
    auto vec3 = [n](const grain_array<double>& a, const grain_array<double>& b, const grain_array<double>& c) {
        std::vector<double> v(3 * n);
        for (std::size_t i = 0; i < n; ++i) {
            v[3 * i] = a[i];
            v[3 * i + 1] = b[i];
            v[3 * i + 2] = c[i];
        }
        return v;
    };
    std::vector<double> diameter(n);
    for (std::size_t i = 0; i < n; ++i) diameter[i] = 2 * s.radius[i];
    std::vector<std::int64_t> connectivity(n), offsets(n);
    for (std::size_t i = 0; i < n; ++i) {
        connectivity[i] = static_cast<std::int64_t>(i);
        offsets[i] = static_cast<std::int64_t>(i + 1);
    }
    atomic_output f(path);
    vtk_xml::begin_polydata(f, s.time);
    f << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
      << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
         "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
    vtk_xml::data_array(f, "id", 1, s.id.vec());
    vtk_xml::data_array(f, "radius", 1, s.radius.vec());
    vtk_xml::data_array(f, "diameter", 1, diameter);
    vtk_xml::data_array(f, "mass", 1, s.mass.vec());
    vtk_xml::data_array(f, "velocity", 3, vec3(s.vx, s.vy, s.vz));
    vtk_xml::data_array(f, "angular_velocity", 3, vec3(s.wx, s.wy, s.wz));
    vtk_xml::data_array(f, "force", 3, vec3(s.fx, s.fy, s.fz));
    vtk_xml::data_array(f, "torque", 3, vec3(s.tx, s.ty, s.tz));
    vtk_xml::data_array(f, "contact_count", 1, contacts.pairs);
    vtk_xml::data_array(f, "wall_contact_count", 1, contacts.walls);
    f << "      </PointData>\n      <Points>\n";
    vtk_xml::data_array(f, "Points", 3, vec3(s.x, s.y, s.z));
    f << "      </Points>\n      <Verts>\n";
    vtk_xml::data_array(f, "connectivity", 1, connectivity);
    vtk_xml::data_array(f, "offsets", 1, offsets);
    f << "      </Verts>\n";
    vtk_xml::end_polydata(f);
    f.commit();
}

/// A checkpoint that cannot be used (unreadable, truncated, corrupt, from another build,
/// or holding a state that no run of this program produces): the message names the file
/// and what is wrong.
class checkpoint_error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// FNV-1a, 64 bits: the checkpoint's checksum. Every single-byte change of the input
/// changes it (each step is a bijection of the state for a fixed input byte).
inline std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ULL) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) {
        h ^= p[k];
        h *= 0x100000001b3ULL;
    }
    return h;
}

/// The checkpoint file: a header (magic, format version, layout fingerprint, payload
/// size), the payload (fields in archive order, native byte order, no padding bytes),
/// and the FNV-1a 64 checksum of header and payload.
struct checkpoint_format {
    /// The first 8 bytes of every checkpoint file ("GRDEMCK" and a newline).
    static constexpr char magic[8] = {'G', 'R', 'D', 'E', 'M', 'C', 'K', '\n'};
    /// The newest format version this build writes (5: the contact law and its
    /// characteristic velocity, after the scene and the contact constants; 4: the OpenMP
    /// team that ran, after the protocol; 3: wall histories in rows,
    /// particle_system::wall_slot). A run of the default law (Hertz) is written in
    /// version 4, which holds its whole state (version_for()).
    static constexpr std::uint32_t version = 5;
    /// The version a run of the contact law m writes: 4 for Hertz (a version 2-4 file is a
    /// Hertz run), 5 for another law.
    static constexpr std::uint32_t version_for(contact_model m) { return m == contact_model::hertz ? 4 : 5; }
    /// The oldest version this build reads (2: a dense wall history of 9 values per grain);
    /// a file of a version outside [oldest_version, version] is refused.
    static constexpr std::uint32_t oldest_version = 2;
    /// Header size (bytes): magic, version (uint32), layout fingerprint and payload size (uint64).
    static constexpr std::size_t header_bytes = 8 + 4 + 8 + 8;
    /// Trailer size (bytes): the uint64 FNV-1a checksum of header and payload.
    static constexpr std::size_t trailer_bytes = 8;
    /// Byte order and scalar sizes of this build: a file of another machine or build
    /// differs here and is refused.
    static std::uint64_t layout() {
        const std::uint64_t probe[] = {0x0102030405060708ULL, sizeof(double), sizeof(std::uint32_t),
                                       sizeof(std::uint64_t), sizeof(int), std::numeric_limits<double>::digits};
        return fnv1a64(probe, sizeof probe);
    }
};

/// Writes a checkpoint: fields collect in memory; commit() writes header, payload and
/// checksum to PATH.tmp, flushes it to the disk (fsync) and renames it over PATH, so a
/// kill at any moment leaves either the previous checkpoint or the new one. A failed
/// write (a full disk) removes PATH.tmp, keeps the previous PATH and is an io_error.
/// A struct is written field by field (no padding bytes in the file) through its static
/// `archive_fields(Archive&, Self&)`.
class archive_out {
public:
    /// An empty checkpoint of format `version` (checkpoint_format::oldest_version to
    /// checkpoint_format::version; an older one is for a build that reads no newer).
    explicit archive_out(std::uint32_t version = checkpoint_format::version) : version_(version) {
        if (version < checkpoint_format::oldest_version || version > checkpoint_format::version)
            throw std::invalid_argument("archive_out: format version " + std::to_string(version) + " is not in [" +
                                        std::to_string(checkpoint_format::oldest_version) + ", " +
                                        std::to_string(checkpoint_format::version) + "]");
    }
    /// The format version being written.
    [[nodiscard]] std::uint32_t version() const noexcept { return version_; }
    /// Appends one value: a bool as one byte 0/1, a number or enum in native byte order,
    /// a C array element by element, a struct through its static archive_fields().
    template <class T>
    void put(const T& v) {
        if constexpr (std::is_same_v<T, bool>) {
            const std::uint8_t b = v ? 1 : 0;
            raw(&b, 1);
        } else if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
            raw(&v, sizeof(T));
        } else if constexpr (std::is_array_v<T>) {
            for (const auto& e : v) put(e);
        } else {
            T::archive_fields(*this, v); // a struct listing its fields
        }
    }
    /// Appends the N elements of a std::array (no count: N is part of the format).
    template <class T, std::size_t N>
    void put(const std::array<T, N>& v) {
        for (const auto& e : v) put(e);
    }
    /// Appends a vector: its element count (uint64), then the elements.
    template <class T>
    void put(const std::vector<T>& v) {
        put(static_cast<std::uint64_t>(v.size()));
        if constexpr (std::is_arithmetic_v<T>) raw(v.data(), v.size() * sizeof(T));
        else
            for (const auto& e : v) put(e);
    }
    /// Appends a string: its length in bytes (uint64), then the bytes.
    void put(const std::string& s) {
        put(static_cast<std::uint64_t>(s.size()));
        raw(s.data(), s.size());
    }
    /// Writes each argument in turn (the order is the format).
    template <class... Ts>
    void fields(const Ts&... v) {
        (put(v), ...);
    }
    /// A vector of records: the count, then `f(archive, element)` for each.
    template <class T, class F>
    void each(const std::vector<T>& v, F&& f) {
        put(static_cast<std::uint64_t>(v.size()));
        for (const auto& e : v) f(*this, e);
    }

    /// Writes the file atomically (see the class comment).
    void commit(const std::string& path) const {
        std::string head(checkpoint_format::magic, 8);
        auto append = [&head](const auto& v) { head.append(reinterpret_cast<const char*>(&v), sizeof v); };
        append(version_);
        append(checkpoint_format::layout());
        append(static_cast<std::uint64_t>(buf_.size()));
        const std::uint64_t sum = fnv1a64(buf_.data(), buf_.size(), fnv1a64(head.data(), head.size()));
        write_durably(path, {head, buf_, std::string_view(reinterpret_cast<const char*>(&sum), sizeof sum)},
                      "checkpoint ");
    }

private:
    void raw(const void* p, std::size_t n) {
        if (n > 0) buf_.append(static_cast<const char*>(p), n);  // an empty array's data() may be null
    }
    std::uint32_t version_;
    std::string buf_;
};

/// Reads a checkpoint: the whole file is checked (size, magic, version, layout,
/// checksum) before a field is read; every array size is checked against the bytes left
/// before anything is allocated. Any failure is a checkpoint_error naming the file.
class archive_in {
public:
    /// Opens and checks the checkpoint at `path` (see the class comment); throws a
    /// checkpoint_error if it cannot be used.
    explicit archive_in(std::string path) : path_(std::move(path)) {
        if (path_.empty()) fail("no file name given");
        std::error_code ec;
        if (!std::filesystem::exists(path_, ec)) fail("no such file");
        if (!std::filesystem::is_regular_file(path_, ec)) fail("not a regular file");
        const auto size = std::filesystem::file_size(path_, ec);
        if (ec) fail("cannot read (" + ec.message() + ")");
        constexpr std::size_t frame = checkpoint_format::header_bytes + checkpoint_format::trailer_bytes;
        if (size < frame) fail("truncated (" + std::to_string(size) + " bytes, shorter than the header)");
        std::ifstream f(path_, std::ios::binary);
        if (!f) fail("cannot open for reading");
        char head[checkpoint_format::header_bytes];
        f.read(head, sizeof head);
        if (!f) fail("cannot read the header");
        if (std::memcmp(head, checkpoint_format::magic, 8) != 0) {
            // The first format: a length-prefixed "grandis-dem-checkpoint-1", no checksum.
            if (std::memcmp(head + 8, "grandis-dem-checkp", 18) == 0)
                fail("format version 1 (an earlier build, no checksum), this build reads version " +
                     std::to_string(checkpoint_format::version) + ": rerun the scene");
            fail("not a grandis DEM checkpoint (wrong magic bytes)");
        }
        std::uint32_t version = 0;
        std::uint64_t layout = 0, payload = 0;
        std::memcpy(&version, head + 8, 4);
        std::memcpy(&layout, head + 12, 8);
        std::memcpy(&payload, head + 20, 8);
        if (version < checkpoint_format::oldest_version || version > checkpoint_format::version)
            fail("format version " + std::to_string(version) + ", this build reads versions " +
                 std::to_string(checkpoint_format::oldest_version) + " to " + std::to_string(checkpoint_format::version));
        version_ = version;
        if (layout != checkpoint_format::layout())
            fail("written by a build with another byte order or scalar sizes (layout fingerprint differs)");
        if (payload != size - frame)
            fail("truncated or extended: the header announces " + std::to_string(payload) + " payload bytes, the file holds " +
                 std::to_string(size - frame));
        buf_.resize(static_cast<std::size_t>(payload));
        std::uint64_t sum = 0;
        f.read(buf_.data(), static_cast<std::streamsize>(buf_.size()));
        f.read(reinterpret_cast<char*>(&sum), sizeof sum);
        if (!f) fail("cannot read the payload");
        if (sum != fnv1a64(buf_.data(), buf_.size(), fnv1a64(head, sizeof head))) fail("checksum mismatch (corrupt file)");
    }

    /// Reads one value written by archive_out::put(); a bool byte other than 0 or 1
    /// is a checkpoint_error.
    template <class T>
    void get(T& v) {
        if constexpr (std::is_same_v<T, bool>) {
            std::uint8_t b = 0;
            raw(&b, 1);
            if (b > 1) fail("a flag holds " + std::to_string(b) + ", not 0 or 1");
            v = b != 0;
        } else if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
            raw(&v, sizeof(T));
        } else if constexpr (std::is_array_v<T>) {
            for (auto& e : v) get(e);
        } else {
            T::archive_fields(*this, v);
        }
    }
    /// Reads the N elements of a std::array.
    template <class T, std::size_t N>
    void get(std::array<T, N>& v) {
        for (auto& e : v) get(e);
    }
    /// Reads a vector (count, then elements); a count larger than the bytes left is a
    /// checkpoint_error, raised before anything is allocated.
    template <class T>
    void get(std::vector<T>& v) {
        const std::size_t n = count(std::is_arithmetic_v<T> ? sizeof(T) : 1);
        v.resize(n);
        if constexpr (std::is_arithmetic_v<T>) raw(v.data(), n * sizeof(T));
        else
            for (auto& e : v) get(e);
    }
    /// Reads a string (length, then bytes), the length checked like a vector's count.
    void get(std::string& s) {
        s.resize(count(1));
        raw(s.data(), s.size());
    }

    /// Reads each argument in turn, in the order fields() wrote them.
    template <class... Ts>
    void fields(Ts&... v) {
        (get(v), ...);
    }
    /// A vector of records written by archive_out::each.
    template <class T, class F>
    void each(std::vector<T>& v, F&& f) {
        v.resize(count(1));
        for (auto& e : v) f(*this, e);
    }

    /// Every byte read: the file holds nothing after the last field.
    void finish() const {
        if (pos_ != buf_.size())
            fail(std::to_string(buf_.size() - pos_) + " bytes after the last field (written by another build?)");
    }

    /// Throws a checkpoint_error "checkpoint PATH: what".
    [[noreturn]] void fail(const std::string& what) const { throw checkpoint_error("checkpoint " + path_ + ": " + what); }
    /// The file being read.
    [[nodiscard]] const std::string& path() const { return path_; }
    /// The file's format version (checkpoint_format::oldest_version to checkpoint_format::version).
    [[nodiscard]] std::uint32_t version() const noexcept { return version_; }

private:
    // An element count, checked against the bytes left (each element takes at least
    // `min_bytes`): a corrupt size cannot allocate more than the file holds.
    std::size_t count(std::size_t min_bytes) {
        std::uint64_t n = 0;
        get(n);
        if (n > (buf_.size() - pos_) / min_bytes)
            fail("an array of " + std::to_string(n) + " elements at byte " + std::to_string(pos_) + " exceeds the file");
        return static_cast<std::size_t>(n);
    }
    void raw(void* p, std::size_t n) {
        if (n > buf_.size() - pos_) fail("truncated: a field ends past the payload");
        if (n == 0) return;  // an empty array: its data() may be null, which memcpy must not get
        std::memcpy(p, buf_.data() + pos_, n);
        pos_ += n;
    }
    std::string path_;
    std::string buf_;
    std::size_t pos_{0};
    std::uint32_t version_{0};
};

/// The wall histories in the archive: from version 3 the rows (particle_system::wall_slot,
/// wall_shear); version 2 held three dense arrays of 3 values per grain (side wall, base
/// or rim, piston), converted to rows on reading (a row for each grain with a non-zero
/// value) and from rows on writing.
template <class Archive, class System>
void wall_history_fields(Archive& a, System& s) {
    if (a.version() >= 3) {
        a.fields(s.wall_slot.v_, s.wall_shear.v_);
        return;
    }
    constexpr std::size_t row = particle_system::wall_row;
    if constexpr (std::is_const_v<System>) {
        for (int kind = 0; kind < 3; ++kind) a.put(s.wall_histories(kind));
    } else {
        const std::size_t n = s.x.v_.size();
        const char* names[3] = {"h_side", "h_base", "h_piston"};
        std::vector<double> dense[3];
        for (int kind = 0; kind < 3; ++kind) {
            a.get(dense[kind]);
            if (dense[kind].size() != 3 * n)
                a.fail(std::string("array ") + names[kind] + " has " + std::to_string(dense[kind].size()) + " entries, expected " +
                       std::to_string(3 * n) + " (" + std::to_string(n) + " grains)");
        }
        s.wall_slot.v_.assign(n, particle_system::no_wall_slot);
        s.wall_shear.v_.clear();
        for (std::size_t i = 0; i < n; ++i) {
            bool any = false;
            for (const auto& d : dense) any = any || d[3 * i] != 0.0 || d[3 * i + 1] != 0.0 || d[3 * i + 2] != 0.0;
            if (!any) continue;
            s.wall_slot.v_[i] = static_cast<std::uint32_t>(s.wall_shear.v_.size() / row);
            for (const auto& d : dense) s.wall_shear.v_.insert(s.wall_shear.v_.end(), d.begin() + static_cast<std::ptrdiff_t>(3 * i),
                                                                  d.begin() + static_cast<std::ptrdiff_t>(3 * i + 3));
        }
    }
}

/// The complete state of a system in archive order (the thread count is not part of it):
/// one list serves saving (archive_out, const system) and loading (archive_in), so the
/// two cannot drift apart.
template <class Archive, class System>
void system_fields(Archive& a, System& s) {
    // The grain arrays are read-only outside the system; this function is their friend
    // (the loader writes them, then check_system() and restored() make them consistent).
    a.fields(s.x.v_, s.y.v_, s.z.v_, s.vx.v_, s.vy.v_, s.vz.v_, s.wx.v_, s.wy.v_, s.wz.v_, s.fx.v_, s.fy.v_, s.fz.v_,
             s.tx.v_, s.ty.v_, s.tz.v_, s.radius.v_, s.mass.v_, s.inv_mass.v_, s.inv_inertia.v_, s.x0.v_, s.y0.v_,
             s.z0.v_);
    wall_history_fields(a, s);
    a.fields(s.shear.v_, s.id.v_, s.row_start.v_, s.nbr.v_, s.time, s.step_count, s.dt, s.gravity, s.skin);
    auto& w = s.walls;
    a.fields(w.side, w.silo_radius, w.base, w.orifice_radius, w.plugged, w.piston, w.piston_mass, w.piston_radius,
             w.removal_z);
    for (auto* c : {&s.pp, &s.pw}) a.fields(c->Y_eff, c->G_eff, c->beta, c->friction, c->limit_force);
    if (a.version() >= 5) {
        a.fields(s.law, s.pp.characteristic_velocity, s.pw.characteristic_velocity);
    } else if constexpr (std::is_const_v<System>) {
        if (s.law != contact_model::hertz)
            throw std::invalid_argument("checkpoint format version " + std::to_string(a.version()) + " holds no contact law but " +
                                        "Hertz's; the law " + contact_model_name(s.law) + " needs version 5");
    } else {
        s.law = contact_model::hertz; // versions 2-4: the Hertz law
        s.pp.characteristic_velocity = s.pw.characteristic_velocity = 0;
    }
    a.fields(s.piston_z, s.piston_v, s.piston_f, s.next_id, s.rebuilds);
    a.each(s.removed_log, [](auto& ar, auto& r) { ar.fields(r.time, r.mass, r.id); });
    a.fields(s.profile_dz, s.profile_force);
}

/// Appends the whole particle_system (grains, neighbour list with histories, walls, piston,
/// tallies, removal log) to a checkpoint.
inline void save_system(archive_out& a, const particle_system& s) { system_fields(a, s); }

/// Checks that a loaded system is one the kernel can continue: array sizes agree with the
/// grain count, the neighbour list is a half list of in-range indices, every value is
/// finite and every mass, radius and inverse positive. Throws checkpoint_error via `a`.
inline void check_system(const archive_in& a, const particle_system& s, std::size_t max_grains) {
    const std::size_t n = s.x.size();
    if (n > max_grains)
        a.fail(std::to_string(n) + " grains, more than the " + std::to_string(max_grains) + " of the scene");
    auto sized = [&](const auto& v, std::size_t want, const char* name) {
        if (v.size() != want)
            a.fail(std::string("array ") + name + " has " + std::to_string(v.size()) + " entries, expected " +
                   std::to_string(want) + " (" + std::to_string(n) + " grains)");
    };
    const std::pair<const std::vector<double>*, const char*> per_grain[] = {
        {&s.y.vec(), "y"}, {&s.z.vec(), "z"}, {&s.vx.vec(), "vx"}, {&s.vy.vec(), "vy"}, {&s.vz.vec(), "vz"}, {&s.wx.vec(), "wx"}, {&s.wy.vec(), "wy"},
        {&s.wz.vec(), "wz"}, {&s.fx.vec(), "fx"}, {&s.fy.vec(), "fy"}, {&s.fz.vec(), "fz"}, {&s.tx.vec(), "tx"}, {&s.ty.vec(), "ty"}, {&s.tz.vec(), "tz"},
        {&s.radius.vec(), "radius"}, {&s.mass.vec(), "mass"}, {&s.inv_mass.vec(), "inv_mass"}, {&s.inv_inertia.vec(), "inv_inertia"},
        {&s.x0.vec(), "x0"}, {&s.y0.vec(), "y0"}, {&s.z0.vec(), "z0"}};
    for (const auto& [v, name] : per_grain) sized(*v, n, name);
    sized(s.wall_slot, n, "wall_slot");
    constexpr std::size_t row = particle_system::wall_row;
    if (s.wall_shear.size() % row != 0)
        a.fail("array wall_shear has " + std::to_string(s.wall_shear.size()) + " entries, not a multiple of " + std::to_string(row));
    {
        const std::size_t rows = s.wall_shear.size() / row;
        std::vector<char> used(rows, 0);
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint32_t r = s.wall_slot[i];
            if (r == particle_system::no_wall_slot) continue;
            if (r >= rows)
                a.fail("wall_slot " + std::to_string(r) + " of grain " + std::to_string(i) + " is outside the " +
                       std::to_string(rows) + " wall history rows");
            if (used[r]) a.fail("two grains share wall history row " + std::to_string(r));
            used[r] = 1;
        }
    }
    sized(s.id, n, "id");
    sized(s.row_start, n + 1, "row_start");
    if (s.row_start[0] != 0) a.fail("row_start[0] = " + std::to_string(s.row_start[0]) + ", not 0");
    for (std::size_t i = 0; i < n; ++i)
        if (s.row_start[i + 1] < s.row_start[i])
            a.fail("row_start decreases at grain " + std::to_string(i));
    sized(s.nbr, s.row_start[n], "nbr");
    sized(s.shear, 3 * s.nbr.size(), "shear");
    for (std::size_t i = 0; i < n; ++i)
        for (std::uint32_t k = s.row_start[i]; k < s.row_start[i + 1]; ++k)
            if (s.nbr[k] <= i || s.nbr[k] >= n)
                a.fail("neighbour " + std::to_string(s.nbr[k]) + " of grain " + std::to_string(i) + " is outside (" +
                       std::to_string(i) + ", " + std::to_string(n) + ")");
    if (s.law != contact_model::hertz && s.law != contact_model::hooke)
        a.fail("contact law " + std::to_string(static_cast<int>(s.law)) + " is not one of 0 (hertz), 1 (hooke)");
    if (s.law == contact_model::hooke)
        for (const auto* c : {&s.pp, &s.pw})
            if (!(std::isfinite(c->characteristic_velocity) && c->characteristic_velocity > 0))
                a.fail("the Hooke law's characteristic velocity is not a positive number");
    auto finite = [&](const std::vector<double>& v, const char* name) {
        for (std::size_t i = 0; i < v.size(); ++i)
            if (!std::isfinite(v[i])) a.fail(std::string(name) + "[" + std::to_string(i) + "] is not finite");
    };
    finite(s.x, "x");
    for (const auto& [v, name] : per_grain) finite(*v, name);
    for (const auto* v : {&s.wall_shear.vec(), &s.shear.vec(), &s.profile_force}) finite(*v, "history or profile");
    for (const auto* v : {&s.radius.vec(), &s.mass.vec(), &s.inv_mass.vec(), &s.inv_inertia.vec()})
        for (std::size_t i = 0; i < n; ++i)
            if (!((*v)[i] > 0)) a.fail("grain " + std::to_string(i) + ": a radius, mass or inverse is not positive");
    std::vector<std::uint32_t> ids(s.id.vec());
    std::sort(ids.begin(), ids.end());
    if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) a.fail("two grains share an id");
    if (!ids.empty() && ids.back() >= s.next_id)
        a.fail("grain id " + std::to_string(ids.back()) + " is not below next_id " + std::to_string(s.next_id));
    for (const auto& r : s.removed_log)
        if (!std::isfinite(r.time) || !(r.mass > 0) || r.id >= s.next_id) a.fail("a removal record is invalid");
    const std::pair<double, const char*> scalars[] = {
        {s.time, "time"}, {s.dt, "dt"}, {s.skin, "skin"}, {s.gravity[0], "gravity"}, {s.gravity[1], "gravity"},
        {s.gravity[2], "gravity"}, {s.piston_z, "piston_z"}, {s.piston_v, "piston_v"}, {s.piston_f, "piston_f"},
        {s.profile_dz, "profile_dz"}, {s.walls.silo_radius, "silo_radius"}, {s.walls.orifice_radius, "orifice_radius"},
        {s.walls.piston_mass, "piston_mass"}, {s.walls.piston_radius, "piston_radius"}, {s.walls.removal_z, "removal_z"}};
    for (const auto& [v, name] : scalars)
        if (!std::isfinite(v)) a.fail(std::string(name) + " = " + std::to_string(v) + " is not finite");
    if (!(s.time >= 0)) a.fail("time is negative");
}

/// Reads a particle_system saved by save_system() and checks it (array lengths, indices,
/// ids, finite values, at most max_grains grains); a defect is a checkpoint_error.
inline void load_system(archive_in& a, particle_system& s, std::size_t max_grains) {
    system_fields(a, s);
    check_system(a, s, max_grains);
    s.restored();
}

} // namespace grandis::dem
