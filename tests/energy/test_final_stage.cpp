// The final-stage variants (energy/final_stage.hpp; docs/theory.md, "The final stage: model
// variants"). For each: its limit (its new constant at the value that gives back a balance
// the library already has, exactly), Q_ini (the tall-column rate) against the paper's
// balance within the bound the derivation gives, and the exponents of Q_end = Q(M = 0) in
// P, rho_b, D_e and D_s measured by finite ratios of the balance's own rates on random
// scenes: an independent check of the exponents derived in docs/reports/final_stage.md.
//
// Random scenes: tests/support/random_scenes.hpp (its ranges); the Hagen closure, where
// used, sets alpha = 1/(2 mu_o) and gamma = (1 - beta)/mu_o on them. lambda 0-1,
// theta 0-3, s 0-1, ell 1-50 mm.
#include <doctest/doctest.h>

#include "random_scenes.hpp"
#include "relative.hpp"

#include <cmath>
#include <limits>
#include <random>

#include <grandis/core/error.hpp>
#include <grandis/energy/final_stage.hpp>
#include <grandis/flow/asymptotic.hpp>

using namespace grandis;

namespace {
constexpr int scenes = grandis_test::balance_property_scenes;

// The Hagen relations between the dissipation constants (paper, after Eq. eq-q-asint-inf).
scene<double> hagen(const scene<double>& s) { return flow::with_closure(s, flow::hagen_closure(s.constants.mu_o, s.constants.beta)); }
// The scene with D_e = D_o - k d multiplied by f (d and D_s kept).
scene<double> scale_effective_orifice(scene<double> s, double f) {
    const double de = effective_orifice_diameter(s) * f;
    s.silo.orifice_diameter = de + s.constants.k * s.grains.diameter;
    return s;
}
// The scene with D_s multiplied by f at the same piston pressure P = g M_p / A_s.
scene<double> scale_silo(scene<double> s, double f) {
    s.silo.silo_diameter *= f;
    s.piston_mass *= f * f;
    return s;
}

// Q_end of each variant for a scene (kg/s).
struct variants {
    double lambda, theta, speed, ell;
    double paper(const scene<double>& s) const { return energy::make_quasi_static_balance(s).flow_rate(0.0); }
    double plug(const scene<double>& s) const {
        return energy::make_plug_flow_balance(s, stress::make_walters(s), speed).flow_rate(0.0);
    }
    double temperature(const scene<double>& s) const {
        return energy::make_granular_temperature_balance(s, stress::make_walters(s), theta).flow_rate(0.0);
    }
    double flat(const scene<double>& s) const {
        return energy::make_flat_base_balance(s, stress::make_walters(s), lambda, ell).flow_rate(0.0);
    }
};

// d ln Q / d ln x by a central ratio of step 1e-5 (truncation ~1e-10 phi^2, rounding ~1e-11).
template <class F, class S>
double local_exponent(F q, S scaled, const scene<double>& s) {
    const double h = 1e-5;
    return std::log(q(scaled(s, 1 + h)) / q(scaled(s, 1 - h))) / std::log((1 + h) / (1 - h));
}
}  // namespace

TEST_CASE("final-stage variants: each new constant at its neutral value gives back a balance of the library exactly") {
    std::mt19937_64 rng(91);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < scenes; ++i) {
        auto [s, mass] = grandis_test::random_balance_scene(rng);
        const auto w = stress::make_walters(s);
        const auto paper = energy::make_quasi_static_balance(s, w);
        const auto plate = energy::make_orifice_plate_balance(s, w);
        for (double m : {0.0, mass}) {
            // s = 0: no kinetic term; s = 1/2: the centre of mass of Eq. (k-in), the orifice-plate balance
            CHECK(energy::make_plug_flow_balance(s, w, 0.0).flow_rate(m) == paper.flow_rate(m));
            const double q_plate = plate.flow_rate(m), q_half = energy::make_plug_flow_balance(s, w, 0.5).flow_rate(m);
            if (q_plate == 0) CHECK(q_half == 0.0);
            else CHECK(q_half == rel(q_plate).epsilon(1e-15));
            CHECK(energy::make_granular_temperature_balance(s, w, 0.0).flow_rate(m) == paper.flow_rate(m));
            const auto flat0 = energy::make_flat_base_balance(s, w, 0.0, 1e-3 + 0.05 * u(rng));
            CHECK(flat0.head(m).value == paper.head(m).value);
            CHECK(flat0.flow_rate(m) == paper.flow_rate(m));
        }
    }
}

TEST_CASE("final-stage variants: Q_ini against the paper's balance") {
    std::mt19937_64 rng(92);
    std::uniform_real_distribution<double> u(0, 1);
    int tall_flowing = 0;
    for (int i = 0; i < scenes; ++i) {
        auto [s, mass] = grandis_test::random_balance_scene(rng);
        const auto w = stress::make_walters(s);
        const auto paper = energy::make_quasi_static_balance(s, w);
        const double a = paper.mass_per_height();
        const double lambda = u(rng), theta = 3 * u(rng), speed = u(rng), ell = 1e-3 + 0.05 * u(rng);
        // A and B change the rate by a factor that is the same at every M (a cubic term),
        // so they change Q_ini as much as Q_end: 1/sqrt(1 - y), y = s^2 (rho_o A_o/(rho_b A_s))^2,
        // and 1/sqrt(1 + theta)
        const double r = outlet_density(s) * orifice_area(s) / (bulk_density(s) * silo_area(s));
        const double y = speed * speed * r * r;
        CHECK(y <= 0.45 * 0.45 * 0.45 * 0.45 / 4);  // D_e/D_s <= 0.45, rho_o/rho_b = 1/2: Q_ini up by <= 0.52 %
        const double q = paper.flow_rate(mass);
        if (q > 0) {
            CHECK(energy::make_plug_flow_balance(s, w, speed).flow_rate(mass) == rel(q / std::sqrt(1 - y)).epsilon(1e-13));
            CHECK(energy::make_granular_temperature_balance(s, w, theta).flow_rate(mass) ==
                  rel(q / std::sqrt(1 + theta)).epsilon(1e-13));
        }
        // C: on a column of height z the head moves by lambda e^{-z/ell} (R_o/R_s) times the
        // cone's head, at most; so the rate by half that over H. Tall: z = 10 ell and 40 ell.
        for (double heights : {10.0, 40.0}) {
            const double m = heights * ell * a;
            const auto flat = energy::make_flat_base_balance(s, w, lambda, ell);
            const double q0 = paper.flow_rate(m), q1 = flat.flow_rate(m);
            const double h = paper.head(m).value;
            const double cone = std::abs(paper.term<rheology::cone_friction_term<double>>().head(paper.point(m)).value);
            const double bound = lambda * std::exp(-heights) * (effective_orifice_diameter(s) / s.silo.silo_diameter) * cone;
            if (h > 2 * bound && q0 > 0) {
                ++tall_flowing;
                CHECK(std::abs(q1 / q0 - 1) <= 0.5 * bound / (h - bound) * 1.0000001 + 1e-15);
            }
        }
    }
    CHECK(tall_flowing > scenes / 2);
}

TEST_CASE("final-stage variants: Q_end keeps the powers 1/2 in P and rho_b (finite ratios)") {
    std::mt19937_64 rng(93);
    std::uniform_real_distribution<double> u(0, 1);
    int checked = 0;
    for (int i = 0; i < scenes; ++i) {
        auto [s, mass] = grandis_test::random_balance_scene(rng);
        if (s.piston_mass == 0) continue;
        const variants v{u(rng), 3 * u(rng), u(rng), 1e-3 + 0.05 * u(rng)};
        if (!(v.flat(s) > 0)) continue;  // arrested at the end: no exponent
        ++checked;
        const double fp = 1 + 4 * u(rng), fr = 0.3 + 3 * u(rng);
        scene<double> sp = s;
        sp.piston_mass *= fp;  // P times fp
        scene<double> sr = s;
        sr.grains.material_density *= fr;  // rho_b times fr (rho_o with it), P fixed
        for (auto q : {&variants::paper, &variants::plug, &variants::temperature, &variants::flat}) {
            CHECK((v.*q)(sp) / (v.*q)(s) == rel(std::sqrt(fp)).epsilon(1e-12));
            CHECK((v.*q)(sr) / (v.*q)(s) == rel(std::sqrt(fr)).epsilon(1e-12));
        }
    }
    CHECK(checked > scenes / 5);  // 97 of 300: 30 % have no piston, many arrest at the end
}

TEST_CASE("final-stage variants: the exponents of Q_end in D_e and D_s are the derived ones") {
    std::mt19937_64 rng(94);
    std::uniform_real_distribution<double> u(0, 1);
    int checked = 0;
    for (int i = 0; i < scenes; ++i) {
        auto [s0, mass] = grandis_test::random_balance_scene(rng);
        if (s0.piston_mass == 0) continue;
        const bool hagen_closure = u(rng) < 0.5;
        const scene<double> s = hagen_closure ? hagen(s0) : s0;
        const variants v{u(rng), 3 * u(rng), u(rng), 1e-3 + 0.05 * u(rng)};
        const double x = effective_orifice_diameter(s) / s.silo.silo_diameter;
        const double mu = s.constants.mu_o, al = s.constants.alpha, be = s.constants.beta, ga = s.constants.gamma;
        // the derivation: Q_end = rho_o A_o sqrt(2 P eps(x) / rho_b) / sqrt(c/c_out), so at
        // fixed P and rho_b  n_De = 2 + phi, n_Ds = -phi with phi = d ln(sqrt(eps) sqrt(c_out/c)) / d ln x
        const double eps_paper = 1 - mu * ga - 2 * mu * al * be * (1 - x);
        const double eps_flat = eps_paper - 2 * v.lambda * mu * al * be * x * (1 - x);
        if (!(eps_flat > 1e-3 * mu * al * be)) continue;  // (nearly) arrested at the end
        ++checked;
        const double phi_paper = mu * al * be * x / eps_paper;
        const double phi_flat = mu * al * be * x * (1 - v.lambda + 2 * v.lambda * x) / eps_flat;
        const double r = s.constants.outlet_density_ratio * x * x;  // rho_o A_o / (rho_b A_s)
        const double y = v.speed * v.speed * r * r;
        const double phi_plug = phi_paper + 2 * y / (1 - y);
        auto check = [&](auto q, double phi) {
            const double n_de = local_exponent(q, scale_effective_orifice, s);
            const double n_ds = local_exponent(q, scale_silo, s);
            CHECK(n_de == rel(2 + phi).epsilon(1e-5));
            CHECK(n_ds + phi == doctest::Approx(0.0).epsilon(1e-5).scale(std::abs(phi) + 1));
        };
        check([&](const scene<double>& t) { return v.paper(t); }, phi_paper);
        check([&](const scene<double>& t) { return v.plug(t); }, phi_plug);
        check([&](const scene<double>& t) { return v.temperature(t); }, phi_paper);
        check([&](const scene<double>& t) { return v.flat(t); }, phi_flat);
        if (hagen_closure) {
            // exact power laws, over finite ratios (factor 1.3 in D_e, 1.6 in D_s): the paper's
            // 5/2 and -1/2, the flat base's (lambda = 1) 3 and -1, the DEM's Eq. (eq:scaling)
            const variants full{1.0, 0.0, 0.0, v.ell};
            auto exponent = [&](auto q, auto scaled, double f) { return std::log(q(scaled(s, f)) / q(s)) / std::log(f); };
            auto paper = [&](const scene<double>& t) { return full.paper(t); };
            auto flat = [&](const scene<double>& t) { return full.flat(t); };
            if (x * 1.3 < 0.9) {
                CHECK(exponent(paper, scale_effective_orifice, 1.3) == rel(2.5).epsilon(1e-11));
                CHECK(exponent(flat, scale_effective_orifice, 1.3) == rel(3.0).epsilon(1e-11));
            }
            CHECK(exponent(paper, scale_silo, 1.6) == rel(-0.5).epsilon(1e-11));
            CHECK(exponent(flat, scale_silo, 1.6) == rel(-1.0).epsilon(1e-11));
        }
    }
    CHECK(checked > scenes / 3);
}

TEST_CASE("final-stage variants: bad input names the parameter") {
    scene<double> s;
    const auto w = stress::make_walters(s);
    CHECK_THROWS_AS(energy::make_plug_flow_balance(s, w, 1.5), invalid_parameter);
    CHECK_THROWS_AS(energy::make_plug_flow_balance(s, w, -0.1), invalid_parameter);
    CHECK_THROWS_AS(energy::make_granular_temperature_balance(s, w, -1.0), invalid_parameter);
    CHECK_THROWS_AS(energy::make_granular_temperature_balance(s, w, std::numeric_limits<double>::infinity()), invalid_parameter);
    try {
        energy::make_plug_flow_balance(s, w, 2.0);
        FAIL("no exception");
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "speed_ratio");
    }
}
