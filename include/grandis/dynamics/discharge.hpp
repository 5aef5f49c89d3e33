#pragma once
// grandis::dynamics: the whole discharge M(t), Q(t) of a scene with a chosen model and
// solver, or with model::automatic, the cheapest model whose estimated error against the
// richer ones is below the requested tolerance.
//
//   grandis::dynamics::discharge_solver solver;          // re-use it across a sweep
//   auto r = solver.solve(scene, 0.5, {.chosen = model::automatic, .rtol = 1e-6});
//   r.end, r.discharge_time, r.mass_left, r.flow_rate_start, r.flow_rate_end ...

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <utility>
#include <string>
#include <type_traits>
#include <vector>

#include <grandis/core/error.hpp>
#include <grandis/core/parameters.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dynamics/cvode.hpp>
#include <grandis/dynamics/integrate.hpp>
#include <grandis/dynamics/models.hpp>
#include <grandis/dynamics/quadrature.hpp>
#include <grandis/flow/asymptotic.hpp>
#include <optional>

namespace grandis::dynamics {

/// The integration method.
enum class solver { quadrature, cvode_bdf, cvode_adams, dopri5, rk4, automatic };
/// \var solver::quadrature
/// t(M) as the integral of dM/Q(M) (quasi-static models only)
/// \var solver::cvode_bdf
/// CVODE, BDF (stiff)
/// \var solver::cvode_adams
/// CVODE, Adams-Moulton (non-stiff)
/// \var solver::dopri5
/// Boost.Odeint's adaptive Dormand-Prince 5(4)
/// \var solver::rk4
/// classical Runge-Kutta 4 with a fixed step
/// \var solver::automatic
/// the cheapest accurate one for the model (the default): the quadrature for the separable
/// models; for the inertial model dopri5 where it is not stiff, CVODE BDF where it is, each
/// falling back on the other if it fails (discharge_result::method says which ran)

/// The solver's name ("quadrature", "cvode-bdf", "cvode-adams", "dopri5", "rk4", "auto").
inline const char* to_string(solver s) {
    switch (s) {
    case solver::quadrature: return "quadrature";
    case solver::cvode_bdf: return "cvode-bdf";
    case solver::cvode_adams: return "cvode-adams";
    case solver::dopri5: return "dopri5";
    case solver::rk4: return "rk4";
    case solver::automatic: return "auto";
    }
    return "?";
}

/// How the CVODE quasi-static problem is posed. regular: the pair (M, sqrt H) with
/// tolerances scaled to the problem (the default). naive: dM/dt = -Q(M) alone with a fixed
/// absolute tolerance of 1e-10 kg and the root on M, kept to show why it fails (its root
/// is double where Q(0) = 0, so the time error goes like sqrt(atol); docs/reports/dynamics_numerics.md).
enum class formulation { regular, naive };

/// What to solve and how: the model, the solver, the tolerance, the output grid.
struct discharge_options {
    /// The model; model::automatic picks the cheapest one within rtol.
    model chosen{model::quasi_static};
    /// The numerical method; solver::automatic picks the cheapest accurate one for the model.
    solver method{solver::automatic};
    /// Relative tolerance of the discharge time, in [1e-14, 0.1].
    double rtol{1e-8};
    start from{start::rest};                             ///< inertial model only
    double t_max{std::numeric_limits<double>::infinity()}; ///< s
    std::vector<double> grid{};                          ///< output times (s), ascending
    double rk4_step{0};   ///< s; 0: chosen from rtol and the scene's time scale
    /// How the CVODE quasi-static problem is posed (regular unless studying the naive form).
    formulation posed{formulation::regular};
    /// The constants that close Eq. (diff); none: from the scene (Jenike's rule, Eq. eq-B).
    /// flow::hagen_closure(mu_o, beta) makes the tall-column rate Hagen's exactly.
    std::optional<flow::closure<double>> closure{};
};

/// What a solve produced: the model and solver used, how and when it ended, M(t) on the grid.
struct discharge_result {
    /// The model used (the choice of model::automatic, or the one requested).
    model used{model::quasi_static};
    /// The solver that produced the result (never solver::automatic: the one it chose, or
    /// the one it fell back on).
    solver method{solver::cvode_bdf};
    /// How the discharge ended: emptied, arrested, or unfinished at t_max.
    outcome end{outcome::unfinished};
    double discharge_time{0};    ///< s: time of the end (emptied/arrested) or t_max
    double mass_left{0};         ///< kg: 0 when emptied
    double flow_rate_start{0};   ///< Q at t = 0 (kg/s)
    double flow_rate_end{0};     ///< Q just before the end (kg/s)
    /// Right-hand-side (or integrand) evaluations.
    long rhs_evaluations{0};
    /// Solver steps.
    long steps{0};
    /// model::automatic: estimated relative difference of the discharge time between the
    /// model used and the inertial model (0 for a model chosen by the caller).
    double model_error_estimate{0};
    std::vector<double> time{};           ///< the grid (s)
    std::vector<double> mass{};           ///< M (kg)
    std::vector<double> flow_rate{};      ///< Q (kg/s)
    std::vector<double> flow_rate_rate{}; ///< dQ/dt (kg/s^2); d2M/dt2 = -dQ/dt
};

/// The estimates behind model::automatic, from the scene's own numbers.
struct model_error_estimates {
    /// (t_qs - t_op)/t_op = f - 1 with f the orifice-plate factor: exact (Q scales by f).
    double quasi_static_vs_orifice_plate{0};
    /// |t_in - t_op|/t_op to first order in 1/(relaxation rate x discharge time):
    /// the start-up delay from rest, 2 ln 2 / lambda_0, plus the lag of an adiabatic
    /// follower, (1/(2 a^2 c)) [(M0/4 + Mp)/Q0 - Mp/Q_end - t_op/4] (docs/dynamics.md).
    double orifice_plate_vs_inertial{0};
    double relaxation_rate_start{0};  ///< lambda_0 = 2 a^2 c Q0 / (M0/4 + Mp) (1/s)
    double discharge_time{0};         ///< t_op (s), orifice-plate, by quadrature
};

/// Solves discharges; keep one per thread and re-use it (CVODE memory, tanh-sinh abscissas).
class discharge_solver {
public:
    discharge_solver() = default;

    /// The discharge of a scene from initial_mass (kg); throws invalid_parameter on bad input.
    discharge_result solve(const scene<double>& scene_in, double initial_mass, const discharge_options& o) {
        validate(scene_in);
        // Enumerations cast from integers (a config file, a binding): refuse what none names.
        check_choices(o);
        const scene<double> s = o.closure ? flow::with_closure(scene_in, *o.closure) : scene_in;
        const auto walters = o.closure ? stress::make_walters(s, o.closure->tan_phi, o.closure->B) : stress::make_walters(s);
        validate_mass("initial_mass", initial_mass);
        validate_column(s, initial_mass);
        validate_outflow(s);
        check_numbers(o);

        model m = o.chosen;
        double estimate = 0;
        if (m == model::automatic) {
            const auto e = estimate_model_errors(s, walters, initial_mass, o.from);
            const double tol = o.rtol;
            if (e.quasi_static_vs_orifice_plate + e.orifice_plate_vs_inertial <= tol) {
                m = model::quasi_static;
                estimate = e.quasi_static_vs_orifice_plate + e.orifice_plate_vs_inertial;
            } else if (e.orifice_plate_vs_inertial <= tol) {
                m = model::orifice_plate;
                estimate = e.orifice_plate_vs_inertial;
            } else {
                m = model::inertial;
            }
            // The quadrature reference exists only for the quasi-static models.
        }
        discharge_options numeric = o;
        if (m == model::inertial && o.method == solver::quadrature && o.chosen == model::automatic)
            numeric.method = solver::automatic;  // the reference needs a separable model
        else if (m == model::inertial && o.method == solver::quadrature)
            throw std::invalid_argument("solver quadrature needs a separable model (quasi-static or orifice-plate): "
                                        "the inertial model is second order in M");
        if (o.posed == formulation::naive && o.method == solver::automatic && m != model::inertial)
            numeric.method = solver::cvode_bdf;  // the naive probe is a CVODE set-up
        if (o.posed == formulation::naive && (m == model::inertial || (numeric.method != solver::cvode_bdf &&
                                                                       numeric.method != solver::cvode_adams)))
            throw std::invalid_argument("the naive formulation exists only for CVODE and the quasi-static models");

        if (o.chosen == model::automatic) {
            // rtol is the budget for model and numerics together: the solve gets a tenth.
            numeric.rtol = std::max(o.rtol / 10, 1e-14);
        }
        discharge_result r;
        if (numeric.method == solver::automatic) solve_automatic(s, walters, initial_mass, m, numeric, r);
        else dispatch(s, walters, initial_mass, m, numeric, r);
        r.used = m;
        r.model_error_estimate = estimate;
        return r;
    }

    /// The discharge from initial_mass (kg) under any balance (energy::work_energy_balance:
    /// the paper's, one extended with plus() by a researcher's own term, or a final-stage
    /// variant; double precision). A first-order balance (no term with an inertia) is
    /// integrated as the quasi-static system dM/dt = -sqrt(g H(M) / c), one with an inertia
    /// as the inertial system dQ/dt = [g H - c Q^2] / mu(M); the arrest is H's largest zero
    /// below M0 (arrest_mass for any head). The balance is the model: o.chosen is not used
    /// (result.used says which system ran), and a closure belongs to the balance's stress
    /// model (o.closure must be empty). Every ODE solver runs it; solver::quadrature (a
    /// first-order balance only) is the tanh-sinh of t(M) = int dM/Q, the reference; a
    /// balance with rate-dependent terms (Balance::rate_dependent: Q(M) the root of
    /// g H(M, Q) = c Q^2) is integrated as rate_dependent_system by the ODE solvers;
    /// solver::automatic runs dopri5 (an inertial balance: where it is not stiff), then
    /// CVODE BDF, then BDF at a hundredth of rtol, then dopri5 without a step budget
    /// where stiffness does not rule it out. Throws invalid_parameter on bad input (a head
    /// that is not finite at M0 or at M = 0, c <= 0), std::invalid_argument for options that
    /// do not apply (a closure, the naive formulation, the quadrature of an inertial
    /// balance), solver_failure where the solver cannot finish.
    template <class Stress, class... Terms>
    discharge_result solve(const energy::work_energy_balance<Stress, Terms...>& b, double initial_mass,
                           const discharge_options& o) {
        using Balance = energy::work_energy_balance<Stress, Terms...>;
        static_assert(std::is_same_v<typename Balance::value_type, double>, "solve(balance): a balance of doubles");
        check_choices(o);
        if (o.closure)
            throw std::invalid_argument("solve(balance): a closure belongs to the balance: build it from the scene "
                                        "flow::with_closure(s, c) and stress::make_walters(that scene, c.tan_phi, c.B); "
                                        "leave discharge_options::closure empty");
        if (o.posed == formulation::naive)
            throw std::invalid_argument("solve(balance): the naive formulation exists only for a scene's quasi-static models");
        validate_mass("initial_mass", initial_mass);
        check_numbers(o);
        // A term's mistake (a NaN, an overflow) would read as a column that does not flow.
        for (const double m : {initial_mass, 0.0}) {
            double h = 0;
            if constexpr (Balance::rate_dependent) h = b.rate_head(m, 0.0).value;  // the static head
            else h = b.head(m).value;
            if (!std::isfinite(h)) {
                std::string range = "finite at every mass: a term's head is not finite at M = ";
                range += grandis::detail::fmt(m);
                range += " kg";
                throw invalid_parameter("head", h, range);
            }
        }
        if (!(b.rate_cubed() > 0) || !std::isfinite(b.rate_cubed()))
            throw invalid_parameter("rate_cubed", b.rate_cubed(),
                                    "(0, inf) m^2/kg^2: the balance's sum of c_i, g H = c Q^2 at steady flow");
        discharge_result r;
        if constexpr (Balance::rate_dependent) {
            static_assert(!Balance::inertial, "solve(balance): a rate-dependent balance with an inertia is not integrated");
            if (o.method == solver::quadrature)
                throw std::invalid_argument("solver quadrature needs Q = sqrt(g H(M) / c): this balance's rate depends on "
                                            "its own head's rate terms (a root of g H(M, Q) = c Q^2); use an ODE solver");
            const rate_dependent_system<Balance> sys(b, initial_mass);
            auto one = [&](const discharge_options& numeric, discharge_result& out) {
                out.method = numeric.method;
                run(sys, initial_mass, numeric, out);
            };
            if (o.method == solver::automatic) automatic_sequence(false, 0, false, o, one, r);
            else one(o, r);
            r.used = model::quasi_static;
        } else if constexpr (Balance::inertial) {
            if (o.method == solver::quadrature)
                throw std::invalid_argument("solver quadrature needs a first-order balance (no term with an inertia): "
                                            "this one is second order in M");
            const basic_inertial_system<Balance> base(b, initial_mass, o.from);
            auto one = [&](const discharge_options& numeric, discharge_result& out) {
                auto sys = base;
                set_stop_mass(sys, initial_mass, numeric.rtol);
                out.method = numeric.method;
                run(sys, initial_mass, numeric, out);
            };
            if (o.method == solver::automatic) {
                auto probe = base;
                set_stop_mass(probe, initial_mass, o.rtol);
                automatic_sequence(true, stability_steps(probe, probe.piston_mass()), false, o, one, r);
            } else {
                one(o, r);
            }
            r.used = model::inertial;
        } else {
            const basic_quasi_static_system<balance_head<Balance>> sys(balance_head<Balance>(b), b.prefactor(),
                                                                       initial_mass);
            auto one = [&](const discharge_options& numeric, discharge_result& out) {
                out.method = numeric.method;
                if (numeric.method == solver::quadrature) run_quadrature(sys, initial_mass, numeric, out);
                else run(sys, initial_mass, numeric, out);
            };
            if (o.method == solver::automatic) automatic_sequence(false, 0, false, o, one, r);
            else one(o, r);
            r.used = model::quasi_static;
        }
        return r;
    }

    /// The inertial model's step count that dopri5's stability alone would need, the
    /// integral of the relaxation rate lambda = 2 a^2 c Q / (M/4 + M_p) over the discharge
    /// (dt = dM/Q: 8 a^2 c ln((M0/4 + M_p)/(M_end/4 + M_p))) over dopri5's stability limit
    /// h lambda <= 3.3. Measured on wide random scenes it matches dopri5's steps wherever it
    /// exceeds ~1000 (the step is set by stability, not accuracy). M_end: the arrest mass,
    /// else the stop mass of the free discharge (0 with a piston). +inf where no bound holds.
    template <class InertialSystem>
    static double stability_steps(const InertialSystem& sys, double piston_mass) {
        const double m0 = sys.mass_scale(), a = sys.mass_per_height(), c = sys.c();
        const double end = sys.end_mass() > 0 ? sys.end_mass() : sys.stop_level() * m0;
        const double mp = std::max(piston_mass, 0.0);
        const double n = 8 * a * a * c * std::log((m0 / 4 + mp) / (end / 4 + mp)) / 3.3;
        return std::isfinite(n) ? std::max(n, 0.0) : std::numeric_limits<double>::infinity();
    }
    /// solver::automatic calls the inertial problem stiff where stability_steps exceeds this:
    /// dopri5 then needs more steps than CVODE BDF takes at any rtol on the wide scenes
    /// (BDF: 20-2000 steps; a BDF step costs about 1.5 dopri5 steps).
    static constexpr double stiff_steps = 500;
    /// solver::automatic's step budget for dopri5 on the inertial model: beyond it the
    /// problem is taken for stiff and CVODE BDF solves it.
    static constexpr long automatic_dopri5_steps = 20'000;
    /// solver::automatic's dopri5 after a CVODE BDF failure runs only where stability_steps
    /// is below this (about 2 s of dopri5).
    static constexpr double fallback_dopri5_steps = 4e6;
    /// solver::automatic retries a failed CVODE BDF solve once at this factor of its rtol.
    static constexpr double bdf_retry_rtol_factor = 1e-2;

private:
    /// The inertial model with the stop mass of its free discharge set from rtol.
    static inertial_system make_inertial(const scene<double>& s, const stress::walters_model<double>& walters,
                                         double initial_mass, const discharge_options& o) {
        inertial_system sys(s, walters, initial_mass, o.from, prevalidated);
        set_stop_mass(sys, initial_mass, o.rtol);
        return sys;
    }
    /// Stop short of the singular end of a free discharge: the closed-form tail's relative
    /// error is O(fraction^1.5) of the discharge time (docs/reports/dynamics_numerics.md). The tail takes H
    /// linear, H'(0) M: the stop mass is also that fraction of the decay mass of H, below
    /// which H bends (a tall column: M_x << M0).
    template <class InertialSystem>
    static void set_stop_mass(InertialSystem& sys, double initial_mass, double rtol) {
        const double mx = sys.head().decay_mass();
        const double depth = std::isfinite(mx) ? std::min(1.0, mx / initial_mass) : 1.0;
        sys.set_stop_mass_fraction(0.1 * std::pow(rtol, 2.0 / 3.0) * depth);
    }

    /// The enumerations of the options, cast from integers (a config file, a binding):
    /// refuse what none names.
    static void check_choices(const discharge_options& o) {
        if (static_cast<unsigned>(o.method) > static_cast<unsigned>(solver::automatic))
            throw invalid_parameter("solver", static_cast<double>(static_cast<int>(o.method)),
                                    "0-5: quadrature, cvode-bdf, cvode-adams, dopri5, rk4, auto");
        if (static_cast<unsigned>(o.chosen) > static_cast<unsigned>(model::automatic))
            throw invalid_parameter("model", static_cast<double>(static_cast<int>(o.chosen)),
                                    "0-3: quasi-static, orifice-plate, inertial, automatic");
        if (static_cast<unsigned>(o.from) > static_cast<unsigned>(start::quasi_static))
            throw invalid_parameter("start", static_cast<double>(static_cast<int>(o.from)), "0-1: rest, quasi-static");
        if (static_cast<unsigned>(o.posed) > static_cast<unsigned>(formulation::naive))
            throw invalid_parameter("formulation", static_cast<double>(static_cast<int>(o.posed)), "0-1: regular, naive");
    }
    /// The numbers of the options: rtol, t_max, rk4_step and the grid.
    static void check_numbers(const discharge_options& o) {
        if (!(o.rtol >= 1e-14 && o.rtol <= 1e-1)) throw invalid_parameter("rtol", o.rtol, "[1e-14, 0.1]");
        if (!(o.t_max > 0)) throw invalid_parameter("t_max", o.t_max, "(0, inf] s");
        if (o.rk4_step < 0 || !std::isfinite(o.rk4_step)) throw invalid_parameter("rk4_step", o.rk4_step, "[0, inf) s");
        for (std::size_t i = 0; i < o.grid.size(); ++i)
            if (!(o.grid[i] >= 0) || !std::isfinite(o.grid[i]) || (i > 0 && o.grid[i] < o.grid[i - 1]))
                throw invalid_parameter("grid", o.grid[i], "finite, >= 0 s, ascending");
    }

    /// One solve of model m with numeric.method (not automatic).
    void dispatch(const scene<double>& s, const stress::walters_model<double>& walters, double initial_mass, model m,
                  const discharge_options& numeric, discharge_result& r) {
        r.method = numeric.method;
        if (m == model::inertial) {
            const inertial_system sys = make_inertial(s, walters, initial_mass, numeric);
            run(sys, s, walters, initial_mass, numeric, r);
        } else if (numeric.method == solver::quadrature) {
            run_quadrature(s, walters, initial_mass, m == model::orifice_plate, numeric, r);
        } else if (numeric.posed == formulation::naive) {
            naive_system sys(s, walters, initial_mass, m == model::orifice_plate);
            run(sys, s, walters, initial_mass, numeric, r);
        } else {
            quasi_static_system sys(s, walters, initial_mass, m == model::orifice_plate, prevalidated);
            run(sys, s, walters, initial_mass, numeric, r);
        }
    }

    /// solver::automatic: the quadrature for the separable models (dopri5 if it fails); for
    /// the inertial model dopri5 within automatic_dopri5_steps where stability_steps says it
    /// is not stiff, else (or when dopri5 fails or runs out of steps) CVODE BDF, then BDF at
    /// a tighter rtol, and dopri5 without a step budget when BDF fails. A failure of every one names each.
    void solve_automatic(const scene<double>& s, const stress::walters_model<double>& walters, double initial_mass,
                         model m, const discharge_options& numeric, discharge_result& out) {
        auto one = [&](const discharge_options& o, discharge_result& r) { dispatch(s, walters, initial_mass, m, o, r); };
        if (m != model::inertial) {
            automatic_sequence(false, 0, true, numeric, one, out);
            return;
        }
        const inertial_system probe = make_inertial(s, walters, initial_mass, numeric);
        automatic_sequence(true, stability_steps(probe, s.piston_mass), true, numeric, one, out);
    }

    /// The order of solver::automatic's attempts, each by solve_one(options, result):
    /// first order: the quadrature then dopri5 (quadrature_first), or dopri5 then CVODE BDF
    /// then BDF at bdf_retry_rtol_factor rtol; second order (inertial, predicted: the
    /// stability step count of dopri5): see solve_automatic.
    template <class SolveOne>
    void automatic_sequence(bool inertial, double predicted, bool quadrature_first, const discharge_options& numeric,
                            const SolveOne& solve_one, discharge_result& out) {
        auto attempt = [&](solver method, long dopri5_steps, std::string& why, double rtol_factor = 1) {
            discharge_options o = numeric;
            o.method = method;
            o.rtol *= rtol_factor;
            discharge_result r;
            const long kept = dopri5_max_steps_;
            dopri5_max_steps_ = dopri5_steps;
            try {
                solve_one(o, r);
            } catch (const solver_failure& e) {
                dopri5_max_steps_ = kept;
                if (!why.empty()) why += "; ";
                why += e.what();
                return false;
            }
            dopri5_max_steps_ = kept;
            out = std::move(r);
            return true;
        };
        // BDF's error test can fail repeatedly at a bend of the right-hand side at one
        // tolerance and pass it at a tighter one (a more accurate answer, at more cost).
        auto bdf_retry = [&](std::string& why) {
            return numeric.rtol * bdf_retry_rtol_factor >= 1e-12 &&
                   attempt(solver::cvode_bdf, dopri5_max_steps_, why, bdf_retry_rtol_factor);
        };
        std::string why;
        if (!inertial) {
            if (quadrature_first) {
                if (attempt(solver::quadrature, dopri5_max_steps_, why) || attempt(solver::dopri5, dopri5_max_steps_, why))
                    return;
            } else if (attempt(solver::dopri5, dopri5_max_steps_, why) || attempt(solver::cvode_bdf, dopri5_max_steps_, why) ||
                       bdf_retry(why)) {
                return;
            }
            throw automatic_failure(why);
        }
        const bool stiff = !(predicted <= stiff_steps);
        bool dopri5_budget_only = false;  // dopri5 stopped by the budget alone (worth a full run)
        if (!stiff) {
            if (attempt(solver::dopri5, automatic_dopri5_steps, why)) return;
            dopri5_budget_only = why.find(too_many_steps_marker) != std::string::npos;
        }
        if (attempt(solver::cvode_bdf, dopri5_max_steps_, why)) return;
        if (bdf_retry(why)) return;
        // dopri5 after BDF, unless stability alone would take it past fallback_dopri5_steps
        // (seconds of work bound to end in its step limit).
        if (stiff && !(predicted <= fallback_dopri5_steps)) {
            why += "; dopri5 not tried: its stability bound alone needs ";
            why += grandis::detail::fmt(predicted);
            why += " steps (the problem is stiff); try a larger rtol";
        } else if ((stiff || dopri5_budget_only) && attempt(solver::dopri5, dopri5_max_steps_, why))
            return;
        throw automatic_failure(why);
    }

public:

    /// The continuum model's range for the column: at least one grain (M0 >= rho pi d^3 / 6)
    /// and a column height M0 / (rho_b A_s) of at most 1e12 m (beyond, H and the time scale
    /// leave double precision; a near-zero density would give such a column). Each is
    /// evaluated in logarithms (grandis::detail::require_scale): the refusal names the input
    /// furthest from the reference scene (--rho 1e308 is the density, not M0 = 0.5 kg) with
    /// its finite bound given the others.
    static void validate_column(const scene<double>& s, double initial_mass) {
        using grandis::detail::require_scale;
        const double rho = s.grains.material_density, d = s.grains.diameter, phi = s.grains.packing_fraction;
        const double ds = s.silo.silo_diameter, no_bound = std::numeric_limits<double>::infinity();
        require_scale("M0 / (rho pi d^3 / 6), the grains in the column,",
                      {{"initial_mass", initial_mass, 1, "kg"}, {"material_density", rho, -1, "kg/m^3"}, {"grain_diameter", d, -3, "m"}},
                      1, no_bound, "", 6 / math::pi<double>());
        require_scale("the column height M0 / (rho_b A_s)",
                      {{"initial_mass", initial_mass, 1, "kg"}, {"material_density", rho, -1, "kg/m^3"},
                       {"packing_fraction", phi, -1, ""}, {"silo_diameter", ds, -2, "m"}},
                      0, 1e12, "m", 4 / math::pi<double>());
    }

    /// The outflow's range for the dynamics: p^2 = 2 g (rho_o A_e)^2, the square of the
    /// prefactor of Eq. (diff) (Q = p sqrt(H)), and (rho_o A_e)^2, whose inverse is the
    /// coefficient of Eq. (wout), must be normal doubles with room to spare, in
    /// [1e-290, 1e290]. Beyond, the prefactor sqrt(g / c), c = 1/(2 (rho_o A_e)^2), is
    /// rounding noise or 0 (rho_o/rho_b = 1e-160 made it 0: CVODE and RK4 never returned,
    /// dopri5 reported a NaN time). Names the input furthest from the reference scene, with
    /// its bound (exact for rho_o/rho_b, rho, phi and g; for D_o through D_e = D_o - k d).
    static void validate_outflow(const scene<double>& s) {
        const double ro = s.constants.outlet_density_ratio, rho = s.grains.material_density;
        const double phi = s.grains.packing_fraction, g = s.gravity, d0 = s.silo.orifice_diameter;
        // (rho_o A_e)^2 = (ro rho phi D_o^2)^2 w with w = (pi/4)^2 (D_e/D_o)^4, folded into the bounds
        const double w = std::pow(math::pi<double>() / 4 * std::pow(effective_orifice_diameter(s) / d0, 2), 2);
        const double lo = 1e-290, hi = 1e290;
        using grandis::detail::require_scale;
        require_scale("(rho_o/rho_b rho phi D_o^2)^2 (the outflow term of Eq. (wout))",
                      {{"outlet_density_ratio", ro, 2, ""}, {"material_density", rho, 2, "kg/m^3"},
                       {"packing_fraction", phi, 2, ""}, {"orifice_diameter", d0, 4, "m"}},
                      lo / w, hi / w, "kg^2/m^2");
        require_scale("g (rho_o/rho_b rho phi D_o^2)^2 (the flow-rate prefactor of Eq. (diff))",
                      {{"outlet_density_ratio", ro, 2, ""}, {"material_density", rho, 2, "kg/m^3"},
                       {"packing_fraction", phi, 2, ""}, {"orifice_diameter", d0, 4, "m"}, {"gravity", g, 1, "m/s^2"}},
                      lo / (2 * w), hi / (2 * w), "kg^2/(m s^2)");
    }

    /// The automatic choice's estimates (see model_error_estimates).
    model_error_estimates estimate_model_errors(const scene<double>& s, double initial_mass, start from) {
        return estimate_model_errors(s, stress::make_walters(s), initial_mass, from);
    }
    /// The same, with a given Walters model (e.g. under a closure).
    model_error_estimates estimate_model_errors(const scene<double>& s, const stress::walters_model<double>& walters,
                                                double initial_mass, start from) {
        model_error_estimates e;
        const double f = orifice_plate_factor(s);
        e.quasi_static_vs_orifice_plate = f - 1;
        inertial_system in(s, walters, initial_mass, from, prevalidated);
        const auto q = quadrature().solve(prevalidated, s, walters, initial_mass, true);
        e.discharge_time = q.discharge_time;
        const double q0 = in.steady_rate(initial_mass);
        if (q.end != outcome::emptied || !(q0 > 0)) {
            // Arrest: the models disagree on whether and when the column stops; no
            // first-order estimate. Use the inertial model.
            e.orifice_plate_vs_inertial = std::numeric_limits<double>::infinity();
            return e;
        }
        const double a = in.mass_per_height(), c = in.c(), mp = s.piston_mass;
        const double k = 1 / (2 * a * a * c);
        e.relaxation_rate_start = in.relaxation_rate(initial_mass, q0);
        const double qe = in.steady_rate(0.0);
        const double end_term = mp > 0 ? mp / qe : 0.0;  // M_p/Q_end -> 0 without a piston
        const double lag = k * ((initial_mass / 4 + mp) / q0 - end_term - q.discharge_time / 4);
        const double startup = from == start::rest ? 2 * std::log(2.0) / e.relaxation_rate_start : 0.0;
        e.orifice_plate_vs_inertial = (std::abs(startup) + std::abs(lag)) / q.discharge_time;
        return e;
    }

    /// The tanh-sinh reference solver kept by this object.
    quadrature_solver<double>& quadrature() {
        if (!quadrature_) quadrature_ = std::make_unique<quadrature_solver<double>>();
        return *quadrature_;
    }

private:
    /// dM/dt = -Q(M) alone (a one-component state), Q continued through M = 0 by
    /// p sqrt(|H|) so that the root on M is crossed. Only to show why it fails.
    class naive_system {
    public:
        naive_system(const scene<double>& s, const stress::walters_model<double>& w, double m0, bool orifice_plate)
            : qs_(s, w, m0, orifice_plate, prevalidated), m0_(m0) {}
        static constexpr std::size_t state_size = 1;
        static constexpr bool second_order = false;
        bool rhs(const state<1>& y, state<1>& dy) const {
            const double h = qs_.head().head(y[0] * m0_);
            dy[0] = -qs_.prefactor() * std::sqrt(std::abs(h)) / m0_;
            return true;
        }
        void jacobian(const state<1>& y, jacobian<1>& J) const {
            const auto h = qs_.head()(y[0] * m0_);
            const double sq = std::sqrt(std::abs(h.head));
            J[0][0] = sq > 0 ? -qs_.prefactor() * h.slope * (h.head >= 0 ? 1 : -1) / (2 * sq) : 0;
        }
        bool initial_state(state<1>& y) const {
            y = {1.0};
            return qs_.head().head(m0_) > 0;
        }
        const head_function<double>& head() const { return qs_.head(); }
        physical_state physical(const state<1>& y) const {
            const double m = y[0] * m0_;
            const auto h = qs_.head()(m);
            const double q = qs_.prefactor() * std::sqrt(std::max(h.head, 0.0));
            return {m, q, -qs_.prefactor() * qs_.prefactor() * h.slope / 2};
        }
        double mass_scale() const { return m0_; }
        double end_mass() const { return qs_.end_mass(); }
        double stop_level() const { return 0.0; }
        double tail_time(const state<1>&) const { return 0.0; }

    private:
        quasi_static_system qs_;
        double m0_;
    };

    /// The CVODE integrator of a method for N-component systems, built on first use and
    /// kept (one per method and state size).
    template <std::size_t N>
    cvode::integrator& cvode_for(solver m) {
        auto& slot = cvode_[{m == solver::cvode_bdf ? 0 : 1, N}];
        if (!slot)
            slot = std::make_unique<cvode::integrator>(static_cast<int>(N), m == solver::cvode_bdf ? cvode::method::bdf
                                                                                                   : cvode::method::adams,
                                                       detail::cvode_roots<N>);
        return *slot;
    }

public:
    /// Integrates any discharge model (discharge_system, of any state size) of a scene from
    /// M0 = m0 (kg) with the options' solver (not quadrature: a separable model's reference
    /// is solve()) into r. The Walters model gives the quasi-static rates that set the time
    /// scale and the steps near the knee of H. Inputs are not validated again here: solve()
    /// is the checked entry.
    template <discharge_system System>
    void run(const System& sys, const scene<double>& s, const stress::walters_model<double>& walters, double m0,
             const discharge_options& o, discharge_result& r) {
        const quasi_static_system rates(s, walters, m0, false, prevalidated);
        run_with_rates(sys, [&rates](double m) { return rates.flow_rate(m); }, m0, o, r);
    }
    /// The same with no scene: the physics is the system's alone. Its rate scale is its
    /// reference_rate(M) hint (kg/s: the systems of any balance), or else its rate at M0.
    template <discharge_system System>
    void run(const System& sys, double m0, const discharge_options& o, discharge_result& r) {
        if constexpr (detail::has_rate_hint<System>)
            run_with_rates(sys, [&sys](double m) { return sys.reference_rate(m); }, m0, o, r);
        else
            run_with_rates(sys, [](double) { return 0.0; }, m0, o, r);
    }

private:
    /// run()'s integration; rate(M) (kg/s) gives the time scale M0 / Q and the knee's steps.
    template <discharge_system System, class Rate>
    void run_with_rates(const System& sys, const Rate& rate, double m0, const discharge_options& o, discharge_result& r) {
        constexpr std::size_t N = System::state_size;
        if (o.method == solver::quadrature)
            throw std::invalid_argument("run: the quadrature solver integrates no ODE; use solve()");
        if (o.method == solver::automatic)
            throw std::invalid_argument("run: solver::automatic chooses among solve()'s solvers; name one here");
        state<N> y0{};
        const bool flowing = sys.initial_state(y0);
        const auto p0 = sys.physical(y0);
        r.flow_rate_start = p0.flow_rate;
        if (!flowing) {
            // No real flow rate at M0 (H <= 0): the column does not move.
            r.end = outcome::arrested;
            r.discharge_time = 0;
            r.mass_left = m0;
            r.flow_rate_start = 0;
            fill_constant(o.grid, 0, m0, r);
            return;
        }
        integration_settings st;
        st.rtol = o.rtol;
        st.atol = o.rtol * atol_fraction;
        st.t_max = o.t_max;
        st.grid = o.grid;
        // The quasi-static rate at the top and the bottom (an inertial start from rest has Q = 0;
        // a light piston has Q(0) -> 0): the time scale M0 / Q of the whole discharge.
        const double q_scale = std::max({p0.flow_rate, rate(m0), rate(0.0)});
        st.time_scale = q_scale > 0 ? m0 / q_scale : 1.0;
        st.emptied_mass = sys.end_mass() > 0 ? -1.0 : std::numeric_limits<double>::infinity();
        st.rk4_step = o.rk4_step > 0 ? o.rk4_step : st.time_scale * std::pow(o.rtol, 0.25) / 4;
        if constexpr (requires { sys.spectral_bound(); }) {
            // The fixed step must also resolve the fastest mode (near the end, where H''
            // is largest): h |lambda| <= (120 rtol)^(1/5) keeps RK4's local error in that
            // mode, (h lambda)^5 / 120, below rtol, and inside its stability limit 2.78.
            const double lambda = sys.spectral_bound();
            if (o.rk4_step == 0 && lambda > 0)
                st.rk4_step = std::min(st.rk4_step, std::pow(120 * o.rtol, 0.2) / lambda);
        }
        if (o.method == solver::cvode_bdf || o.method == solver::cvode_adams) {
            // CVODE controls the error per step, so its global error grows like
            // rtol^(q/(q+1)) (q <= 5) rather than rtol. Asking it for
            // 0.3 rtol (rtol/1e-4)^0.2 makes the global error proportional to rtol over
            // 1e-4 ... 1e-10 (measured: 0.5 ... 3 rtol; tests/dynamics/test_solvers.cpp).
            const double internal = cvode_tolerance(o.rtol);
            st.rtol = internal;
            st.atol = internal * atol_fraction;
        }
        if constexpr (detail::has_head_hint<System>) {
            // Within knee_decays decay masses of the bottom H bends (e^{-40} ~ 4e-18 above):
            // steps there traverse at most one decay mass at the quasi-static rate of the knee
            // or of the bottom, whichever is larger.
            const double mx = sys.head().decay_mass();
            const double q_top = std::max(rate(std::min(m0, knee_decays * mx)), rate(0.0));
            if (std::isfinite(mx) && mx > 0 && q_top > 0) {
                st.knee_level = knee_decays * mx / m0;
                st.knee_step = mx / q_top;
            }
        }
        if (o.posed == formulation::naive) {  // the naive probe: rtol as given, atol 1e-10 kg
            st.rtol = o.rtol;
            st.atol = 1e-10 / m0;
        }
        if (st.t_max <= 1e-8 * st.time_scale) {
            // A time limit below 1e-8 of the discharge's time scale (and below CVODE's
            // resolution of t near 0): one Euler step is exact to (t_max / T)^2 < 1e-16.
            state<N> dy{}, ye{};
            (void)sys.rhs(y0, dy);
            for (std::size_t i = 0; i < N; ++i) ye[i] = y0[i] + st.t_max * dy[i];
            const auto pe = sys.physical(ye);
            r.end = outcome::unfinished;
            r.discharge_time = st.t_max;
            r.mass_left = pe.mass;
            r.flow_rate_end = std::max(pe.flow_rate, 0.0);
            fill_constant(o.grid, r.flow_rate_start, m0, r);
            for (std::size_t i = 0; i < o.grid.size(); ++i) {
                if (o.grid[i] <= 0) continue;
                r.mass[i] = r.mass_left;
                r.flow_rate[i] = o.grid[i] <= st.t_max ? r.flow_rate_end : 0.0;
            }
            return;
        }
        trajectory<N> tr;
        switch (o.method) {
        case solver::cvode_bdf:
        case solver::cvode_adams:
            try {
                tr = integrate_cvode(cvode_for<N>(o.method), sys, st);
            } catch (const cvode::error& e) {
                throw solver_failure(cvode_failure_text(o.method, e, cvode_for<N>(o.method).time()));
            }
            break;
        case solver::dopri5: tr = integrate_dopri5(sys, st, dopri5_max_steps_); break;
        case solver::rk4: tr = integrate_rk4(sys, st); break;
        case solver::quadrature:
        case solver::automatic: break;  // handled by the caller
        }
        if constexpr (detail::has_head_hint<System>) if (N >= 2 && System::second_order && tr.event == 1) {
            // The flow can only stop where the bracket H vanishes (quasi-static: s^2 = H) or is
            // negative (inertial: Q' = a^2 (g H - c Q^2)/(M/4 + M_p) <= 0 at Q = 0). A stop
            // where H is clearly positive is an artefact of an unstable step: say so.
            const double m_stop = sys.physical(tr.end_state).mass;
            const double h_stop = sys.head().head(std::max(m_stop, 0.0));
            const double h_scale = std::abs(sys.head().head(m0));  // > 0: it flowed
            if (h_stop > std::sqrt(o.rtol) * h_scale)
                throw solver_failure(std::string(to_string(o.method)) + ": the flow rate vanished at t = " +
                                     std::to_string(tr.end_time) + " s where the bracket of Eq. (diff) is positive (H = " +
                                     std::to_string(h_stop) + " m): an unstable step, not an arrest; try " +
                                     (o.method == solver::cvode_bdf || o.method == solver::cvode_adams
                                          ? "a smaller rtol"
                                          : "cvode-bdf or a smaller step"));
        }
        double tail = 0;  // closed-form end of the inertial free discharge (models.hpp)
        if (tr.end == outcome::emptied) tail = detail::tail_time_of(sys, tr.end_state);
        if (tail > 0 && tr.end_time + tail > st.t_max) {
            tr.end = outcome::unfinished;
            tail = st.t_max - tr.end_time;
        }
        r.end = tr.end;
        r.discharge_time = tr.end_time + tail;
        r.rhs_evaluations = tr.rhs_evaluations;
        r.steps = tr.steps;
        const auto pe = sys.physical(tr.end_state);
        r.mass_left = tr.end == outcome::emptied ? 0.0 : std::max(pe.mass, 0.0);
        r.flow_rate_end = tr.end == outcome::arrested ? 0.0 : std::max(pe.flow_rate, 0.0);
        double tail_total = 0;
        if (tail > 0) {  // the tail ends with M = Q = 0 (or is cut by t_max)
            tail_total = detail::tail_time_of(sys, tr.end_state);
            const double tau = tail_total - tail;  // left at t_max (0 when emptied)
            const double A = pe.mass / (tail_total * tail_total);
            r.mass_left = A * tau * tau;
            r.flow_rate_end = 2 * A * tau;
        }
        const std::size_t n = o.grid.size();
        r.time = o.grid;
        r.mass.resize(n);
        r.flow_rate.resize(n);
        r.flow_rate_rate.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            if (i < tr.grid_states.size() && o.grid[i] <= tr.end_time) {
                const auto p = sys.physical(tr.grid_states[i]);
                r.mass[i] = std::max(p.mass, 0.0);
                r.flow_rate[i] = std::max(p.flow_rate, 0.0);
                r.flow_rate_rate[i] = p.flow_rate_rate;
            } else if (tail > 0 && o.grid[i] < tr.end_time + tail) {  // tail <= tail_total
                // On the self-similar tail M = A tau^2, Q = 2 A tau.
                const auto pe_ = sys.physical(tr.end_state);
                const double tau_s = tail_total, tau = tr.end_time + tail_total - o.grid[i];
                const double A = pe_.mass / (tau_s * tau_s);
                r.mass[i] = A * tau * tau;
                r.flow_rate[i] = 2 * A * tau;
                r.flow_rate_rate[i] = -2 * A;
            } else {  // after the end: the silo is empty or the column at rest
                r.mass[i] = r.mass_left;
                r.flow_rate[i] = 0;
                r.flow_rate_rate[i] = 0;
            }
        }
    }

private:
    void run_quadrature(const scene<double>& s, const stress::walters_model<double>& walters, double m0,
                        bool orifice_plate, const discharge_options& o, discharge_result& r) {
        auto& q = quadrature();
        const auto qr = q.solve(prevalidated, s, walters, m0, orifice_plate, std::min(quadrature_tolerance_cap, std::sqrt(o.rtol)));
        // the rates on the grid, or at t_max, need the system; the time alone does not
        std::optional<quasi_static_system> sys;
        if (!o.grid.empty() || qr.discharge_time > o.t_max) sys.emplace(s, walters, m0, orifice_plate, prevalidated);
        fill_from_quadrature(q, qr, sys ? &*sys : nullptr, o, r);
    }
    /// The quadrature of a first-order balance's system (a head other than the scene's).
    template <class Head>
    void run_quadrature(const basic_quasi_static_system<Head>& sys, double m0, const discharge_options& o,
                        discharge_result& r) {
        quadrature_solver<double, Head> q;
        const auto qr = q.solve(sys.head(), sys.prefactor(), m0, std::min(quadrature_tolerance_cap, std::sqrt(o.rtol)));
        fill_from_quadrature(q, qr, &sys, o, r);
    }
    /// The result of a quadrature qr of q (M on the grid by q.mass_on_grid), with the
    /// rates of the system sys on the grid and at t_max (sys may be null where there is
    /// no grid and the discharge ends before t_max).
    template <class Quadrature, class System>
    static void fill_from_quadrature(Quadrature& q, const quadrature_result<double>& qr, const System* sys,
                                     const discharge_options& o, discharge_result& r) {
        r.end = qr.end;
        r.discharge_time = qr.discharge_time;
        r.mass_left = qr.mass_left;
        r.flow_rate_start = qr.flow_rate_start;
        r.flow_rate_end = qr.flow_rate_end;
        if (qr.discharge_time > o.t_max) {
            r.end = outcome::unfinished;
            r.discharge_time = o.t_max;
        }
        r.time = o.grid;
        if (!o.grid.empty()) r.mass = q.mass_on_grid(o.grid, qr.discharge_time);
        r.rhs_evaluations = static_cast<long>(q.evaluations());
        r.steps = 0;
        if (r.end == outcome::unfinished) {  // stopped by t_max: the state there
            r.mass_left = q.mass_on_grid({o.t_max}, qr.discharge_time)[0];
            r.flow_rate_end = sys->flow_rate(r.mass_left);
        }
        r.flow_rate.resize(r.mass.size());
        r.flow_rate_rate.resize(r.mass.size());
        for (std::size_t i = 0; i < r.mass.size(); ++i) {
            const auto h = sys->head()(r.mass[i]);
            const bool moving = o.grid[i] < qr.discharge_time && h.head > 0;
            r.flow_rate[i] = moving ? sys->prefactor() * std::sqrt(h.head) : 0.0;
            r.flow_rate_rate[i] = moving ? -sys->prefactor() * sys->prefactor() * h.slope / 2 : 0.0;
        }
    }

public:
    /// A CVODE failure in the project's words: which solver, why, what to try (the text of
    /// the solver_failure a solve throws; public for its tests).
    static std::string cvode_failure_text(solver method, const cvode::error& e, double t) {
        const std::string name = to_string(method);
        const std::string& flag = e.flag_name();
        std::string why, what;
        if (flag == "CV_TOO_MUCH_WORK") {
            why = "more steps than allowed (500000) before the end";
            what = method == solver::cvode_adams ? "cvode-bdf (the problem may be stiff) or a larger rtol"
                                                 : "a larger rtol";
        } else if (flag == "CV_TOO_MUCH_ACC") {
            why = "the tolerance asked is below what double precision resolves on this state";
            what = "a larger rtol (1e-12 or more)";
        } else if (flag == "CV_ERR_FAILURE" || flag == "CV_CONV_FAILURE") {
            why = "the error test failed repeatedly down to the smallest step (the solution changes faster there "
                  "than any step resolves)";
            what = "the other CVODE method, dopri5, or a larger rtol";
        } else if (flag == "CV_REPTD_RHSFUNC_ERR" || flag == "CV_FIRST_RHSFUNC_ERR" || flag == "CV_UNREC_RHSFUNC_ERR") {
            why = "every trial step left the model's domain (a non-finite right-hand side)";
            what = "dopri5, or a scene closer to the model's range";
        } else {
            why = "CVODE stopped (" + flag + ")";
            what = "another solver (dopri5, or quadrature for the quasi-static models)";
        }
        return name + ": failed near t = " + grandis::detail::fmt(t) + " s: " + why + "; try " + what + " [" + flag + "]";
    }

private:
    static void fill_constant(const std::vector<double>& grid, double q, double m, discharge_result& r) {
        r.time = grid;
        r.mass.assign(grid.size(), m);
        r.flow_rate.assign(grid.size(), q);
        r.flow_rate_rate.assign(grid.size(), 0.0);
    }

public:
    /// The relative tolerance handed to CVODE for a requested rtol (see run()).
    /// Never below 5e-15 (about 20 unit roundoffs), where CVODE refuses the accuracy asked
    /// (CV_TOO_MUCH_ACC): rtol below ~1e-12 then gets what double precision allows.
    static double cvode_tolerance(double rtol) { return std::max(0.3 * rtol * std::pow(rtol / 1e-4, 0.2), 5e-15); }

private:
    /// The tanh-sinh termination tolerance of the quadrature solver: sqrt(rtol), at most
    /// this (each level doubles the correct digits, so the error reached is about the
    /// square of the difference of the last two levels).
    static constexpr double quadrature_tolerance_cap = 1e-4;
    /// The knee of integrate_cvode, in decay masses of H above the bottom.
    static constexpr double knee_decays = 40;
    /// atol of the O(1) scaled state as a fraction of rtol.
    static constexpr double atol_fraction = 1e-2;

    /// The failure of every solver solver::automatic tried, each in its own words.
    static solver_failure automatic_failure(const std::string& why) {
        std::string text = "auto: every solver failed: ";
        text += why;
        return solver_failure(text);
    }
    /// dopri5's step limit in run() (solve_automatic lowers it while it tries dopri5).
    long dopri5_max_steps_{20'000'000};
    /// The words of dopri5's step-limit failure (integrate_dopri5).
    static constexpr const char* too_many_steps_marker = "dopri5: more than ";

    /// The CVODE integrators, by (0: BDF, 1: Adams; the state size).
    std::map<std::pair<int, std::size_t>, std::unique_ptr<cvode::integrator>> cvode_;
    std::unique_ptr<quadrature_solver<double>> quadrature_;
};

/// One-off solve (builds the integrators; use discharge_solver in loops).
inline discharge_result solve_discharge(const scene<double>& s, double initial_mass, const discharge_options& o = {}) {
    discharge_solver solver;
    return solver.solve(s, initial_mass, o);
}

} // namespace grandis::dynamics
