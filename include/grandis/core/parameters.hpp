#pragma once
// The value types that describe a scene: silo geometry, grains, forcing and the model's
// calibration constants. All lengths in m, masses in kg, densities in kg/m^3, pressures
// in Pa, g in m/s^2. Templated on the scalar so the same scene can be evaluated in
// double, in 50-digit multiprecision (references) or with autodiff variables (scaling
// exponents). Defaults are exact ratios in T, so a multiprecision scene's k is 1.72 to
// 50 digits, not the double 1.7199999999999999734. Validation: core/validation.hpp.

#include <grandis/core/math.hpp>

/// \namespace grandis
/// The closed-form theory of forced silo discharge (arXiv:2509.04368): the scene
/// (silo, grains, piston, constants; SI units), its validation and the closed forms.
namespace grandis {

/// Standard gravity used by the paper (m/s^2).
inline constexpr double standard_gravity = 9.81;

/// A flat-bottomed cylindrical silo with a centred circular orifice.
template <class T = double>
struct silo_geometry {
    T silo_diameter{math::ratio<T>(3, 100)};     ///< D_s (m). Paper's reference: 30 d.
    T orifice_diameter{math::ratio<T>(6, 1000)}; ///< D_o (m). Paper's reference: 6 d.
};

/// Grains and their contact material. Packing fraction and material density give the
/// bulk density rho_b = rho * phi used by the continuum model; the contact properties are
/// used by the DEM kernel and by the rheology.
template <class T = double>
struct grain_properties {
    T diameter{math::ratio<T>(1, 1000)};          ///< d (m): mean grain diameter.
    T material_density{2500};   ///< rho (kg/m^3): density of the grain material (glass).
    T packing_fraction{math::ratio<T>(6, 10)};    ///< phi: solid fraction of the column, in (0, 0.74].
    T friction{math::ratio<T>(1, 2)};            ///< mu: particle-particle Coulomb friction (paper, Sec. 2).
    T wall_friction{math::ratio<T>(1, 2)};       ///< mu_wall: particle-wall Coulomb friction (paper, Sec. 2).
    T young_modulus{70000000};      ///< Y (Pa) (paper, Sec. 2).
    T poisson_ratio{math::ratio<T>(1, 4)};      ///< nu, in (-1, 0.5) (paper, Sec. 2).
    T restitution{math::ratio<T>(95, 100)};        ///< e, in (0, 1] (paper, Sec. 2).
};

/// Calibration constants of the continuum model. Defaults are the paper's values.
template <class T = double>
struct model_constants {
    /// Beverloo empty-annulus constant k in D_e = D_o - k d. The paper fits k = 1.72 to
    /// its free-discharge DEM data (Sec. "Initial flow rate").
    T k{math::ratio<T>(172, 100)};
    /// Orifice correction of the Walters base pressure, Eq. (eq-walters2); fitted 0.7
    /// to the DEM base pressure (Fig. szz).
    T beta{math::ratio<T>(7, 10)};
    /// Quasistatic effective friction mu_o of the mu(I) dissipation terms; 0.20 makes
    /// Eq. (eq-q-asint-inf) reduce to Hagen (mu_o = tan(phi)).
    T mu_o{math::ratio<T>(2, 10)};
    /// Stagnant-cone constant alpha in the convention of Eq. (wd) (the 2*pi is written
    /// out, see docs/theory.md); 2.5 = 1/(2 mu_o), the Hagen condition.
    T alpha{math::ratio<T>(5, 2)};
    /// Piston slip factor gamma of Eq. (eq:wd3); 1.5 = (1 - beta)/mu_o, Hagen condition.
    T gamma{math::ratio<T>(3, 2)};
    /// tan(delta), effective internal friction of the Walters model; 0.204 fits the DEM
    /// pressures (Fig. szz) and gives B = 1/4 with Jenike's rule.
    T tan_delta{math::ratio<T>(204, 1000)};
    /// Beverloo constant C; 0.58 is the experimental universal value (Nedderman).
    T beverloo_C{math::ratio<T>(58, 100)};
    /// Prefactor chi of the empirical final-rate scaling, Eq. (eq:scaling); 0.25 from
    /// the paper's DEM data (Fig. scaling).
    T chi{math::ratio<T>(1, 4)};
    /// rho_o / rho_b: bulk density at the orifice over that in the silo; 1/2 from DEM
    /// measurements (Darias et al. 2020), used in Eq. (diff).
    T outlet_density_ratio{math::ratio<T>(1, 2)};
};

/// A full scene: what the closed forms and the dynamics need.
template <class T = double>
struct scene {
    /// Silo, orifice and column geometry.
    silo_geometry<T> silo{};
    /// Grain diameter and densities.
    grain_properties<T> grains{};
    T piston_mass{6};                 ///< M_p (kg); 0 for free discharge.
    /// Calibration constants of the continuum model.
    model_constants<T> constants{};
    T gravity{math::ratio<T>(981, 100)};  ///< g (m/s^2), the paper's 9.81.

    /// Converts every field to another scalar type (e.g. double -> multiprecision).
    template <class U>
    [[nodiscard]] scene<U> cast() const;
};

template <class T>
template <class U>
scene<U> scene<T>::cast() const {
    auto c = [](const T& x) { return U(x); };
    scene<U> s;
    s.silo = {c(silo.silo_diameter), c(silo.orifice_diameter)};
    s.grains = {c(grains.diameter),      c(grains.material_density), c(grains.packing_fraction),
                c(grains.friction),      c(grains.wall_friction),    c(grains.young_modulus),
                c(grains.poisson_ratio), c(grains.restitution)};
    s.piston_mass = c(piston_mass);
    s.constants = {c(constants.k),         c(constants.beta),       c(constants.mu_o),
                   c(constants.alpha),     c(constants.gamma),      c(constants.tan_delta),
                   c(constants.beverloo_C), c(constants.chi),        c(constants.outlet_density_ratio)};
    s.gravity = c(gravity);
    return s;
}

// ---- derived quantities (free functions: the scene stores only independent inputs) ----

/// rho_b = rho * phi (kg/m^3).
template <class T>
T bulk_density(const scene<T>& s) { return s.grains.material_density * s.grains.packing_fraction; }

/// rho_o = (rho_o/rho_b) rho_b, the bulk density at the orifice (kg/m^3).
template <class T>
T outlet_density(const scene<T>& s) { return s.constants.outlet_density_ratio * bulk_density(s); }

/// A_s = pi D_s^2 / 4 (m^2).
template <class T>
T silo_area(const scene<T>& s) { return math::pi<T>() * s.silo.silo_diameter * s.silo.silo_diameter / T(4); }

/// D_e = D_o - k d: the Beverloo effective orifice. The paper replaces D_o by D_e "in the
/// rest of the model equations"; grandis does so in A_o (outflow, Eq. wout), R_o (cone,
/// Eq. eq:wd2) and the D_o/D_s ratio of Eq. (eq-q-inf). See docs/theory.md.
template <class T>
T effective_orifice_diameter(const scene<T>& s) {
    return s.silo.orifice_diameter - s.constants.k * s.grains.diameter;
}

/// A_o = pi D_e^2 / 4 (m^2), with the effective orifice.
template <class T>
T orifice_area(const scene<T>& s) {
    const T de = effective_orifice_diameter(s);
    return math::pi<T>() * de * de / T(4);
}

/// P = g M_p / A_s (Pa): the pressure the piston's weight applies. The paper writes
/// P = 4 M_p / (pi D_s^2) without g in Sec. 3 (an erratum); Eq. (eq-q-0) has the g.
template <class T>
T piston_pressure(const scene<T>& s) { return s.gravity * s.piston_mass / silo_area(s); }

/// Column height z = M / (rho_b A_s) (m), Eq. (equiv).
template <class T>
T column_height(const scene<T>& s, const T& mass) { return mass / (bulk_density(s) * silo_area(s)); }

/// Mass of one grain (kg).
template <class T>
T grain_mass(const scene<T>& s) {
    const T d = s.grains.diameter;
    return s.grains.material_density * math::pi<T>() * d * d * d / T(6);
}

/// Returns a copy of the scene with the piston mass set so that P = pressure.
template <class T>
scene<T> with_piston_pressure(scene<T> s, const T& pressure) {
    s.piston_mass = pressure * silo_area(s) / s.gravity;
    return s;
}

} // namespace grandis
