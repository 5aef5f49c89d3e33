#pragma once
// Two kinetic terms of the balance beyond the paper's: the column's kinetic energy in plug
// flow, and the fluctuation (granular-temperature) energy carried out with the grains.
// Both are cubic in Q (core/components.hpp); docs/theory.md, "The final stage: model variants"
// (derived in docs/reports/final_stage.md).

#include <cmath>
#include <string_view>

#include <grandis/core/components.hpp>
#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/energy/power_terms.hpp>

namespace grandis::energy {

/// The kinetic energy lost with the mass leaving a column whose grains move at s |z'|:
/// K = s^2 M z'^2 / 2 = s^2 M Q^2 / (2 (rho_b A_s)^2), whose rate has the part
/// -s^2 Q^3 / (2 (rho_b A_s)^2), a cubic coefficient -s^2 / (2 (rho_b A_s)^2) (it feeds the
/// flow). s = 1 is plug flow (every grain at the piston's speed); s = 1/2, the centre of mass
/// of Eq. (kinetic-cm2), is the second term of Eq. (k-in) (column_kinetic_loss_term); s = 0
/// drops it. (The rate's other part, s^2 M Q dQ/dt / (rho_b A_s)^2, is an inertia that the
/// quasi-static rates do not see; it is not shipped.)
template <class T = double>
struct plug_flow_kinetic_loss_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "plug_flow_kinetic_loss";
    /// rho_b A_s (kg/m).
    T mass_per_height{1};
    /// s, the grains' speed over |z'| (1 in plug flow).
    T speed_ratio{1};
    /// From rho_b A_s (kg/m) and s in [0, 1].
    plug_flow_kinetic_loss_term(const T& mass_per_length, const T& speed)
        : mass_per_height(mass_per_length), speed_ratio(speed) {
        const double v = math::to_double(speed);
        if (!(v >= 0 && v <= 1)) throw invalid_parameter("speed_ratio", v, "[0, 1] (1 is plug flow, 1/2 the centre of mass)");
    }
    /// -s^2 / (2 (rho_b A_s)^2) (m^2/kg^2).
    [[nodiscard]] T rate_cubed() const {
        return T(-speed_ratio * speed_ratio / (T(2) * mass_per_height * mass_per_height));
    }
};

/// The fluctuation energy carried out: grains leave with a velocity variance theta times
/// v_out^2 (a granular temperature, the part of K that Eq. kinetic-cm3 splits off), so the
/// energy carried out is (1 + theta) W_out: a cubic coefficient theta times the outflow's of
/// Eq. (wout) (outflow_term). theta = 0 is the paper's balance.
template <class T = double>
struct outflow_temperature_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "outflow_temperature";
    /// The outflow term whose energy this multiplies (rho_o A_o).
    outflow_term<T> outflow{};
    /// theta >= 0: the exit velocity variance over v_out^2.
    T temperature_ratio{0};
    /// From the outflow term and theta >= 0.
    outflow_temperature_term(const outflow_term<T>& out, const T& theta) : outflow(out), temperature_ratio(theta) {
        const double v = math::to_double(theta);
        if (!(v >= 0 && std::isfinite(v))) throw invalid_parameter("temperature_ratio", v, "[0, inf)");
    }
    /// theta / (2 (rho_o A_o)^2) (m^2/kg^2).
    [[nodiscard]] T rate_cubed() const { return T(temperature_ratio * outflow.rate_cubed()); }
};

} // namespace grandis::energy
