// Flow-rate laws: the reductions the paper states, identities between the asymptotic
// forms and Eq. (diff), and the empirical laws' validity flags.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <vector>

#include <grandis/flow/asymptotic.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/empirical.hpp>
#include <grandis/flow/quasi_static.hpp>

namespace fl = grandis::flow;
using grandis::scene;

TEST_CASE("Beverloo and Hagen at the reference silo") {
    scene<double> s;
    const double de = 0.006 - 1.72e-3;
    // Independent value (python3 + mpmath, mp.dps = 30):
    //   mpf('0.58')*1500*sqrt(mpf('9.81'))*(mpf('0.006')-mpf('1.72e-3'))**mpf(2.5) = 3.26560143972133e-3
    CHECK(fl::beverloo_rate(s) == rel(3.26560143972133e-3).epsilon(1e-13));
    // and its exponents: Q proportional to rho_b, sqrt(g), D_e^(5/2)
    scene<double> heavy = s, strong = s, wide = s;
    heavy.grains.material_density *= 3;
    strong.gravity *= 4;
    wide.silo.orifice_diameter = 2 * de + (s.silo.orifice_diameter - de);  // D_e doubled
    CHECK(fl::beverloo_rate(heavy) == rel(3 * fl::beverloo_rate(s)).epsilon(1e-14));
    CHECK(fl::beverloo_rate(strong) == rel(2 * fl::beverloo_rate(s)).epsilon(1e-14));
    CHECK(fl::beverloo_rate(wide) == rel(std::pow(2.0, 2.5) * fl::beverloo_rate(s)).epsilon(1e-14));
    // Hagen's rate is the outlet density times the orifice area times the free-fall speed
    // from a height D_e: rho_o (pi D_e^2 / 4) sqrt(2 g D_e)
    const double area = M_PI * de * de / 4, fall_speed = std::sqrt(2 * s.gravity * de);
    CHECK(fl::hagen_rate(s) == rel(grandis::outlet_density(s) * area * fall_speed).epsilon(1e-14));
    // Independent value (python3 + mpmath, mp.dps = 30):
    //   pi*sqrt(2)/4*750*sqrt(mpf('9.81'))*(mpf('0.006')-mpf('1.72e-3'))**mpf(2.5) = 3.12687174986277e-3
    CHECK(fl::hagen_rate(s) == rel(3.12687174986277e-3).epsilon(1e-13));
    // With rho_o = rho_b/2, Hagen is Beverloo with C = pi sqrt(2)/8 = 0.5554. The paper says
    // "less than 4 %" from C = 0.58; it is 4.25 % (erratum 7 in docs/theory.md). mpmath, as
    // above: 1 - pi*sqrt(2)/8/mpf('0.58') = 0.0424821253969038
    CHECK(1 - fl::hagen_rate(s) / fl::beverloo_rate(s) == rel(0.0424821253969038).epsilon(1e-12));
}

TEST_CASE("Q_ini is Hagen exactly under mu_o = tan(phi) = 1/(2 alpha), B = 1/4, gamma = (1-beta)/mu_o") {
    for (double mu_o : {0.1, 0.2, 0.35}) {
        for (double beta : {0.3, 0.7, 1.0}) {
            const auto c = fl::hagen_closure(mu_o, beta);
            for (double ds : {0.012, 0.03, 0.3}) {
                for (double mp : {0.0, 6.0, 200.0}) {
                    scene<double> s;
                    s.silo.silo_diameter = ds;
                    s.piston_mass = mp;
                    for (double m : {0.01, 1.0, 100.0}) {
                        const auto r = fl::initial_rate(s, m, c);
                        REQUIRE(r.flowing);
                        CHECK(r.head == rel(grandis::effective_orifice_diameter(s)).epsilon(1e-9));
                        CHECK(r.flow_rate == rel(fl::hagen_rate(s)).epsilon(1e-9));
                    }
                }
            }
        }
    }
}

TEST_CASE("the general Q_end equals the reduced Eq. (eq-q-0) under the same relations") {
    for (double beta : {0.4, 0.7}) {
        for (double ds : {0.02, 0.03, 0.1}) {
            for (double mp : {0.1, 6.0, 50.0}) {
                scene<double> s;
                s.silo.silo_diameter = ds;
                s.piston_mass = mp;
                s.constants.beta = beta;
                const auto c = fl::hagen_closure(0.2, beta);
                const auto r = fl::final_rate(s, c);
                REQUIRE(r.flowing);
                CHECK(r.flow_rate == rel(fl::final_rate_reduced(s)).epsilon(1e-13));
            }
        }
    }
    // the paper's defaults satisfy mu_o alpha = 1/2 and mu_o gamma = 1 - beta, so the general
    // form with the Walters closure is the reduced one too (Q_end does not involve B or tan phi)
    scene<double> s;
    CHECK(fl::final_rate(s).flow_rate == rel(fl::final_rate_reduced(s)).epsilon(1e-14));
    CHECK(fl::final_rate_reduced(s) == rel(0.0359304).epsilon(1e-6));
}

TEST_CASE("Q_end (eq-q-inf) is Eq. (diff) at M = 0; Q_ini (eq-q-asint-inf) is Eq. (diff) for a tall column") {
    for (double mp : {1.0, 6.0, 30.0}) {
        scene<double> s;
        s.piston_mass = mp;
        s.grains.wall_friction = 0.3;  // keep tan(phi) != mu_o so that nothing cancels by accident
        s.constants.mu_o = 0.15;
        const fl::quasi_static_model<double> model(s);
        const auto end = fl::final_rate(s);
        CHECK(model.rate(0.0).flow_rate == rel(end.flow_rate).epsilon(1e-14));
        CHECK(model.head(0.0) == rel(end.head).epsilon(1e-14));
        // tall column: Eq. (diff) -> Eq. (eq-q-asint-inf) as e^{-4Bz/D_s} -> 0
        const double rb_as = grandis::bulk_density(s) * grandis::silo_area(s);
        const auto w = grandis::stress::make_walters(s);
        // the difference is exactly the exponential tail the tall-column limit drops:
        // H_diff - H_ini = -mu_o 2 pi R_s/(g rho_b A_s) (beta P - G) e^{-x} (alpha (R_s - R_o) - K D_s/(4B)),
        // G = g rho_b D_s/(4B), K = B/tan(phi)
        const double g = 9.81, rs = s.silo.silo_diameter / 2, ro = grandis::effective_orifice_diameter(s) / 2;
        const double big_g = g * grandis::bulk_density(s) * s.silo.silo_diameter / (4 * w.B);
        for (double z : {0.05, 0.2, 0.5, 1.0}) {
            const double m = z * rb_as;
            const auto ini = fl::initial_rate(s, m);
            const double x = 4 * w.B * z / s.silo.silo_diameter;
            const double tail = -s.constants.mu_o * 2 * M_PI * rs / (g * rb_as) * (w.beta * w.piston_pressure - big_g) * std::exp(-x) *
                                (s.constants.alpha * (rs - ro) - w.stress_ratio * s.silo.silo_diameter / (4 * w.B));
            const double scale = (m + mp) / rb_as;  // size of the terms that cancel in the difference
            CHECK(std::abs((model.head(m) - ini.head) - tail) <= 1e-14 * scale);
        }
    }
}

TEST_CASE("no real rate is reported, not returned as NaN") {
    scene<double> s;
    s.constants.mu_o = 0.5;  // mu_o > tan(phi): a tall column arrests
    const auto r = fl::initial_rate(s, 50.0);
    CHECK_FALSE(r.flowing);
    CHECK(r.flow_rate == 0.0);
    CHECK(r.head < 0);
    const auto q = fl::quasi_static_rate(s, 50.0);
    CHECK_FALSE(q.flowing);
    CHECK(q.flow_rate == 0.0);
    s.constants.gamma = 10;  // piston dissipation beyond its power: no final rate
    CHECK_FALSE(fl::final_rate(s).flowing);
}

TEST_CASE("empirical final rate, Eq. (eq:scaling), with its validity range") {
    scene<double> s;
    const auto r = fl::final_rate_empirical(s);
    // Independent value (python3 + mpmath, mp.dps = 30): P = 9.81*6/(pi*0.015**2),
    //   mpf('0.25')*sqrt(1500*P)*(mpf('0.006')-mpf('1.72e-3'))**3/mpf('0.03') = 7.30196293285312e-3
    CHECK(r.flow_rate == rel(7.30196293285312e-3).epsilon(1e-13));
    // exponents: sqrt(P) (4 M_p), D_e^3 (D_e doubled), 1/D_s at fixed P (D_s doubled, 4 M_p)
    const double de = grandis::effective_orifice_diameter(s);
    scene<double> loaded = s, open = s, broad = s;
    loaded.piston_mass *= 4;
    open.silo.orifice_diameter = 2 * de + (s.silo.orifice_diameter - de);
    broad.silo.silo_diameter *= 2;
    broad.piston_mass *= 4;
    CHECK(fl::final_rate_empirical(loaded).flow_rate == rel(2 * r.flow_rate).epsilon(1e-14));
    CHECK(fl::final_rate_empirical(open).flow_rate == rel(8 * r.flow_rate).epsilon(1e-14));
    CHECK(fl::final_rate_empirical(broad).flow_rate == rel(0.5 * r.flow_rate).epsilon(1e-14));
    CHECK(r.within_validity);
    scene<double> wide = s;
    wide.silo.silo_diameter = 0.07;  // > 10 D_o
    CHECK_FALSE(fl::final_rate_empirical(wide).silo_narrow_enough);
    CHECK_FALSE(fl::final_rate_empirical(wide).within_validity);
    scene<double> light = s;
    light.piston_mass = 0.01;  // P = 139 Pa < 10 g rho_b D_s = 4414 Pa
    CHECK_FALSE(fl::final_rate_empirical(light).pressure_high_enough);
    CHECK(fl::final_rate_empirical(light).silo_narrow_enough);
}

TEST_CASE("Peng et al.'s linear model") {
    // Q_free at P = 0, and linear in P: equal increments for equal pressure steps
    CHECK(fl::peng_linear_rate(0.003, 2e-8, 0.0) == 0.003);
    const double q1 = fl::peng_linear_rate(0.003, 2e-8, 1e5), q2 = fl::peng_linear_rate(0.003, 2e-8, 2e5);
    CHECK(q2 - q1 == rel(q1 - 0.003).epsilon(1e-12));
    CHECK(q1 - 0.003 == rel(2e-3).epsilon(1e-12));  // a P = 2e-8 kg/(s Pa) x 1e5 Pa
}
