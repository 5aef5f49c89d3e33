#pragma once
// Files of the DEM kernel, written by hand (no VTK or HDF5 dependency): VTK legacy
// PolyData snapshots for ParaView, and a binary checkpoint of the whole system state
// (particles, neighbour list with contact histories, walls, piston), so that a restart
// continues the very same trajectory.

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <grandis/dem/system.hpp>

namespace grandis::dem {

/// Writes the grains as VTK legacy ASCII PolyData: points, radius, velocity, id.
inline void write_vtk(const particle_system& s, const std::string& path) {
    std::ofstream f(path);
    if (!f) throw std::runtime_error("cannot write VTK snapshot " + path);
    f.precision(9);
    const std::size_t n = s.size();
    f << "# vtk DataFile Version 3.0\ngrandis dem t=" << s.time << "\nASCII\nDATASET POLYDATA\nPOINTS " << n
      << " double\n";
    for (std::size_t i = 0; i < n; ++i) f << s.x[i] << ' ' << s.y[i] << ' ' << s.z[i] << '\n';
    f << "VERTICES " << n << ' ' << 2 * n << '\n';
    for (std::size_t i = 0; i < n; ++i) f << "1 " << i << '\n';
    f << "POINT_DATA " << n << "\nSCALARS radius double 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < n; ++i) f << s.radius[i] << '\n';
    f << "SCALARS id unsigned_int 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < n; ++i) f << s.id[i] << '\n';
    f << "VECTORS velocity double\n";
    for (std::size_t i = 0; i < n; ++i) f << s.vx[i] << ' ' << s.vy[i] << ' ' << s.vz[i] << '\n';
}

/// Binary archive helpers (native endianness; the checkpoint is for the same machine).
class archive_out {
public:
    explicit archive_out(const std::string& path) : f_(path, std::ios::binary) {
        if (!f_) throw std::runtime_error("cannot write checkpoint " + path);
    }
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        f_.write(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    template <class T>
    void put(const std::vector<T>& v) {
        put(static_cast<std::uint64_t>(v.size()));
        f_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
    }
    void put(const std::string& s) {
        put(static_cast<std::uint64_t>(s.size()));
        f_.write(s.data(), static_cast<std::streamsize>(s.size()));
    }
    /// Writes each argument in turn (the order is the format).
    template <class... Ts>
    void fields(const Ts&... v) {
        (put(v), ...);
    }
    void close() {
        f_.close();
        if (!f_) throw std::runtime_error("checkpoint write failed");
    }

private:
    std::ofstream f_;
};

class archive_in {
public:
    explicit archive_in(const std::string& path) : f_(path, std::ios::binary) {
        if (!f_) throw std::runtime_error("cannot read checkpoint " + path);
    }
    template <class T>
    void get(T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        f_.read(reinterpret_cast<char*>(&v), sizeof(T));
        check();
    }
    template <class T>
    void get(std::vector<T>& v) {
        std::uint64_t n = 0;
        get(n);
        if (n > (std::uint64_t{1} << 34)) throw std::runtime_error("corrupt checkpoint (array size)");
        v.resize(n);
        f_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
        check();
    }
    void get(std::string& s) {
        std::uint64_t n = 0;
        get(n);
        if (n > (1u << 24)) throw std::runtime_error("corrupt checkpoint (string size)");
        s.resize(n);
        f_.read(s.data(), static_cast<std::streamsize>(n));
        check();
    }

    /// Reads each argument in turn, in the order fields() wrote them.
    template <class... Ts>
    void fields(Ts&... v) {
        (get(v), ...);
    }

private:
    void check() {
        if (!f_) throw std::runtime_error("truncated or corrupt checkpoint");
    }
    std::ifstream f_;
};

/// The complete state of a system in archive order (the thread count is not part of it):
/// one list serves saving (archive_out, const system) and loading (archive_in), so the
/// two cannot drift apart.
template <class Archive, class System>
void system_fields(Archive& a, System& s) {
    a.fields(s.x, s.y, s.z, s.vx, s.vy, s.vz, s.wx, s.wy, s.wz, s.fx, s.fy, s.fz, s.tx, s.ty, s.tz, s.radius, s.mass,
             s.inv_mass, s.inv_inertia, s.x0, s.y0, s.z0, s.h_side, s.h_base, s.h_piston, s.shear, s.id, s.row_start,
             s.nbr, s.time, s.step_count, s.dt, s.gravity, s.skin, s.walls, s.pp, s.pw, s.piston_z, s.piston_v,
             s.piston_f, s.next_id, s.rebuilds, s.removed_log, s.profile_dz, s.profile_force);
}

inline void save_system(archive_out& a, const particle_system& s) { system_fields(a, s); }

inline void load_system(archive_in& a, particle_system& s) {
    system_fields(a, s);
    const std::size_t n = s.x.size();
    if (s.row_start.size() != n + 1 || s.shear.size() != 3 * s.nbr.size() || s.id.size() != n)
        throw std::runtime_error("corrupt checkpoint (inconsistent arrays)");
    s.restored();
}

} // namespace grandis::dem
