#pragma once
// The DEM scene flags shared by `grandis dem` and `grandis liggghts`: geometry, material,
// piston, grain count, time step, seed, discharge time and sample interval, bound to a
// dem::silo_config, and the map from the kernel's parameter names to these flags.
#include <map>
#include <string>

#include <grandis/dem/dem.hpp>

#include "cli.hpp"

namespace grandis::cli {

/// The kernel's parameter names (grandis::invalid_parameter) -> the DEM subcommands' flags.
inline std::string dem_flag(const std::string& parameter) {
    static const std::map<std::string, std::string> flags = {
        {"grains", "--grains"},       {"threads", "--threads"},           {"dt", "--dt"},
        {"t_max", "--t-max"},         {"vtk_every", "--vtk-every"},       {"checkpoint_every", "--checkpoint-every"},
        {"polydispersity", "--polydispersity"}, {"ke_threshold", "--ke-threshold"},
        {"sample_interval", "--sample-interval"}, {"progress_every", "--progress-every"},
        {"seed", "--seed"},           {"limit_force", "--limit-force"},   {"reinsert", "--reinsert"},
        {"settle_time", "--settle-time"}, {"discharge_time", "--t-max"}, {"piston_settle_time", "--piston-settle-time"},
        {"print_interval", "--sample-interval"}, {"static_window", "--static-window"},
        {"contact_law", "--contact-law"}, {"characteristic_velocity", "--characteristic-velocity"},
    };
    auto it = flags.find(parameter);
    return it != flags.end() ? it->second : flag_for_parameter(parameter);
}

/// A DEM scene read from the command line. Register with add_flags(), parse, then
/// finish() checks the counts and copies them into `config`. Not copyable: the parser
/// holds pointers into it.
struct dem_scene {
    dem::silo_config config; ///< the scene (and run settings the flags do not touch)
    int grains{static_cast<int>(config.grains)};
    std::uint64_t seed{1};
    bool limit_force{false};
    std::string contact_law{"hertz"};

    dem_scene() = default;
    dem_scene(const dem_scene&) = delete;
    dem_scene& operator=(const dem_scene&) = delete;

    /// Registers the scene flags; their defaults are the current values of `config`.
    /// fixed_discharge: --t-max is a fixed discharge time (a LIGGGHTS deck), not a limit.
    void add_flags(options& o, bool fixed_discharge = false) {
        add_scene_parameter_flags(o, config.physics, used_by_dem);
        o.add("grains", grains, "count", "number of grains");
        o.add("polydispersity", config.polydispersity, "1", "radii uniform in r (1 +- p)");
        o.add("dt", config.dt, "s", "time step (0: 0.75 of the safe limit from the Rayleigh and Hertz times)");
        o.add("seed", seed, "int", "random seed of insertion and re-insertion, in [0, 2^64 - 1] (a study's seeds)");
        o.add_switch("limit-force", limit_force, "clip attractive normal forces (LIGGGHTS limitForce on)");
        o.add("contact-law", contact_law, "hertz|hooke",
              "contact law: LIGGGHTS' model hertz tangential history, or model hooke tangential history (a linear "
              "spring, see --characteristic-velocity)");
        o.add("characteristic-velocity", config.characteristic_velocity, "m/s",
              "the Hooke law's characteristic velocity V (LIGGGHTS' characteristicVelocity, >= 0.01): its spring is the "
              "secant stiffness of a Hertz impact at V (read with --contact-law hooke only)");
        o.add("t-max", config.t_max, "s",
              fixed_discharge ? "discharge time (> 0)" : "discharge time limit (0: until emptied or clogged, at most 600 s)");
        o.add("sample-interval", config.sample_interval, "s", "interval of the time series");
        if (!fixed_discharge)
            o.add("piston-end-height", config.piston_end_height, "m",
                  "end a forced discharge (outcome piston_down) once the piston's face is this close to the base: the "
                  "last layers, which a heavy piston crushes, are left out (0: off)");
    }

    /// After parsing: the counts checked (usage_error naming the flag) and copied.
    void finish() {
        if (grains < 1) throw usage_error("flag --grains: " + std::to_string(grains) + " is not a positive count");
        config.grains = static_cast<std::size_t>(grains);
        config.seed = seed;
        config.limit_force = limit_force;
        const auto law = dem::contact_model_of(contact_law);
        if (!law)
            throw usage_error("--contact-law = '" + contact_law + "' is invalid: valid range is one of " +
                              dem::contact_model_names);
        config.contact_law = *law;
    }
};

} // namespace grandis::cli
