// `grandis predict`: the closed-form results of the theory for one scene.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <grandis/core/equations.hpp>
#include <grandis/grandis.hpp>

#include "cli.hpp"

namespace {

using namespace grandis;

/// A local exponent; empty where its law has no real rate (arrested: no log-derivative).
struct exponent_row {
    std::string law;
    analysis::scene_parameter parameter;
    std::optional<double> value;
};

/// Everything `grandis predict` prints, for one scene at initial mass M0.
struct prediction {
    scene<double> s;  ///< with the Hagen closure's constants when it is selected
    stress::walters_model<double> w;
    double z0, p, sigma_zz_base, sigma_rr_mean, q_bev, q_hagen, q_end_red;
    /// Q_ini, Eq. (eq-q-asint-inf); empty for a frictionless wall (tan(phi) = 0), which has
    /// no tall-column limit (the stress never saturates)
    std::optional<flow::rate_result<double>> q_ini;
    flow::rate_result<double> q_qs, q_end;
    std::optional<flow::rate_result<double>> q_ini_hagen;  ///< empty where the Hagen closure does not apply
    flow::empirical_result<double> q_emp;
    bool reduced_holds;
    std::vector<exponent_row> exps;
};

prediction evaluate(scene<double> s, double initial_mass, bool hagen) {
    auto closure_of = [hagen](const auto& sc) {
        return hagen ? flow::hagen_closure(sc.constants.mu_o, sc.constants.beta) : flow::closure_from_scene(sc);
    };
    const auto closure = closure_of(s);
    if (hagen) s = flow::with_closure(s, closure);
    prediction r{s, stress::make_walters(s, closure.tan_phi, closure.B), 0, 0, 0, 0, 0, 0, 0, {}, {}, {}, {}, {}, false, {}};
    const auto& w = r.w;
    r.z0 = column_height(s, initial_mass);
    r.p = piston_pressure(s);
    r.sigma_zz_base = stress::base_sigma_zz(w, r.z0);
    r.sigma_rr_mean = stress::mean_sigma_rr(w, r.z0);
    r.q_bev = flow::beverloo_rate(s);
    r.q_hagen = flow::hagen_rate(s);
    if (closure.tan_phi > 0) r.q_ini = flow::initial_rate(s, initial_mass, closure);
    r.q_qs = flow::make_quasi_static_model(s, closure).rate(initial_mass);
    r.q_end = flow::final_rate(s, closure);
    r.q_end_red = flow::final_rate_reduced(s);
    r.q_emp = flow::final_rate_empirical(s);
    try {
        r.q_ini_hagen = flow::initial_rate(s, initial_mass, flow::hagen_closure(s.constants.mu_o, s.constants.beta));
    } catch (const invalid_parameter&) {
        // mu_o = 0 or beta > 1: no Hagen closure (its gamma = (1 - beta)/mu_o would be negative or infinite)
    }
    // Eq. (eq-q-0) presumes rho_o = rho_b/2, mu_o alpha = 1/2, mu_o gamma = 1 - beta
    const auto& k = s.constants;
    r.reduced_holds = std::abs(k.outlet_density_ratio - 0.5) < 1e-12 && std::abs(k.mu_o * k.alpha - 0.5) < 1e-12 &&
                      std::abs(k.mu_o * k.gamma - (1 - k.beta)) < 1e-12;

    using sp = analysis::scene_parameter;
    auto add_exp = [&](const std::string& law, sp par, auto&& f) {
        std::optional<double> v;
        if (law == "Q_ini" && !r.q_ini) {  // no tall-column limit: no exponent
            r.exps.push_back({law, par, v});
            return;
        }
        try {
            v = analysis::scaling_exponent(s, par, f);
        } catch (const model_breakdown&) {
        }
        r.exps.push_back({law, par, v});
    };
    auto f_end = [&](const auto& sc) { return flow::final_rate(sc, closure_of(sc)).flow_rate; };
    auto f_ini = [&, m = initial_mass](const auto& sc) {
        using S = std::decay_t<decltype(sc.piston_mass)>;
        return flow::initial_rate(sc, S(m), closure_of(sc)).flow_rate;
    };
    auto f_bev = [](const auto& sc) { return flow::beverloo_rate(sc); };
    for (sp par : {sp::piston_pressure, sp::bulk_density, sp::silo_diameter_at_fixed_pressure, sp::effective_orifice_diameter})
        add_exp("Q_end", par, f_end);
    for (sp par : {sp::piston_mass, sp::silo_diameter, sp::effective_orifice_diameter}) add_exp("Q_ini", par, f_ini);
    add_exp("Q_beverloo", sp::effective_orifice_diameter, f_bev);
    return r;
}

/// The first printed quantity of r that is not a finite number, or "".
std::string first_non_finite(const prediction& r) {
    const std::pair<const char*, double> values[] = {
        {"rho_b", bulk_density(r.s)}, {"the column height M0/(rho_b A_s)", r.z0}, {"B (Eq. eq-B)", r.w.B},
        {"tan(phi)", r.w.tan_phi}, {"P = g M_p/A_s", r.p}, {"sigma_zz at the base (Eq. eq-walters2)", r.sigma_zz_base},
        {"<sigma_rr> (Eq. eq-walters3)", r.sigma_rr_mean}, {"Q Beverloo", r.q_bev}, {"Q Hagen (Eq. eq-q-asint2)", r.q_hagen},
        {"alpha", r.s.constants.alpha}, {"gamma", r.s.constants.gamma},
        {"Q_ini (Eq. eq-q-asint-inf)", r.q_ini ? r.q_ini->flow_rate : 0.0}, {"Q_ini's head", r.q_ini ? r.q_ini->head : 0.0},
        {"Q quasi-static (Eq. diff)", r.q_qs.flow_rate}, {"the head of Eq. (diff)", r.q_qs.head},
        {"Q_end (Eq. eq-q-inf)", r.q_end.flow_rate}, {"Q_end's head", r.q_end.head},
        {"Q_end reduced (Eq. eq-q-0)", r.q_end_red}, {"Q_end empirical (Eq. eq:scaling)", r.q_emp.flow_rate},
        {"Q_ini with the Hagen closure", r.q_ini_hagen ? r.q_ini_hagen->flow_rate : 0.0},
    };
    for (const auto& [name, v] : values)
        if (!std::isfinite(v)) return name;
    for (const auto& e : r.exps)
        if (e.value && !std::isfinite(*e.value)) return "the exponent of " + e.law + " in " + std::string(analysis::name(e.parameter));
    return "";
}

int run_predict(int argc, char** argv) {
    return cli::guarded("grandis predict", [&]() -> int {
        scene<double> s;  // the paper's reference silo
        double initial_mass = 0.5;
        bool json = false;
        std::string closure_name = "walters";
        cli::options o("grandis predict",
                       "Closed-form predictions of the work-energy theory for one scene (SI units).\n"
                       "Defaults: the paper's reference silo, D_s = 30 d, D_o = 6 d, d = 1 mm, glass, M_p = 6 kg.");
        cli::add_scene_flags(o, s, initial_mass);
        cli::add_closure_flag(o, closure_name);
        std::string scene_path;
        o.add("scene", scene_path, "FILE",
              "read the scene from this JSON file first (the parameters' keys, M0 and closure, as grandis predict "
              "--json prints them); the flags given override it");
        o.add_switch("json", json, "print one JSON object instead of the table");
        if (const std::string file = cli::scene_argument(argc, argv); !file.empty())
            cli::apply_theory_scene_file(file, s, initial_mass, closure_name, "grandis predict");
        if (!o.parse(argc, argv)) return 0;
        const bool hagen = cli::hagen_closure_selected(o, closure_name);
        validate(s);
        validate_mass("initial_mass", initial_mass);
        // every printed number finite, or the input that prevents it named with its range
        require_finite_results(s, initial_mass, [hagen](const scene<double>& sc, double m) { return first_non_finite(evaluate(sc, m, hagen)); });
        const prediction pr = evaluate(s, initial_mass, hagen);
        s = pr.s;
        const auto& w = pr.w;
        const double z0 = pr.z0, p = pr.p, q_bev = pr.q_bev, q_hagen = pr.q_hagen, q_end_red = pr.q_end_red;
        const auto &q_qs = pr.q_qs, &q_end = pr.q_end;
        const auto& q_ini = pr.q_ini;  // empty: a frictionless wall has no tall-column limit
        const char* no_tall_column = "no tall-column limit: a frictionless wall (tan(phi) = 0) never saturates the stress";
        const auto& q_emp = pr.q_emp;
        const bool reduced_holds = pr.reduced_holds;
        const auto& exps = pr.exps;

        if (json) {
            // an exponent whose law has no real rate (arrested) is left out and listed instead
            cli::json_object exponents;
            std::string undefined = "[";
            for (const auto& e : exps) {
                const std::string key = e.law + "_vs_" + std::string(analysis::name(e.parameter));
                if (e.value) exponents.add(key, *e.value);
                else undefined += (undefined.size() > 1 ? ", " : "") + cli::json_object::quote(key);
            }
            undefined += "]";
            cli::json_object j;
            // every parameter of the theory, keyed as in core/scene_parameters.hpp
            for_each_scene_parameter(s, [&](const scene_parameter& sp, double field) {
                if (sp.use & used_by_theory) j.add(std::string(sp.key), field);
            });
            j.add("M0", initial_mass).add("closure", closure_name).add("rho_b", bulk_density(s))
                .add("De", effective_orifice_diameter(s)).add("column_height", z0)
                .add("B", w.B).add("tan_phi", w.tan_phi).add("P", p)
                .add("sigma_zz_base", pr.sigma_zz_base).add("sigma_rr_mean", pr.sigma_rr_mean)
                .add("Q_beverloo", q_bev).add("Q_hagen", q_hagen);
            // a frictionless wall has no tall-column limit: no Q_ini (as Q_ini_hagen_closure where that closure does not apply)
            if (q_ini) j.add("Q_ini", q_ini->flow_rate).add("Q_ini_flowing", q_ini->flowing);
            j.add("Q_ini_tall_column_limit", q_ini.has_value());
            if (pr.q_ini_hagen) j.add("Q_ini_hagen_closure", pr.q_ini_hagen->flow_rate);
            j.add("Q_ini_hagen_closure_applicable", pr.q_ini_hagen.has_value())
                .add("Q_quasi_static", q_qs.flow_rate).add("Q_quasi_static_flowing", q_qs.flowing)
                .add("Q_end", q_end.flow_rate).add("Q_end_flowing", q_end.flowing)
                .add("Q_end_reduced", q_end_red).add("Q_end_reduced_relations_hold", reduced_holds)
                .add("Q_end_empirical", q_emp.flow_rate).add("Q_end_empirical_valid", q_emp.within_validity)
                .add("exponents", exponents).raw("exponents_undefined", undefined);
            std::cout << j.str() << "\n";
            return 0;
        }
        auto row = [](const std::string& name, double v, const char* unit, const char* note = "") {
            std::printf("  %-50s %14.6g %-8s %s\n", name.c_str(), v, unit, note);
        };
        // a name with the paper's printed equation number and its label: "Q_end, Eq. (41) [eq-q-inf]"
        auto eq = [](const char* name, const char* label) { return std::string(name) + ", " + equation_ref(label); };
        std::printf("grandis predict: D_s = %g m, D_o = %g m, d = %g m, rho = %g kg/m^3, phi = %g, M_p = %g kg, M0 = %g kg\n\n",
                    s.silo.silo_diameter, s.silo.orifice_diameter, s.grains.diameter, s.grains.material_density,
                    s.grains.packing_fraction, s.piston_mass, initial_mass);
        std::printf("stresses (Walters; closure: %s)\n", hagen ? "Hagen, tan(phi) = mu_o, B = 1/4" : ("Jenike's rule and " + equation_ref("eq-B")).c_str());
        row(eq("tan(phi)", "ec-jenike"), w.tan_phi, "");
        row(eq("B", "eq-B"), w.B, "");
        row("P = g M_p / A_s", p, "Pa");
        row("column height z0", z0, "m");
        row("mu_o", s.constants.mu_o, "");
        row("alpha (the convention of " + equation_ref("wd") + ")", s.constants.alpha, "");
        row("beta", s.constants.beta, "");
        row("gamma", s.constants.gamma, "");
        row(eq("sigma_zz at the base", "eq-walters2"), pr.sigma_zz_base, "Pa");
        row(eq("<sigma_rr> over the column", "eq-walters3"), pr.sigma_rr_mean, "Pa");
        std::printf("\nflow rates\n");
        row("Q Beverloo", q_bev, "kg/s");
        row(eq("Q Hagen", "eq-q-asint2"), q_hagen, "kg/s");
        if (q_ini)
            row(eq("Q_ini at M0", "eq-q-asint-inf"), q_ini->flow_rate, "kg/s", q_ini->flowing ? "" : "arrested: no real rate");
        else
            std::printf("  %-50s %14s %-8s %s\n", eq("Q_ini at M0", "eq-q-asint-inf").c_str(), "n/a", "", no_tall_column);
        if (!hagen) {
            if (pr.q_ini_hagen)
                row("Q_ini at M0, Hagen closure", pr.q_ini_hagen->flow_rate, "kg/s", pr.q_ini_hagen->flowing ? "" : "arrested: no real rate");
            else
                std::printf("  %-50s %14s %-8s %s\n", "Q_ini at M0, Hagen closure", "n/a", "", "the Hagen closure needs mu_o > 0, beta <= 1");
        }
        row(eq("Q quasi-static at M0", "diff"), q_qs.flow_rate, "kg/s", q_qs.flowing ? "" : "arrested: no real rate");
        row(eq("Q_end general", "eq-q-inf"), q_end.flow_rate, "kg/s", q_end.flowing ? "" : "no real rate");
        row(eq("Q_end reduced", "eq-q-0"), q_end_red, "kg/s",
            reduced_holds ? "" : "its relations do not hold for these constants (rho_o = rho_b/2, mu_o alpha = 1/2, mu_o gamma = 1 - beta)");
        row(eq("Q_end empirical", "eq:scaling"), q_emp.flow_rate, "kg/s",
            q_emp.within_validity ? "within stated validity" : "OUTSIDE stated validity (Ds < 10 Do, P > 10 g rho_b Ds)");
        std::printf("\nlocal exponents d ln Q / d ln x (autodiff)\n");
        for (const auto& e : exps) {
            const std::string label = e.law + " vs " + std::string(analysis::name(e.parameter));
            if (!e.value)
                std::printf("  %-50s %14s %-8s %s\n", label.c_str(), "n/a", "",
                            e.law == "Q_ini" && !q_ini ? "no tall-column limit" : "no real rate (arrested)");
            else std::printf("  %-50s %14.6f\n", label.c_str(), *e.value);
        }
        return 0;
    });
}

cli::registrar reg{{"predict", "closed-form stresses, flow rates and scaling exponents for one scene", &run_predict}};

}  // namespace
