// The balance with a term of your own, integrated in time: M(t) under any solver, with
// no scene and no model to pick (the balance is the model).
#include <cstdio>
#include <string_view>

#include <grandis/dynamics/discharge.hpp>

template <class T>
struct base_friction {  // a head loss k sigma^0_zz (k in m/Pa), as in custom_term.cpp
    static constexpr std::string_view name = "base_friction";
    T head_per_stress;
    grandis::mass_jet<T> head(const grandis::column_point<T>& c) const { return T(-head_per_stress) * c.base_sigma_zz(); }
};

int main() {
    using namespace grandis::dynamics;
    grandis::scene<double> s;  // the paper's silo: D_s = 30 mm, D_o = 6 mm, M_p = 6 kg
    const auto first_order = grandis::energy::make_quasi_static_balance(s).plus(base_friction<double>{1e-7});
    const auto inertial = grandis::energy::make_inertial_balance(s).plus(base_friction<double>{1e-7});
    discharge_solver ds;  // (a variable named solver would hide the enum solver)
    discharge_options o;
    o.rtol = 1e-8;
    o.grid = {0, 50, 100, 150};  // s
    for (auto method : {solver::quadrature, solver::cvode_bdf, solver::dopri5, solver::automatic}) {
        o.method = method;
        const auto r = ds.solve(first_order, 0.5, o);
        std::printf("%-10s (%s) T = %.9g s, M(100 s) = %.6f kg (%s)\n", to_string(method), to_string(r.method),
                    r.discharge_time, r.mass[2], to_string(r.end));
    }
    o.method = solver::automatic;
    const auto r = ds.solve(inertial, 0.5, o);  // the full balance: second order in M
    std::printf("inertial   T = %.9g s by %s\n", r.discharge_time, to_string(r.method));
    return r.end == outcome::emptied ? 0 : 1;
}
