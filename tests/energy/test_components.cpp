// The work-energy balance assembled from components (energy/balance.hpp): a term and a
// stress model the library does not ship plug in without touching it; removing terms
// recovers the closed-form limits; the head's slope and curvature (the jets the dynamics
// use) equal the derivatives of its value by autodiff; and on random scenes the terms'
// powers close the balance on the quasi-static rate (the inertial right-hand side:
// tests/dynamics/test_models.cpp).
//
// Random scenes: tests/support/random_scenes.hpp (its ranges).
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string_view>

#include <boost/math/differentiation/autodiff.hpp>

#include <grandis/core/validation.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/flow/quasi_static.hpp>
#include <grandis/stress/walters.hpp>

using namespace grandis;

namespace {

// A term grandis does not ship: Coulomb friction of a shear band on the base, a head loss
// proportional to the base pressure, -k sigma^0_zz (k in m/Pa).
template <class T>
struct base_friction_term {
    static constexpr std::string_view name = "base_friction";
    T head_per_stress;
    [[nodiscard]] mass_jet<T> head(const column_point<T>& c) const { return T(-head_per_stress) * c.base_sigma_zz(); }
};

// A stress model grandis does not ship: the hydrostatic column (no wall friction carries
// any weight), sigma_zz = beta P + rho_b g z, sigma_rr = K sigma_zz at every depth.
template <class T>
struct hydrostatic_stress {
    using value_type = T;
    T weight;           // g rho_b (Pa/m)
    T base_load;        // beta P (Pa)
    T stress_ratio;     // K
    [[nodiscard]] column_stress_state<T> column(const T& z) const {
        column_stress_state<T> c;
        c.height = z;
        c.base_sigma_zz = T(base_load + weight * z);
        c.base_sigma_zz_dz = weight;
        c.base_sigma_zz_dz2 = T(0);
        c.mean_sigma_rr = T(stress_ratio * (base_load + weight * z / T(2)));
        c.base_sigma_rr = T(stress_ratio * c.base_sigma_zz);
        c.base_sigma_rr_dz = T(stress_ratio * weight);
        return c;
    }
    [[nodiscard]] T decay_height() const { return T(std::numeric_limits<double>::infinity()); }
};

static_assert(stress_model<hydrostatic_stress<double>>);
static_assert(stress_model<stress::walters_stress<double>>);
static_assert(balance_term<base_friction_term<double>, double>);
static_assert(!energy::quasi_static_balance<double>::inertial);
static_assert(energy::inertial_balance<double>::inertial);

}  // namespace

TEST_CASE("a term the library does not ship plugs into the balance: base friction = a larger cone constant") {
    scene<double> s;
    s.piston_mass = 2;
    const auto w = stress::make_walters(s);
    const auto paper = energy::make_quasi_static_balance(s, w);
    const double k = 2e-5;  // m/Pa
    const auto extended = paper.plus(base_friction_term<double>{k});
    static_assert(decltype(extended)::term_count == decltype(paper)::term_count + 1);
    CHECK(decltype(extended)::names().back() == "base_friction");
    // A head loss -k sigma^0_zz is the cone term's form: the same balance as a scene whose
    // cone constant is alpha + k / (f (R_s - R_o)), f = mu_o 2 pi R_s / (g rho_b A_s).
    scene<double> s2 = s;
    const double rs = s.silo.silo_diameter / 2, ro = effective_orifice_diameter(s) / 2;
    const double f = rheology::side_wall_friction_term<double>(s).friction_factor;
    s2.constants.alpha = s.constants.alpha + k / (f * (rs - ro));
    const auto wider_cone = energy::make_quasi_static_balance(s2, stress::make_walters(s2));
    for (double m : {0.0, 0.01, 0.1, 1.0, 5.0}) {
        const auto a = extended.head(m), b = wider_cone.head(m);
        const double scale = extended.head_magnitude(m) * 1e-14;
        CHECK(std::abs(a.value - b.value) <= scale);
        CHECK(a.slope == rel(b.slope).epsilon(1e-12));
        CHECK(a.curvature == rel(b.curvature).epsilon(1e-12));
        // the head loss is k times the base pressure of Eq. (eq-walters2) (an independent path)
        const double z = m / paper.mass_per_height();
        CHECK(paper.head(m).value - a.value == rel(k * stress::base_sigma_zz(w, z)).epsilon(1e-9));
        // the flow rate follows: Q = p sqrt(H), 0 where H <= 0
        if (b.value > scale) CHECK(extended.flow_rate(m) == rel(wider_cone.flow_rate(m)).epsilon(1e-12));
        if (b.value < -scale) CHECK(extended.flow_rate(m) == 0.0);
    }
    // its power is in the table of powers, -g Q k sigma^0_zz, and removing it gives back the paper's balance
    const discharge_state<double> x{0.5, -0.01, 0.0};
    const auto powers = extended.powers(x);
    CHECK(powers.back() ==
          rel(-s.gravity * 0.01 * k * stress::base_sigma_zz(w, 0.5 / paper.mass_per_height())).epsilon(1e-12));
    const auto back = extended.without<base_friction_term<double>>();
    static_assert(std::is_same_v<std::decay_t<decltype(back)>, energy::quasi_static_balance<double>>);
    CHECK(back.head(0.3).value == paper.head(0.3).value);
}

TEST_CASE("a stress model the library does not ship: the hydrostatic column, and Walters' model tends to it as B -> 0") {
    scene<double> s;
    s.piston_mass = 1.5;
    // Walters with B -> 0 at a fixed stress ratio K = B / tan(phi) = 1/3 is the hydrostatic
    // column with sigma_rr = K sigma_zz, to O(4 B (z + beta P / (g rho_b)) / D_s)
    const double tan_phi = 3e-12, B = 1e-12;
    const auto w = stress::make_walters(s, tan_phi, B);
    const auto walters = energy::make_quasi_static_balance(s, w);
    const hydrostatic_stress<double> hydro{s.gravity * bulk_density(s), s.constants.beta * piston_pressure(s), B / tan_phi};
    const auto flat = walters.with_stress(hydro);
    CHECK(!std::isfinite(flat.decay_mass()));
    for (double m : {0.0, 0.05, 0.4, 2.0}) {
        const auto a = flat.head(m), b = walters.head(m);
        const double x = 4 * B * (m / walters.mass_per_height() + s.constants.beta * piston_pressure(s) /
                                                                  (s.gravity * bulk_density(s))) / s.silo.silo_diameter;
        const double tol = 10 * x + 1e-13;
        CHECK(x < 1e-9);
        CHECK(std::abs(a.value - b.value) <= tol * walters.head_magnitude(m));
        CHECK(a.slope == rel(b.slope).epsilon(tol));
        // H'' of the hydrostatic column: only the side wall's d sigma_rr/dz = K g rho_b
        const double ff = rheology::side_wall_friction_term<double>(s).friction_factor, a2 = walters.mass_per_height();
        CHECK(a.curvature == rel(-ff * (B / tan_phi) * s.gravity * bulk_density(s) / (a2 * a2)).epsilon(1e-12));
        // closed form of Eq. (diff) for the hydrostatic column, written out independently:
        // H = (M + M_p)/a - f [K (beta P z + g rho_b z^2/2) + alpha (R_s - R_o) (beta P + g rho_b z)
        //     + gamma g M_p/(2 pi R_s)]
        const double z = m / a2, K = B / tan_phi, bp = s.constants.beta * piston_pressure(s), grb = s.gravity * bulk_density(s);
        const double rs = s.silo.silo_diameter / 2, ro = effective_orifice_diameter(s) / 2;
        const double h = (m + s.piston_mass) / a2 -
                         ff * (K * (bp * z + grb * z * z / 2) + s.constants.alpha * (rs - ro) * (bp + grb * z) +
                               s.constants.gamma * s.gravity * s.piston_mass / (2 * math::pi<double>() * rs));
        CHECK(a.value == rel(h).epsilon(1e-12));
    }
}

TEST_CASE("removing the dissipation terms recovers Torricelli's law with the piston's weight") {
    scene<double> s;
    s.piston_mass = 3;
    const auto b = energy::make_quasi_static_balance(s)
                       .without<rheology::side_wall_friction_term<double>>()
                       .without<rheology::cone_friction_term<double>>()
                       .without<rheology::piston_friction_term<double>>();
    static_assert(std::decay_t<decltype(b)>::term_count == 3);
    const double a = bulk_density(s) * silo_area(s), ao = orifice_area(s), rho_o = outlet_density(s);
    for (double m : {0.0, 0.1, 1.0, 10.0}) {
        // Q = rho_o A_o sqrt(2 g h), h = (M + M_p)/(rho_b A_s): the column and piston as a liquid head
        CHECK(b.flow_rate(m) == rel(rho_o * ao * std::sqrt(2 * s.gravity * (m + s.piston_mass) / a)).epsilon(1e-14));
        CHECK(b.head(m).curvature == 0.0);
    }
    // only the cone left, no piston: H = M/a - f alpha (R_s - R_o) sigma^0_zz(z), with
    // Eq. (eq-walters2) for sigma^0_zz (stress::sigma_zz, a separate implementation)
    scene<double> free = s;
    free.piston_mass = 0;
    const auto w = stress::make_walters(free);
    const auto cone_only = energy::make_quasi_static_balance(free, w)
                               .without<rheology::side_wall_friction_term<double>>()
                               .without<rheology::piston_friction_term<double>>();
    const double f = rheology::side_wall_friction_term<double>(free).friction_factor;
    const double rs = free.silo.silo_diameter / 2, ro = effective_orifice_diameter(free) / 2;
    for (double m : {0.01, 0.3, 3.0}) {
        const double z = m / a;
        const double h = z - f * free.constants.alpha * (rs - ro) * stress::sigma_zz(w, z);
        CHECK(cone_only.head(m).value == rel(h).epsilon(1e-12));
    }
    // removing the kinetic-energy loss from the orifice-plate balance gives back Eq. (diff)'s
    // prefactor; keeping it gives the orifice-plate factor
    const auto op = energy::make_orifice_plate_balance(s, stress::make_walters(s));
    CHECK(op.without<energy::column_kinetic_loss_term<double>>().prefactor() ==
          rel(rho_o * ao * std::sqrt(2 * s.gravity)).epsilon(1e-14));
    CHECK(op.prefactor() / energy::make_quasi_static_balance(s).prefactor() == rel(flow::orifice_plate_factor(s)).epsilon(1e-14));
}

TEST_CASE("random scenes: the head's slope and curvature are the derivatives of its value (autodiff)") {
    using boost::math::differentiation::make_fvar;
    using dual2 = boost::math::differentiation::autodiff_fvar<double, 2>;
    std::mt19937_64 rng(20261218);
    const int n = 200;
    for (int i = 0; i < n; ++i) {
        const auto [s, m] = grandis_test::random_balance_scene(rng);
        CAPTURE(i);
        const auto b = energy::make_inertial_balance(s);
        const auto j = b.head(m);
        // the same balance in dual numbers of order 2: H(M) and its derivatives from the value alone
        const scene<dual2> sd = s.cast<dual2>();
        const auto bd = energy::make_inertial_balance(sd);
        const dual2 h = bd.head(make_fvar<double, 2>(m)).value;
        const double mag = b.head_magnitude(m);
        const double eps = std::numeric_limits<double>::epsilon();
        CHECK(std::abs(j.value - h.derivative(0)) <= 64 * eps * mag);
        // the slope's terms: 1/a and f sigma_rr / a; the curvature's: f K sigma_zz' / a^2
        // scales of the slope and curvature terms: value / M and value / M^2 of the largest heads
        const double a = b.mass_per_height();
        CHECK(std::abs(j.slope - h.derivative(1)) <= 1e-12 * (mag / m + 1 / a));
        CHECK(std::abs(j.curvature - h.derivative(2)) <= 1e-9 * std::abs(h.derivative(2)) + 1e-13 * mag / (m * m));
        // and the inertia mu = (M/4 + M_p)/a^2 with its slope 1/(4 a^2)
        const auto mu = b.inertia(b.point(m));
        CHECK(mu.value == rel((m / 4 + s.piston_mass) / (a * a)).epsilon(1e-14));
        CHECK(mu.slope == rel(1 / (4 * a * a)).epsilon(1e-14));
    }
}

TEST_CASE("random scenes: the terms' powers close the balance on the quasi-static rate") {
    std::mt19937_64 rng(424242);
    const int n = 300;
    int flowing = 0;
    for (int i = 0; i < n; ++i) {
        const auto [s, m] = grandis_test::random_balance_scene(rng);
        CAPTURE(i);
        const auto w = stress::make_walters(s);
        const auto qs = energy::make_quasi_static_balance(s, w);
        const double q = qs.flow_rate(m);
        if (!(q > 0)) {
            CHECK(qs.head(m).value <= 0);  // no real rate: the head is not positive
            continue;
        }
        ++flowing;
        // quasi-static: dK/dt = 0 and the powers sum to zero at Q(M)
        const discharge_state<double> x{m, -q, 0.0};
        const auto p = qs.powers(x);
        double largest = 0;
        for (double v : p) largest = std::max(largest, std::abs(v));
        CHECK(std::abs(qs.residual(x)) <= 1e-12 * largest);
    }
    CHECK(flowing > n / 2);
}
