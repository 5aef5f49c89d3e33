#pragma once
// Prandtl's friction hill in the last layer of a forced discharge: the grains between the
// piston and the base, a layer of thickness h, squeezed radially towards the orifice. With
// Coulomb friction mu on both plates and an isotropic stress p (the slab approximation),
// radial equilibrium gives dp/dr = 2 mu p / h, so the pressure rises from the orifice's
// edge outwards, p(r) = p_o e^{2 mu (r - R_o) / h}, and the piston's load fixes p_o:
//   P pi R_s^2 = p_o pi R_o^2 + integral_{R_o}^{R_s} p(r) 2 pi r dr.
// The orifice sees p_o / P, which is 1 for a thick layer (or no friction) and falls like
// (mu R_s / h) e^{-2 mu (R_s - R_o) / h} as the layer thins. docs/reports/final_stage.md, "Variant D".
//
//   double share = grandis::rheology::friction_hill_pressure_ratio(0.006, 0.003, 0.002, 0.5);

#include <cmath>

#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>

namespace grandis::rheology {

/// p_o / P of the friction hill above: the pressure at the orifice's edge over the piston's
/// mean pressure, for a silo of radius R_s, an orifice of radius R_o (0 <= R_o < R_s), a
/// layer of thickness h > 0 and a plate friction mu >= 0 (m, m, m, 1). With u = 2 mu L / h,
/// L = R_s - R_o, the load integral is
///   S = R_o^2 + 2 R_o L (e^u - 1) / u + 2 L^2 (u e^u - e^u + 1) / u^2,   p_o / P = R_s^2 / S,
/// evaluated without cancellation: a series for u < 1e-3 (S -> R_s^2), scaled by e^{-u} for
/// u > 1 (no overflow for thin layers: the ratio underflows to 0 only below 1e-308).
/// Bad input throws invalid_parameter naming the argument.
template <class T>
T friction_hill_pressure_ratio(const T& silo_radius, const T& orifice_radius, const T& layer_thickness, const T& friction) {
    using std::exp;
    using std::expm1;
    const double rs = math::to_double(silo_radius), ro = math::to_double(orifice_radius);
    const double h = math::to_double(layer_thickness), mu = math::to_double(friction);
    if (!(std::isfinite(rs) && rs > 0)) throw invalid_parameter("silo_radius", rs, "(0, inf) m");
    if (!(std::isfinite(ro) && ro >= 0 && ro < rs)) throw invalid_parameter("orifice_radius", ro, "[0, silo_radius) m");
    if (!(std::isfinite(h) && h > 0)) throw invalid_parameter("layer_thickness", h, "(0, inf) m");
    if (!(std::isfinite(mu) && mu >= 0)) throw invalid_parameter("friction", mu, "[0, inf)");
    const T length = silo_radius - orifice_radius;
    const T u = T(2) * friction * length / layer_thickness;
    const double ud = math::to_double(u);
    if (ud > 1) {
        // S e^{-u} = R_o^2 e^{-u} + 2 R_o L (1 - e^{-u}) / u + 2 L^2 (u - 1 + e^{-u}) / u^2
        const T decay = exp(-u);
        const T scaled = orifice_radius * orifice_radius * decay + T(2) * orifice_radius * length * (T(1) - decay) / u +
                         T(2) * length * length * (u - T(1) + decay) / (u * u);
        return T(silo_radius * silo_radius * decay / scaled);
    }
    // (e^u - 1)/u and (u e^u - e^u + 1)/u^2 = sum_{n>=2} (n - 1) u^{n-2} / n!
    T first, second;
    if (ud < 1e-3) {
        first = T(1) + u / T(2) + u * u / T(6) + u * u * u / T(24);
        second = T(1) / T(2) + u / T(3) + u * u / T(8) + u * u * u / T(30);
    } else {
        const T em1 = expm1(u);
        first = em1 / u;
        second = (u * (em1 + T(1)) - em1) / (u * u);
    }
    const T load = orifice_radius * orifice_radius + T(2) * orifice_radius * length * first + T(2) * length * length * second;
    return T(silo_radius * silo_radius / load);
}

}  // namespace grandis::rheology
