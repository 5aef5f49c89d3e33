#pragma once
// The final-stage variants of the work-energy balance (docs/theory.md, "The final stage:
// model variants"; derived and tested against the DEM in docs/reports/final_stage.md): the
// paper's quasi-static balance, Eq. (diff), with one more term each.
//
//   auto plug = energy::make_plug_flow_balance(s, w);                  // K_in in plug flow
//   auto temp = energy::make_granular_temperature_balance(s, w, 0.3);  // fluctuations carried out
//   auto flat = energy::make_flat_base_balance(s, w, 1.0, 0.01);       // the cone gives way to the base
//   double q_end = flat.flow_rate(0.0);                                // Q_end (kg/s)

#include <grandis/energy/balance.hpp>
#include <grandis/energy/kinetic_variants.hpp>
#include <grandis/rheology/flat_base.hpp>

namespace grandis::energy {

/// Variant A: the paper's balance with the column's kinetic energy of a column moving at
/// s |z'| (plug flow: s = 1).
template <class T>
using plug_flow_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_friction_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>, plug_flow_kinetic_loss_term<T>>;

/// Variant B: the paper's balance with the fluctuation energy theta W_out carried out.
template <class T>
using granular_temperature_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_friction_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>, outflow_temperature_term<T>>;

/// Variant C: the paper's balance with the flat base replacing the cone as the column vanishes.
template <class T>
using flat_base_balance =
    work_energy_balance<stress::walters_stress<T>, gravity_term<T>, piston_weight_term<T>,
                        rheology::side_wall_friction_term<T>, rheology::cone_friction_term<T>,
                        rheology::piston_friction_term<T>, outflow_term<T>, rheology::flat_base_friction_term<T>>;

/// Variant A for a scene under a Walters model, grains at speed_ratio |z'| (s in [0, 1]).
template <class T>
plug_flow_balance<T> make_plug_flow_balance(const scene<T>& s, const stress::walters_model<T>& w,
                                            const T& speed_ratio = T(1)) {
    return make_quasi_static_balance(s, w).plus(
        plug_flow_kinetic_loss_term<T>(T(bulk_density(s) * silo_area(s)), speed_ratio));
}

/// Variant B for a scene under a Walters model, exit velocity variance theta v_out^2 (theta >= 0).
template <class T>
granular_temperature_balance<T> make_granular_temperature_balance(const scene<T>& s, const stress::walters_model<T>& w,
                                                                  const T& temperature_ratio) {
    const auto b = make_quasi_static_balance(s, w);
    return b.plus(outflow_temperature_term<T>(b.template term<outflow_term<T>>(), temperature_ratio));
}

/// Variant C for a scene under a Walters model: strength lambda >= 0 (1: a flat base at
/// M = 0) and transition height ell > 0 (m; rheology::stagnant_cone_height is the natural one).
template <class T>
flat_base_balance<T> make_flat_base_balance(const scene<T>& s, const stress::walters_model<T>& w, const T& strength,
                                            const T& transition_height) {
    return make_quasi_static_balance(s, w).plus(rheology::flat_base_friction_term<T>(s, strength, transition_height));
}

} // namespace grandis::energy
