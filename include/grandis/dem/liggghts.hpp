#pragma once
// LIGGGHTS 3.8 input for the same silo scene as a grandis run, and a reader of its
// output, so that the two codes can be compared on identical initial conditions.
//
// The deck (documented in docs/dem_runs.md, Sec. 5):
//   * the grains: read_data with grandis' inserted positions, radii, densities and
//     velocities (same initial condition, no LIGGGHTS insertion);
//   * contact: pair_style gran model hertz tangential history, or with the Hooke law
//     model hooke tangential history and the characteristicVelocity of grandis' run
//     (fix property/global characteristicVelocity scalar V); limitForce as grandis;
//     atom types 1 grains, 2 walls (so that wall friction can differ) and, with a
//     piston, 3 the piston (grain-piston friction: the wall friction, as grandis'
//     piston, or liggghts_case::piston_friction);
//   * side wall: primitive zcylinder; base: an STL mesh, a full disc while plugged and
//     an annulus (orifice as a 96-gon) after unplugging, both fix mesh/surface/stress,
//     whose force is the base force; grains leave through the box floor at
//     z = -removal_depth (boundary f, lost atoms ignored), as grandis removes them;
//   * protocol: settle for the time grandis needed, then the static window, (piston:
//     place it on the settled column and settle again), unplug, discharge for a fixed
//     time; `fix print` writes t, grains in the simulation, grains and mass in the silo,
//     base force, slab mass and, with a piston, its z, v_z and the grains' force on it.
//   * heavy piston (M_p > 0, grandis' inertial disc of radius R_s - d_min/4, which slides
//     along z without friction against the side wall):
//     LIGGGHTS has no heavy-wall primitive. A dummy atom of mass M_p (type 3, outside
//     the silo, touching nothing) is integrated by nve/sphere under gravity plus the
//     force of the grains on the piston mesh (fix addforce of f_pist[3]); the mesh
//     (fix mesh/surface/stress) is moved by `fix move/mesh linear/variable` at the
//     dummy's velocity, so it follows the dummy's trajectory exactly. The mesh force a
//     variable can read during a step is the previous step's; the deck applies the
//     linear extrapolation 2 F_n - F_(n-1) (from `fix ave/time ... ave window 2`), without
//     which the one-step lag pumps energy into the piston's bounce (docs/reports/dem_liggghts.md).

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <grandis/core/files.hpp>
#include <grandis/dem/silo.hpp>

namespace grandis::dem {

/// The protocol of a LIGGGHTS deck written by write_liggghts_case(): phase durations,
/// output interval and the bulk-density slab (the scene itself comes from the
/// silo_simulation). Times are simulated seconds, rounded to whole steps of the scene's dt.
struct liggghts_case {
    double settle_time{0.15};      ///< s before the static window (grandis' settle time)
    double static_window{0.01};    ///< s
    double discharge_time{1.0};    ///< s after unplugging
    double piston_settle_time{0.1}; ///< s with the piston on the plugged column (grandis' piston settling time)
    /// Grain-piston friction coefficient; < 0: the scene's wall friction, as grandis'
    /// piston contact (a grain-wall contact); 0: a frictionless piston face.
    double piston_friction{-1};
    double print_interval{0.01};   ///< s between rows of the out_*.txt files
    /// \var slab_lo
    /// lower end z of the bulk-density slab (m, >= 0), silo_result::slab_lo of the grandis run
    double slab_lo{0}, slab_hi{0}; ///< bulk-density slab (m), as grandis measured it
    /// Sides of the polygons approximating the base disc and the orifice in the STL meshes (>= 3)
    int mesh_segments{96};
};

/// Refuses a protocol that LIGGGHTS could not run as written: a time step that is not a
/// positive normal number, or a phase whose step count is beyond 1e12 (a `run` count
/// LIGGGHTS reads as a 64-bit integer; 1e12 steps are far beyond any run on one machine).
/// Throws invalid_parameter naming "dt" or the phase's field.
inline void check_liggghts_case(const liggghts_case& lc, double dt) {
    if (!(std::isnormal(dt) && dt > 0)) throw invalid_parameter("dt", dt, "a positive normal number of seconds");
    constexpr double max_steps = 1e12;
    for (auto [name, t] : {std::pair{"settle_time", lc.settle_time}, {"static_window", lc.static_window},
                           {"discharge_time", lc.discharge_time}, {"piston_settle_time", lc.piston_settle_time},
                           {"print_interval", lc.print_interval}}) {
        if (!(t >= 0 && t <= max_steps * dt)) {
            std::ostringstream os;
            os.precision(6);
            os << "[0, " << max_steps * dt << "] s: at most 1e12 steps of dt = " << dt << " s";
            throw invalid_parameter(name, t, os.str());
        }
    }
}

namespace detail {
inline void stl_triangle(std::ostream& f, const double a[3], const double b[3], const double c[3]) {
    f << "facet normal 0 0 1\n outer loop\n";
    for (const double* p : {a, b, c}) f << "  vertex " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    f << " endloop\nendfacet\n";
}
} // namespace detail

/// Writes an ASCII STL annulus r_in <= r <= r_out in the plane z (r_in = 0: a disc), as
/// PATH.tmp renamed once complete. A failed write is an io_error naming the file (no
/// PATH.tmp left).
inline void write_stl_annulus(const std::string& path, double r_in, double r_out, double z, int segments) {
    atomic_output f(path);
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
    f.commit();
}

/// The piston as the deck builds it: a disc of radius R_s - d_min/4 (grandis' piston),
/// and the dummy atom that carries its mass M_p.
struct liggghts_piston {
    double mass;           ///< M_p (kg)
    double radius;         ///< disc radius (m)
    double dummy_diameter; ///< the dummy atom's diameter (m)
    double dummy_density;  ///< chosen so that its mass is M_p (kg/m^3)
    double dummy_x;        ///< dummy position (x = y, outside the silo) (m)
    long dummy_id;         ///< its atom id in data.grains
    /// The piston's own pressure M_p g / A_s (Pa).
    [[nodiscard]] double pressure(const silo_config& c) const { return mass * c.physics.gravity / silo_area(c.physics); }
};

/// The piston of the deck for the scene of `sim` (mass 0: free discharge, no piston).
inline liggghts_piston liggghts_piston_of(const silo_simulation& sim) {
    const auto& c = sim.cfg;
    const double d = c.physics.grains.diameter, Rs = sim.sys.walls.silo_radius;
    const double dmin = d * (1 - c.polydispersity);
    liggghts_piston p{};
    p.mass = c.physics.piston_mass;
    p.radius = Rs - 0.25 * dmin; // as silo_simulation::transitions() places it
    p.dummy_diameter = 0.5 * d;
    p.dummy_density = p.mass / (std::numbers::pi / 6 * p.dummy_diameter * p.dummy_diameter * p.dummy_diameter);
    // x = y = R_s + d/2: r = 1.41 (R_s + d/2), beyond the side wall, the base meshes
    // (r <= R_s + d) and every grain, inside the box (|x| + d/4 < R_s + d).
    p.dummy_x = Rs + 0.5 * d;
    long id = 0;
    for (std::size_t i = 0; i < sim.sys.size(); ++i) id = std::max<long>(id, static_cast<long>(sim.sys.id[i]) + 1);
    p.dummy_id = id + 1;
    return p;
}

/// Writes data.grains, base_full.stl, base_orifice.stl and in.silo (with a piston also
/// piston.stl) into `dir` for the state of `sim` (call before sim.run(): the inserted,
/// not yet settled grains). The piston mass is the scene's, sim.cfg.physics.piston_mass.
/// A simulation with no grains yet (a poured fill, `pour = true`, inserts them during its
/// run) throws invalid_parameter: such a deck would have no grains. Each file is written
/// as FILE.tmp and renamed once complete; one that cannot be written is an io_error
/// naming it (no FILE.tmp left; in.silo, written last, is absent then).
inline void write_liggghts_case(const std::string& dir, const silo_simulation& sim, const liggghts_case& lc) {
    const auto& s = sim.sys;
    if (s.size() == 0)
        throw invalid_parameter("grains in the simulation", 0.0,
                                "[1, inf): a poured fill (pour = true) inserts its grains during the run; write the deck for "
                                "pour = false (grandis dem --fill lattice)");
    const auto& c = sim.cfg;
    const auto& g = c.physics.grains;
    const double Rs = s.walls.silo_radius, Ro = s.walls.orifice_radius, d = g.diameter;
    const liggghts_piston pp = liggghts_piston_of(sim);
    const bool piston = pp.mass > 0;
    double ztop = 0;
    for (std::size_t i = 0; i < s.size(); ++i) ztop = std::max(ztop, s.z[i] + s.radius[i]);
    const double zhi = ztop + 4 * d, zlo = -c.removal_depth;
    {
        atomic_output f(dir + "/data.grains");
        f.precision(17);
        f << "LIGGGHTS data file written by grandis\n\n" << s.size() + (piston ? 1 : 0) << " atoms\n"
          << (piston ? 3 : 2) << " atom types\n\n";
        f << -Rs - d << ' ' << Rs + d << " xlo xhi\n" << -Rs - d << ' ' << Rs + d << " ylo yhi\n"
          << zlo << ' ' << zhi << " zlo zhi\n\nAtoms\n\n";
        for (std::size_t i = 0; i < s.size(); ++i)
            f << s.id[i] + 1 << " 1 " << 2 * s.radius[i] << ' ' << g.material_density << ' ' << s.x[i] << ' ' << s.y[i]
              << ' ' << s.z[i] << '\n';
        // The piston's dummy atom waits (not integrated) just below the box top.
        if (piston)
            f << pp.dummy_id << " 3 " << pp.dummy_diameter << ' ' << pp.dummy_density << ' ' << pp.dummy_x << ' '
              << pp.dummy_x << ' ' << zhi - d << '\n';
        f << "\nVelocities\n\n";
        for (std::size_t i = 0; i < s.size(); ++i)
            f << s.id[i] + 1 << ' ' << s.vx[i] << ' ' << s.vy[i] << ' ' << s.vz[i] << ' ' << s.wx[i] << ' ' << s.wy[i]
              << ' ' << s.wz[i] << '\n';
        if (piston) f << pp.dummy_id << " 0 0 0 0 0 0\n";
        f.commit();
    }
    write_stl_annulus(dir + "/base_full.stl", 0, Rs + d, 0, lc.mesh_segments);
    write_stl_annulus(dir + "/base_orifice.stl", Ro, Rs + d, 0, lc.mesh_segments);
    if (piston) write_stl_annulus(dir + "/piston.stl", 0, pp.radius, 0, lc.mesh_segments);
    const double dt = s.dt;
    auto steps = [&](double t) { return static_cast<long>(std::llround(t / dt)); };
    const long every = std::max<long>(1, steps(lc.print_interval));
    atomic_output f(dir + "/in.silo");
    f.precision(12);
    const bool hooke_law = s.law == contact_model::hooke;
    const std::string model = std::string(hooke_law ? "model hooke tangential history" : "model hertz tangential history") +
                              (s.pp.limit_force ? " limitForce on" : "");
    // Walls and integration act on the grains only where a dummy atom exists.
    const std::string grains = piston ? "grains" : "all";
    if (piston)
        f << "# grandis: forced discharge (piston M_p = " << pp.mass << " kg, radius " << pp.radius
          << " m, M_p g / A_s = " << pp.pressure(c) << " Pa, grain-piston friction "
          << (lc.piston_friction < 0 ? g.wall_friction : lc.piston_friction) << ") of the scene D_s = " << 2 * Rs << " m, D_o = " << 2 * Ro
          << " m, " << s.size() << " grains\n";
    else
        f << "# grandis: free discharge of the scene D_s = " << 2 * Rs << " m, D_o = " << 2 * Ro << " m, " << s.size()
          << " grains\n";
    f << "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\n"
      << "communicate single vel yes\nunits si\n"
      << "read_data data.grains\n"
      << "neighbor " << s.skin << " bin\nneigh_modify delay 0\n";
    if (piston) {
        // Type 3 (piston) has the grains' elastic constants and friction mp with them.
        const double Y = g.young_modulus, nu = g.poisson_ratio, e = g.restitution, mu = g.friction, mw = g.wall_friction;
        const double mp = lc.piston_friction < 0 ? mw : lc.piston_friction;
        f << "group grains type 1\ngroup piston type 3\n"
          << "fix m1 all property/global youngsModulus peratomtype " << Y << ' ' << Y << ' ' << Y << '\n'
          << "fix m2 all property/global poissonsRatio peratomtype " << nu << ' ' << nu << ' ' << nu << '\n'
          << "fix m3 all property/global coefficientRestitution peratomtypepair 3";
        for (int k = 0; k < 9; ++k) f << ' ' << e;
        // Pairs 1-1, 1-2, 1-3, 2-1, ..., 3-3 (wall and piston never touch each other).
        f << "\nfix m4 all property/global coefficientFriction peratomtypepair 3 " << mu << ' ' << mw << ' ' << mp << ' '
          << mw << ' ' << mw << ' ' << mw << ' ' << mp << ' ' << mw << ' ' << mw << '\n';
    } else {
        f << "fix m1 all property/global youngsModulus peratomtype " << g.young_modulus << ' ' << g.young_modulus << '\n'
          << "fix m2 all property/global poissonsRatio peratomtype " << g.poisson_ratio << ' ' << g.poisson_ratio << '\n'
          << "fix m3 all property/global coefficientRestitution peratomtypepair 2 " << g.restitution << ' '
          << g.restitution << ' ' << g.restitution << ' ' << g.restitution << '\n'
          << "fix m4 all property/global coefficientFriction peratomtypepair 2 " << g.friction << ' ' << g.wall_friction
          << ' ' << g.wall_friction << ' ' << g.wall_friction << '\n';
    }
    if (hooke_law) // the Hooke law's k_n (normal_model_hooke.h): the grains' characteristic velocity
        f << "fix m5 all property/global characteristicVelocity scalar " << s.pp.characteristic_velocity << '\n';
    f << "pair_style gran " << model << "\npair_coeff * *\n"
      << "timestep " << dt << '\n'
      << "fix gravi all gravity " << c.physics.gravity << " vector 0.0 0.0 -1.0\n"
      << "fix basefull all mesh/surface/stress file base_full.stl type 2\n"
      << "fix wbase " << grains << " wall/gran " << model << " mesh n_meshes 1 meshes basefull\n"
      << "fix wcyl " << grains << " wall/gran " << model << " primitive type 2 zcylinder " << Rs << " 0.0 0.0\n"
      << "fix integr " << grains << " nve/sphere\n"
      << "region silo cylinder z 0 0 " << Rs << " 0 " << zhi << " units box\n"
      << "region slab cylinder z 0 0 " << Rs << ' ' << lc.slab_lo << ' ' << std::max(lc.slab_hi, lc.slab_lo + d)
      << " units box\n"
      << "variable t equal time\n"
      << (piston ? "variable na equal count(grains)\n" : "variable na equal atoms\n")
      << "variable n equal count(" << grains << ",silo)\n"
      << "variable m equal mass(" << grains << ",silo)\nvariable ms equal mass(" << grains << ",slab)\n"
      << "variable fb equal f_basefull[3]\n"
      << "compute rke all erotate/sphere\n"
      << "thermo_style custom step atoms ke c_rke cpu\nthermo " << 10 * every << "\nthermo_modify lost ignore norm no\n"
      << "fix out all print " << every << " \"${t} ${na} ${n} ${m} ${fb} ${ms}\" file out_settle.txt screen no title none\n"
      << "run " << steps(lc.settle_time) << '\n'
      << "unfix out\n"
      << "fix out all print 1 \"${t} ${na} ${n} ${m} ${fb} ${ms}\" file out_static.txt screen no title none\n"
      << "run " << steps(lc.static_window) << '\n'
      << "unfix out\n";
    std::string cols = "${t} ${na} ${n} ${m} ${fo} ${ms}";
    std::string base_meshes = "n_meshes 1 meshes baseor";
    if (piston) {
        // grandis places the piston 1e-3 d_min above the highest grain surface; bound()
        // gives the highest centre, + r_max (exact for monodisperse grains).
        const double dmin = d * (1 - c.polydispersity), rmax = 0.5 * d * (1 + c.polydispersity);
        f << "# the piston: placed on the settled column, then the column settles under it\n"
          << "variable zp0 equal bound(grains,zmax)+" << rmax + 1e-3 * dmin << '\n'
          << "set atom " << pp.dummy_id << " z ${zp0}\n"
          << "fix pist all mesh/surface/stress file piston.stl type 3 move 0.0 0.0 ${zp0}\n"
          << "unfix wbase\n"
          << "fix wbase grains wall/gran " << model << " mesh n_meshes 2 meshes basefull pist\n"
          << "variable zpist equal z[" << pp.dummy_id << "]\n"
          << "variable vpist equal vz[" << pp.dummy_id << "]\n"
          << "variable fpist equal f_pist[3]\n"
          << "variable zero equal 0.0\n"
          // f_pist[3] read during a step is the previous step's force F_(n-1); the
          // window average W = (F_(n-1) + F_(n-2))/2 gives 2 F_(n-1) - F_(n-2) = 3 F_(n-1) - 2 W.
          << "fix fpavg all ave/time 1 1 1 f_pist[3] ave window 2\n"
          << "variable fpext equal 3.0*f_pist[3]-2.0*f_fpavg\n"
          << "fix pforce piston addforce 0.0 0.0 v_fpext\n"
          // nve before move/mesh: the mesh moves by dt v_(n+1/2) right after the dummy does.
          << "fix pint piston nve/sphere\n"
          << "fix pmove all move/mesh mesh pist linear/variable v_zero v_zero v_vpist\n"
          << "fix out all print " << every
          << " \"${t} ${na} ${n} ${m} ${fb} ${ms} ${zpist} ${vpist} ${fpist}\" file out_piston.txt screen no title none\n"
          << "run " << steps(lc.piston_settle_time) << '\n'
          << "unfix out\n";
        cols += " ${zpist} ${vpist} ${fpist}";
        base_meshes = "n_meshes 2 meshes baseor pist";
    }
    f << "unfix wbase\nunfix basefull\n"
      << "fix baseor all mesh/surface/stress file base_orifice.stl type 2\n"
      << "fix wbase " << grains << " wall/gran " << model << " mesh " << base_meshes << '\n'
      << "variable fo equal f_baseor[3]\n"
      << "fix out all print " << every << " \"" << cols << "\" file out_discharge.txt screen no title none\n"
      << "run " << steps(lc.discharge_time) << '\n';
    f.commit();
}

/// One row of LIGGGHTS' `fix print` output. The piston columns follow the six of free
/// discharge in out_piston.txt and out_discharge.txt of a deck with a piston.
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
    bool has_piston{false};  ///< the row has the three piston columns
    double piston_z{0};      ///< the piston's height (m)
    double piston_v{0};      ///< its velocity along z (m/s)
    double piston_force{0};  ///< upward force of the grains on it (N)
};

/// Rows of an out_*.txt file (six columns, or nine with the piston's). Empty lines and
/// comments ('#', as a `fix print` title) are skipped; any other line must be a row: every
/// row of the file with the same count of columns (6 or 9), each a finite number, the
/// time strictly increasing, the counts of atoms and grains non-negative integers (the
/// grains in the silo at most the atoms) and the masses non-negative. A file with no row
/// at all is not an output of the deck. Anything else throws std::runtime_error naming
/// the file and line (path:line: ...) and what is wrong there.
inline std::vector<liggghts_row> read_liggghts_rows(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error("cannot read " + path);
    std::vector<liggghts_row> rows;
    std::string line;
    std::size_t number = 0, columns = 0;
    auto fail = [&](const std::string& why) {
        std::string m = path;
        m += ':';
        m += std::to_string(number);
        m += ": ";
        m += why;
        throw std::runtime_error(m);
    };
    auto shown = [](const std::string& token) {  // a damaged token, cut to 60 characters
        return token.size() <= 60 ? token : token.substr(0, 57) + "...";
    };
    static const char* const names[] = {"t",          "atoms",    "grains_in_silo", "mass_in_silo", "base_force",
                                        "slab_mass",  "piston_z", "piston_v",       "piston_force"};
    while (std::getline(f, line)) {
        ++number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const auto first = line.find_first_not_of(" \t");
        if (first == std::string::npos || line[first] == '#') continue;
        std::istringstream is(line);
        std::vector<double> v;
        for (std::string token; is >> token;) {
            if (v.size() == 9) fail("more than 9 columns (a row has 6, or 9 with the piston's)");
            double x = 0;
            const char* b = token.data();
            const char* e = b + token.size();
            const auto [ptr, ec] = std::from_chars(b, e, x);
            if (ec != std::errc() || ptr != e || !std::isfinite(x))
                fail(std::string(names[v.size()]) + " = '" + shown(token) + "' is not a finite number");
            v.push_back(x);
        }
        if (v.size() != 6 && v.size() != 9)
            fail(std::to_string(v.size()) + " columns: a row has 6 (t, atoms, grains, mass, base force, slab mass), or 9 "
                                            "with the piston's (z, v_z, force)");
        if (columns == 0) columns = v.size();
        if (v.size() != columns)
            fail(std::to_string(v.size()) + " columns where the rows before have " + std::to_string(columns));
        liggghts_row r{};
        r.t = v[0];
        r.atoms = v[1];
        r.grains_in_silo = v[2];
        r.mass_in_silo = v[3];
        r.base_force = v[4];
        r.slab_mass = v[5];
        if (columns == 9) {
            r.has_piston = true;
            r.piston_z = v[6];
            r.piston_v = v[7];
            r.piston_force = v[8];
        }
        auto value = [](double x) {  // the shortest text that reads back as x
            char buf[32];
            const auto end = std::to_chars(buf, buf + sizeof buf, x).ptr;
            return std::string(buf, end);
        };
        if (!rows.empty() && !(r.t > rows.back().t))
            fail(std::string("the time t = ") + value(r.t) + " s does not increase (the row before has t = " + value(rows.back().t) + " s)");
        for (int k : {1, 2})
            if (!(v[k] >= 0 && v[k] == std::floor(v[k]) && v[k] <= 9007199254740992.0))
                fail(std::string(names[k]) + " = " + value(v[k]) + " is not a count: valid range is integers in [0, 2^53]");
        if (r.grains_in_silo > r.atoms)
            fail(std::string("grains_in_silo = ") + value(r.grains_in_silo) + " is more than the atoms = " + value(r.atoms));
        for (int k : {3, 5})
            if (!(v[k] >= 0)) fail(std::string(names[k]) + " = " + value(v[k]) + " kg is invalid: valid range is [0, inf) kg");
        rows.push_back(r);
    }
    if (rows.empty()) throw std::runtime_error(path + ": no row (a LIGGGHTS fix-print file of the deck has rows of 6 or 9 numbers)");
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
