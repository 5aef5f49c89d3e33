// A seeded sweep of random scenes through model::automatic, and the scenes it found that
// once failed, each as a regression test.
//
// Scenes (log-uniform unless said): D_s 0.01-1 m; D_o/D_s 0.03-0.9; d 0.1-5 mm;
// rho 500-1e4 kg/m^3; phi 0.3-0.74 (uniform); M_p = 0 for 20 % of the scenes, else
// 1e-3-1e3 kg; M0 1e-3-1e3 kg; g 1-30 m/s^2; uniform: k 0.2-3, beta 0.2-1.1,
// mu_o 0.05-0.5, alpha 0.5-10, gamma 0.2-6, tan_delta 0.1-1.6, mu_wall 0.1-1,
// C 0.5-0.75, chi 0.2-0.9, rho_o/rho_b 0.3-1; the Hagen closure for 20 % of them.
// Scenes the range rules refuse (no effective orifice, a closure without a valid
// gamma) are drawn again. rtol 1e-8 for three scenes in four, 1e-4 for the rest.
//
// Checked, against the inertial model solved by CVODE BDF at rtol 1e-11, where that fails
// (33 very wide silos, stiff at the rate (A_s/A_o)^2 Q/(M/4 + M_p)) at 1e-10 or 1e-9, its
// error taken as 10 times its tolerance; 4 scenes, discharge times 5e8-5e10 s, have none
// (BDF fails at all three; Adams and dopri5 at 1e-10 and 1e-11 too) and are counted:
//  * every scene gets a result with finite numbers, or a solver_failure that says which
//    solver, why and what to try (the documented outcome), never another exception;
//  * the outcome (emptied or arrested) is the inertial model's;
//  * on every scene where the automatic choice kept a quasi-static model, the model error
//    (that model solved to ~1e-11, the median of three solvers, against the reference) is
//    at most model_error_estimate (+1e-10, the references' own error);
//  * what is not yet met is counted and bounded, a regression guard: solver failures,
//    outcomes that differ, discharge times more than rtol off, and scenes beyond the
//    estimate + rtol/10 (all of them the numerical error of the solve, which gets rtol/10
//    but is measured up to 64 times that on a quasi-static model, 82 times on the inertial
//    one; docs/reports/dynamics_numerics.md, "Random sweep").
// Release: 2500 scenes; the sanitizer build (GRANDIS_SANITIZE) runs 250.
#include <doctest/doctest.h>

#include "draws.hpp"
#include "relative.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <grandis/dynamics/discharge.hpp>

using namespace grandis;
using namespace grandis::dynamics;

namespace {

#ifdef GRANDIS_SANITIZE_BUILD
constexpr int sweep_scenes = 250;
#else
constexpr int sweep_scenes = 2500;
#endif

using grandis_test::log_uniform;
using grandis_test::uniform;

struct case_ {
    scene<double> s;
    double m0{};
    std::optional<flow::closure<double>> closure;
    double rtol{};
};

bool accepted(const case_& c) {
    try {
        validate(c.s);
        if (c.closure) validate(flow::with_closure(c.s, *c.closure));
        return true;
    } catch (const invalid_parameter&) {
        return false;
    }
}

case_ draw(std::mt19937_64& rng) {
    for (;;) {
        case_ c;
        auto& s = c.s;
        s.silo.silo_diameter = log_uniform(rng, 0.01, 1);
        s.silo.orifice_diameter = s.silo.silo_diameter * log_uniform(rng, 0.03, 0.9);
        s.grains.diameter = log_uniform(rng, 1e-4, 5e-3);
        s.grains.material_density = log_uniform(rng, 500, 1e4);
        s.grains.packing_fraction = uniform(rng, 0.3, 0.74);
        s.piston_mass = uniform(rng, 0, 1) < 0.2 ? 0.0 : log_uniform(rng, 1e-3, 1e3);
        c.m0 = log_uniform(rng, 1e-3, 1e3);
        s.gravity = log_uniform(rng, 1, 30);
        auto& k = s.constants;
        k.k = uniform(rng, 0.2, 3);
        k.beta = uniform(rng, 0.2, 1.1);
        k.mu_o = uniform(rng, 0.05, 0.5);
        k.alpha = uniform(rng, 0.5, 10);
        k.gamma = uniform(rng, 0.2, 6);
        k.tan_delta = uniform(rng, 0.1, 1.6);
        s.grains.wall_friction = uniform(rng, 0.1, 1);
        k.beverloo_C = uniform(rng, 0.5, 0.75);
        k.chi = uniform(rng, 0.2, 0.9);
        k.outlet_density_ratio = uniform(rng, 0.3, 1);
        if (uniform(rng, 0, 1) < 0.2) {
            try {
                c.closure = flow::hagen_closure(k.mu_o, k.beta);  // refuses beta > 1 (gamma < 0)
            } catch (const invalid_parameter&) {
                c.closure = flow::closure<double>{k.mu_o, 0.25, k.mu_o, 1 / (2 * k.mu_o), k.beta, (1 - k.beta) / k.mu_o};
            }
        }
        c.rtol = uniform(rng, 0, 1) < 0.75 ? 1e-8 : 1e-4;
        if (accepted(c)) return c;
    }
}

std::string describe(const case_& c) {
    std::string d;
    auto add = [&d](const char* flag, double v) {
        char buf[64];
        std::snprintf(buf, sizeof buf, " --%s %.17g", flag, v);
        d += buf;
    };
    const auto& s = c.s;
    add("Ds", s.silo.silo_diameter); add("Do", s.silo.orifice_diameter); add("d", s.grains.diameter);
    add("rho", s.grains.material_density); add("packing-fraction", s.grains.packing_fraction);
    add("Mp", s.piston_mass); add("M0", c.m0); add("g", s.gravity); add("k", s.constants.k);
    add("beta", s.constants.beta); add("mu-o", s.constants.mu_o); add("alpha", s.constants.alpha);
    add("gamma", s.constants.gamma); add("tan-delta", s.constants.tan_delta); add("mu-wall", s.grains.wall_friction);
    add("C", s.constants.beverloo_C); add("chi", s.constants.chi);
    add("outlet-density-ratio", s.constants.outlet_density_ratio); add("rtol", c.rtol);
    if (c.closure) d += " --closure hagen";
    return d;
}

} // namespace

TEST_CASE("sweep: model::automatic on random scenes, against the inertial model") {
    std::mt19937_64 rng(7177);
    discharge_solver solver;
    int solver_failures = 0, reference_failures = 0, off = 0, estimate_short = 0, outcome_differs = 0;
    int model_reference_failures = 0;
    double worst_model = 0, worst_numeric = 0;
    int loose_references = 0;
    for (int n = 0; n < sweep_scenes; ++n) {
        const auto c = draw(rng);
        CAPTURE(n);
        const std::string flags = describe(c);
        CAPTURE(flags);
        discharge_options o;
        o.chosen = model::automatic;
        o.rtol = c.rtol;
        o.closure = c.closure;
        discharge_result r;
        try {
            r = solver.solve(c.s, c.m0, o);
        } catch (const solver_failure& e) {
            // The documented outcome of a solver that cannot finish: which solver, why, what to try.
            const std::string what = e.what();
            CHECK(what.find("; try ") != std::string::npos);
            CHECK(what.find("CVODE::") == std::string::npos);
            ++solver_failures;
            MESSAGE("solver failure: " << what << ":" << flags);
            continue;
        }
        CHECK(std::isfinite(r.discharge_time));
        CHECK(r.discharge_time >= 0);
        CHECK(r.mass_left >= 0);
        CHECK(r.mass_left <= c.m0);
        CHECK(std::isfinite(r.flow_rate_end));
        // The reference: CVODE BDF on the inertial model at rtol 1e-11, else 1e-10, else 1e-9
        // (a very wide silo makes it stiff, at the rate (A_s/A_o)^2 Q/(M/4 + M_p)); its error
        // is taken as 10 times its tolerance.
        discharge_result truth;
        double ref_error = 0;
        for (double ref_tol : {1e-11, 1e-10, 1e-9}) {
            try {
                discharge_options t = o;
                t.chosen = model::inertial;
                t.method = solver::cvode_bdf;  // not the automatic path under test (dopri5 mostly)
                t.rtol = ref_tol;
                truth = solver.solve(c.s, c.m0, t);
                ref_error = 10 * ref_tol;
                break;
            } catch (const solver_failure&) {
            }
        }
        if (ref_error == 0) {
            ++reference_failures;
            MESSAGE("no inertial reference (CVODE BDF fails at rtol 1e-11, 1e-10 and 1e-9):" << flags);
            continue;
        }
        if (ref_error > 1e-10) ++loose_references;
        if (r.end != truth.end) {
            ++outcome_differs;
            MESSAGE("outcome " << std::string(to_string(r.end)) << " against " << std::string(to_string(truth.end)) << ":" << flags);
            continue;
        }
        const double e = truth.discharge_time > 0 ? std::abs(r.discharge_time / truth.discharge_time - 1) : 0.0;
        if (e > c.rtol + ref_error) {
            ++off;
            MESSAGE("error " << e << " (" << std::string(to_string(r.used)) << ", estimate " << r.model_error_estimate
                             << "):" << flags);
        }
        // The model error alone: the chosen model solved to ~1e-11 (the median of the
        // quadrature, dopri5 and CVODE BDF: each of them fails on some scenes nobody chose, a
        // light piston under a tall column for the quadrature) against the inertial reference.
        // The automatic choice claims it is at most its estimate; the numerics get rtol/10.
        if (r.used != model::inertial) {
            std::vector<double> times;
            for (auto [method, tol] : {std::pair{solver::quadrature, 1e-12}, std::pair{solver::dopri5, 1e-11},
                                       std::pair{solver::cvode_bdf, 1e-11}}) {
                discharge_options m = o;
                m.chosen = r.used;
                m.method = method;
                m.rtol = tol;
                try {
                    times.push_back(solver.solve(c.s, c.m0, m).discharge_time);
                } catch (const solver_failure&) {
                }
            }
            if (times.size() < 3) {
                ++model_reference_failures;
            } else {
                std::sort(times.begin(), times.end());
                const double model_time = times[1];
                const double model_error = std::abs(model_time / truth.discharge_time - 1);
                const double numeric_error = std::abs(r.discharge_time / model_time - 1);
                // The model references are good to ~1e-10 (10 times their tolerances).
                const double slack = ref_error + 1e-10;
                CHECK(model_error <= r.model_error_estimate + slack);
                worst_model = std::max(worst_model, (model_error - slack) / std::max(r.model_error_estimate, 1e-300));
                worst_numeric = std::max(worst_numeric, numeric_error / (c.rtol / 10));
                if (e > r.model_error_estimate + c.rtol / 10 + ref_error) {
                    ++estimate_short;
                    MESSAGE("beyond estimate + rtol/10: error " << e / c.rtol << " rtol = model " << model_error / c.rtol
                                                               << " rtol (estimate " << r.model_error_estimate / c.rtol
                                                               << " rtol) + numerics " << numeric_error / c.rtol
                                                               << " rtol (" << std::string(to_string(r.used)) << "):" << flags);
                }
            }
        } else if (e > c.rtol / 10 + ref_error) {
            ++estimate_short;
            MESSAGE("inertial solve beyond rtol/10: error " << e / c.rtol << " rtol:" << flags);
        }
    }
    MESSAGE("model error / estimate <= " << worst_model << "; numerical error / (rtol/10) <= " << worst_numeric << "; "
            << model_reference_failures << " scenes without a model reference");
    MESSAGE(sweep_scenes << " scenes: " << solver_failures << " solver failures (documented), " << reference_failures
                         << " without an inertial reference (" << loose_references << " with a looser one), " << outcome_differs << " outcomes differ, " << off
                         << " beyond rtol, " << estimate_short << " beyond estimate + rtol/10");
    // What the sweep measured (docs/reports/dynamics_numerics.md, "Random sweep"): the residue of
    // scenes where the automatic choice is not yet within its tolerance. A regression guard, not a claim.
    CHECK(solver_failures <= sweep_scenes / 1000);  // measured: 0 of 2500
    CHECK(outcome_differs <= sweep_scenes / 300);   // measured: 0 of 2500
    CHECK(reference_failures <= std::max(2, sweep_scenes / 500));  // measured: 3 of 2500
    CHECK(off <= std::max(1, sweep_scenes / 500));  // measured: 2 of 2500 (inertial, 5.6 and 1.3 rtol)
    CHECK(estimate_short <= sweep_scenes / 100);    // measured: 19 of 2500
    CHECK(worst_numeric <= 1);                      // measured: 0.48 (the quadrature of a quasi-static model)
}

namespace {
case_ reproducer(double ds, double d0, double d, double rho, double phi, double mp, double m0, double g, double k,
                 double beta, double mu_o, double alpha, double gamma, double tan_delta, double mu_wall, double C,
                 double chi, double ratio, double rtol) {
    case_ c;
    auto& s = c.s;
    s.silo.silo_diameter = ds;
    s.silo.orifice_diameter = d0;
    s.grains.diameter = d;
    s.grains.material_density = rho;
    s.grains.packing_fraction = phi;
    s.piston_mass = mp;
    c.m0 = m0;
    s.gravity = g;
    s.constants.k = k;
    s.constants.beta = beta;
    s.constants.mu_o = mu_o;
    s.constants.alpha = alpha;
    s.constants.gamma = gamma;
    s.constants.tan_delta = tan_delta;
    s.grains.wall_friction = mu_wall;
    s.constants.beverloo_C = C;
    s.constants.chi = chi;
    s.constants.outlet_density_ratio = ratio;
    c.rtol = rtol;
    return c;
}
} // namespace

TEST_CASE("sweep reproducer: a 2 g free discharge in a wide silo (was CV_ERR_FAILURE)") {
    const auto c = reproducer(0.18697375985668752, 0.0071961360909823845, 0.001321327965406918, 1763.6787806662905,
                              0.67435984330036747, 0, 0.0021913385700500997, 3.5742307456463744, 1.1076565960527711,
                              0.21619913035811911, 0.051516169270403679, 8.0695199030865776, 0.50647495769654627,
                              0.91812997046016209, 0.40811276080318526, 0.53173543314580751, 0.84255956566167467,
                              0.33820601407733419, 1e-8);
    discharge_solver solver;
    discharge_options o;
    o.chosen = model::automatic;
    o.rtol = c.rtol;
    const auto r = solver.solve(c.s, c.m0, o);  // the automatic solver
    o.method = solver::cvode_bdf;                // the solver that failed
    const auto bdf = solver.solve(c.s, c.m0, o);
    // Against the quasi-static quadrature and the inertial model at rtol 1e-11.
    o.chosen = model::inertial;
    o.rtol = 1e-11;
    const auto truth = solver.solve(c.s, c.m0, o);
    CHECK(r.end == outcome::emptied);
    CHECK(truth.end == outcome::emptied);
    CHECK(r.discharge_time == rel(truth.discharge_time).epsilon(c.rtol));
    CHECK(bdf.discharge_time == rel(truth.discharge_time).epsilon(c.rtol));
}

TEST_CASE("sweep reproducer: a stiff inertial column whose BDF solve fails at rtol/10 (was a solver failure)") {
    // A 162 kg column in a 0.21 m silo over a 7 mm orifice, arrested with 26.19 kg left:
    // CVODE BDF's error test fails near t = 3404 s at rtol 1e-5 (the automatic path's
    // numerical tolerance for rtol 1e-4) and passes at 1e-4 and 1e-6; dopri5 is ruled out
    // by stiffness (1.2e8 steps). The automatic path retries BDF at rtol/100.
    const auto c = reproducer(0.21365885366929796, 0.0069537891993747408, 0.0019295586506640752, 1730.6106800450175,
                              0.52305975555976691, 0.094410207134027008, 161.97854189722793, 4.2603321807759551,
                              2.2600091361749617, 0.40767802683061555, 0.29200688151197035, 5.1018404043509955,
                              2.439828507370521, 0.42428039347021573, 0.94012983095042801, 0.64184732831810609,
                              0.67729839177859574, 0.92979201083923435, 1e-4);
    discharge_solver solver;
    discharge_options o;
    o.chosen = model::automatic;
    o.rtol = c.rtol;
    const auto r = solver.solve(c.s, c.m0, o);
    // Against the inertial model by CVODE BDF at rtol 1e-11 and the quasi-static quadrature
    // (the two models agree to 2e-9 on this column).
    o.chosen = model::inertial;
    o.method = solver::cvode_bdf;
    o.rtol = 1e-11;
    const auto truth = solver.solve(c.s, c.m0, o);
    o.chosen = model::quasi_static;
    o.method = solver::quadrature;
    const auto qs = solver.solve(c.s, c.m0, o);
    CHECK(r.end == outcome::arrested);
    CHECK(truth.end == outcome::arrested);
    CHECK(r.method == solver::cvode_bdf);
    CHECK(truth.discharge_time == rel(qs.discharge_time).epsilon(1e-8));
    CHECK(r.discharge_time == rel(truth.discharge_time).epsilon(c.rtol));
    CHECK(r.mass_left == rel(truth.mass_left).epsilon(c.rtol));
}

TEST_CASE("sweep reproducer: a light piston in a narrow silo (was 6e-3 off)") {
    // A 12 kg column over a 0.73 mm orifice: T = 18943.22 s (CVODE BDF at rtol 1e-10 and
    // 1e-12, Adams, and the quasi-static quadrature agree); it reported 18828.24 s.
    const auto c = reproducer(0.022460360844224991, 0.00072969458284075398, 0.0001913641199306453, 1397.000848813225,
                              0.71001458995748423, 0.0013635949853295466, 12.041940585891632, 1.8046777341002438,
                              0.29551576880878588, 1.0148866877549396, 0.13046510950837356, 0.93162324926735229,
                              5.3334116263224107, 0.2425682387403848, 0.25165342562812215, 0.56381374015920649,
                              0.25833648774050399, 0.50593740091151818, 1e-8);
    discharge_solver solver;
    discharge_options o;
    o.chosen = model::automatic;
    o.rtol = c.rtol;
    const auto r = solver.solve(c.s, c.m0, o);
    o.chosen = model::inertial;
    o.method = solver::cvode_bdf;
    o.rtol = 1e-11;
    const auto truth = solver.solve(c.s, c.m0, o);
    CHECK(r.end == outcome::emptied);
    CHECK(truth.discharge_time == rel(18943.224).epsilon(1e-6));
    CHECK(r.discharge_time == rel(truth.discharge_time).epsilon(c.rtol));
}

TEST_CASE("sweep reproducer: an arrest near the bottom is not stepped over (was 'emptied')") {
    // H is linear down to ~1 kg, then drops below zero within ~0.1 kg (decay mass 0.05 kg):
    // the quasi-static column arrests at 0.1176 kg, the inertial one at 0.1108 kg.
    const auto c = reproducer(0.10723896510043483, 0.030941754872491376, 0.0040677349296114728, 765.23208163035054,
                              0.51918021846710771, 2.1884866179522144, 240.95233752095749, 11.430931088848629,
                              0.63619360537724878, 0.67706538749812251, 0.42328257595709651, 4.2444555027489219,
                              0.90225378322115724, 1.5183980655478015, 0.61718583425268558, 0.64315237541256032,
                              0.38186892917608295, 0.8127105550842868, 1e-8);
    discharge_solver solver;
    quadrature_solver<long double> q;
    const auto ref = q.solve(c.s.cast<long double>(), static_cast<long double>(c.m0), false, 1e-9L);
    REQUIRE(ref.end == outcome::arrested);
    for (auto method : {solver::cvode_bdf, solver::cvode_adams, solver::dopri5}) {
        const std::string name = to_string(method);
        CAPTURE(name);
        discharge_options o;
        o.chosen = model::quasi_static;
        o.method = method;
        o.rtol = c.rtol;
        const auto r = solver.solve(c.s, c.m0, o);
        CHECK(r.end == outcome::arrested);
        CHECK(r.discharge_time == rel(static_cast<double>(ref.discharge_time)).epsilon(10 * c.rtol));
        CHECK(r.mass_left == rel(static_cast<double>(ref.mass_left)).epsilon(1e-6));
        o.chosen = model::automatic;
        o.method = solver::cvode_bdf;
        const auto a = solver.solve(c.s, c.m0, o);
        CHECK(a.end == outcome::arrested);
        o.chosen = model::inertial;
        o.rtol = 1e-12;
        const auto in = solver.solve(c.s, c.m0, o);
        CHECK(in.end == outcome::arrested);
        CHECK(a.discharge_time == rel(in.discharge_time).epsilon(c.rtol));
    }
}

TEST_CASE("sweep reproducer: H(0) = 0 with H'(0) < 0 is an arrest, not an emptied silo") {
    // Without a piston H(0) = 0, but here H falls below zero just above M = 0 (H'(0) < 0),
    // so the column arrests at the zero of H at ~0.42 kg, inside the first of arrest_mass's
    // 32 samples of (0, M0). The quadrature reported 'emptied' at 343.46 s; the inertial
    // model (rtol 1e-11) arrests at 345.732 s with 0.41679 kg left.
    const auto c = reproducer(0.27700564708629544, 0.051309693891447322, 0.0049457528727404575, 983.21487446775154,
                              0.50915762415478327, 0, 623.63072961777766, 12.038960714936229, 2.5810021438648691,
                              0.82035560888379622, 0.14968898708816175, 4.3369946551657428, 2.8748929597819131,
                              1.1936957686874208, 0.93501066753722972, 0.68909646572266448, 0.25976651005819662,
                              0.33221504558210613, 1e-4);
    const head_function<double> h(c.s);
    REQUIRE(h.head(0.0) == 0.0);
    REQUIRE(h(0.0).slope < 0);
    const double ma = arrest_mass(h, c.m0);
    CHECK(ma > 0.4);
    CHECK(ma < 0.43);
    CHECK(std::abs(h.head(ma)) <= 1e-12 * h.head(c.m0));
    CHECK(h.head(1.001 * ma) > 0);
    discharge_solver solver;
    discharge_options o;
    o.chosen = model::quasi_static;
    o.method = solver::quadrature;
    const auto q = solver.solve(c.s, c.m0, o);
    CHECK(q.end == outcome::arrested);
    CHECK(q.mass_left == rel(ma));
    o.chosen = model::inertial;
    o.method = solver::cvode_bdf;
    o.rtol = 1e-11;
    const auto in = solver.solve(c.s, c.m0, o);
    CHECK(in.end == outcome::arrested);
    // The inertial column coasts a little past the quasi-static arrest point.
    CHECK(in.discharge_time == rel(q.discharge_time).epsilon(1e-4));
}
