// Reproduces, from the theory, the scaling plots of the paper's Figs. 3-6: Q_ini and
// Q_end against P, rho, D_o - k d and D_s, with the reduced Eq. (eq-q-0) and the
// empirical Eq. (eq:scaling) for comparison. Writes scaling_{pressure,density,orifice,
// silo}.csv (header line first, a unit in every column name) and scaling_laws.json (the
// sweeps' fixed parameters) into --out; docs/figures/scaling_laws.gp renders them.
//
//   scaling_laws [--out DIR] [--points N] [--pressure-min Pa] [--pressure-max Pa] ...
//   (scaling_laws --help lists every flag with its default)
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include <grandis/grandis.hpp>

#include "program_support.hpp"

using namespace grandis;

namespace {

struct row_writer {
    std::FILE* f;
    row_writer(const std::string& path, const char* x_column) : f(std::fopen(path.c_str(), "w")) {
        if (!f) throw cli::usage_error("flag --out: cannot write " + path);
        std::fprintf(f,
                     "%s,Q_free_kg_per_s,Q_ini_walters_kg_per_s,Q_ini_hagen_kg_per_s,Q_end_kg_per_s,"
                     "Q_end_reduced_kg_per_s,Q_end_empirical_kg_per_s,empirical_valid_flag\n",
                     x_column);
    }
    ~row_writer() { std::fclose(f); }
    row_writer(const row_writer&) = delete;
    row_writer& operator=(const row_writer&) = delete;

    void write(double x, const scene<double>& s, double initial_mass) {
        const double q_free = flow::hagen_rate(s);
        const auto ini = flow::initial_rate(s, initial_mass);
        const auto ini_h = flow::initial_rate(s, initial_mass, flow::hagen_closure(s.constants.mu_o, s.constants.beta));
        const auto end = flow::final_rate(s);
        const auto emp = flow::final_rate_empirical(s);
        std::fprintf(f, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", x, q_free, ini.flow_rate, ini_h.flow_rate,
                     end.flow_rate, flow::final_rate_reduced(s), emp.flow_rate, emp.within_validity ? 1 : 0);
    }
};

// A sweep's range: both ends positive and min < max (the points are spaced evenly in log).
struct sweep_range {
    const char* name;
    double min, max;
};

void check_range(const sweep_range& r) {
    const std::string lo = std::string(r.name) + "-min", hi = std::string(r.name) + "-max";
    if (!(r.min > 0)) throw cli::usage_error("flag --" + lo + ": " + cli::options::format(r.min) + " is not positive");
    if (!(r.max > r.min))
        throw cli::usage_error("flag --" + hi + ": " + cli::options::format(r.max) + " is not above --" + lo + " = " +
                               cli::options::format(r.min));
}

// Point i of n, evenly spaced in log between the range's ends (both included).
double log_point(const sweep_range& r, int i, int n) {
    return r.min * std::pow(r.max / r.min, static_cast<double>(i) / (n - 1));
}

}  // namespace

int main(int argc, char** argv) {
    return cli::guarded("scaling_laws", [&]() -> int {
        std::string out = ".";
        int points = 40;
        double m0 = 0.5, pressure = 85e3;
        sweep_range p{"pressure", 1e2, 1e6}, rho{"density-ratio", 0.25, 8}, de{"orifice", 1, 12}, ds{"silo-ratio", 2, 40};
        cli::options o("scaling_laws",
                       "The theory's version of the paper's Figs. 3-6 (SI units): Q_free, Q_ini (Jenike and Hagen\n"
                       "closures), Q_end, reduced and empirical Q_end against the piston pressure, the grain density,\n"
                       "the effective orifice and the silo diameter, around the reference silo (D_s = 30 d, D_o = 6 d).\n"
                       "Writes scaling_pressure.csv, scaling_density.csv, scaling_orifice.csv, scaling_silo.csv and\n"
                       "scaling_laws.json into --out.");
        o.add("out", out, "DIR", "folder for the CSV and JSON files (created if missing)");
        o.add("points", points, "count", "points per sweep, evenly spaced in log, >= 2");
        o.add("M0", m0, "kg", "initial mass of grains for Q_ini");
        o.add("pressure", pressure, "Pa", "piston pressure of the density, orifice and silo sweeps");
        o.add("pressure-min", p.min, "Pa", "pressure sweep: lowest piston pressure P");
        o.add("pressure-max", p.max, "Pa", "pressure sweep: highest piston pressure P");
        o.add("density-ratio-min", rho.min, "1", "density sweep: lowest rho / rho_glass (rho_glass = 2500 kg/m^3)");
        o.add("density-ratio-max", rho.max, "1", "density sweep: highest rho / rho_glass");
        o.add("orifice-min", de.min, "1", "orifice sweep: lowest (D_o - k d)/d");
        o.add("orifice-max", de.max, "1", "orifice sweep: highest (D_o - k d)/d");
        o.add("silo-ratio-min", ds.min, "1", "silo sweep: lowest D_s / D_o");
        o.add("silo-ratio-max", ds.max, "1", "silo sweep: highest D_s / D_o");
        if (!o.parse(argc, argv)) return 0;
        if (points < 2 || points > 1'000'000)
            throw cli::usage_error("flag --points: " + std::to_string(points) + " is outside [2, 1000000]");
        for (const auto& r : {p, rho, de, ds}) check_range(r);
        if (!(pressure >= 0)) throw cli::usage_error("flag --pressure: " + cli::options::format(pressure) + " is negative");
        validate_mass("initial_mass", m0);
        const scene<double> reference;
        validate(with_piston_pressure(reference, pressure));
        const auto dir = cli::prepare_output_folder(out);
        auto path = [&](const char* name) { return (dir / name).string(); };
        {  // Fig. presion: P from 100 Pa to 1 MPa, D_o = 6 d, D_s = 30 d
            row_writer w(path("scaling_pressure.csv"), "P_Pa");
            for (int i = 0; i < points; ++i) {
                const double x = log_point(p, i, points);
                w.write(x, with_piston_pressure(reference, x), m0);
            }
        }
        {  // Fig. densidad: rho / rho_glass from 0.25 to 8 at P = 85 kPa
            row_writer w(path("scaling_density.csv"), "rho_over_rho_glass");
            for (int i = 0; i < points; ++i) {
                const double x = log_point(rho, i, points);
                scene<double> s = reference;
                s.grains.material_density = 2500 * x;
                w.write(x, with_piston_pressure(s, pressure), m0);
            }
        }
        {  // Fig. orificio: (D_o - k d)/d from 1 to 12 at P = 85 kPa, D_s = 30 d
            row_writer w(path("scaling_orifice.csv"), "De_over_d");
            for (int i = 0; i < points; ++i) {
                const double x = log_point(de, i, points);
                scene<double> s = reference;
                s.silo.orifice_diameter = (x + s.constants.k) * s.grains.diameter;
                w.write(x, with_piston_pressure(s, pressure), m0);
            }
        }
        {  // Fig. silo: D_s / D_o from 2 to 40 at P = 85 kPa, D_o = 6 d
            row_writer w(path("scaling_silo.csv"), "Ds_over_Do");
            for (int i = 0; i < points; ++i) {
                const double x = log_point(ds, i, points);
                scene<double> s = reference;
                s.silo.silo_diameter = x * s.silo.orifice_diameter;
                w.write(x, with_piston_pressure(s, pressure), m0);
            }
        }
        {
            cli::json_object j;
            j.add("program", "scaling_laws")
                .add("M0_kg", m0)
                .add("pressure_Pa", pressure)
                .add("points", points)
                .add("silo_diameter_m", reference.silo.silo_diameter)
                .add("orifice_diameter_m", reference.silo.orifice_diameter)
                .add("grain_diameter_m", reference.grains.diameter)
                .add("material_density_kg_per_m3", reference.grains.material_density)
                .add("rho_glass_kg_per_m3", 2500.0);
            std::ofstream js(path("scaling_laws.json"));
            if (!(js << j.str() << "\n")) throw cli::usage_error("flag --out: cannot write " + path("scaling_laws.json"));
        }
        std::printf("wrote %s/scaling_{pressure,density,orifice,silo}.csv and scaling_laws.json\n", dir.string().c_str());
        return 0;
    });
}
