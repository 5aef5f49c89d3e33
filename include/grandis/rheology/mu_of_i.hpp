#pragma once
// The local mu(I) rheology (GDR MiDi; Jop, Forterre and Pouliquen, Nature 441, 2006).
// The paper uses only its quasistatic limit mu_o = mu(I -> 0), treated as a fitted
// constant of the dissipation terms (model_constants::mu_o = 0.20); the full curve is here
// so that a user can check how far a flow is from quasistatic, and as a balance term whose
// friction follows the shear rate (side_wall_mu_of_i_term: a rate-dependent head).

#include <cmath>
#include <string_view>

#include <grandis/core/components.hpp>
#include <grandis/core/error.hpp>
#include <grandis/core/math.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/state.hpp>

namespace grandis::rheology {

/// Parameters of mu(I) = mu_s + (mu_2 - mu_s) / (I_0 / I + 1). Defaults: glass beads,
/// Jop, Forterre & Pouliquen (2006).
template <class T = double>
struct jop_rheology {
    T mu_s{0.38};  ///< quasistatic friction mu(0)
    T mu_2{0.64};  ///< limiting friction mu(inf)
    T I_0{0.279};  ///< inertial number scale
};

/// The inertial number of a simple shear flow, I = gamma_dot d / sqrt(p / rho)
/// (shear rate in 1/s, grain diameter in m, confining pressure in Pa, material density).
template <class T>
T inertial_number(const T& shear_rate, const T& grain_diameter, const T& pressure, const T& material_density) {
    using std::sqrt;
    if (!(math::to_double(pressure) > 0))
        throw invalid_parameter("pressure", math::to_double(pressure), "(0, inf) Pa");
    return T(shear_rate * grain_diameter / sqrt(pressure / material_density));
}

/// The paper's plane-shear form I = v d sqrt(rho) / (L sqrt(sigma_zz)) (plates a gap L
/// apart moving at relative speed v); the same as inertial_number with shear rate v/L.
template <class T>
T inertial_number_plane_shear(const T& speed, const T& gap, const T& grain_diameter, const T& pressure,
                              const T& material_density) {
    return inertial_number(T(speed / gap), grain_diameter, pressure, material_density);
}

/// mu(I), the effective friction coefficient; written as mu_s + dmu I/(I_0 + I), which is
/// the same as the Jop form and finite at I = 0.
template <class T>
T friction(const jop_rheology<T>& r, const T& I) {
    if (!(math::to_double(I) >= 0)) throw invalid_parameter("inertial_number", math::to_double(I), "[0, inf)");
    return T(r.mu_s + (r.mu_2 - r.mu_s) * I / (r.I_0 + I));
}

/// The quasistatic limit mu_o = mu(I -> 0) = mu_s.
template <class T>
T quasistatic_friction(const jop_rheology<T>& r) { return r.mu_s; }

/// The paper's practical criterion for quasistatic flow (Sec. "Dissipated energy"): I < 0.01.
template <class T>
bool is_quasistatic(const T& I) { return math::to_double(I) < 0.01; }

/// The side wall's shear of Eq. (eq:wd1) with the friction of mu(I) in place of mu_o: a
/// rate-dependent head (core/components.hpp, has_rate_head),
///   h(M, Q) = -mu(I) f' z \<sigma_rr\>,   f' = 2 pi R_s / (g rho_b A_s),
/// with the inertial number of the wall's shear band, the plane-shear form
///   I = v d sqrt(rho_s) / (L sqrt(\<sigma_rr\>)),   v = Q / (rho_b A_s)
/// (the column's slip speed at the wall, the band L wide). mu_s = mu_2 = mu_o is the paper's
/// rate-independent term (rheology::side_wall_friction_term) exactly; in general the flow's
/// dissipation grows with its rate, and the balance's Q(M) is the root of g H(M, Q) = c Q^2.
template <class T = double>
struct side_wall_mu_of_i_term {
    /// The term's name in tables and CSV columns.
    static constexpr std::string_view name = "side_wall_mu_of_i_dissipation";
    /// f' = 2 pi R_s / (g rho_b A_s) (1/Pa): head per unit of friction and of z \<sigma_rr\> (Pa m).
    T area_factor{0};
    /// mu(I): mu_s, mu_2, I_0.
    jop_rheology<T> rheology{};
    /// d sqrt(rho_s) / L (sqrt(kg/m^3)): I = this v / sqrt(\<sigma_rr\>).
    T inertial_factor{0};

    /// From a scene (R_s, g, rho_b A_s, d, rho_s), the rheology and the band's width L (m, > 0).
    side_wall_mu_of_i_term(const scene<T>& s, const jop_rheology<T>& r, const T& band_width) : rheology(r) {
        using std::sqrt;
        const double w = math::to_double(band_width);
        if (!(std::isfinite(w) && w > 0)) throw invalid_parameter("band_width", w, "(0, inf) m");
        if (!(math::to_double(r.mu_s) >= 0)) throw invalid_parameter("mu_s", math::to_double(r.mu_s), "[0, inf)");
        if (!(math::to_double(r.mu_2) >= math::to_double(r.mu_s)))
            throw invalid_parameter("mu_2", math::to_double(r.mu_2), "[mu_s, inf)");
        if (!(math::to_double(r.I_0) > 0)) throw invalid_parameter("I_0", math::to_double(r.I_0), "(0, inf)");
        area_factor = T(T(2) * math::pi<T>() * (s.silo.silo_diameter / T(2)) / (s.gravity * bulk_density(s) * silo_area(s)));
        inertial_factor = T(s.grains.diameter * sqrt(s.grains.material_density) / band_width);
    }

    /// h(M, Q) (m) with its slopes: with I = k Q, k = inertial_factor / (rho_b A_s sqrt(\<sigma_rr\>)),
    /// S = z \<sigma_rr\> and S' = sigma_rr(base) / (rho_b A_s),
    ///   dh/dM = -(f'/(rho_b A_s)) [mu sigma_rr(base) - mu'(I) I (sigma_rr(base) - \<sigma_rr\>) / 2],
    ///   dh/dQ = -f' mu'(I) k S,   mu' = (mu_2 - mu_s) I_0 / (I_0 + I)^2.
    /// Where \<sigma_rr\> <= 0 (no stress on the wall) the head and its slopes are those of mu_s.
    [[nodiscard]] rate_jet<T> head(const column_point<T>& c, const T& rate) const {
        using std::sqrt;
        const T& a = c.mass_per_height;
        const T& mean = c.stress.mean_sigma_rr;
        const T& base = c.stress.base_sigma_rr;
        const T load = T(mean * c.stress.height);  // S = z <sigma_rr>
        T k = T(0);
        if (mean > T(0)) k = T(inertial_factor / (a * sqrt(mean)));
        const T I = T(k * rate);
        const T dmu = T(rheology.mu_2 - rheology.mu_s);
        const T mu = T(rheology.mu_s + dmu * I / (rheology.I_0 + I));
        const T mu_prime = T(dmu * rheology.I_0 / ((rheology.I_0 + I) * (rheology.I_0 + I)));
        return {T(-area_factor * mu * load), T(-(area_factor / a) * (mu * base - mu_prime * I * (base - mean) / T(2))),
                T(-area_factor * mu_prime * k * load)};
    }
};

} // namespace grandis::rheology
