// Reproduces, from the theory, the scaling plots of the paper's Figs. 3-6: Q_ini and
// Q_end over Q_free against P, rho, D_o - k d and D_s, with the reduced Eq. (eq-q-0) and the
// empirical Eq. (eq:scaling) for comparison.
// Usage: scaling_laws [output-folder]   (writes scaling_*.csv there; default: .)
#include <cstdio>
#include <string>

#include <grandis/grandis.hpp>

using namespace grandis;

namespace {

struct row_writer {
    std::FILE* f;
    explicit row_writer(const std::string& path) : f(std::fopen(path.c_str(), "w")) {
        if (!f) throw std::runtime_error("cannot write " + path);
        std::fprintf(f, "x,Q_free,Q_ini_walters,Q_ini_hagen,Q_end,Q_end_reduced,Q_end_empirical,empirical_valid\n");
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

}  // namespace

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    const double m0 = 0.5;
    {  // Fig. presion: P from 100 Pa to 1 MPa, D_o = 6 d, D_s = 30 d
        row_writer w(out + "/scaling_pressure.csv");
        for (double p = 1e2; p <= 1e6 * 1.0001; p *= 1.2) {
            scene<double> s = with_piston_pressure(scene<double>{}, p);
            w.write(p, s, m0);
        }
    }
    {  // Fig. densidad: rho / rho_glass from 0.25 to 8 at P = 85 kPa
        row_writer w(out + "/scaling_density.csv");
        for (double r = 0.25; r <= 8.0001; r *= 1.1) {
            scene<double> s;
            s.grains.material_density = 2500 * r;
            s = with_piston_pressure(s, 85e3);
            w.write(r, s, m0);
        }
    }
    {  // Fig. orificio: (D_o - k d)/d from 1 to 12 at P = 85 kPa, D_s = 30 d
        row_writer w(out + "/scaling_orifice.csv");
        for (double de = 1.0; de <= 12.0001; de *= 1.08) {
            scene<double> s;
            s.silo.orifice_diameter = (de + s.constants.k) * s.grains.diameter;
            s = with_piston_pressure(s, 85e3);
            w.write(de, s, m0);
        }
    }
    {  // Fig. silo: D_s / D_o from 2 to 40 at P = 85 kPa, D_o = 6 d
        row_writer w(out + "/scaling_silo.csv");
        for (double r = 2.0; r <= 40.0001; r *= 1.08) {
            scene<double> s;
            s.silo.silo_diameter = r * s.silo.orifice_diameter;
            s = with_piston_pressure(s, 85e3);
            w.write(r, s, m0);
        }
    }
    std::printf("wrote %s/scaling_{pressure,density,orifice,silo}.csv\n", out.c_str());
    return 0;
}
