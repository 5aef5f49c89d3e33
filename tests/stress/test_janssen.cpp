#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>

#include <boost/math/quadrature/tanh_sinh.hpp>

#include <grandis/stress/janssen.hpp>

namespace st = grandis::stress;

TEST_CASE("Janssen: hydrostatic near the surface, saturation at depth, ODE satisfied") {
    st::janssen_parameters<double> p{1500, 0.03, 0.5, 0.4, 9.81, 0.0};
    const double lambda = st::janssen_length(p);
    // lambda is the e-folding depth of the approach to saturation (its value follows from
    // the slice balance checked below, whose coefficient is 4 K mu_w / D_s)
    CHECK(1 - st::janssen_vertical_stress(p, lambda) / st::janssen_saturation_stress(p) == rel(std::exp(-1.0)).epsilon(1e-14));
    // near the surface: rho_b g h (1 - x/2), x = 4 K mu_w h / D_s
    CHECK(st::janssen_vertical_stress(p, 1e-9) == rel(1500 * 9.81 * 1e-9 * (1 - 2 * 0.5 * 0.4 * 1e-9 / 0.03)).epsilon(1e-15));
    CHECK(st::janssen_vertical_stress(p, 40 * lambda) == rel(st::janssen_saturation_stress(p)).epsilon(1e-15));
    // d sigma/dh = rho_b g - 4 K mu_w sigma / D_s (Janssen's slice balance), by central differences
    for (double h : {0.01, 0.05, 0.2}) {
        const double eps = 1e-6;
        const double ds = (st::janssen_vertical_stress(p, h + eps) - st::janssen_vertical_stress(p, h - eps)) / (2 * eps);
        CHECK(ds == rel(1500 * 9.81 - 4 * 0.5 * 0.4 * st::janssen_vertical_stress(p, h) / 0.03).epsilon(1e-7));
    }
    const double h95 = st::janssen_depth_for_fraction(p, 0.95);
    CHECK(st::janssen_vertical_stress(p, h95) == rel(0.95 * st::janssen_saturation_stress(p)).epsilon(1e-14));
    // a surcharge decays over the same length
    st::janssen_parameters<double> q = p;
    q.surcharge = 1e4;
    CHECK(st::janssen_vertical_stress(q, lambda) - st::janssen_vertical_stress(p, lambda) == rel(1e4 / M_E).epsilon(1e-13));
}

// ---- janssen_stress: Janssen's column as a stress model of the balance ----------------

#include <random>

#include <grandis/core/components.hpp>
#include <grandis/energy/balance.hpp>
#include <grandis/stress/walters.hpp>

#include "random_scenes.hpp"

static_assert(grandis::stress_model<st::janssen_stress<double>>);

namespace {
// Walters' column is Janssen's with K mu_w = B, K = B / tan(phi) and the surcharge beta P.
st::janssen_parameters<double> janssen_of(const st::walters_model<double>& w) {
    return {w.bulk_density, w.silo_diameter, w.stress_ratio, w.tan_phi, w.gravity, w.beta * w.piston_pressure};
}
}  // namespace

TEST_CASE("janssen_stress with Walters' K mu_w = B, K = B/tan(phi), q = beta P is Walters' column (random scenes)") {
    // Two forms written apart: walters_stress (Eqs. eq-walters2, eq-walters3 from the
    // Walters model) and janssen_stress (janssen_vertical_stress and its own mean and
    // slopes). Scenes of tests/support/random_scenes.hpp (D_s 10-63 mm, M_p 0 or 1 g-10 kg,
    // beta 0.3-1, tan(delta) 0.1-0.6), columns from 1e-6 to 1e2 decay heights.
    std::mt19937_64 rng(20261225);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 300; ++k) {
        const auto draw = grandis_test::random_balance_scene(rng);
        const auto w = st::make_walters(draw.s);
        const st::walters_stress<double> walters(w);
        const st::janssen_stress<double> janssen(janssen_of(w));
        CHECK(janssen.decay_height() == rel(walters.decay_height()).epsilon(1e-14));
        const double z = walters.decay_height() * std::pow(10.0, -6 + 8 * u(rng));
        const auto a = janssen.column(z), b = walters.column(z);
        INFO("scene " << k << ", z = " << z << " m");
        CHECK(a.base_sigma_zz == rel(b.base_sigma_zz).epsilon(1e-13));
        CHECK(a.base_sigma_zz_dz == rel(b.base_sigma_zz_dz).epsilon(1e-12));
        CHECK(a.base_sigma_zz_dz2 == rel(b.base_sigma_zz_dz2).epsilon(1e-12));
        CHECK(a.mean_sigma_rr == rel(b.mean_sigma_rr).epsilon(1e-13));
        CHECK(a.base_sigma_rr == rel(b.base_sigma_rr).epsilon(1e-13));
        CHECK(a.base_sigma_rr_dz == rel(b.base_sigma_rr_dz).epsilon(1e-12));
    }
}

TEST_CASE("janssen_stress: the column mean is the integral of sigma_rr, its slopes are those of the stress") {
    st::janssen_parameters<double> p{1500, 0.03, 0.45, 0.35, 9.81, 2e3};
    const st::janssen_stress<double> js(p);
    boost::math::quadrature::tanh_sinh<double> integrator;
    for (double z : {1e-4, 0.01, 0.05, 0.3}) {
        const auto c = js.column(z);
        const double integral = integrator.integrate([&](double h) { return p.K * st::janssen_vertical_stress(p, h); }, 0.0, z);
        CHECK(c.mean_sigma_rr == rel(integral / z).epsilon(1e-12));
        const double eps = 1e-6 * z;
        const double dzz = (st::janssen_vertical_stress(p, z + eps) - st::janssen_vertical_stress(p, z - eps)) / (2 * eps);
        CHECK(c.base_sigma_zz_dz == rel(dzz).epsilon(1e-7));
        const double d2 = (js.column(z + eps).base_sigma_zz_dz - js.column(z - eps).base_sigma_zz_dz) / (2 * eps);
        CHECK(c.base_sigma_zz_dz2 == rel(d2).epsilon(1e-7));
        // d(z <sigma_rr>)/dz = sigma_rr at the base
        const double dm = ((z + eps) * js.column(z + eps).mean_sigma_rr - (z - eps) * js.column(z - eps).mean_sigma_rr) / (2 * eps);
        CHECK(c.base_sigma_rr == rel(dm).epsilon(1e-7));
    }
    // K mu_w = 0: hydrostatics, sigma_zz = rho_b g z + q, <sigma_rr> = K (rho_b g z / 2 + q)
    st::janssen_parameters<double> flat = p;
    flat.wall_friction = 0;
    const st::janssen_stress<double> hydro(flat);
    CHECK(!std::isfinite(hydro.decay_height()));
    const auto c = hydro.column(0.2);
    CHECK(c.base_sigma_zz == rel(1500 * 9.81 * 0.2 + 2e3).epsilon(1e-15));
    CHECK(c.mean_sigma_rr == rel(0.45 * (1500 * 9.81 * 0.1 + 2e3)).epsilon(1e-15));
    CHECK(c.base_sigma_zz_dz == rel(1500 * 9.81).epsilon(1e-15));
    CHECK(c.base_sigma_zz_dz2 == 0.0);
    // deep: saturation, sigma_zz -> rho_b g lambda, the slopes vanish
    const auto deep = js.column(60 * js.decay_height());
    CHECK(deep.base_sigma_zz == rel(st::janssen_saturation_stress(p)).epsilon(1e-14));
    CHECK(std::abs(deep.base_sigma_zz_dz) < 1e-20 * 1500 * 9.81);
}

TEST_CASE("the paper's balance with Janssen's column swapped in gives the same Q(M) where the columns agree") {
    grandis::scene<double> s;
    s.piston_mass = 2;
    const auto w = st::make_walters(s);
    const auto paper = grandis::energy::make_quasi_static_balance(s, w);
    const auto swapped = paper.with_stress(st::janssen_stress<double>(janssen_of(w)));
    CHECK(swapped.decay_mass() == rel(paper.decay_mass()).epsilon(1e-14));
    for (double m : {0.001, 0.05, 0.5, 3.0}) {
        CHECK(swapped.head(m).value == rel(paper.head(m).value).epsilon(1e-12));
        CHECK(swapped.flow_rate(m) == rel(paper.flow_rate(m)).epsilon(1e-12));
    }
    // a smaller wall friction (a smoother wall than Jenike's rule gives): less dissipation, a faster flow
    auto smooth = janssen_of(w);
    smooth.wall_friction *= 0.5;
    const auto faster = paper.with_stress(st::janssen_stress<double>(smooth));
    CHECK(faster.decay_mass() == rel(2 * paper.decay_mass()).epsilon(1e-14));
}
