#include <grandis/grandis.hpp>   // closed forms: needs only Eigen and Boost headers
#include <cstdio>

int main() {
    grandis::scene<double> s;                 // the paper's reference silo (SI units)
    s.silo.orifice_diameter = 0.008;          // D_o = 8 mm
    s.piston_mass = 10;                       // M_p = 10 kg
    grandis::validate(s);                     // throws invalid_parameter naming the field
    const grandis::flow::quasi_static_model<double> model(s);   // Eq. (diff)
    const auto r = model.rate(0.2);           // Q at M = 0.2 kg, or "arrested"
    std::printf("Q = %g kg/s (%s), Q_end = %g kg/s\n", r.flow_rate, r.flowing ? "flowing" : "arrested",
                grandis::flow::final_rate(s).flow_rate);
}
