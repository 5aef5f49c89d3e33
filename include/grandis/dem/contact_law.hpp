#pragma once
// The contact-law seam of the DEM kernel: the `contact_law` concept that the pair loop and
// the wall loop (force_loop.hpp, walls.hpp) are templated on, its two models, LIGGGHTS'
// Hertz/Coulomb history law (hertz_law, contact.hpp) and Hooke/Coulomb history law
// (hooke_law, hooke.hpp), and the run's choice between them (contact_model, with the names
// of the `--contact-law` flag). particle_system::evaluate dispatches on it once per force
// evaluation.

#include <cmath>
#include <concepts>
#include <optional>
#include <string_view>

#include <grandis/dem/contact.hpp>
#include <grandis/dem/hooke.hpp>

namespace grandis::dem {

/// What the force loops need of a contact law, evaluated for one contact with effective
/// radius R* and mass m* (a wall: the grain's radius and mass) at overlap delta > 0:
/// * `evaluate<Advance, Tally>(r_eff, m_eff, delta, nx, ny, nz, vn, vtx, vty, vtz, shear,
///   dt, dissipation)`: the forces (contact_forces) with hertz_history_law's conventions
///   (n from the partner to i, vn = (v_i - v_j).n, v_t at the contact point, the history
///   xi in `shear`, advanced when Advance; Tally: add the dissipated power to
///   `dissipation` and fill history2);
/// * `normal_energy(forces, delta)`: the normal spring's elastic energy (J);
/// * `lost_spring_power(r_eff, m_eff, delta_old, history2, dt)`: the power (W) booked when
///   a pair whose surfaces separated drops a history of |xi|^2 = history2 that it loaded
///   at last step's overlap delta_old > 0 (its spring energy over dt);
/// * `separation_needs_mass`: whether lost_spring_power reads m_eff (else the pair loop
///   passes 0 and skips computing it).
template <class L>
concept contact_law = std::copyable<L> && requires(const L& law, double x, double* shear, double& dissipation,
                                                   const contact_forces& forces) {
    { law.template evaluate<true, true>(x, x, x, x, x, x, x, x, x, x, shear, x, dissipation) } -> std::same_as<contact_forces>;
    { law.template evaluate<false, false>(x, x, x, x, x, x, x, x, x, x, shear, x, dissipation) } -> std::same_as<contact_forces>;
    { law.normal_energy(forces, x) } -> std::same_as<double>;
    { law.lost_spring_power(x, x, x, x, x) } -> std::same_as<double>;
    { L::separation_needs_mass } -> std::convertible_to<bool>;
};

/// LIGGGHTS' `model hertz tangential history` (contact.hpp: hertz_history_law), the
/// kernel's default law.
struct hertz_law {
    hertz_factors f; ///< the law's factors for the pair of materials

    /// The law for the constants c.
    static hertz_law of(const contact_constants& c) { return {hertz_factors::of(c)}; }

    /// hertz_history_law<Advance, Tally> with these factors.
    template <bool Advance, bool Tally>
    contact_forces evaluate(double r_eff, double m_eff, double delta, double nx, double ny, double nz, double vn, double vtx,
                            double vty, double vtz, double* shear, double dt, double& dissipation) const {
        return hertz_history_law<Advance, Tally>(f, r_eff, m_eff, delta, nx, ny, nz, vn, vtx, vty, vtz, shear, dt, dissipation);
    }

    /// Hertz' elastic energy 8/15 Y* sqrt(R*) delta^(5/2) = 2/5 k_n delta^2 (J).
    [[nodiscard]] double normal_energy(const contact_forces& c, double delta) const { return 0.4 * c.kn * delta * delta; }

    /// Whether the pair loop must pass the reduced mass to the law's separation test (Hertz: no).
    static constexpr bool separation_needs_mass = false;
    /// k_t(delta_old) |xi|^2 / (2 dt), k_t = 8 G* sqrt(R* delta_old).
    [[nodiscard]] double lost_spring_power(double r_eff, double, double delta_old, double history2, double dt) const {
        return 0.5 * f.kt_f * std::sqrt(r_eff * delta_old) * history2 / dt;
    }
};
static_assert(contact_law<hertz_law>);

/// LIGGGHTS' `model hooke tangential history` (hooke.hpp: hooke_history_law); needs the
/// characteristic velocity (contact_constants::characteristic_velocity > 0).
struct hooke_law {
    hooke_factors f; ///< the law's factors for the pair of materials

    /// The law for the constants c.
    static hooke_law of(const contact_constants& c) { return {hooke_factors::of(c)}; }

    /// hooke_history_law<Advance, Tally> with these factors.
    template <bool Advance, bool Tally>
    contact_forces evaluate(double r_eff, double m_eff, double delta, double nx, double ny, double nz, double vn, double vtx,
                            double vty, double vtz, double* shear, double dt, double& dissipation) const {
        return hooke_history_law<Advance, Tally>(f, r_eff, m_eff, delta, nx, ny, nz, vn, vtx, vty, vtz, shear, dt, dissipation);
    }

    /// The linear spring's elastic energy k_n delta^2 / 2 (J).
    [[nodiscard]] double normal_energy(const contact_forces& c, double delta) const { return hooke_elastic_energy(c.kn, delta); }

    /// Whether the pair loop must pass the reduced mass to the law's separation test (Hooke: yes).
    static constexpr bool separation_needs_mass = true;
    /// k_t |xi|^2 / (2 dt), k_t = k_n(R*, m*) (the same at any overlap).
    [[nodiscard]] double lost_spring_power(double r_eff, double m_eff, double, double history2, double dt) const {
        return 0.5 * f.kn(r_eff, m_eff) * history2 / dt;
    }
};
static_assert(contact_law<hooke_law>);

/// The contact law of a run (`grandis dem --contact-law`).
enum class contact_model : int {
    hertz = 0, ///< hertz_law: LIGGGHTS' model hertz tangential history (the default)
    hooke = 1, ///< hooke_law: LIGGGHTS' model hooke tangential history
};

/// The law's name ("hertz", "hooke"): the flag's value, summary.json's "contact_law".
inline const char* contact_model_name(contact_model m) { return m == contact_model::hooke ? "hooke" : "hertz"; }

/// The law of a name, or none (the valid names: contact_model_names).
inline std::optional<contact_model> contact_model_of(std::string_view name) {
    if (name == "hertz") return contact_model::hertz;
    if (name == "hooke") return contact_model::hooke;
    return std::nullopt;
}

/// The valid names, for messages.
inline constexpr const char* contact_model_names = "hertz, hooke";

} // namespace grandis::dem
