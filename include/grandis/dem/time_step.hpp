#pragma once
// The checks of a silo configuration before a run: the time-step limits of its grains
// (Rayleigh time, Hertz contact time, the velocity-Verlet bound at the largest impact and
// under the static load: silo_time_step_limits), the stiffness rules (impact and load
// overlaps: check_silo_stiffness), the time step's range (check_silo_time_step), the
// discharge time's (check_silo_t_max) and the run settings' (check_silo_config).

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include <grandis/core/error.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/dem/contact.hpp>
#include <grandis/dem/hooke.hpp>
#include <grandis/dem/silo_config.hpp>

namespace grandis::dem {

/// Computes the time-step limits for grains of this configuration.
inline time_step_limits silo_time_step_limits(const silo_config& c, double fill_top) {
    const auto& g = c.physics.grains;
    const material m{g.young_modulus, g.poisson_ratio};
    const double rmin = 0.5 * g.diameter * (1 - c.polydispersity);
    const double mmin = g.material_density * std::numbers::pi / 6 * std::pow(2 * rmin, 3);
    const double Y = effective_young(m, m);
    double v = c.max_impact_speed;
    if (v == 0)
        v = std::sqrt((c.pour ? c.pour_speed * c.pour_speed : 0.0) + 2 * c.physics.gravity * (fill_top + c.removal_depth)) + 0.1;
    time_step_limits L{};
    L.impact_speed = v;
    L.rayleigh_time = rayleigh_time(rmin, g.material_density, m);
    // Pair (R* = r/2, m* = m/2) and wall (R* = r, m* = m) contacts: the stiffer bounds dt.
    L.verlet_bound = std::min(verlet_stability_bound(Y, rmin / 2, mmin / 2, v), verlet_stability_bound(Y, rmin, mmin, v));
    L.hertz_time = std::min(hertz_contact_time(Y, rmin / 2, mmin / 2, v), hertz_contact_time(Y, rmin, mmin, v));
    // delta_max / d does not depend on the grain size (delta_max scales with r).
    L.impact_overlap = hertz_peak_overlap(Y, rmin, mmin, v) / (2 * rmin);
    // The static load: the whole weight and the piston on the base (no wall friction).
    const double column_mass = static_cast<double>(c.grains) * grain_mass(c.physics);
    L.load_pressure = c.physics.gravity * (column_mass + c.physics.piston_mass) / silo_area(c.physics);
    const double load_force = L.load_pressure * g.diameter * g.diameter;
    const double load_delta = hertz_static_overlap(Y, rmin / 2, load_force);
    L.load_overlap = load_delta / (2 * rmin);
    // The loaded contact's stiffness bounds dt as well (a heavy piston squeezes the grains).
    L.verlet_bound = std::min(L.verlet_bound, verlet_stability_bound_at_overlap(Y, rmin / 2, mmin / 2, load_delta));
    if (c.contact_law == contact_model::hooke) {
        // The linear spring: k_n of the pair (R* = r/2, m* = m/2) and the wall (R* = r,
        // m* = m), the same at any overlap: omega^2 = k_n / m*, the undamped impact's
        // peak overlap v sqrt(m* / k_n), its duration pi sqrt(m* / k_n), the static
        // overlap F / k_n.
        const contact_constants cc = contact_constants::make(m, m, 1.0, 0.0, false, c.characteristic_velocity);
        const double kn_pair = hooke(cc, rmin / 2, mmin / 2).kn, kn_wall = hooke(cc, rmin, mmin).kn;
        L.verlet_bound = std::min(hooke_verlet_bound(kn_pair, mmin / 2), hooke_verlet_bound(kn_wall, mmin));
        L.hertz_time = std::numbers::pi * std::min(std::sqrt(mmin / 2 / kn_pair), std::sqrt(mmin / kn_wall));
        L.impact_overlap = v * std::sqrt(mmin / kn_wall) / (2 * rmin);
        L.load_overlap = load_force / kn_pair / (2 * rmin);
    }
    L.safe = std::min(c.safe_rayleigh_fraction * L.rayleigh_time, c.safe_verlet_fraction * L.verlet_bound);
    L.recommended = 0.75 * L.safe;
    L.minimum = c.min_dt_fraction * L.safe;
    return L;
}

/// Refuses grains too soft for the run: an impact at the expected speed or the static
/// load would push contacts beyond the overlaps Hertz' law describes (the run would
/// stop, or grains pass through each other and the walls). Names the Young modulus,
/// or the piston mass where the column alone would be fine.
inline void check_silo_stiffness(const silo_config& c, const time_step_limits& L) {
    const double Y = c.physics.grains.young_modulus;
    // delta_max ~ Y^(-2/5) (hertz_peak_overlap), the static delta ~ (F / Y)^(2/3)
    // (hertz_static_overlap): the smallest Y for each rule, and the load allowed.
    // Hooke (k_n ~ Y^(4/5) at a fixed V): the impact overlap ~ Y^(-2/5) as Hertz's, the
    // static one ~ F / Y^(4/5).
    const bool hooke_law = c.contact_law == contact_model::hooke;
    const double Y_impact = Y * std::pow(L.impact_overlap / c.max_overlap_fraction, 2.5);
    const double Y_load = Y * std::pow(L.load_overlap / c.load_overlap_fraction, hooke_law ? 1.25 : 1.5);
    const double load_ratio = std::pow(c.load_overlap_fraction / L.load_overlap, hooke_law ? 1.0 : 1.5); // allowed / actual
    const double column_mass = static_cast<double>(c.grains) * grain_mass(c.physics);
    const double Mp_max = load_ratio * (column_mass + c.physics.piston_mass) - column_mass;
    std::ostringstream os;
    os.precision(4);
    const bool impact_bad = L.impact_overlap > c.max_overlap_fraction, load_bad = L.load_overlap > c.load_overlap_fraction;
    if (!impact_bad && load_bad && c.physics.piston_mass > 0 && Mp_max > 0) {
        os << "[0, " << Mp_max << "] kg at Y = " << Y << " Pa: the base pressure " << L.load_pressure
           << " Pa squeezes the contacts by " << L.load_overlap << " d, beyond " << c.load_overlap_fraction << " d";
        throw invalid_parameter("piston_mass", c.physics.piston_mass, os.str());
    }
    if (impact_bad || load_bad) {
        os << "[" << std::max(Y_impact, Y_load) << ", inf) Pa: an impact at " << L.impact_speed << " m/s overlaps "
           << L.impact_overlap << " d (at most " << c.max_overlap_fraction << " d), the base pressure "
           << L.load_pressure << " Pa squeezes the contacts by " << L.load_overlap << " d (at most "
           << c.load_overlap_fraction << " d)";
        throw invalid_parameter("young_modulus", Y, os.str());
    }
}

/// Refuses a time step beyond the safe limit, or so far below it that the run would
/// not end (more than 1 / min_dt_fraction times the steps it needs).
inline void check_silo_time_step(double dt, const time_step_limits& L) {
    if (!(dt >= L.minimum) || !std::isfinite(dt) || dt > L.safe) {
        std::ostringstream os;
        os.precision(4);
        os << "[" << L.minimum << ", " << L.safe << "] s: at most min(0.4 Rayleigh time " << L.rayleigh_time
           << " s, 0.5 Verlet stability bound " << L.verlet_bound << " s at impact speed " << L.impact_speed
           << " m/s and under the static load), at least " << L.minimum / L.safe << " of that";
        throw invalid_parameter("dt", dt, os.str());
    }
}


/// The most steps of discharge t_max may ask for.
inline constexpr double silo_max_discharge_steps = 0x1p50;
/// The clock advances by time += dt: beyond 2^52 steps dt falls below half an ulp of
/// the time and the run would never end. At most 2^50 steps of discharge keeps a
/// factor 4 for settling and the rounding of the sum (a bad dt is refused by name
/// elsewhere; dt = 0, not yet chosen, is checked once it is).
inline void check_silo_t_max(const silo_config& c) {
    if (c.dt > 0 && std::isfinite(c.dt) && c.t_max > silo_max_discharge_steps * c.dt) {
        std::ostringstream os;
        os.precision(4);
        os << "[0, " << silo_max_discharge_steps * c.dt << "] s: at most 2^50 steps of dt = " << c.dt
           << " s, beyond which the simulated time stops advancing";
        throw invalid_parameter("t_max", c.t_max, os.str());
    }
}

/// Checks a configuration's run settings (the scene's physics is validate()'s) and resolves
/// skin = 0 to 0.1 d: invalid_parameter naming the field, its value and its range.
inline void check_silo_config(silo_config& cfg) {
    if (cfg.grains < 1 || cfg.grains > 50'000'000)
        throw invalid_parameter("grains", static_cast<double>(cfg.grains), "[1, 5e7]");
    if (!(cfg.polydispersity >= 0 && cfg.polydispersity < 0.5))
        throw invalid_parameter("polydispersity", cfg.polydispersity, "[0, 0.5)");
    {
        // The smallest grain's mass, moment of inertia and their inverses must be normal
        // numbers (a density of 1e-320 kg/m^3 gives a mass of 0).
        const double dmin = cfg.physics.grains.diameter * (1 - cfg.polydispersity);
        const double volume = std::numbers::pi / 6 * dmin * dmin * dmin;
        constexpr double min_mass = 1e-250, max_mass = 1e250; // kg: I = m d^2 / 10 and 1 / I stay normal
        const double mass = cfg.physics.grains.material_density * volume;
        if (!(mass >= min_mass && mass <= max_mass)) {
            std::ostringstream os;
            os.precision(4);
            os << "[" << min_mass / volume << ", " << max_mass / volume << "] kg/m^3 for grains of " << dmin
               << " m: the smallest grain's mass in [1e-250, 1e250] kg";
            throw invalid_parameter("material_density", cfg.physics.grains.material_density, os.str());
        }
    }
    if (cfg.threads < 1 || cfg.threads > 1024) throw invalid_parameter("threads", cfg.threads, "[1, 1024]");
    if (cfg.skin == 0) cfg.skin = 0.1 * cfg.physics.grains.diameter;
    if (!(cfg.skin > 0 && cfg.skin < cfg.physics.grains.diameter))
        throw invalid_parameter("skin", cfg.skin, "(0, d) m (0: 0.1 d)");
    if (!(cfg.max_overlap_fraction > 0 && cfg.max_overlap_fraction <= 0.5))
        throw invalid_parameter("max_overlap_fraction", cfg.max_overlap_fraction, "(0, 0.5]");
    if (!(cfg.load_overlap_fraction > 0 && cfg.load_overlap_fraction <= cfg.max_overlap_fraction))
        throw invalid_parameter("load_overlap_fraction", cfg.load_overlap_fraction, "(0, max_overlap_fraction]");
    if (!(cfg.min_dt_fraction > 0 && cfg.min_dt_fraction <= 1))
        throw invalid_parameter("min_dt_fraction", cfg.min_dt_fraction, "(0, 1]");
    if (!(cfg.ke_threshold > 0)) throw invalid_parameter("ke_threshold", cfg.ke_threshold, "(0, inf) J");
    if (!(cfg.sample_interval > 0)) throw invalid_parameter("sample_interval", cfg.sample_interval, "(0, inf) s");
    if (!(cfg.t_max >= 0)) throw invalid_parameter("t_max", cfg.t_max, "[0, inf) s");
    if (!(cfg.piston_end_height >= 0 && std::isfinite(cfg.piston_end_height)))
        throw invalid_parameter("piston_end_height", cfg.piston_end_height, "[0, inf) m (0: off)");
    check_silo_t_max(cfg); // again once dt = 0 is resolved
    if (!(cfg.vtk_every >= 0)) throw invalid_parameter("vtk_every", cfg.vtk_every, "[0, inf) s");
    if (!(cfg.progress_every > 0 && std::isfinite(cfg.progress_every)))
        throw invalid_parameter("progress_every", cfg.progress_every, "(0, inf) s");
    if (!(cfg.checkpoint_every >= 0))
        throw invalid_parameter("checkpoint_every", cfg.checkpoint_every, "[0, inf) s");
    if (cfg.reinsert && cfg.physics.piston_mass > 0)
        throw invalid_parameter("piston_mass", cfg.physics.piston_mass, "0 kg when re-inserting grains");
    if (!(cfg.max_impact_speed >= 0))
        throw invalid_parameter("max_impact_speed", cfg.max_impact_speed, "[0, inf) m/s");
    if (cfg.contact_law != contact_model::hertz && cfg.contact_law != contact_model::hooke)
        throw invalid_parameter("contact_law", static_cast<int>(cfg.contact_law), "0 (hertz) or 1 (hooke)");
    if (cfg.contact_law == contact_model::hooke &&
        !(cfg.characteristic_velocity >= 0.01 && std::isfinite(cfg.characteristic_velocity)))
        throw invalid_parameter("characteristic_velocity", cfg.characteristic_velocity,
                                "[0.01, inf) m/s (LIGGGHTS requires characteristicVelocity >= 1e-2 in SI units)");
}

} // namespace grandis::dem
