// `grandis predict`: the closed-form results of the theory for one scene.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <grandis/grandis.hpp>

#include "cli.hpp"

namespace {

using namespace grandis;

struct exponent_row {
    std::string law;
    analysis::scene_parameter parameter;
    double value;
};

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
        o.add_switch("json", json, "print one JSON object instead of the table");
        if (!o.parse(argc, argv)) return 0;
        const bool hagen = cli::hagen_closure_selected(o, closure_name);
        validate(s);
        validate_mass("initial_mass", initial_mass);
        auto closure_of = [hagen](const auto& sc) {
            return hagen ? flow::hagen_closure(sc.constants.mu_o, sc.constants.beta) : flow::closure_from_scene(sc);
        };
        const auto closure = closure_of(s);
        if (hagen) s = flow::with_closure(s, closure);
        const auto w = stress::make_walters(s, closure.tan_phi, closure.B);
        const double z0 = column_height(s, initial_mass);
        const double p = piston_pressure(s);
        const double q_bev = flow::beverloo_rate(s);
        const double q_hagen = flow::hagen_rate(s);
        const auto q_ini = flow::initial_rate(s, initial_mass, closure);
        const auto q_qs = flow::make_quasi_static_model(s, closure).rate(initial_mass);
        const auto q_end = flow::final_rate(s, closure);
        const double q_end_red = flow::final_rate_reduced(s);
        const auto q_emp = flow::final_rate_empirical(s);
        const auto q_ini_hagen = flow::initial_rate(s, initial_mass, flow::hagen_closure(s.constants.mu_o, s.constants.beta));
        // Eq. (eq-q-0) presumes rho_o = rho_b/2, mu_o alpha = 1/2, mu_o gamma = 1 - beta
        const auto& k = s.constants;
        const bool reduced_holds = std::abs(k.outlet_density_ratio - 0.5) < 1e-12 && std::abs(k.mu_o * k.alpha - 0.5) < 1e-12 &&
                                   std::abs(k.mu_o * k.gamma - (1 - k.beta)) < 1e-12;

        using sp = analysis::scene_parameter;
        std::vector<exponent_row> exps;
        auto add_exp = [&](const std::string& law, sp par, auto&& f) {
            double v = 0;
            try {
                v = analysis::scaling_exponent(s, par, f);
            } catch (const model_breakdown&) {
                v = std::numeric_limits<double>::quiet_NaN();  // printed as null / "n/a"
            }
            exps.push_back({law, par, v});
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

        if (json) {
            cli::json_object exponents;
            for (const auto& e : exps) exponents.add(e.law + "_vs_" + std::string(analysis::name(e.parameter)), e.value);
            cli::json_object j;
            j.add("Ds", s.silo.silo_diameter).add("Do", s.silo.orifice_diameter).add("d", s.grains.diameter)
                .add("rho", s.grains.material_density).add("packing_fraction", s.grains.packing_fraction)
                .add("Mp", s.piston_mass).add("M0", initial_mass).add("closure", closure_name).add("rho_b", bulk_density(s))
                .add("De", effective_orifice_diameter(s)).add("column_height", z0)
                .add("B", w.B).add("tan_phi", w.tan_phi).add("P", p)
                .add("sigma_zz_base", stress::base_sigma_zz(w, z0)).add("sigma_rr_mean", stress::mean_sigma_rr(w, z0))
                .add("Q_beverloo", q_bev).add("Q_hagen", q_hagen)
                .add("mu_o", s.constants.mu_o).add("alpha", s.constants.alpha).add("beta", s.constants.beta)
                .add("gamma", s.constants.gamma)
                .add("Q_ini", q_ini.flow_rate).add("Q_ini_flowing", q_ini.flowing)
                .add("Q_ini_hagen_closure", q_ini_hagen.flow_rate)
                .add("Q_quasi_static", q_qs.flow_rate).add("Q_quasi_static_flowing", q_qs.flowing)
                .add("Q_end", q_end.flow_rate).add("Q_end_flowing", q_end.flowing)
                .add("Q_end_reduced", q_end_red).add("Q_end_reduced_relations_hold", reduced_holds)
                .add("Q_end_empirical", q_emp.flow_rate).add("Q_end_empirical_valid", q_emp.within_validity)
                .add("exponents", exponents);
            std::cout << j.str() << "\n";
            return 0;
        }
        auto row = [](const char* name, double v, const char* unit, const char* note = "") {
            std::printf("  %-44s %14.6g %-8s %s\n", name, v, unit, note);
        };
        std::printf("grandis predict: D_s = %g m, D_o = %g m, d = %g m, rho = %g kg/m^3, phi = %g, M_p = %g kg, M0 = %g kg\n\n",
                    s.silo.silo_diameter, s.silo.orifice_diameter, s.grains.diameter, s.grains.material_density,
                    s.grains.packing_fraction, s.piston_mass, initial_mass);
        std::printf("stresses (Walters; closure: %s)\n", hagen ? "Hagen, tan(phi) = mu_o, B = 1/4" : "Jenike's rule and Eq. (eq-B)");
        row("tan(phi)  Eq. (ec-jenike)", w.tan_phi, "");
        row("B  Eq. (eq-B)", w.B, "");
        row("P = g M_p / A_s", p, "Pa");
        row("column height z0", z0, "m");
        row("mu_o", s.constants.mu_o, "");
        row("alpha (convention of Eq. wd)", s.constants.alpha, "");
        row("beta", s.constants.beta, "");
        row("gamma", s.constants.gamma, "");
        row("sigma_zz at the base  (eq-walters2)", stress::base_sigma_zz(w, z0), "Pa");
        row("<sigma_rr> over the column (eq-walters3)", stress::mean_sigma_rr(w, z0), "Pa");
        std::printf("\nflow rates\n");
        row("Q Beverloo", q_bev, "kg/s");
        row("Q Hagen  (eq-q-asint2)", q_hagen, "kg/s");
        row("Q_ini at M0  (eq-q-asint-inf)", q_ini.flow_rate, "kg/s", q_ini.flowing ? "" : "arrested: no real rate");
        if (!hagen) row("Q_ini at M0, Hagen closure", q_ini_hagen.flow_rate, "kg/s", q_ini_hagen.flowing ? "" : "arrested: no real rate");
        row("Q quasi-static at M0  (diff)", q_qs.flow_rate, "kg/s", q_qs.flowing ? "" : "arrested: no real rate");
        row("Q_end general  (eq-q-inf)", q_end.flow_rate, "kg/s", q_end.flowing ? "" : "no real rate");
        row("Q_end reduced  (eq-q-0)", q_end_red, "kg/s",
            reduced_holds ? "" : "its relations do not hold for these constants (rho_o = rho_b/2, mu_o alpha = 1/2, mu_o gamma = 1 - beta)");
        row("Q_end empirical  (eq:scaling)", q_emp.flow_rate, "kg/s",
            q_emp.within_validity ? "within stated validity" : "OUTSIDE stated validity (Ds < 10 Do, P > 10 g rho_b Ds)");
        std::printf("\nlocal exponents d ln Q / d ln x (autodiff)\n");
        for (const auto& e : exps) {
            const std::string label = e.law + " vs " + std::string(analysis::name(e.parameter));
            if (std::isnan(e.value)) std::printf("  %-44s %14s\n", label.c_str(), "n/a");
            else std::printf("  %-44s %14.6f\n", label.c_str(), e.value);
        }
        return 0;
    });
}

cli::registrar reg{{"predict", "closed-form stresses, flow rates and scaling exponents for one scene", &run_predict}};

}  // namespace
