#pragma once
// The checkpoint of a silo run: the scene it records (silo_scene_fields; a restart must
// give the same values), the protocol's state after the particles in archive order
// (silo_checkpoint::fields), and writing and reading the whole run (silo_checkpoint::save,
// load, with the checks that a loaded state is one this program produces). The particle
// system's part is io.hpp's (save_system, load_system); the file format is io.hpp's
// archive_out and archive_in. silo_checkpoint works on a silo_simulation (protocol.hpp),
// whose friend it is; it is written for any `Sim` with its members, so that this header
// comes before the class.

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>

#include <grandis/core/error.hpp>
#include <grandis/core/scene_parameters.hpp>
#include <grandis/dem/contact.hpp>
#include <grandis/dem/io.hpp>
#include <grandis/dem/outputs.hpp>
#include <grandis/dem/silo_config.hpp>
#include <grandis/dem/time_step.hpp>

namespace grandis::dem {

/// The scene of a run, as (parameter name, field) pairs: saved in the checkpoint, and
/// a restart must give the same values (the names are invalid_parameter's).
template <class Config, class F>
void silo_scene_fields(Config& c, F&& f) {
    // the physical parameters of the scene, in the table's order (core/scene_parameters.hpp;
    // the names are string literals there, so name.data() ends in a NUL)
    for_each_scene_parameter(c.physics, [&f](const scene_parameter& p, auto& field) {
        if (p.use & physical) f(p.name.data(), field);
    });
    f("grains", c.grains);
    f("polydispersity", c.polydispersity);
    f("skin", c.skin);
    f("seed", c.seed);
    f("reinsert", c.reinsert);
    f("limit_force", c.limit_force);
    f("pour", c.pour);
    f("pour_speed", c.pour_speed);
    f("ke_threshold", c.ke_threshold);
    f("settle_max_time", c.settle_max_time);
    f("static_window", c.static_window);
    f("sample_interval", c.sample_interval);
    f("smooth_samples", c.smooth_samples);
    f("stall_time", c.stall_time);
    f("removal_depth", c.removal_depth);
    f("max_impact_speed", c.max_impact_speed);
    f("safe_rayleigh_fraction", c.safe_rayleigh_fraction);
    f("safe_verlet_fraction", c.safe_verlet_fraction);
    f("steady_from", c.steady_from);
    f("steady_to", c.steady_to);
    f("steady_skip", c.steady_skip);
}

/// Saving and loading a silo run (silo_simulation::save, restart, from_settled).
struct silo_checkpoint {
    /// The protocol's state after the particles, the RNG and the phase, in archive order:
    /// one list for save() and load().
    template <class Archive, class Self>
    static void fields(Archive& a, Self& self) {
        auto& r = self.res;
        a.fields(r.settled, r.settle_time, r.bulk_density, r.packing_fraction, r.fill_height, r.slab_lo, r.slab_hi,
                 r.base_pressure_static, r.wall_force_static, r.base_pressure_piston);
        a.fields(self.phase_start_, self.t_unplug_, self.last_removal_, self.fill_.top_of_fill, self.cfg.dt, self.next_sample_,
                 self.next_vtk_, self.next_checkpoint_, self.vtk_count_, self.acc_, self.acc_steps_, self.prev_, self.window_,
                 self.removed_seen_, self.static_acc_, self.static_steps_, self.cum_, self.q_hist_, self.inserted_u_,
                 self.discharged_mass_, self.discharged_n_, self.steps_discharge_);
        a.each(self.fill_.pending, [](auto& ar, auto& q) { ar.fields(q.x, q.y, q.z, q.r, q.vx, q.vy); });
        a.fields(self.fill_.layer_end, self.fill_.pour_layer, self.fill_.pour_next, self.fill_.pour_layer_spacing, self.fill_.last_insert,
                 self.out_.bytes);
        if (a.version() >= 4) a.fields(self.threads_ran_); // the team that ran (0: no step yet)
    }

    /// The contact law and its characteristic velocity saved after the scene (format 5;
    /// a file of version 2-4 holds a Hertz run): `check(name, given, saved, saved's text)`
    /// for the law, and for the characteristic velocity when the law is Hooke's. Reads
    /// them from `a` and compares them with c's.
    template <class F>
    static void law_fields(const silo_config& c, archive_in& a, F&& check) {
        contact_model law = contact_model::hertz;
        double v = 0;
        if (a.version() >= 5) a.fields(law, v);
        if (law != contact_model::hertz && law != contact_model::hooke)
            a.fail("contact law " + std::to_string(static_cast<int>(law)) + " is not one of 0 (hertz), 1 (hooke)");
        check("contact_law", static_cast<int>(c.contact_law), static_cast<int>(law), std::string(contact_model_name(law)));
        if (law == contact_model::hooke) check("characteristic_velocity", c.characteristic_velocity, v, shortest(v));
    }

    /// The scene saved in the checkpoint read by `a`: c with the fields of
    /// silo_scene_fields() and the contact law (law_fields) replaced by the saved values.
    static silo_config saved_scene(archive_in& a, silo_config c) {
        silo_scene_fields(c, [&a](const char*, auto& field) { a.get(field); });
        contact_model law = contact_model::hertz;
        double v = c.characteristic_velocity;
        if (a.version() >= 5) a.fields(law, v);
        c.contact_law = law;
        c.characteristic_velocity = v;
        return c;
    }

    /// The shortest text that reads back as v ("on"/"off" for a bool).
        template <class T>
        static std::string shortest(T v) {
            if constexpr (std::is_same_v<T, bool>) {
                return v ? "on" : "off";
            } else {
                char buf[64];
                const auto r = std::to_chars(buf, buf + sizeof buf, v);
                return std::string(buf, r.ptr);
            }
        }

        /// The valid range of a scene field that differs from the checkpoint's: its saved value.
        static std::string saved_value(const std::string& value, const std::string& checkpoint) {
            return value + ", the value saved in checkpoint " + checkpoint + " (a run from a saved state continues its scene)";
        }

    /// Writes the whole state of s to `path` atomically (archive_out::commit): the scene,
    /// the particle system, the random generator, the phase and the protocol's state. The
    /// outputs are flushed first and their lengths saved, so a restart cuts them back to
    /// this step.
    template <class Sim>
    static void save(Sim& s, const std::string& path, std::uint32_t format_version) {
        if (format_version == 0) format_version = checkpoint_format::version_for(s.cfg.contact_law);
        if (format_version < 5 && s.cfg.contact_law != contact_model::hertz)
            throw std::invalid_argument("checkpoint format version " + std::to_string(format_version) +
                                        " holds no contact law but Hertz's; the law " + contact_model_name(s.cfg.contact_law) +
                                        " needs version 5");
        s.out_.record_lengths();
        archive_out a(format_version);
        silo_scene_fields(s.cfg, [&a](const char*, const auto& v) { a.put(v); });
        if (a.version() >= 5) a.fields(s.cfg.contact_law, s.cfg.characteristic_velocity);
        save_system(a, s.sys);
        std::ostringstream r;
        r << s.rng;
        a.put(r.str());
        a.put(static_cast<int>(s.ph));
        fields(a, s);
        a.commit(path);
        s.last_checkpoint_ = path;
        s.last_checkpoint_time_ = s.sys.time;
    }

    /// Reads a checkpoint over s (an unfilled simulation) and checks it against `fresh`,
    /// a new simulation of the configuration given for the restart: the scene must be the
    /// same, and every array, index, phase and value one this program can produce.
    template <class Sim>
    static void load(Sim& s, const std::string& path, const Sim& fresh, double dt_given) {
        archive_in a(path);
        s.loaded_from_ = path;
        silo_scene_fields(s.cfg, [&a](const char* name, const auto& given) {
            std::remove_cvref_t<decltype(given)> saved{};
            a.get(saved);
            if (saved != given)
                throw scene_mismatch(name, static_cast<double>(given), saved_value(shortest(saved), a.path()));
        });
        law_fields(s.cfg, a, [&a](const char* name, const auto& given, const auto& saved, const std::string& shown) {
            if (saved != given) throw scene_mismatch(name, static_cast<double>(given), saved_value(shown, a.path()));
        });
        load_system(a, s.sys, s.cfg.grains);
        std::string r;
        a.get(r);
        std::istringstream rs(r);
        rs >> s.rng;
        if (!rs) a.fail("the random generator's state does not parse");
        int p = 0;
        a.get(p);
        if (p < static_cast<int>(phase::settling) || p > static_cast<int>(phase::done))
            a.fail("phase " + std::to_string(p) + " is not one of 0 (settling) to 4 (done)");
        s.ph = static_cast<phase>(p);
        fields(a, s);
        a.finish();
        check(s, a, fresh, dt_given);
        // Only a held run saves a measured column still in the static phase (the others
        // leave it in the step that measures it).
        s.held_ = s.ph == phase::static_measure && s.sys.time - s.phase_start_ >= s.cfg.static_window;
        s.sys.threads = s.cfg.threads;
        s.sys.energy_tally = s.cfg.energy_balance;
        s.resumed_ = true;
        s.saved_threads_ = s.threads_ran_;
        s.last_checkpoint_ = path;
        s.last_checkpoint_time_ = s.sys.time;
        if (s.ph == phase::discharging) {
            // Speed is measured over the resumed part only.
            s.steps_discharge_ = 0;
            s.discharge_wall_start_ = std::chrono::steady_clock::now();
            s.discharge_clock_running_ = true;
        }
        s.res.dt = s.cfg.dt;
        s.res.threads = s.cfg.threads;
        s.res.grains = s.cfg.grains;
    }

    /// The loaded state against the fresh run of the same scene (same walls, contact
    /// constants, fill, pour schedule) and the rules of a fresh run (the time step).
    template <class Sim>
    static void check(Sim& s, const archive_in& a, const Sim& fresh, double dt_given) {
        const auto& w = s.sys.walls;
        const auto& fw = fresh.sys.walls;
        if (w.side != fw.side || w.base != fw.base || w.silo_radius != fw.silo_radius ||
            w.orifice_radius != fw.orifice_radius || w.removal_z != fw.removal_z)
            a.fail("the walls differ from the scene's");
        const bool piston_expected = s.cfg.physics.piston_mass > 0 && s.ph >= phase::piston_settling;
        if (w.plugged != (s.ph < phase::discharging) || w.piston != piston_expected)
            a.fail(std::string("the plug or piston state does not fit the phase ") + phase_name(s.ph));
        if (w.piston && !(w.piston_mass == s.cfg.physics.piston_mass && w.piston_radius > 0 && w.piston_radius < w.silo_radius))
            a.fail("the piston differs from the scene's");
        auto same = [](const contact_constants& u, const contact_constants& v) {
            return u.Y_eff == v.Y_eff && u.G_eff == v.G_eff && u.beta == v.beta && u.friction == v.friction &&
                   u.limit_force == v.limit_force && u.characteristic_velocity == v.characteristic_velocity;
        };
        if (s.sys.law != fresh.sys.law) a.fail("the contact law differs from the scene's");
        if (!same(s.sys.pp, fresh.sys.pp) || !same(s.sys.pw, fresh.sys.pw)) a.fail("the contact constants differ from the scene's");
        for (int k = 0; k < 3; ++k)
            if (s.sys.gravity[k] != fresh.sys.gravity[k]) a.fail("gravity differs from the scene's");
        if (s.sys.skin != s.cfg.skin) a.fail("the Verlet skin differs from the scene's");
        if (s.fill_.top_of_fill != fresh.fill_.top_of_fill || s.fill_.layer_end != fresh.fill_.layer_end ||
            s.fill_.pour_layer_spacing != fresh.fill_.pour_layer_spacing || s.sys.profile_dz != fresh.sys.profile_dz ||
            s.sys.profile_force.size() != fresh.sys.profile_force.size())
            a.fail("the fill (column height, pour layers, profile bins) differs from the scene's");
        if (s.fill_.pour_layer > s.fill_.layer_end.size()) a.fail("pour layer " + std::to_string(s.fill_.pour_layer) + " is past the last");
        const bool pouring = s.fill_.pour_layer < s.fill_.layer_end.size();
        if (pouring ? s.fill_.pending.size() != fresh.fill_.pending.size() : !s.fill_.pending.empty())
            a.fail("the grains still to pour do not fit the pour layer");
        std::size_t unpoured = 0;
        if (pouring) unpoured = s.fill_.pending.size() - (s.fill_.pour_layer == 0 ? 0 : s.fill_.layer_end[s.fill_.pour_layer - 1]);
        if (s.sys.size() + unpoured > s.cfg.grains) a.fail("more grains than the scene's " + std::to_string(s.cfg.grains));
        // Time step: the saved one, under the rules of a fresh run.
        if (dt_given != 0 && dt_given != s.cfg.dt) {
            throw scene_mismatch("dt", dt_given, saved_value(shortest(s.cfg.dt), a.path()));
        }
        if (s.sys.dt != s.cfg.dt) a.fail("the system's time step differs from the protocol's");
        s.limits = fresh.limits;
        try {
            check_silo_time_step(s.cfg.dt, s.limits);
        } catch (const invalid_parameter& e) {
            std::ostringstream os;
            os.precision(17);
            os << "time step dt = " << s.cfg.dt << " s is invalid: valid range is " << e.valid_range();
            a.fail(os.str());
        }
        const double t_steps = static_cast<double>(s.sys.step_count) * s.sys.dt;
        if (!(std::abs(s.sys.time - t_steps) <= 1e-8 * t_steps + s.sys.dt)) a.fail("time and step count disagree");
        // Grains: inside the silo's reach, radii of the scene's distribution.
        const auto& g = s.cfg.physics.grains;
        const double rmin = 0.5 * g.diameter * (1 - s.cfg.polydispersity), rmax = 0.5 * g.diameter * (1 + s.cfg.polydispersity);
        const double reach = w.silo_radius + g.diameter, z_top = 1e3 * (s.fill_.top_of_fill + g.diameter);
        for (std::size_t i = 0; i < s.sys.size(); ++i) {
            if (!(s.sys.radius[i] >= rmin * (1 - 1e-12) && s.sys.radius[i] <= rmax * (1 + 1e-12)))
                a.fail("grain " + std::to_string(i) + ": radius outside the scene's range");
            if (!(std::abs(s.sys.mass[i] * s.sys.inv_mass[i] - 1) < 1e-12)) a.fail("grain " + std::to_string(i) + ": 1/mass");
            if (!(s.sys.x[i] * s.sys.x[i] + s.sys.y[i] * s.sys.y[i] <= reach * reach && s.sys.z[i] >= w.removal_z && s.sys.z[i] <= z_top))
                a.fail("grain " + std::to_string(i) + ": position outside the silo");
        }
        // Protocol values.
        const double values[] = {s.phase_start_, s.t_unplug_, s.last_removal_, s.next_sample_, s.next_vtk_, s.next_checkpoint_,
                                 s.acc_steps_, s.static_steps_, s.inserted_u_, s.discharged_mass_, s.steps_discharge_, s.fill_.pour_next,
                                 s.fill_.last_insert, s.prev_.t, s.prev_.K, s.prev_.U, s.prev_.M, s.prev_.discharged,
                                 s.acc_.piston_work, s.acc_.out_energy, s.acc_.base_force, s.acc_.side_force,
                                 s.acc_.piston_force, s.cum_.W_g, s.cum_.W_p, s.cum_.W_out, s.res.settle_time,
                                 s.res.bulk_density, s.res.fill_height, s.res.base_pressure_static, s.res.base_pressure_piston};
        for (double v : values)
            if (!std::isfinite(v)) a.fail("a protocol value (time, sum or result) is not finite");
        // The contact energy terms are nan where a piece ran without the tally (energy_balance).
        for (double v : {s.prev_.E, s.acc_.diss, s.cum_.W_d})
            if (std::isinf(v)) a.fail("a protocol energy sum is infinite");
        for (double q : s.q_hist_)
            if (!std::isfinite(q)) a.fail("a flow-rate sample is not finite");
        if (s.q_hist_.size() > 4096) a.fail("more flow-rate samples than the window keeps");
        for (const auto& q : s.fill_.pending)
            if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && q.r >= rmin * (1 - 1e-12) &&
                  q.r <= rmax * (1 + 1e-12) && std::isfinite(q.vx) && std::isfinite(q.vy)))
                a.fail("a grain still to pour is invalid");
        if (s.vtk_count_ < 0 || s.removed_seen_ > s.sys.removed_log.size() || s.acc_steps_ < 0 || s.static_steps_ < 0)
            a.fail("a counter is out of range");
        if (s.threads_ran_ < 0 || s.threads_ran_ > 1024)
            a.fail("the thread count " + std::to_string(s.threads_ran_) + " is outside [0, 1024]");
        if (!(s.sys.dt > 0 && s.next_sample_ >= 0 && s.next_sample_ <= s.sys.time + s.cfg.sample_interval + s.sys.dt))
            a.fail("the next sample time does not follow the clock");
        const bool files = s.out_.bytes[0] != silo_outputs::no_output;
        for (auto b : s.out_.bytes)
            if ((b != silo_outputs::no_output) != files || (files && b > (std::uint64_t{1} << 50)))
                a.fail("the recorded output lengths are invalid");
    }
};

} // namespace grandis::dem
