// M(t) of a balance with a rate-dependent head (the side wall's mu(I): energy::make_mu_of_i_balance)
// from every ODE solver (dynamics::rate_dependent_system), against an independent reference:
// the time t(M) = integral_M^M0 dM' / Q(M') by adaptive Gauss-Kronrod quadrature (Boost) of
// the balance's own Q(M). Scenes: tests/support/random_scenes.hpp (random_balance_scene,
// seeded; its ranges there), with a piston or without; rheologies mu_s = mu_o, mu_2 - mu_s
// 0.05-0.5, I_0 0.05-0.5, bands 2-50 d. Also: mu_s = mu_2 gives the paper's M(t); an arrest
// is reported as one, at the static head's zero.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <grandis/dynamics/discharge.hpp>

#include "draws.hpp"
#include "mu_of_i_scenes.hpp"
#include "random_scenes.hpp"
#include "relative.hpp"

using namespace grandis;
using namespace grandis::dynamics;
using grandis_test::log_uniform;
using grandis_test::uniform;

namespace {

#ifdef GRANDIS_SANITIZE_BUILD
constexpr int scenes = 6;
#else
constexpr int scenes = 40;
#endif

using case_t = grandis_test::mu_of_i_draw;

case_t draw(std::mt19937_64& rng) { return grandis_test::random_mu_of_i_scene(rng); }

// t(M) from M0 down to M: the quadrature of 1/Q (the integrable 1/sqrt singularity at the end
// of a free discharge is resolved by the substitution M = M_end + u^2)
template <class B>
double time_to(const B& b, double m0, double m, double m_end) {
    auto f = [&](double u) {
        const double mm = m_end + u * u;
        return 2 * u / b.flow_rate(mm);
    };
    return boost::math::quadrature::gauss_kronrod<double, 61>::integrate(f, std::sqrt(std::max(0.0, m - m_end)),
                                                                          std::sqrt(m0 - m_end), 20, 1e-12);
}

}  // namespace

TEST_CASE("rate-dependent balance: every solver's M(t) is the quadrature of its own Q(M)") {
    std::mt19937_64 rng(2412);
    discharge_solver solver;
    int checked = 0;
    double worst[2] = {0, 0};
    for (int k = 0; checked < scenes && k < 40 * scenes; ++k) {
        const auto c = draw(rng);
        const auto b = energy::make_mu_of_i_balance(c.s, stress::make_walters(c.s), c.r, c.band);
        const rate_dependent_system<decltype(b)> probe(b, c.mass);
        if (!(b.flow_rate(c.mass) > 0) || probe.end_mass() > 0) continue;  // arrested: the next case
        ++checked;
        const double t_end = time_to(b, c.mass, 0.0, 0.0);
        for (const auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4, solver::automatic}) {
            discharge_options o;
            o.method = method;
            o.rtol = 1e-8;
            o.grid = {0.0, 0.3 * t_end, 0.7 * t_end, 0.95 * t_end};
            const auto r = solver.solve(b, c.mass, o);
            CAPTURE(k);
            CAPTURE(std::string(to_string(method)));
            CAPTURE(c.s.piston_mass);
            REQUIRE(r.end == outcome::emptied);
            // within 2e-6 of the reference at rtol = 1e-8 (measured: at most 4e-7), rk4's fixed
            // step within 1e-3 (5e-4): its steps do not resolve the end of a free discharge,
            // where the wall's stress vanishes, I grows without bound and mu(I) turns to mu_2
            const double tol = method == solver::rk4 ? 1e-3 : 2e-6;
            worst[method == solver::rk4] = std::max(worst[method == solver::rk4], std::abs(r.discharge_time / t_end - 1));
            CHECK(r.discharge_time == rel(t_end).epsilon(tol));
            for (std::size_t i = 1; i < o.grid.size(); ++i) {
                CHECK(time_to(b, c.mass, r.mass[i], 0.0) == rel(o.grid[i]).epsilon(tol));
                // Q is integrated, not solved for: on the constraint Q(M) to 1e-4 (3e-5 measured, at
                // the end of a free discharge)
                CHECK(r.flow_rate[i] == rel(b.flow_rate(r.mass[i])).epsilon(1e-4));
            }
        }
    }
    CHECK(checked == scenes);
    MESSAGE("largest relative error of the discharge time: " << worst[0] << " (CVODE, dopri5, automatic), " << worst[1] << " (rk4)");
}

TEST_CASE("rate-dependent balance: a constant friction gives the paper's discharge") {
    std::mt19937_64 rng(31);
    discharge_solver solver;
    int checked = 0;
    for (int k = 0; checked < scenes / 2 && k < 40 * scenes; ++k) {
        auto c = draw(rng);
        c.r.mu_2 = c.r.mu_s;
        const auto b = energy::make_mu_of_i_balance(c.s, stress::make_walters(c.s), c.r, c.band);
        const auto paper = energy::make_quasi_static_balance(c.s);
        discharge_options o;
        o.method = solver::cvode_bdf;
        o.rtol = 1e-9;
        const auto r0 = solver.solve(paper, c.mass, o);
        if (r0.end != outcome::emptied) continue;
        ++checked;
        const auto r = solver.solve(b, c.mass, o);
        CAPTURE(k);
        REQUIRE(r.end == outcome::emptied);
        CHECK(r.discharge_time == rel(r0.discharge_time).epsilon(1e-6));
    }
    CHECK(checked == scenes / 2);
}

TEST_CASE("rate-dependent balance: an arrest at the static head's zero") {
    std::mt19937_64 rng(5150);
    discharge_solver solver;
    int checked = 0;
    for (int k = 0; checked < scenes / 2 && k < 200 * scenes; ++k) {
        const auto c = draw(rng);
        const auto b = energy::make_mu_of_i_balance(c.s, stress::make_walters(c.s), c.r, c.band);
        const rate_dependent_system<decltype(b)> sys(b, c.mass);
        if (!(b.flow_rate(c.mass) > 0) || !(sys.end_mass() > 0)) continue;
        ++checked;
        CAPTURE(k);
        // the static head vanishes there and is positive just above
        CHECK(std::abs(b.rate_head(sys.end_mass(), 0.0).value) <= 1e-9 * std::abs(b.rate_head(c.mass, 0.0).value) + 1e-300);
        discharge_options o;
        o.method = solver::cvode_bdf;
        o.rtol = 1e-8;
        const auto r = solver.solve(b, c.mass, o);
        CHECK(r.end == outcome::arrested);
        // stopped at Q = 1e-9 Q_ref: within 1e-5 of the arrest on the exponential approach
        CHECK(r.mass_left == rel(sys.end_mass()).epsilon(1e-5));
        CHECK(r.flow_rate_end == 0.0);
    }
    CHECK(checked > 0);
    // the quadrature solver needs a closed-form rate: refused, saying why
    const auto c = draw(rng);
    const auto b = energy::make_mu_of_i_balance(c.s, stress::make_walters(c.s), c.r, c.band);
    discharge_options o;
    o.method = solver::quadrature;
    CHECK_THROWS_WITH_AS(solver.solve(b, c.mass, o), doctest::Contains("ODE solver"), std::invalid_argument);
}
