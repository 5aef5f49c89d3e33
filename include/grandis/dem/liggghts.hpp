#pragma once
// LIGGGHTS 3.8 input for the same silo scene as a grandis run, and a reader of its
// output, so that the two codes can be compared on identical initial conditions.
//
// The deck (documented in docs/dem.md):
//   * the grains: read_data with grandis' inserted positions, radii, densities and
//     velocities (same initial condition, no LIGGGHTS insertion);
//   * contact: pair_style gran model hertz tangential history (limitForce as grandis);
//     two atom types (1 grains, 2 walls) so that wall friction can differ;
//   * side wall: primitive zcylinder; base: an STL mesh, a full disc while plugged and
//     an annulus (orifice as a 96-gon) after unplugging, both fix mesh/surface/stress,
//     whose force is the base force; grains leave through the box floor at
//     z = -removal_depth (boundary f, lost atoms ignored), as grandis removes them;
//   * protocol: settle for the time grandis needed, then the static window, unplug,
//     discharge for a fixed time; `fix print` writes t, atoms, grains and mass in the
//     silo, base force, slab mass.
//   * heavy piston (forced discharge): a disc mesh moved by `fix move/mesh linear/variable`
//     at the velocity of a dummy point mass M_p integrated by hand from gravity plus the
//     disc's `mesh/surface/stress` force (serial only), see write_liggghts_case().

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <grandis/dem/silo.hpp>

namespace grandis::dem {

/// The protocol of a LIGGGHTS deck written by write_liggghts_case(): phase durations,
/// output interval and the bulk-density slab (the scene itself comes from the
/// silo_simulation). Times are simulated seconds, rounded to whole steps of the scene's dt.
struct liggghts_case {
    double settle_time{0.15};      ///< s before the static window (grandis' settle time)
    double static_window{0.01};    ///< s
    double discharge_time{1.0};    ///< s after unplugging
    double print_interval{0.01};   ///< s between rows of out.txt
    /// \var slab_lo
    /// lower end z of the bulk-density slab (m, >= 0), silo_result::slab_lo of the grandis run
    double slab_lo{0}, slab_hi{0}; ///< bulk-density slab (m), as grandis measured it
    /// Sides of the polygons approximating the base disc and the orifice in the STL meshes (>= 3)
    int mesh_segments{96};
};

namespace detail {
inline void stl_triangle(std::ostream& f, const double a[3], const double b[3], const double c[3]) {
    f << "facet normal 0 0 1\n outer loop\n";
    for (const double* p : {a, b, c}) f << "  vertex " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    f << " endloop\nendfacet\n";
}
} // namespace detail

/// Writes an ASCII STL annulus r_in <= r <= r_out in the plane z (r_in = 0: a disc).
inline void write_stl_annulus(const std::string& path, double r_in, double r_out, double z, int segments) {
    std::ofstream f(path);
    if (!f) throw std::runtime_error("cannot write " + path);
    f.precision(12);
    f << "solid grandis\n";
    for (int k = 0; k < segments; ++k) {
        const double a0 = 2 * std::numbers::pi * k / segments, a1 = 2 * std::numbers::pi * (k + 1) / segments;
        const double o0[3] = {r_out * std::cos(a0), r_out * std::sin(a0), z};
        const double o1[3] = {r_out * std::cos(a1), r_out * std::sin(a1), z};
        if (r_in <= 0) {
            const double c[3] = {0, 0, z};
            detail::stl_triangle(f, c, o0, o1);
        } else {
            const double i0[3] = {r_in * std::cos(a0), r_in * std::sin(a0), z};
            const double i1[3] = {r_in * std::cos(a1), r_in * std::sin(a1), z};
            detail::stl_triangle(f, i0, o0, o1);
            detail::stl_triangle(f, i0, o1, i1);
        }
    }
    f << "endsolid grandis\n";
}

/// Writes data.grains, base_full.stl, base_orifice.stl and in.silo into `dir` for the
/// state of `sim` (call before sim.run(): the inserted, not yet settled grains).
inline void write_liggghts_case(const std::string& dir, const silo_simulation& sim, const liggghts_case& lc) {
    const auto& s = sim.sys;
    const auto& c = sim.cfg;
    const auto& g = c.physics.grains;
    const double Rs = s.walls.silo_radius, Ro = s.walls.orifice_radius, d = g.diameter;
    double ztop = 0;
    for (std::size_t i = 0; i < s.size(); ++i) ztop = std::max(ztop, s.z[i] + s.radius[i]);
    const double zhi = ztop + 4 * d, zlo = -c.removal_depth;
    {
        std::ofstream f(dir + "/data.grains");
        if (!f) throw std::runtime_error("cannot write " + dir + "/data.grains");
        f.precision(17);
        f << "LIGGGHTS data file written by grandis\n\n" << s.size() << " atoms\n2 atom types\n\n";
        f << -Rs - d << ' ' << Rs + d << " xlo xhi\n" << -Rs - d << ' ' << Rs + d << " ylo yhi\n"
          << zlo << ' ' << zhi << " zlo zhi\n\nAtoms\n\n";
        for (std::size_t i = 0; i < s.size(); ++i)
            f << s.id[i] + 1 << " 1 " << 2 * s.radius[i] << ' ' << g.material_density << ' ' << s.x[i] << ' ' << s.y[i]
              << ' ' << s.z[i] << '\n';
        f << "\nVelocities\n\n";
        for (std::size_t i = 0; i < s.size(); ++i)
            f << s.id[i] + 1 << ' ' << s.vx[i] << ' ' << s.vy[i] << ' ' << s.vz[i] << ' ' << s.wx[i] << ' ' << s.wy[i]
              << ' ' << s.wz[i] << '\n';
    }
    write_stl_annulus(dir + "/base_full.stl", 0, Rs + d, 0, lc.mesh_segments);
    write_stl_annulus(dir + "/base_orifice.stl", Ro, Rs + d, 0, lc.mesh_segments);
    const double dt = s.dt;
    auto steps = [&](double t) { return static_cast<long>(std::llround(t / dt)); };
    const long every = std::max<long>(1, steps(lc.print_interval));
    std::ofstream f(dir + "/in.silo");
    if (!f) throw std::runtime_error("cannot write " + dir + "/in.silo");
    f.precision(12);
    const std::string model = std::string("model hertz tangential history") + (s.pp.limit_force ? " limitForce on" : "");
    f << "# grandis: free discharge of the scene D_s = " << 2 * Rs << " m, D_o = " << 2 * Ro << " m, "
      << s.size() << " grains\n"
      << "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\n"
      << "communicate single vel yes\nunits si\n"
      << "read_data data.grains\n"
      << "neighbor " << s.skin << " bin\nneigh_modify delay 0\n"
      << "fix m1 all property/global youngsModulus peratomtype " << g.young_modulus << ' ' << g.young_modulus << '\n'
      << "fix m2 all property/global poissonsRatio peratomtype " << g.poisson_ratio << ' ' << g.poisson_ratio << '\n'
      << "fix m3 all property/global coefficientRestitution peratomtypepair 2 " << g.restitution << ' '
      << g.restitution << ' ' << g.restitution << ' ' << g.restitution << '\n'
      << "fix m4 all property/global coefficientFriction peratomtypepair 2 " << g.friction << ' ' << g.wall_friction
      << ' ' << g.wall_friction << ' ' << g.wall_friction << '\n'
      << "pair_style gran " << model << "\npair_coeff * *\n"
      << "timestep " << dt << '\n'
      << "fix gravi all gravity " << c.physics.gravity << " vector 0.0 0.0 -1.0\n"
      << "fix basefull all mesh/surface/stress file base_full.stl type 2\n"
      << "fix wbase all wall/gran " << model << " mesh n_meshes 1 meshes basefull\n"
      << "fix wcyl all wall/gran " << model << " primitive type 2 zcylinder " << Rs << " 0.0 0.0\n"
      << "fix integr all nve/sphere\n"
      << "region silo cylinder z 0 0 " << Rs << " 0 " << zhi << " units box\n"
      << "region slab cylinder z 0 0 " << Rs << ' ' << lc.slab_lo << ' ' << std::max(lc.slab_hi, lc.slab_lo + d)
      << " units box\n"
      << "variable t equal time\nvariable na equal atoms\nvariable n equal count(all,silo)\n"
      << "variable m equal mass(all,silo)\nvariable ms equal mass(all,slab)\n"
      << "variable fb equal f_basefull[3]\n"
      << "compute rke all erotate/sphere\n"
      << "thermo_style custom step atoms ke c_rke cpu\nthermo " << 10 * every << "\nthermo_modify lost ignore norm no\n"
      << "fix out all print " << every << " \"${t} ${na} ${n} ${m} ${fb} ${ms}\" file out_settle.txt screen no title none\n"
      << "run " << steps(lc.settle_time) << '\n'
      << "unfix out\n"
      << "fix out all print 1 \"${t} ${na} ${n} ${m} ${fb} ${ms}\" file out_static.txt screen no title none\n"
      << "run " << steps(lc.static_window) << '\n'
      << "unfix out\nunfix wbase\nunfix basefull\n"
      << "fix baseor all mesh/surface/stress file base_orifice.stl type 2\n"
      << "fix wbase all wall/gran " << model << " mesh n_meshes 1 meshes baseor\n"
      << "variable fo equal f_baseor[3]\n"
      << "fix out all print " << every << " \"${t} ${na} ${n} ${m} ${fo} ${ms}\" file out_discharge.txt screen no title none\n"
      << "run " << steps(lc.discharge_time) << '\n';
}

/// One row of LIGGGHTS' `fix print` output.
struct liggghts_row {
    /// \var t
    /// simulated time (s)
    /// \var atoms
    /// grains still in the LIGGGHTS domain (including those below the base not yet lost)
    /// \var grains_in_silo
    /// grains with centres inside the silo cylinder above the base
    /// \var mass_in_silo
    /// mass of those grains (kg)
    /// \var base_force
    /// z component of the grains' force on the base mesh (N; negative: pressing down)
    /// \var slab_mass
    /// mass of the grains with centres in the bulk-density slab (kg)
    double t, atoms, grains_in_silo, mass_in_silo, base_force, slab_mass;
};

/// Reads the rows of a `fix print` file (out_settle.txt, out_static.txt,
/// out_discharge.txt); lines that are empty, comments or incomplete are skipped.
inline std::vector<liggghts_row> read_liggghts_rows(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error("cannot read " + path);
    std::vector<liggghts_row> rows;
    std::string line;
    while (std::getline(f, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream is(line);
        liggghts_row r{};
        if (is >> r.t >> r.atoms >> r.grains_in_silo >> r.mass_in_silo >> r.base_force >> r.slab_mass) rows.push_back(r);
    }
    return rows;
}

/// "Loop time of X on P procs for N steps with M atoms" lines of log.liggghts, in order.
struct liggghts_loop {
    /// wall-clock time of the run's loop (s)
    double seconds;
    /// MPI processes
    int procs;
    /// time steps of the run
    long steps;
    /// atoms at the end of the run
    long atoms;
};

/// Reads every "Loop time" line of a LIGGGHTS log (one per `run` command, in order).
inline std::vector<liggghts_loop> read_liggghts_loops(const std::string& log_path) {
    std::ifstream f(log_path);
    if (!f) throw std::runtime_error("cannot read " + log_path);
    std::vector<liggghts_loop> out;
    std::string line;
    while (std::getline(f, line)) {
        liggghts_loop l{};
        if (std::sscanf(line.c_str(), "Loop time of %lf on %d procs for %ld steps with %ld atoms", &l.seconds, &l.procs,
                        &l.steps, &l.atoms) == 4)
            out.push_back(l);
    }
    return out;
}

} // namespace grandis::dem
