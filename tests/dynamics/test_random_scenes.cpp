// Tolerance proportionality on scenes nobody chose: every solver of the quasi-static
// models against the tanh-sinh reference (long double, error ~1e-15) on seeded random
// scenes, and the final state of a run cut by a time limit.
//
// Scenes (log-uniform unless said): D_s 10-63 mm; D_o/D_s 0.1-0.45 (uniform); grain
// diameter d = D_o/n with n 4-20 (uniform); M0 1 g - 1 kg (columns from a fraction of
// a millimetre to metres tall); M_p = 0 (free discharge) for 30 % of the scenes, else
// 1 g - 10 kg; the paper's constants and glass beads otherwise; quasi-static and
// orifice-plate models alternately. Solvers: cvode-bdf, cvode-adams and dopri5 at rtol
// 1e-5 and 1e-9, rk4 at 1e-4 and 1e-6 (its fixed step makes tighter ones slow), the
// quadrature solver at 1e-8. Claim: the relative error of the discharge time is at most
// 10 rtol, the outcome (emptied or arrested) is the reference's, and a run stopped at
// t_max = T/2 reports Q_end = Q(mass_left) and mass_left within 10 rtol of M(T/2).
#include <doctest/doctest.h>

#include "draws.hpp"
#include "relative.hpp"

#include <cmath>
#include <random>
#include <string>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

using grandis_test::log_uniform;

struct random_scene {
    scene<double> s;
    double m0;
};

random_scene draw(std::mt19937_64& rng) {
    random_scene r;
    auto& s = r.s;
    s.silo.silo_diameter = log_uniform(rng, 0.010, 0.063);
    s.silo.orifice_diameter = s.silo.silo_diameter * std::uniform_real_distribution<double>(0.1, 0.45)(rng);
    s.grains.diameter = s.silo.orifice_diameter / std::uniform_real_distribution<double>(4, 20)(rng);
    s.piston_mass = std::uniform_real_distribution<double>(0, 1)(rng) < 0.3 ? 0.0 : log_uniform(rng, 1e-3, 10);
    r.m0 = log_uniform(rng, 1e-3, 1.0);
    return r;
}

struct solver_case {
    solver method;
    double rtol;
};

} // namespace

TEST_CASE("random scenes: every solver within 10 rtol of the quadrature reference") {
    std::mt19937_64 rng(20260914);
    discharge_solver solver;
    const solver_case cases[] = {{solver::cvode_bdf, 1e-5},   {solver::cvode_bdf, 1e-9},  {solver::cvode_adams, 1e-5},
                                 {solver::cvode_adams, 1e-9}, {solver::dopri5, 1e-5},     {solver::dopri5, 1e-9},
                                 {solver::rk4, 1e-4},         {solver::rk4, 1e-6},        {solver::quadrature, 1e-8}};
    int free_scenes = 0, arrested_scenes = 0;
    double worst = 0;  // largest error / rtol
    const int n_scenes = 240;
    for (int k = 0; k < n_scenes; ++k) {
        const auto [s, m0] = draw(rng);
        const bool orifice_plate = k % 2 == 1;
        if (s.piston_mass == 0) ++free_scenes;
        quadrature_solver<long double> reference;
        const auto ref = reference.solve(s.cast<long double>(), static_cast<long double>(m0), orifice_plate, 1e-9L);
        if (ref.end == outcome::arrested) ++arrested_scenes;
        const double t_ref = static_cast<double>(ref.discharge_time);
        const double m_half = static_cast<double>(reference.mass_on_grid({ref.discharge_time / 2}, ref.discharge_time)[0]);
        const quasi_static_system qs(s, m0, orifice_plate);
        for (const auto& c : cases) {
            CAPTURE(k);
            CAPTURE(s.silo.silo_diameter);
            CAPTURE(s.silo.orifice_diameter);
            CAPTURE(s.grains.diameter);
            CAPTURE(s.piston_mass);
            CAPTURE(m0);
            CAPTURE(orifice_plate);
            const std::string method_name = to_string(c.method);
            CAPTURE(method_name);
            CAPTURE(c.rtol);
            discharge_options o;
            o.chosen = orifice_plate ? model::orifice_plate : model::quasi_static;
            o.method = c.method;
            o.rtol = c.rtol;
            const auto r = solver.solve(s, m0, o);
            REQUIRE(r.end == ref.end);
            if (t_ref == 0) {
                CHECK(r.discharge_time == 0.0);
                continue;
            }
            const double e = std::abs(r.discharge_time / t_ref - 1);
            worst = std::max(worst, e / c.rtol);
            CHECK(e <= 10 * c.rtol);
            if (ref.end == outcome::emptied) CHECK(r.mass_left == 0.0);
            // Cut at half the discharge: the state there, Q_end the rate of that state.
            o.t_max = t_ref / 2;
            const auto h = solver.solve(s, m0, o);
            CHECK(h.end == outcome::unfinished);
            CHECK(h.discharge_time == o.t_max);
            CHECK(h.mass_left == rel(m_half).epsilon(10 * c.rtol));
            CHECK(h.flow_rate_end == rel(qs.flow_rate(h.mass_left)).epsilon(10 * c.rtol));
        }
    }
    MESSAGE("free discharges: " << free_scenes << " of " << n_scenes << ", arrests " << arrested_scenes
                                << ", worst error " << worst << " rtol");
    CHECK(free_scenes >= 50);
}
