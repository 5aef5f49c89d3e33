// The fits of analysis/fits.hpp on synthetic data with known parameters and seeded noise:
// the 95 % intervals cover the truth in 95 % of trials (within the binomial band below),
// exact data give the parameters back to rounding, degenerate data the documented outcome.
//
// Random trials (each draws its own scene):
//   exponential Q(M): M_max log-uniform 0.05-50 kg, n = 30-80 masses evenly in [0, M_max],
//     Q_ini log-uniform 1e-4-1 kg/s, Q_end/Q_ini uniform 1.3-3 (rising, forced) or 0.2-0.7
//     (falling) with equal odds, M_decay/M_max uniform 0.08-0.3, Gaussian noise of sd
//     uniform 0.5-2 % of Q_ini;
//   power law: b uniform -3..3, A log-uniform 1e-6-1e3, x log-uniform over [x0, x0 10^s],
//     x0 log-uniform 1e-3-1e3, s uniform 0.5-3, n = 5-30, Gaussian scatter of ln y with
//     sd uniform 0.01-0.3 (weighted: each point's sd that times 10^U(-0.5, 0.5), passed);
//   Beverloo: d log-uniform 0.1-5 mm, k uniform 1-2, C uniform 0.5-0.7, rho_b uniform
//     1000-3000 kg/m^3, g uniform 1-20 m/s^2, n = 4-10 orifices D_o/d = k + U(2, 30),
//     Gaussian scatter of ln W with sd uniform 0.01-0.05;
//   discharge log (fit_discharge_log): an exponential discharge dM/dt = -Q(M), M(t) in
//     closed form, window w log-uniform 0.01-0.2 s with 4-50 samples per window, Q_ini
//     log-uniform 1e-3-0.1 kg/s, Q_end/Q_ini uniform 2-10, M_decay/(Q_end w) uniform 1.5-8
//     (the decay spans 1.5-8 windows of the final flow), M0/M_decay uniform 3-8; shot
//     noise: the discharged mass is the exact one plus a random walk whose step between
//     samples has variance m_grain x (the mass that left), m_grain/(Q_ini w) log-uniform
//     5e-4-5e-2 (a plateau window holds 20-2000 grains);
//   chi: scenes as in tests/cli's predict ranges (D_s 0.02-0.5 m, D_o/D_s 0.05-0.5, d
//     0.5-3 mm, rho 1000-8000 kg/m^3, M_p 0.1-100 kg), chi uniform 0.1-1, n = 3-20, sd of
//     ln Q_end uniform 0.02-0.3; its prediction interval against one more scene's;
//   power-law curvature: b uniform -3..3, n = 4-30, x over 0.5-3 decades, sd of ln y
//     uniform 0.01-0.3: exact curvatures c in -0.5..0.5 back, t^2 = F against
//     fit_power_law's residuals (weighted and not), p < 0.05 in 5 % of pure power laws.
//
// Coverage band. With N trials and a true coverage of 0.95 the observed fraction has the
// binomial sd sqrt(0.95 0.05 / N): 0.0069 for N = 1000, so 93-97 % is +-2.9 sd (a
// correct interval falls outside with probability 0.4 %); under the sanitizers N = 200,
// sd 0.0154, and the band +-2.9 sd is 90.5-99.5 %.
#include <doctest/doctest.h>

#include "draws.hpp"
#include "exponential_projection.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <grandis/analysis/fits.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/empirical.hpp>

namespace an = grandis::analysis;
namespace fl = grandis::flow;

namespace {

// light: the exact-data and degenerate-data loops (smaller under the sanitizers, which
// slow every loop); flat_refused: the accepted count of flat noisy sets refused
// (measured rate 0.969; the threshold 4 binomial sd below it)
#ifdef GRANDIS_SANITIZE_BUILD
constexpr int trials = 200;
constexpr double band_lo = 0.905, band_hi = 0.995;
constexpr int light = 40, flat_sets = 100, flat_refused = 90;
#else
constexpr int trials = 1000;
constexpr double band_lo = 0.93, band_hi = 0.97;
constexpr int light = 200, flat_sets = 200, flat_refused = 184;
#endif

using grandis_test::log_uniform;
using grandis_test::uniform;
int integer(std::mt19937_64& rng, int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }
double normal(std::mt19937_64& rng) { return std::normal_distribution<double>(0, 1)(rng); }

struct exponential_case {
    fl::exponential_rate<double> law;
    std::vector<double> mass, rate;
    double sd;
};

exponential_case draw_exponential(std::mt19937_64& rng, bool noisy) {
    exponential_case c;
    const double m_max = log_uniform(rng, 0.05, 50);
    const int n = integer(rng, 30, 80);
    const double q_ini = log_uniform(rng, 1e-4, 1);
    const double ratio = integer(rng, 0, 1) ? uniform(rng, 1.3, 3) : uniform(rng, 0.2, 0.7);
    c.law = {q_ini, ratio * q_ini, uniform(rng, 0.08, 0.3) * m_max};
    c.sd = uniform(rng, 0.005, 0.02) * q_ini;
    for (int i = 0; i < n; ++i) {
        const double m = m_max * i / (n - 1);
        c.mass.push_back(m);
        c.rate.push_back(c.law(m) + (noisy ? c.sd * normal(rng) : 0.0));
    }
    return c;
}

// A discharge log of Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini from M0 to the empty
// silo: with u = exp(-M/M_decay), dt = M_decay du / (u (a u + Q_ini)), a = Q_end - Q_ini,
// so g = u / (a u + Q_ini) grows as exp(Q_ini t / M_decay) and u = Q_ini g / (1 - a g).
struct discharge_case {
    fl::exponential_rate<double> law;
    double window{0}, grain{0};
    std::vector<double> t, m, M;
};

discharge_case draw_discharge(std::mt19937_64& rng, bool noisy) {
    discharge_case c;
    c.window = log_uniform(rng, 0.01, 0.2);
    const double q_ini = log_uniform(rng, 1e-3, 0.1), q_end = q_ini * uniform(rng, 2, 10);
    const double decay = q_end * c.window * uniform(rng, 1.5, 8), m0 = decay * uniform(rng, 3, 8);
    const double dt = c.window / integer(rng, 4, 50);
    c.law = {q_ini, q_end, decay};
    c.grain = q_ini * c.window * log_uniform(rng, 5e-4, 5e-2);
    const double a = q_end - q_ini, u0 = std::exp(-m0 / decay), g0 = u0 / (a * u0 + q_ini);
    double walk = 0;
    for (int i = 0;; ++i) {
        const double g = g0 * std::exp(q_ini * dt * i / decay);
        const double u = a * g < 1 ? q_ini * g / (1 - a * g) : 2.0;
        if (u >= 1) break;  // empty
        const double mass = -decay * std::log(u);
        if (noisy && i > 0) walk += std::sqrt(c.grain * (c.M.back() - mass)) * normal(rng);
        c.t.push_back(dt * i);
        c.M.push_back(mass);
        c.m.push_back(m0 - mass + walk);
    }
    return c;
}

struct coverage {
    int hits = 0, n = 0;
    void add(bool covered) {
        hits += covered;
        ++n;
    }
    [[nodiscard]] double fraction() const { return static_cast<double>(hits) / n; }
};

// GRANDIS_PRINT_COVERAGE=1 prints each measured coverage (the numbers in docs/reports/fits.md).
void report(const char* what, const coverage& c) {
    if (std::getenv("GRANDIS_PRINT_COVERAGE")) std::printf("coverage %-28s %d / %d = %.3f\n", what, c.hits, c.n, c.fraction());
}

}  // namespace

TEST_CASE("exponential Q(M): 95 % intervals cover the truth in 95 % of seeded trials") {
    std::mt19937_64 rng(20260101);
    coverage ini, end, decay;
    int converged = 0;
    for (int trial = 0; trial < trials; ++trial) {
        const auto c = draw_exponential(rng, true);
        const auto f = an::fit_exponential_rate_lm(c.mass, c.rate);
        converged += f.converged();
        ini.add(f.estimates && f.estimates->initial_rate.covers(c.law.initial_rate));
        end.add(f.estimates && f.estimates->final_rate.covers(c.law.final_rate));
        decay.add(f.estimates && f.estimates->decay_mass.covers(c.law.decay_mass));
    }
    CAPTURE(converged);
    CHECK(converged >= trials * 99 / 100);
    report("exponential Q_ini", ini);
    report("exponential Q_end", end);
    report("exponential M_decay", decay);
    for (const auto* cv : {&ini, &end, &decay}) {
        CAPTURE(cv->fraction());
        CHECK(cv->fraction() >= band_lo);
        CHECK(cv->fraction() <= band_hi);
    }
}

TEST_CASE("exponential Q(M): exact data give the parameters to rounding; agrees with the variable-projection fit") {
    std::mt19937_64 rng(7);
    double worst = 0;
    for (int trial = 0; trial < light; ++trial) {
        const auto c = draw_exponential(rng, false);
        const auto f = an::fit_exponential_rate_lm(c.mass, c.rate);
        REQUIRE(f.converged());
        const auto& e = *f.estimates;
        worst = std::max({worst, std::abs(e.initial_rate.value / c.law.initial_rate - 1), std::abs(e.final_rate.value / c.law.final_rate - 1),
                          std::abs(e.decay_mass.value / c.law.decay_mass - 1)});
        // a perfect fit: the standard errors vanish with the residuals
        CHECK(e.decay_mass.standard_error < 1e-6 * c.law.decay_mass);
    }
    CAPTURE(worst);
    CHECK(worst < 1e-10);
    // noisy data: the same least-squares optimum as variable projection (tests/support/
    // exponential_projection.hpp: a 1-D Brent search over M_decay with the linear part
    // solved exactly, an independent method)
    std::mt19937_64 rng2(11);
    for (int trial = 0; trial < light / 4; ++trial) {
        const auto c = draw_exponential(rng2, true);
        const auto f = an::fit_exponential_rate_lm(c.mass, c.rate);
        const auto g = grandis_test::fit_exponential_projection(c.mass, c.rate);
        REQUIRE(f.converged());
        CHECK(f.estimates->decay_mass.value == rel(g.law.decay_mass).epsilon(1e-5));
        CHECK(f.estimates->initial_rate.value == rel(g.law.initial_rate).epsilon(1e-5));
        CHECK(f.estimates->final_rate.value == rel(g.law.final_rate).epsilon(1e-5));
        // RSS/n of the LM optimum is not above the Brent one's (both minimise the same sum)
        CHECK(f.residual_standard_deviation * std::sqrt(static_cast<double>(c.mass.size() - 3) / static_cast<double>(c.mass.size())) <=
              g.rms_residual * (1 + 1e-9));
    }
}

TEST_CASE("exponential Q(M) beyond the fit's numerical reach: an outcome with its reason, where variable projection still fits") {
    // The fit works in (Q_ini, Q_end, ln M_decay) unscaled. An amplitude of 1e-12 of Q_ini
    // leaves J^T J singular in double, and masses of 1e307 kg leave it no usable step; it
    // says so (not_identifiable, a reason, no estimates) where the reference recovers the
    // law from its centred linear part. These are the limits of the one fit, stated.
    std::vector<double> m, q, big_m, big_q;
    const fl::exponential_rate<double> faint{1.0, 1.0 - 1e-12, 0.3}, huge{2.0, 0.5, 3e306};
    for (int i = 0; i <= 40; ++i) {
        m.push_back(0.05 * i);
        q.push_back(faint(m.back()));
    }
    for (int i = 0; i <= 20; ++i) {
        big_m.push_back(5e306 * i);
        big_q.push_back(huge(big_m.back()));
    }
    for (const auto& [mass, rate, truth] : {std::tuple{m, q, faint}, std::tuple{big_m, big_q, huge}}) {
        const auto f = an::fit_exponential_rate_lm(mass, rate);
        CHECK(f.outcome == an::fit_outcome::not_identifiable);
        CHECK_FALSE(f.estimates.has_value());
        CHECK(f.reason.find("J^T J is singular") != std::string::npos);
        const auto g = grandis_test::fit_exponential_projection(mass, rate);
        CHECK(g.law.decay_mass == rel(truth.decay_mass).epsilon(1e-3));
    }
}

TEST_CASE("exponential Q(M): degenerate data give the documented outcome, no estimates") {
    std::vector<double> mass, flat, flat_noisy, line, negative;
    std::mt19937_64 rng(3);
    const fl::exponential_rate<double> neg{-0.5e-3, 2e-3, 0.2};
    for (int i = 0; i < 40; ++i) {
        const double m = i / 39.0;
        mass.push_back(m);
        flat.push_back(1e-3);
        flat_noisy.push_back(1e-3 + 1e-5 * normal(rng));
        line.push_back(2e-3 - 1e-3 * m + 1e-6 * normal(rng));
        negative.push_back(neg(m));
    }
    SUBCASE("a flat line: M_decay unidentifiable") {
        const auto f = an::fit_exponential_rate_lm(mass, flat);
        CAPTURE(f.reason);
        CHECK(f.outcome == an::fit_outcome::not_identifiable);
        CHECK_FALSE(f.estimates.has_value());
        CHECK(f.reason.find("singular") != std::string::npos);
        // with white noise of 1 % the least squares still find some "decay" in the noise;
        // the rules refuse it in 96.9 % of 1000 seeded sets (measured); asserted: >= 92 %
        // of 200 (binomial sd 1.2 %)
        int refused = 0;
        for (int rep = 0; rep < flat_sets; ++rep) {
            for (auto& q : flat_noisy) q = 1e-3 + 1e-5 * normal(rng);
            const auto g = an::fit_exponential_rate_lm(mass, flat_noisy);
            refused += g.outcome == an::fit_outcome::not_identifiable && !g.estimates && !g.reason.empty();
        }
        CHECK(refused >= flat_refused);
    }
    SUBCASE("a straight line: M_decay runs off beyond the mass range") {
        const auto f = an::fit_exponential_rate_lm(mass, line);
        CAPTURE(f.reason);
        CHECK(f.outcome == an::fit_outcome::not_identifiable);
        CHECK(f.reason.find("M_decay = ") != std::string::npos);
        CHECK(f.last_iterate.decay_mass > 1.0);
    }
    SUBCASE("a plateau below zero: Q_ini < 0 is refused") {
        const auto f = an::fit_exponential_rate_lm(mass, negative);
        CAPTURE(f.reason);
        CHECK(f.outcome == an::fit_outcome::not_identifiable);
        CHECK(f.reason.find("Q_ini = ") != std::string::npos);
        CHECK(f.last_iterate.initial_rate == rel(-0.5e-3).epsilon(1e-8));  // the optimum is found, and refused
    }
    SUBCASE("a final rate below zero (a flow that stops) is refused") {
        std::vector<double> stop;
        const fl::exponential_rate<double> law{2e-3, -1e-3, 0.15};
        for (double m : mass) stop.push_back(law(m));
        const auto f = an::fit_exponential_rate_lm(mass, stop);
        CAPTURE(f.reason);
        CHECK(f.outcome == an::fit_outcome::not_identifiable);
        CHECK(f.reason.find("Q_end = ") != std::string::npos);
    }
    SUBCASE("too few points") {
        const auto f = an::fit_exponential_rate_lm(std::span(mass).first(3), std::span(negative).first(3));
        CHECK(f.outcome == an::fit_outcome::too_few_points);
        CHECK_FALSE(f.estimates.has_value());
    }
    SUBCASE("bad input names the parameter") {
        std::vector<double> bad = negative;
        bad[3] = std::nan("");
        CHECK_THROWS_WITH_AS(an::fit_exponential_rate_lm(mass, bad), doctest::Contains("rate[i]"), grandis::invalid_parameter);
        CHECK_THROWS_WITH_AS(an::fit_exponential_rate_lm(mass, std::span(negative).first(10)), doctest::Contains("rate.size()"),
                             grandis::invalid_parameter);
        std::vector<double> neg_mass = mass;
        neg_mass[0] = -1;
        CHECK_THROWS_WITH_AS(an::fit_exponential_rate_lm(neg_mass, negative), doctest::Contains("mass[i]"), grandis::invalid_parameter);
    }
}

TEST_CASE("power law: intervals cover b and A in 95 % of seeded trials, unweighted and weighted") {
    std::mt19937_64 rng(424242);
    for (bool weighted : {false, true}) {
        coverage b_cov, a_cov;
        for (int trial = 0; trial < trials; ++trial) {
            const double b = uniform(rng, -3, 3), a = log_uniform(rng, 1e-6, 1e3);
            const double x0 = log_uniform(rng, 1e-3, 1e3), span = uniform(rng, 0.5, 3);
            const int n = integer(rng, 5, 30);
            const double sd = uniform(rng, 0.01, 0.3);
            std::vector<double> x, y, y_sd;
            for (int i = 0; i < n; ++i) {
                const double xi = x0 * std::pow(10.0, uniform(rng, 0, span));
                const double sdi = weighted ? sd * std::pow(10.0, uniform(rng, -0.5, 0.5)) : sd;
                const double yi = a * std::pow(xi, b) * std::exp(sdi * normal(rng));
                x.push_back(xi);
                y.push_back(yi);
                y_sd.push_back(sdi * yi);
            }
            const auto f = weighted ? an::fit_power_law(x, y, y_sd) : an::fit_power_law(x, y);
            REQUIRE(f.converged());
            b_cov.add(f.estimates->exponent.covers(b));
            a_cov.add(f.estimates->prefactor.covers(a));
        }
        CAPTURE(weighted);
        report(weighted ? "power law b (weighted)" : "power law b", b_cov);
        report(weighted ? "power law A (weighted)" : "power law A", a_cov);
        for (const auto* cv : {&b_cov, &a_cov}) {
            CAPTURE(cv->fraction());
            CHECK(cv->fraction() >= band_lo);
            CHECK(cv->fraction() <= band_hi);
        }
    }
}

TEST_CASE("power law: exact data, replicate groups, degenerate and bad input") {
    std::mt19937_64 rng(5);
    for (int trial = 0; trial < light / 2; ++trial) {
        const double b = uniform(rng, -3, 3), a = log_uniform(rng, 1e-6, 1e3);
        std::vector<double> x, y;
        for (int i = 0; i < 8; ++i) {
            x.push_back(log_uniform(rng, 1e-2, 1e2));
            y.push_back(a * std::pow(x.back(), b));
        }
        const auto f = an::fit_power_law(x, y);
        REQUIRE(f.converged());
        CHECK(std::abs(f.estimates->exponent.value - b) < 1e-12 * std::max(1.0, std::abs(b)));
        CHECK(f.estimates->prefactor.value == rel(a).epsilon(1e-11));
    }
    // replicates with the same scatter pattern in every group: equal weights, so the fit
    // of the group means equals the unweighted fit of all points (a balanced design)
    std::vector<double> x, y;
    const double offsets[3] = {-0.1, 0.02, 0.08};
    for (double xi : {1.0, 2.0, 5.0, 10.0, 30.0}) {
        const double shift = 0.05 * normal(rng);
        for (double o : offsets) {
            x.push_back(xi);
            y.push_back(3.0 * std::pow(xi, 1.5) * std::exp(shift + o));
        }
    }
    const auto rep = an::fit_power_law_replicates(x, y);
    const auto all = an::fit_power_law(x, y);
    REQUIRE(rep.converged());
    CHECK(rep.samples == 5);
    CHECK(rep.estimates->exponent.value == rel(all.estimates->exponent.value).epsilon(1e-12));
    CHECK(rep.estimates->prefactor.value == rel(all.estimates->prefactor.value).epsilon(1e-12));
    CHECK_THROWS_WITH_AS(an::fit_power_law_replicates(std::span(x).first(4), std::span(y).first(4)), doctest::Contains("replicates"),
                         grandis::invalid_parameter);

    const std::vector<double> same_x{2, 2, 2, 2}, some_y{1, 2, 3, 4};
    CHECK(an::fit_power_law(same_x, some_y).outcome == an::fit_outcome::not_identifiable);
    CHECK(an::fit_power_law(std::span(some_y).first(2), std::span(some_y).first(2)).outcome == an::fit_outcome::too_few_points);
    const std::vector<double> with_zero{1, 0, 3, 4};
    CHECK_THROWS_WITH_AS(an::fit_power_law(with_zero, some_y), doctest::Contains("x[i]"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::fit_power_law(some_y, with_zero), doctest::Contains("y[i]"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::fit_power_law(some_y, std::span(some_y).first(3)), doctest::Contains("y.size()"), grandis::invalid_parameter);
}

namespace {
struct beverloo_case {
    double C, k, rho_b, g, d, sd;
    std::vector<double> orifice, rate;
};

beverloo_case draw_beverloo(std::mt19937_64& rng, bool noisy) {
    beverloo_case c{uniform(rng, 0.5, 0.7), uniform(rng, 1, 2), uniform(rng, 1000, 3000), uniform(rng, 1, 20),
                    log_uniform(rng, 1e-4, 5e-3), uniform(rng, 0.01, 0.05), {}, {}};
    const int n = integer(rng, 4, 10);
    for (int i = 0; i < n; ++i) {
        const double d_o = (c.k + uniform(rng, 2, 30)) * c.d;
        c.orifice.push_back(d_o);
        c.rate.push_back(fl::beverloo_rate(c.C, c.rho_b, c.g, d_o, c.k, c.d) * (noisy ? std::exp(c.sd * normal(rng)) : 1.0));
    }
    return c;
}
}  // namespace

TEST_CASE("Beverloo: C and k fitted together, intervals cover them in 95 % of seeded trials") {
    std::mt19937_64 rng(99);
    coverage c_cov, k_cov;
    for (int trial = 0; trial < trials; ++trial) {
        const auto c = draw_beverloo(rng, true);
        const auto f = an::fit_beverloo(c.orifice, c.rate, c.rho_b, c.g, c.d);
        c_cov.add(f.estimates && f.estimates->C.covers(c.C));
        k_cov.add(f.estimates && f.estimates->k.covers(c.k));
    }
    report("Beverloo C", c_cov);
    report("Beverloo k", k_cov);
    for (const auto* cv : {&c_cov, &k_cov}) {
        CAPTURE(cv->fraction());
        CHECK(cv->fraction() >= band_lo);
        CHECK(cv->fraction() <= band_hi);
    }
}

TEST_CASE("Beverloo: exact data give C and k to rounding; degenerate and bad input") {
    std::mt19937_64 rng(123);
    double worst = 0;
    for (int trial = 0; trial < light; ++trial) {
        const auto c = draw_beverloo(rng, false);
        const auto f = an::fit_beverloo(c.orifice, c.rate, c.rho_b, c.g, c.d);
        REQUIRE(f.converged());
        worst = std::max({worst, std::abs(f.estimates->C.value / c.C - 1), std::abs(f.estimates->k.value / c.k - 1)});
    }
    CAPTURE(worst);
    CHECK(worst < 1e-10);
    const std::vector<double> same{0.006, 0.006, 0.006}, w{1e-3, 1.1e-3, 0.9e-3};
    CHECK(an::fit_beverloo(same, w, 1500, 9.81, 1e-3).outcome == an::fit_outcome::not_identifiable);
    CHECK(an::fit_beverloo(std::span(same).first(2), std::span(w).first(2), 1500, 9.81, 1e-3).outcome == an::fit_outcome::too_few_points);
    CHECK_THROWS_WITH_AS(an::fit_beverloo(same, w, 1500, 9.81, -1e-3), doctest::Contains("grain_diameter"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::fit_beverloo(same, w, 0, 9.81, 1e-3), doctest::Contains("bulk_density"), grandis::invalid_parameter);
}

TEST_CASE("chi of Eq. (eq:scaling): exact data, coverage, validity count, too few scenes") {
    std::mt19937_64 rng(2718);
    auto draw_scene = [&] {
        grandis::scene<double> s;
        s.silo.silo_diameter = log_uniform(rng, 0.02, 0.5);
        s.silo.orifice_diameter = uniform(rng, 0.05, 0.5) * s.silo.silo_diameter;
        s.grains.diameter = std::min(log_uniform(rng, 5e-4, 3e-3), 0.3 * s.silo.orifice_diameter);
        s.grains.material_density = uniform(rng, 1000, 8000);
        s.piston_mass = log_uniform(rng, 0.1, 100);
        return s;
    };
    auto law = [](grandis::scene<double> s) {
        s.constants.chi = 1;
        return fl::final_rate_empirical(s).flow_rate;
    };
    coverage cov, pred;
    for (int trial = 0; trial < trials; ++trial) {
        const double chi = uniform(rng, 0.1, 1), sd = uniform(rng, 0.02, 0.3);
        const int n = integer(rng, 3, 20);
        std::vector<grandis::scene<double>> scenes;
        std::vector<double> exact, noisy;
        std::size_t outside = 0;
        for (int i = 0; i < n; ++i) {
            scenes.push_back(draw_scene());
            exact.push_back(chi * law(scenes.back()));
            noisy.push_back(exact.back() * std::exp(sd * normal(rng)));
            const auto& s = scenes.back();
            outside += !(s.silo.silo_diameter < 10 * s.silo.orifice_diameter &&
                         grandis::piston_pressure(s) > 10 * s.gravity * grandis::bulk_density(s) * s.silo.silo_diameter);
        }
        if (trial < light / 4) {
            const auto f = an::fit_chi(scenes, exact);
            REQUIRE(f.converged());
            CHECK(f.chi->value == rel(chi).epsilon(1e-13));
            CHECK(f.outside_validity == outside);
        }
        const auto fit = an::fit_chi(scenes, noisy);
        cov.add(fit.chi->covers(chi));
        // The prediction interval holds one more scene's Q_end / f (whatever the scene: f
        // divides its law out), drawn with the same scatter.
        const double ratio = chi * std::exp(sd * normal(rng));
        REQUIRE(fit.prediction);
        pred.add(fit.prediction->covers(ratio));
    }
    report("chi", cov);
    report("chi prediction", pred);
    CAPTURE(cov.fraction());
    CHECK(cov.fraction() >= band_lo);
    CHECK(cov.fraction() <= band_hi);
    CAPTURE(pred.fraction());
    CHECK(pred.fraction() >= band_lo);
    CHECK(pred.fraction() <= band_hi);
    const std::vector<grandis::scene<double>> one(1);
    const std::vector<double> q{0.01};
    CHECK(an::fit_chi(one, q).outcome == an::fit_outcome::too_few_points);
}

TEST_CASE("windowed flow rate: a quadratic discharge gives the rate at the window's mean time exactly") {
    std::vector<double> t, m, M;
    const double q0 = 2e-3, dq = 4e-4, total = 1.0;  // Q(t) = q0 + dq t
    for (int i = 0; i < 500; ++i) {
        t.push_back(0.3 + 0.01 * i);
        m.push_back(q0 * t.back() + 0.5 * dq * t.back() * t.back());
        M.push_back(total - m.back());
    }
    for (double window : {0.05, 0.2, 1.0}) {
        const auto rates = an::windowed_flow_rate(t, m, M, window);
        REQUIRE(!rates.empty());
        for (const auto& r : rates) {
            CHECK(r.flow_rate == rel(q0 + dq * r.time).epsilon(1e-9));
            CHECK(r.samples == static_cast<std::size_t>(std::lround(window / 0.01)));
        }
        // disjoint windows tile the log: consecutive mean times one window apart
        CHECK(rates[1].time - rates[0].time == rel(window).epsilon(1e-9));
    }
    // overlapping windows (stride one sample)
    CHECK(an::windowed_flow_rate(t, m, M, 0.1, 0.01).size() == 500 - 10 + 1);
}

TEST_CASE("windowed flow rate: jittered sample times give exactly round(window / dt) samples per window") {
    // Seeded logs: dt log-uniform 1e-3-0.05 s, 200-600 samples, each time jittered by up
    // to 0.24 dt either way (a DEM samples at the first step past each sample time);
    // windows of N dt (N = 3-40, times 1 -+ 1e-9: as a user's decimal window lands), disjoint
    // or with a stride of one sample.
    std::mt19937_64 rng(4242);
    std::uniform_real_distribution<double> u(0, 1);
    for (int scene = 0; scene < 60; ++scene) {
        const double dt = std::pow(10.0, -3 + std::log10(50.0) * u(rng));
        const int n = 200 + static_cast<int>(400 * u(rng));
        const double jitter = 0.24 * u(rng);
        std::vector<double> t, m, M;
        for (int i = 0; i < n; ++i) {
            t.push_back(dt * (i + jitter * (2 * u(rng) - 1)));
            m.push_back(2e-3 * t.back());
            M.push_back(1.0 - m.back());
        }
        const int samples = 3 + static_cast<int>(37 * u(rng));
        const double window = dt * samples * (u(rng) < 0.5 ? 1 - 1e-9 : 1 + 1e-9);
        CAPTURE(dt);
        CAPTURE(jitter);
        CAPTURE(samples);
        const auto disjoint = an::windowed_flow_rate(t, m, M, window);
        REQUIRE(disjoint.size() == static_cast<std::size_t>(n / samples));
        for (const auto& r : disjoint) CHECK(r.samples == static_cast<std::size_t>(samples));
        const auto sliding = an::windowed_flow_rate(t, m, M, window, dt);
        REQUIRE(sliding.size() == static_cast<std::size_t>(n - samples + 1));
        for (const auto& r : sliding) CHECK(r.samples == static_cast<std::size_t>(samples));
    }
}

TEST_CASE("windowed flow rate: the slope's standard error for white mass noise, ~ window^-3/2") {
    const double dt = 0.01, sigma = 1e-5, q = 3e-3;
    std::mt19937_64 rng(31);
#ifdef GRANDIS_SANITIZE_BUILD
    const int n = 20000;
#else
    const int n = 100000;
#endif
    std::vector<double> t(n), m(n), M(n);
    for (int i = 0; i < n; ++i) {
        t[i] = dt * i;
        m[i] = q * t[i] + sigma * normal(rng);
        M[i] = 10 - m[i];
    }
    double previous_rms = 0;
    for (int samples : {10, 20, 40, 80}) {
        const auto rates = an::windowed_flow_rate(t, m, M, samples * dt);
        double mean_se2 = 0, mean_q = 0, var_q = 0;
        for (const auto& r : rates) {
            REQUIRE(r.samples == static_cast<std::size_t>(samples));
            mean_se2 += r.standard_error * r.standard_error;
            mean_q += r.flow_rate;
        }
        mean_se2 /= static_cast<double>(rates.size());
        mean_q /= static_cast<double>(rates.size());
        for (const auto& r : rates) var_q += (r.flow_rate - mean_q) * (r.flow_rate - mean_q);
        var_q /= static_cast<double>(rates.size() - 1);
        // the closed form for least squares on evenly spaced samples
        const double expected2 = sigma * sigma * 12.0 / (samples * (samples * samples - 1.0)) / (dt * dt);
        CAPTURE(samples);
        CHECK(mean_se2 == rel(expected2).epsilon(0.06));  // reported s.e. (from residuals)
        CHECK(var_q == rel(expected2).epsilon(0.25));     // actual scatter of the slopes
        const double rms = std::sqrt(mean_se2);
        if (previous_rms > 0 && samples >= 40) CHECK(rms / previous_rms == rel(std::pow(2.0, -1.5)).epsilon(0.06));
        previous_rms = rms;
    }
}

TEST_CASE("discharge log: with shot noise, the weighted fit's intervals cover Q_ini and Q_end in 95 % of seeded trials") {
    std::mt19937_64 rng(20261222);
    coverage ini, end, decay, end_unweighted;
    int converged = 0;
    for (int trial = 0; trial < trials; ++trial) {
        const auto c = draw_discharge(rng, true);
        const std::vector<double> windows{c.window};
        const auto f = an::fit_discharge_log(c.t, c.m, c.M, windows);
        const auto& e = f.nominal().estimates;
        converged += f.nominal().converged();
        ini.add(e && e->initial_rate.covers(c.law.initial_rate));
        end.add(e && e->final_rate.covers(c.law.final_rate));
        decay.add(e && e->decay_mass.covers(c.law.decay_mass));
        // the same rates fitted unweighted (fit_exponential_rate_lm alone)
        std::vector<double> fm, fq;
        for (const auto& r : f.nominal_rates()) {
            fm.push_back(r.mass);
            fq.push_back(r.flow_rate);
        }
        const auto u = an::fit_exponential_rate_lm(fm, fq);
        end_unweighted.add(u.estimates && u.estimates->final_rate.covers(c.law.final_rate));
    }
    CAPTURE(converged);
    // measured: 990 of 1000 trials, 195 of the first 200 (a rise too short to identify)
    CHECK(converged >= trials * 95 / 100);
    report("discharge log Q_ini", ini);
    report("discharge log Q_end", end);
    report("discharge log M_decay", decay);
    report("discharge log Q_end unweighted", end_unweighted);
    for (const auto* cv : {&ini, &end}) {
        CAPTURE(cv->fraction());
        CHECK(cv->fraction() >= band_lo);
        CHECK(cv->fraction() <= band_hi);
    }
    // M_decay's interval (from ln M_decay's) is looser under shot noise: at least 90 %
    CHECK(decay.fraction() >= band_lo - 0.03);
    // the reason for the weights: unweighted, the plateau's small residuals set the scale
    // of the faster end's, and Q_end's interval is too short (measured 0.77)
    CAPTURE(end_unweighted.fraction());
    CHECK(end_unweighted.fraction() < band_lo - 0.05);
}

TEST_CASE("discharge log: on an exact exponential log the spread over windows measures the window's bias") {
    // The fit at the window w is off the truth by a bias b(w) ~ w^2 (the window's mean
    // mass is not the mass at its mean time); over w, 0.6 w and 1.4 w the half range is
    // (1.96 - 0.36)/2 b(w) = 0.8 b(w): |b| / half range = 1.25 for a pure w^2 bias.
    std::mt19937_64 rng(77);
    std::vector<double> ratio;
    double worst_bias = 0;
    for (int trial = 0; trial < light; ++trial) {
        const auto c = draw_discharge(rng, false);
        const std::vector<double> windows{c.window, 0.6 * c.window, 1.4 * c.window};
        const auto f = an::fit_discharge_log(c.t, c.m, c.M, windows);
        REQUIRE(f.nominal().estimates);
        CHECK(f.converged == 3);
        const double bias = f.nominal().estimates->final_rate.value - c.law.final_rate;
        worst_bias = std::max(worst_bias, std::abs(bias) / c.law.final_rate);
        REQUIRE(f.final_rate_half_range > 0);
        ratio.push_back(std::abs(bias) / f.final_rate_half_range);
    }
    std::sort(ratio.begin(), ratio.end());
    if (std::getenv("GRANDIS_PRINT_COVERAGE"))
        std::printf("window spread |bias| / half range: %.2f-%.2f, median %.2f; worst bias %.2g of Q_end\n", ratio.front(), ratio.back(),
                    ratio[ratio.size() / 2], worst_bias);
    CAPTURE(ratio.front());
    CAPTURE(ratio.back());
    CHECK(ratio.front() > 0.6);  // GRANDIS_PRINT_COVERAGE=1 prints the measured range
    CHECK(ratio.back() < 2.5);
    CHECK(ratio[ratio.size() / 2] == rel(1.25).epsilon(0.15));
    // and the bias itself is small: the window's averaging costs at most 0.3 % of Q_end
    CAPTURE(worst_bias);
    CHECK(worst_bias < 3e-3);
}

TEST_CASE("discharge log: one window, no spread; the weights' scale; the windows a log allows; bad input") {
    std::mt19937_64 rng(5);
    const auto c = draw_discharge(rng, true);
    const std::vector<double> one{c.window};
    const auto f = an::fit_discharge_log(c.t, c.m, c.M, one);
    REQUIRE(f.nominal().estimates);
    CHECK(f.converged == 1);
    CHECK(f.final_rate_half_range == 0);
    CHECK(f.initial_rate_half_range == 0);
    // the weighted fit differs from the unweighted one on the same rates, and both are
    // near the truth (shot noise of 20-2000 grains per plateau window)
    std::vector<double> fm, fq;
    for (const auto& r : f.nominal_rates()) {
        fm.push_back(r.mass);
        fq.push_back(r.flow_rate);
    }
    const auto u = an::fit_exponential_rate_lm(fm, fq);
    REQUIRE(u.estimates);
    CHECK(u.estimates->final_rate.value != f.nominal().estimates->final_rate.value);
    // the weights are normalised to the mean rate: the residual sd stays in kg/s, near the
    // unweighted fit's (the noise of a window at the mean rate against the rms over windows)
    CHECK(f.nominal().residual_standard_deviation == rel(u.residual_standard_deviation).epsilon(0.3));
    // a flat log: the first pass is not identifiable and comes back as it is
    std::vector<double> t, m, M;
    for (int i = 0; i < 400; ++i) {
        t.push_back(0.01 * i);
        m.push_back(2e-3 * t.back() + 1e-6 * normal(rng));
        M.push_back(1.0 - m.back());
    }
    const std::vector<double> w{0.05, 0.03};
    const auto flat = an::fit_discharge_log(t, m, M, w);
    CHECK(flat.converged == 0);
    CHECK(flat.nominal().outcome == an::fit_outcome::not_identifiable);
    CHECK(flat.final_rate_half_range == 0);
    CHECK_THROWS_WITH_AS(an::fit_discharge_log(t, m, M, std::span<const double>{}), doctest::Contains("windows"),
                         grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::fit_discharge_log(t, m, M, w, -1.0), doctest::Contains("mass_min"), grandis::invalid_parameter);
    // spread_windows: the windows the sampling (0.01 s) allows, the nominal first
    CHECK(an::spread_windows(t, 0.05, 0.4) == std::vector<double>{0.05, 0.6 * 0.05, 1.4 * 0.05});
    CHECK(an::spread_windows(t, 0.025, 0.4) == std::vector<double>{0.025, 1.4 * 0.025});  // 0.015 s < 2 intervals
    CHECK(an::spread_windows(t, 3.5, 0.4) == std::vector<double>{3.5, 0.6 * 3.5});        // 4.9 s > the 4 s log
    CHECK(an::spread_windows(t, 0.05, 0) == std::vector<double>{0.05});
    // discharge_window: the 3.99 s log holds 12 windows of 0.3325 s; 100 would be 0.0399 s;
    // 1000 would be 4 ms, below 3 sample intervals (0.03 s)
    CHECK(an::discharge_window(t, 0.05, 12) == 0.05);
    CHECK(an::discharge_window(t, 0.05, 100) == rel(3.99 / 100).epsilon(1e-12));
    CHECK(an::discharge_window(t, 0.05, 1000) == rel(0.03).epsilon(1e-9));
    CHECK(an::discharge_window(t, 0.05, 0) == 0.05);
    CHECK(an::discharge_window(t, 0.025, 1000) == 0.025);  // never longer than asked
    CHECK_THROWS_WITH_AS(an::discharge_window(t, 0.05, -1), doctest::Contains("min_windows"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::discharge_window(t, -0.05, 12), doctest::Contains("window"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::spread_windows(t, 0.05, 1), doctest::Contains("window_spread"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::spread_windows(t, 0.05, -0.1), doctest::Contains("window_spread"), grandis::invalid_parameter);
    const std::vector<double> too_short{0.015};
    CHECK_THROWS_WITH_AS(an::fit_discharge_log(t, m, M, too_short), doctest::Contains("window"), grandis::invalid_parameter);
}

TEST_CASE("windowed flow rate: bad input names the parameter and its range") {
    std::vector<double> t{0, 0.01, 0.02, 0.03, 0.04}, m{0, 1, 2, 3, 4}, M{4, 3, 2, 1, 0};
    CHECK_THROWS_WITH_AS(an::windowed_flow_rate(t, m, M, 0.015), doctest::Contains("window"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::windowed_flow_rate(t, m, M, 0.06), doctest::Contains("window"), grandis::invalid_parameter);
    CHECK(an::windowed_flow_rate(t, m, M, 0.05).size() == 1);  // the whole log, 5 samples
    CHECK_THROWS_WITH_AS(an::windowed_flow_rate(t, m, M, 0.03, -1), doctest::Contains("stride"), grandis::invalid_parameter);
    CHECK_THROWS_WITH_AS(an::windowed_flow_rate(t, std::span(m).first(4), M, 0.03), doctest::Contains("discharged_mass.size()"),
                         grandis::invalid_parameter);
    std::vector<double> back = t;
    back[2] = 0.005;
    CHECK_THROWS_WITH_AS(an::windowed_flow_rate(back, m, M, 0.03), doctest::Contains("time[i] - time[i-1]"), grandis::invalid_parameter);
    CHECK(an::windowed_flow_rate(t, m, M, 0.03).size() == 1);
}

TEST_CASE("power-law curvature: exact curvature back, the F-test identity, calibrated p under a power law") {
    std::mt19937_64 rng(1618);
    // Exact data: ln y = ln A + b ln x + c (ln x - m)^2 gives c back (m the mean of ln x).
    for (int trial = 0; trial < 50; ++trial) {
        const double b = uniform(rng, -3, 3), c = uniform(rng, -0.5, 0.5), A = log_uniform(rng, 1e-3, 1e3);
        const int n = integer(rng, 4, 20);
        const double x0 = log_uniform(rng, 1e-3, 1e3), span = uniform(rng, 0.5, 3);
        std::vector<double> x, y;
        for (int i = 0; i < n; ++i) x.push_back(x0 * std::pow(10.0, span * i / (n - 1)));
        double m = 0;
        for (double v : x) m += std::log(v) / n;
        for (double v : x) y.push_back(A * std::pow(v, b) * std::exp(c * (std::log(v) - m) * (std::log(v) - m)));
        const auto t = an::power_law_curvature(x, y);
        REQUIRE(t.converged());
        CHECK(std::abs(t.curvature->value - c) <= 1e-9 * (1 + std::abs(b)));
    }
    // The t test of c equals the F test of the quadratic against the straight line, whose
    // residual sums come from fit_power_law (another fit): t^2 = (RSS_1 - RSS_2) / (RSS_2 / (n - 3)).
    for (int trial = 0; trial < 200; ++trial) {
        const int n = integer(rng, 5, 30);
        const double b = uniform(rng, -3, 3), sd = uniform(rng, 0.01, 0.3);
        std::vector<double> x, y, w;
        for (int i = 0; i < n; ++i) {
            x.push_back(log_uniform(rng, 0.1, 100));
            y.push_back(std::pow(x.back(), b) * std::exp(sd * normal(rng)));
            w.push_back(y.back() * sd * std::pow(10.0, uniform(rng, -0.5, 0.5)));
        }
        for (bool weighted : {false, true}) {
            const std::span<const double> sds = weighted ? std::span<const double>(w) : std::span<const double>();
            const auto line = an::fit_power_law(x, y, sds);
            const auto quad = an::power_law_curvature(x, y, sds);
            REQUIRE(line.converged());
            REQUIRE(quad.converged());
            const double rss1 = line.residual_standard_deviation * line.residual_standard_deviation * (n - 2);
            const double rss2 = quad.residual_standard_deviation * quad.residual_standard_deviation * (n - 3);
            const double f = (rss1 - rss2) / (rss2 / (n - 3));
            const double tc = quad.curvature->value / quad.curvature->standard_error;
            CHECK(tc * tc == rel(f).epsilon(1e-8));
            CHECK(quad.degrees_of_freedom == static_cast<std::size_t>(n - 3));
        }
    }
    // Under a power law with Gaussian scatter of ln y the p-value is uniform: p < 0.05 in
    // 5 % of trials (the band as the coverage tests', for 1 - 0.95); with a curvature of
    // 0.3 over two decades and 2 % scatter it is below 0.001 in 99 % of trials at least
    // (measured: 999 of 1000; n = 5 leaves 2 degrees of freedom).
    int rejected = 0, detected = 0;
    for (int trial = 0; trial < trials; ++trial) {
        const int n = integer(rng, 5, 20);
        const double b = uniform(rng, -3, 3), sd = uniform(rng, 0.01, 0.3);
        std::vector<double> x, y, yc;
        for (int i = 0; i < n; ++i) x.push_back(std::pow(10.0, 2.0 * i / (n - 1)));
        for (double v : x) {
            y.push_back(std::pow(v, b) * std::exp(sd * normal(rng)));
            const double l = std::log(v) - std::log(10.0);
            yc.push_back(std::pow(v, b) * std::exp(0.3 * l * l + 0.02 * normal(rng)));
        }
        const auto t = an::power_law_curvature(x, y);
        REQUIRE(t.converged());
        CHECK(t.p_value >= 0);
        CHECK(t.p_value <= 1);
        rejected += t.p_value < 0.05;
        detected += an::power_law_curvature(x, yc).p_value < 1e-3;
    }
    const double fraction = static_cast<double>(rejected) / trials;
    CAPTURE(fraction);
    CHECK(1 - fraction >= band_lo);
    CHECK(1 - fraction <= band_hi);
    CHECK(detected >= 0.99 * trials);
    // Too few points, and too few distinct x.
    const std::vector<double> three{1, 2, 3}, ys{1, 2, 3};
    CHECK(an::power_law_curvature(three, ys).outcome == an::fit_outcome::too_few_points);
    const std::vector<double> two_x{1, 1, 2, 2}, y4{1, 1.1, 2, 2.1};
    CHECK(an::power_law_curvature(two_x, y4).outcome == an::fit_outcome::not_identifiable);
}
