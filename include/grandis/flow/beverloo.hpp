#pragma once
// Free-discharge flow rates: Beverloo's correlation and Hagen's form that the
// work-energy theory reduces to.

#include <cmath>

#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>

namespace grandis::flow {

/// Beverloo: Q = C rho_b sqrt(g) (D_o - k d)^{5/2} (kg/s). The paper's first equation.
template <class T>
T beverloo_rate(const T& C, const T& bulk_density, const T& gravity, const T& orifice_diameter, const T& k,
                const T& grain_diameter) {
    using std::pow;
    using std::sqrt;
    const T de = orifice_diameter - k * grain_diameter;
    return T(C * bulk_density * sqrt(gravity) * de * de * sqrt(de));
}

/// Beverloo for a scene (its C, k, rho_b, g, D_o, d).
template <class T>
T beverloo_rate(const scene<T>& s) {
    return beverloo_rate(s.constants.beverloo_C, bulk_density(s), s.gravity, s.silo.orifice_diameter, s.constants.k,
                         s.grains.diameter);
}

/// Hagen, Eq. (eq-q-asint2): Q = (pi sqrt 2 / 4) rho_o sqrt(g) D_e^{5/2} (kg/s), which
/// Eq. (eq-q-asint-inf) becomes under the Hagen relations; with rho_o = rho_b/2 its
/// prefactor pi sqrt(2)/8 = 0.555 plays the role of Beverloo's C.
template <class T>
T hagen_rate(const T& outlet_density, const T& gravity, const T& effective_orifice_diameter) {
    using std::sqrt;
    const T& de = effective_orifice_diameter;
    return T(math::pi<T>() * sqrt(T(2)) / T(4) * outlet_density * sqrt(gravity) * de * de * sqrt(de));
}

/// Hagen's rate with the scene's rho_o, g and D_e (kg/s).
template <class T>
T hagen_rate(const scene<T>& s) {
    return hagen_rate(outlet_density(s), s.gravity, effective_orifice_diameter(s));
}

} // namespace grandis::flow
