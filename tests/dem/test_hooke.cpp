// The second contact law, LIGGGHTS' hooke/history (hooke.hpp), through the kernel's loops:
// its coefficients against LIGGGHTS' formulas (normal_model_hooke.h), the force linear in
// the overlap, the secant identity (the undamped impact at the characteristic velocity V
// reaches Hertz's peak overlap), energy conserved in an elastic head-on collision,
// restitution e and a contact time independent of the impact speed, the same on a wall;
// in a silo run: a checkpoint of format 5 that restarts the same trajectory, and the
// refusals of a restart with another law or velocity.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>

using namespace grandis::dem;

namespace {

constexpr double Y = 70e6, nu = 0.25, rho = 2500, r = 0.5e-3, V = 1.0;

contact_constants constants(double e, double mu = 0.5) {
    const material m{Y, nu};
    return contact_constants::make(m, m, e, mu, false, V);
}

double grain_mass() { return rho * 4.0 / 3 * std::numbers::pi * r * r * r; }

// Two grains approaching head-on at v_rel under the Hooke law, without gravity.
particle_system two_spheres(double e, double v_rel, double dt) {
    particle_system s;
    s.law = contact_model::hooke;
    s.pp = s.pw = constants(e);
    s.gravity[2] = 0;
    s.dt = dt;
    s.skin = 0.1e-3;
    s.add(-r - 1e-6, 0, 0, r, rho, 0.5 * v_rel, 0, 0);
    s.add(r + 1e-6, 0, 0, r, rho, -0.5 * v_rel, 0, 0);
    s.initialise();
    return s;
}

struct collision {
    double restitution, duration, kinetic_ratio;
};

// Runs the collision to separation.
collision collide(double e, double v_rel, double dt) {
    particle_system s = two_spheres(e, v_rel, dt);
    double k0 = 0;
    for (std::size_t i = 0; i < s.size(); ++i) k0 += s.kinetic(i);
    double t_on = -1, t_off = -1;
    for (int k = 0; k < 1000000; ++k) {
        s.step();
        const std::size_t a = s.index_of(0), b = s.index_of(1);
        const double gap = std::abs(s.x[b] - s.x[a]) - 2 * r;
        if (gap < 0 && t_on < 0) t_on = s.time - 0.5 * dt;
        if (gap >= 0 && t_on >= 0) { t_off = s.time - 0.5 * dt; break; }
    }
    double k1 = 0;
    for (std::size_t i = 0; i < s.size(); ++i) k1 += s.kinetic(i);
    const std::size_t a = s.index_of(0), b = s.index_of(1);
    return {(s.vx[b] - s.vx[a]) / v_rel, t_off - t_on, k1 / k0};
}

// The damped linear oscillator's contact duration pi / omega_d, omega_d^2 = k/m* - (gamma/2m*)^2.
double hooke_contact_time(const contact_constants& c, double r_eff, double m_eff) {
    const hertz_coefficients k = hooke(c, r_eff, m_eff);
    return std::numbers::pi / std::sqrt(k.kn / m_eff - std::pow(k.gamman / (2 * m_eff), 2));
}

} // namespace

TEST_CASE("hooke coefficients are LIGGGHTS' (normal_model_hooke.h, characteristicVelocity)") {
    for (double e : {0.3, 0.95, 1.0})
        for (double reff : {r / 2, r})
            for (double meff : {grain_mass() / 2, grain_mass()}) {
                const contact_constants c = constants(e);
                const hertz_coefficients k = hooke(c, reff, meff);
                // LIGGGHTS: kn = 16/15 sqrt(R*) Y* (15 m* V^2 / (16 sqrt(R*) Y*))^0.2, kt = kn,
                // gamman = sqrt(4 m* kn ln(e)^2 / (ln(e)^2 + pi^2)), gammat = gamman.
                const double Ys = effective_young({Y, nu}, {Y, nu}), q = std::sqrt(reff);
                const double kn = 16.0 / 15.0 * q * Ys * std::pow(15.0 * meff * V * V / (16.0 * q * Ys), 0.2);
                const double l2 = std::log(e) * std::log(e);
                const double gn = std::sqrt(4.0 * meff * kn * l2 / (l2 + std::numbers::pi * std::numbers::pi));
                CAPTURE(e);
                CHECK(k.kn == rel(kn).epsilon(1e-14));
                CHECK(k.kt == k.kn);
                if (e == 1.0) CHECK(k.gamman == 0.0);
                else CHECK(k.gamman == rel(gn).epsilon(1e-13));
                CHECK(k.gammat == k.gamman);
            }
}

TEST_CASE("hooke: the force is linear in the overlap; the undamped impact at V reaches Hertz's peak overlap") {
    const contact_constants c = constants(0.9);
    const hooke_factors f = hooke_factors::of(c);
    const double meff = grain_mass() / 2, reff = r / 2;
    const double kn = hooke(c, reff, meff).kn;
    for (double delta : {1e-9, 1e-7, 1e-5, 1e-4}) {
        double shear[3] = {0, 0, 0}, diss = 0;
        const contact_forces k = hooke_history_law<true>(f, reff, meff, delta, 1, 0, 0, 0, 0, 0, 0, shear, 1e-7, diss);
        CHECK(k.kn == kn); // the same stiffness at every overlap
        CHECK(k.fn == rel(kn * delta).epsilon(1e-15));
        CHECK(diss == 0.0); // at rest: no damping, no slip
    }
    // k_n is the secant stiffness of the Hertz impact at V: kn delta_H^2 / 2 = m* V^2 / 2.
    const double delta_H = hertz_peak_overlap(c.Y_eff, reff, meff, V);
    CHECK(V * std::sqrt(meff / kn) == rel(delta_H).epsilon(1e-13));
    CHECK(hooke_elastic_energy(kn, delta_H) == rel(0.5 * meff * V * V).epsilon(1e-13));
}

TEST_CASE("hooke head-on collision: e = 1 conserves the energy, e is reproduced at every impact speed") {
    const double meff = grain_mass() / 2, reff = r / 2;
    for (double e : {1.0, 0.9, 0.5, 0.2}) {
        const double tc = hooke_contact_time(constants(e), reff, meff);
        std::vector<double> measured;
        for (double v : {0.05, 0.5, 1.0, 5.0}) {
            const collision k = collide(e, v, tc / 20000);
            CAPTURE(e);
            CAPTURE(v);
            // The separation falls within a step (dt = t_c / 20000): the measured e carries a
            // first-order error in dt (1.6e-4 of e at e = 0.2, 5 times that at t_c / 4000).
            CHECK(k.restitution == rel(e).epsilon(3e-4));
            CHECK(k.duration == rel(tc).epsilon(2e-4)); // the same at every speed
            if (e == 1.0) CHECK(k.kinetic_ratio == rel(1.0).epsilon(1e-6));
            measured.push_back(k.restitution);
        }
        // Independent of the impact speed from 0.05 to 5 m/s, to that discretisation error.
        const auto [lo, hi] = std::minmax_element(measured.begin(), measured.end());
        CHECK(*hi - *lo < 2.5e-4 * e);
    }
}

TEST_CASE("hooke on the base plane: a grain rebounds with e (R* = r, m* = m)") {
    for (double e : {0.5, 0.9}) {
        particle_system s;
        s.law = contact_model::hooke;
        s.pp = s.pw = constants(e);
        s.gravity[2] = 0;
        s.walls.base = true;
        s.walls.plugged = true;
        s.walls.silo_radius = 1.0;
        const double tc = hooke_contact_time(s.pw, r, grain_mass());
        s.dt = tc / 4000;
        s.add(0, 0, r + 1e-7, r, rho, 0, 0, -0.3);
        s.initialise();
        while (!(s.vz[0] > 0 && s.z[0] > r)) s.step();
        CAPTURE(e);
        CHECK(s.vz[0] / 0.3 == rel(e).epsilon(2e-4));
    }
}

TEST_CASE("hertz stays the default law of the kernel and of the silo") {
    particle_system s;
    CHECK(s.law == contact_model::hertz);
    silo_config c;
    CHECK(c.contact_law == contact_model::hertz);
    CHECK(std::string(contact_model_name(contact_model::hooke)) == "hooke");
    CHECK(contact_model_of("hooke") == contact_model::hooke);
    CHECK(!contact_model_of("Hooke"));
}

namespace {
silo_config small_hooke() {
    silo_config c;
    c.physics.silo.silo_diameter = 6e-3;
    c.physics.silo.orifice_diameter = 4e-3;
    c.physics.piston_mass = 0.002;
    c.grains = 60;
    c.contact_law = contact_model::hooke;
    c.characteristic_velocity = 0.5;
    c.progress = false;
    return c;
}
std::string temp_path(const std::string& name) {
    return (std::filesystem::temp_directory_path() / ("grandis_hooke_" + name)).string();
}
} // namespace

TEST_CASE("a hooke silo run: a checkpoint of format 5 restarts the same trajectory") {
    const silo_config c = small_hooke();
    silo_simulation a(c);
    CHECK(a.sys.law == contact_model::hooke);
    CHECK(a.sys.pp.characteristic_velocity == 0.5);
    while (a.ph != phase::discharging) a.advance();
    for (int k = 0; k < 200; ++k) a.advance();
    const std::string path = temp_path("run.bin");
    a.save(path);
    CHECK(grandis::dem::archive_in(path).version() == 5);
    CHECK_THROWS_AS(a.save(temp_path("v4.bin"), 4), std::invalid_argument);
    silo_simulation b = silo_simulation::restart(path, c);
    CHECK(b.sys.law == contact_model::hooke);
    for (int k = 0; k < 300; ++k) {
        a.advance();
        b.advance();
    }
    CHECK(a.sys.x == b.sys.x);
    CHECK(a.sys.vz == b.sys.vz);
    CHECK(a.sys.shear == b.sys.shear);
    CHECK(silo_simulation::saved_scene(path, silo_config{}).contact_law == contact_model::hooke);
    CHECK(silo_simulation::saved_scene(path, silo_config{}).characteristic_velocity == 0.5);
    // Another law or velocity is another scene.
    silo_config hertz = c;
    hertz.contact_law = contact_model::hertz;
    CHECK_THROWS_AS(silo_simulation::restart(path, hertz), scene_mismatch);
    silo_config faster = c;
    faster.characteristic_velocity = 0.6;
    try {
        silo_simulation::restart(path, faster);
        FAIL("restarted with another characteristic velocity");
    } catch (const scene_mismatch& e) {
        CHECK(e.parameter() == "characteristic_velocity");
    }
    // A Hertz checkpoint stays format 4, and is a Hertz scene.
    silo_simulation h(hertz);
    const std::string hpath = temp_path("hertz.bin");
    h.save(hpath);
    CHECK(grandis::dem::archive_in(hpath).version() == 4);
    CHECK_THROWS_AS(silo_simulation::restart(hpath, c), scene_mismatch);
    std::filesystem::remove(path);
    std::filesystem::remove(hpath);
}

TEST_CASE("a hooke silo refuses a characteristic velocity below LIGGGHTS' 0.01 m/s") {
    silo_config c = small_hooke();
    for (double v : {0.0, 0.005, -1.0, std::nan("")}) {
        c.characteristic_velocity = v;
        try {
            silo_simulation s(c);
            FAIL("accepted " << v);
        } catch (const grandis::invalid_parameter& e) {
            CHECK(e.parameter() == "characteristic_velocity");
            CHECK(e.valid_range().find("[0.01, inf) m/s") != std::string::npos);
        }
    }
    c.contact_law = contact_model::hertz; // read only with the Hooke law
    CHECK_NOTHROW(silo_simulation{c});
}
