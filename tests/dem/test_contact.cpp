// Contact law against closed forms: the force law, head-on restitution, Hertz contact
// time, a sphere on a tilted plane, and the time-step limit with the Verlet blow-up.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <numbers>

#include <grandis/dem/dem.hpp>

using namespace grandis::dem;

namespace {

constexpr double Y = 70e6, nu = 0.25, rho = 2500, r = 0.5e-3;

particle_system two_spheres(double e, double mu, double v_rel, double dt) {
    particle_system s;
    const material m{Y, nu};
    s.pp = contact_constants::make(m, m, e, mu);
    s.pw = s.pp;
    s.gravity[2] = 0;
    s.dt = dt;
    s.skin = 0.1e-3;
    s.add(-r - 1e-6, 0, 0, r, rho, 0.5 * v_rel, 0, 0);
    s.add(r + 1e-6, 0, 0, r, rho, -0.5 * v_rel, 0, 0);
    s.initialise();
    return s;
}

// Runs a head-on collision to separation; returns {restitution, contact duration}.
std::pair<double, double> collide(double e, double v_rel, double dt, bool limit_force = false) {
    particle_system s = two_spheres(e, 0.5, v_rel, dt);
    s.pp.limit_force = limit_force;
    double t_on = -1, t_off = -1;
    for (int k = 0; k < 200000; ++k) {
        s.step();
        const std::size_t a = s.index_of(0), b = s.index_of(1);
        const double gap = std::abs(s.x[b] - s.x[a]) - 2 * r;
        if (gap < 0 && t_on < 0) t_on = s.time - 0.5 * dt;
        if (gap >= 0 && t_on >= 0) { t_off = s.time - 0.5 * dt; break; }
    }
    const std::size_t a = s.index_of(0), b = s.index_of(1);
    return {(s.vx[b] - s.vx[a]) / v_rel, t_off - t_on};
}

} // namespace

TEST_CASE("coefficients are LIGGGHTS' (global_properties.cpp, normal_model_hertz.h)") {
    const material m{Y, nu};
    // Y* = 1/(2 (1 - nu^2)/Y), G* = 1/(4 (2 - nu)(1 + nu)/Y) for identical materials.
    CHECK(effective_young(m, m) == rel(Y / (2 * (1 - nu * nu))).epsilon(1e-14));
    CHECK(effective_shear(m, m) == rel(Y / (4 * (2 - nu) * (1 + nu))).epsilon(1e-14));
    CHECK(damping_beta(1.0) == 0.0);
    const double l = std::log(0.5);
    CHECK(damping_beta(0.5) == rel(l / std::hypot(l, std::numbers::pi)).epsilon(1e-14));
}

TEST_CASE("pair force against the closed form: Hertz spring, damping, first tangential step") {
    const double dt = 1e-7, delta = 2e-6, vn = -0.3, vt = 0.1, e = 0.8;
    particle_system s;
    const material m{Y, nu};
    s.pp = contact_constants::make(m, m, e, 0.5);
    s.gravity[2] = 0;
    s.dt = dt;
    // i at +x, j at -x: n = +x; v_rel = v_i - v_j = (vn, vt, 0).
    s.add(r - 0.5 * delta, 0, 0, r, rho, 0.5 * vn, 0.5 * vt, 0);
    s.add(-r + 0.5 * delta, 0, 0, r, rho, -0.5 * vn, -0.5 * vt, 0);
    s.rebuild();
    s.compute_forces();
    const std::size_t i = s.index_of(0), j = s.index_of(1);
    const double Ys = Y / (2 * (1 - nu * nu)), Gs = Y / (4 * (2 - nu) * (1 + nu));
    const double Rs = r / 2, ms = 0.5 * rho * 4.0 / 3 * std::numbers::pi * r * r * r;
    const double beta = std::log(e) / std::sqrt(std::log(e) * std::log(e) + std::numbers::pi * std::numbers::pi);
    const double gn = -2 * std::sqrt(5.0 / 6) * beta * std::sqrt(2 * Ys * std::sqrt(Rs * delta) * ms);
    const double gt = -2 * std::sqrt(5.0 / 6) * beta * std::sqrt(8 * Gs * std::sqrt(Rs * delta) * ms);
    const double fn = 4.0 / 3 * Ys * std::sqrt(Rs) * std::pow(delta, 1.5) - gn * vn;
    const double kt = 8 * Gs * std::sqrt(Rs * delta);
    const double ft = -kt * vt * dt - gt * vt; // below the Coulomb limit here
    REQUIRE(std::abs(ft) < 0.5 * fn);
    CHECK(s.fx[i] == rel(fn).epsilon(1e-12));
    CHECK(s.fx[j] == rel(-fn).epsilon(1e-12));
    CHECK(s.fy[i] == rel(ft).epsilon(1e-12));
    // Torque on i: (-cr n) x F_t, cr = r - delta/2.
    CHECK(s.tz[i] == rel(-(r - 0.5 * delta) * ft).epsilon(1e-12));
    CHECK(s.tz[j] == rel(-(r - 0.5 * delta) * ft).epsilon(1e-12));
    // Elastic energy 8/15 Y* sqrt(R*) delta^(5/2).
    CHECK(s.tally.elastic_normal == rel(8.0 / 15 * Ys * std::sqrt(Rs) * std::pow(delta, 2.5)).epsilon(1e-12));

    // Coulomb limit: a large tangential velocity saturates at mu |F_n| with the history reset.
    particle_system c;
    c.pp = contact_constants::make(m, m, 1.0, 0.5);
    c.gravity[2] = 0;
    c.dt = 1e-5;
    c.add(r - 0.5 * delta, 0, 0, r, rho, 0, 5.0, 0);
    c.add(-r + 0.5 * delta, 0, 0, r, rho, 0, -5.0, 0);
    c.rebuild();
    c.compute_forces();
    const std::size_t a = c.index_of(0);
    const double fn0 = 4.0 / 3 * Ys * std::sqrt(Rs) * std::pow(delta, 1.5);
    CHECK(c.fy[a] == rel(-0.5 * fn0).epsilon(1e-12));
    CHECK(std::hypot(c.shear[0], c.shear[1], c.shear[2]) == rel(0.5 * fn0 / kt).epsilon(1e-12));
}

TEST_CASE("head-on collision reproduces e within 1% (e = 0.5 and 0.95)") {
    for (double e : {0.5, 0.95}) {
        const auto [e_measured, tc] = collide(e, 1.0, 2e-7);
        INFO("e = " << e << ", measured " << e_measured);
        CHECK(e_measured == rel(e).epsilon(0.01));
    }
    // LIGGGHTS' limitForce (no attraction at the end of the contact) raises e: the damping
    // law was derived for the unclipped force. Independent ODE integration: 0.5503, 0.9505.
    CHECK(collide(0.5, 1.0, 2e-7, true).first == rel(0.5503).epsilon(0.002));
    CHECK(collide(0.95, 1.0, 2e-7, true).first == rel(0.9505).epsilon(0.0005));
}

TEST_CASE("elastic collision lasts the Hertz contact time 2.9432 delta_max / v") {
    const material m{Y, nu};
    const double Ys = effective_young(m, m), ms = 0.5 * rho * 4.0 / 3 * std::numbers::pi * r * r * r;
    for (double v : {0.1, 1.0}) {
        const double th = hertz_contact_time(Ys, r / 2, ms, v);
        const auto [e_measured, tc] = collide(1.0, v, th / 2000);
        INFO("v = " << v << " t_H = " << th << " measured " << tc);
        CHECK(tc == rel(th).epsilon(0.002));
        CHECK(e_measured == rel(1.0).epsilon(1e-4));
    }
}

namespace {
// A sphere resting on the plane z = 0 under gravity g tilted by theta about y.
particle_system tilted(double theta, double mu, bool frozen) {
    particle_system s;
    const material m{Y, nu};
    s.pp = s.pw = contact_constants::make(m, m, 0.95, mu);
    s.gravity[0] = 9.81 * std::sin(theta);
    s.gravity[1] = 0;
    s.gravity[2] = -9.81 * std::cos(theta);
    s.dt = 2e-6;
    s.walls.base = true;
    s.walls.plugged = true;
    s.walls.silo_radius = 1.0;
    const double mass = rho * 4.0 / 3 * std::numbers::pi * r * r * r;
    // Start at the static overlap: m g cos(theta) = 4/3 Y* sqrt(r) delta^(3/2).
    const double Ys = effective_young(m, m);
    const double delta = std::pow(mass * 9.81 * std::cos(theta) / (4.0 / 3 * Ys * std::sqrt(r)), 2.0 / 3);
    s.add(0, 0, r - delta, r, rho);
    if (frozen) s.edit([](auto& a) { a.inv_inertia[0] = 0; }); // no rotation: a block-like slider
    s.initialise();
    return s;
}
} // namespace

TEST_CASE("tilted plane: a non-rotating sphere sticks below tan(theta) = mu and slides above") {
    const double mu = 0.5;
    for (double f : {0.9, 1.1}) {
        const double theta = std::atan(f * mu);
        particle_system s = tilted(theta, mu, true);
        for (int k = 0; k < 5000; ++k) s.step(); // 10 ms: transients of the spring die out
        const double x1 = s.x[0], v1 = s.vx[0], t1 = s.time;
        for (int k = 0; k < 10000; ++k) s.step();
        const double a = (s.vx[0] - v1) / (s.time - t1);
        INFO("tan(theta)/mu = " << f << " displacement " << s.x[0] << " a " << a);
        if (f < 1) {
            // Stuck: only the tangential spring's damped oscillation (~m g sin(theta)/k_t
            // = 2e-8 m), no creep; a slider would have moved a g t^2/2 > 1e-5 m.
            CHECK(std::abs(s.x[0] - x1) < 5e-9);
        } else {
            const double expected = 9.81 * (std::sin(theta) - mu * std::cos(theta));
            CHECK(a == rel(expected).epsilon(0.01));
        }
    }
}

TEST_CASE("tilted plane: a free sphere rolls below tan(theta) = 7/2 mu, slips above") {
    const double mu = 0.1;
    for (double f : {0.8, 1.25}) {
        const double theta = std::atan(f * 3.5 * mu);
        particle_system s = tilted(theta, mu, false);
        for (int k = 0; k < 5000; ++k) s.step();
        const double v1 = s.vx[0], t1 = s.time;
        for (int k = 0; k < 10000; ++k) s.step();
        const double a = (s.vx[0] - v1) / (s.time - t1);
        const double expected = f < 1 ? 5.0 / 7 * 9.81 * std::sin(theta)
                                       : 9.81 * (std::sin(theta) - mu * std::cos(theta));
        INFO("f = " << f << " a = " << a << " expected " << expected);
        CHECK(a == rel(expected).epsilon(0.01));
    }
}

TEST_CASE("time step: the Verlet bound 2/omega is a sharp blow-up; the silo refuses dt beyond the safe limit") {
    // A sphere pressed on the plane by strong gravity: linearised stiffness S_n(delta_0).
    const material m{Y, nu};
    const double g = 1e4, Ys = effective_young(m, m);
    const double mass = rho * 4.0 / 3 * std::numbers::pi * r * r * r;
    const double delta0 = std::pow(mass * g / (4.0 / 3 * Ys * std::sqrt(r)), 2.0 / 3);
    const double omega = std::sqrt(2 * Ys * std::sqrt(r * delta0) / mass);
    auto amplitude = [&](double dt) {
        particle_system s;
        s.pp = s.pw = contact_constants::make(m, m, 1.0, 0.0);
        s.gravity[2] = -g;
        s.dt = dt;
        s.walls.base = true;
        s.walls.silo_radius = 1;
        s.add(0, 0, r - delta0 * 1.001, r, rho);
        s.initialise();
        double amp = 0;
        for (int k = 0; k < 400; ++k) {
            s.step();
            amp = std::max(amp, std::abs(s.z[0] - (r - delta0)));
        }
        return amp / (1e-3 * delta0);
    };
    const double bound = 2 / omega;
    CHECK(amplitude(0.97 * bound) < 50);  // bounded (phase error only)
    CHECK(amplitude(1.03 * bound) > 1e3); // exponential growth just beyond
    // The closed-form bound used by the silo check, at the peak overlap of an impact.
    const double v = 0.5, dmax = hertz_peak_overlap(Ys, r, mass, v);
    CHECK(verlet_stability_bound(Ys, r, mass, v) ==
          rel(2 / std::sqrt(2 * Ys * std::sqrt(r * dmax) / mass)).epsilon(1e-12));

    silo_config c;
    c.grains = 50;
    const auto L = silo_simulation::time_step_limits_for(c, 0.02);
    CHECK(L.safe == rel(std::min(0.4 * L.rayleigh_time, 0.5 * L.verlet_bound)).epsilon(1e-15));
    CHECK(L.rayleigh_time == rel(std::numbers::pi * 0.475e-3 * std::sqrt(2500 / (70e6 / 2.5)) /
                                             (0.1631 * 0.25 + 0.8766)).epsilon(1e-12));
    c.dt = 5e-6; // the paper's step is accepted
    CHECK_NOTHROW(silo_simulation{c});
    c.dt = 1.01 * silo_simulation{c}.limits.safe;
    CHECK_THROWS_AS(silo_simulation{c}, grandis::invalid_parameter);
    try {
        silo_simulation bad{c};
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == "dt");
        CHECK(e.value() == c.dt);
    }
}
