// A dissipation term grandis does not ship, plugged into the balance of Eq. (diff):
// friction in a shear band on the base, a head loss k sigma^0_zz (k in m/Pa).
#include <cstdio>
#include <string_view>

#include <grandis/energy/balance.hpp>

template <class T>
struct base_friction {
    static constexpr std::string_view name = "base_friction";
    T head_per_stress;  // k (m/Pa)
    // the term's head (m) as a function of M, with its slope and curvature: -k sigma^0_zz(M)
    grandis::mass_jet<T> head(const grandis::column_point<T>& c) const { return T(-head_per_stress) * c.base_sigma_zz(); }
};

int main() {
    grandis::scene<double> s;   // the paper's silo: D_s = 30 mm, D_o = 6 mm, M_p = 6 kg
    const auto paper = grandis::energy::make_quasi_static_balance(s);
    const auto extended = paper.plus(base_friction<double>{1e-7});
    for (double mass : {0.5, 0.1, 0.0})
        std::printf("M = %.2f kg: Q = %.4g kg/s (paper), %.4g kg/s (with base friction)\n", mass,
                    paper.flow_rate(mass), extended.flow_rate(mass));
    // the power of each term at a state (W), in the order of the terms
    const auto powers = extended.powers({0.3, -paper.flow_rate(0.3), 0.0});
    const auto names = decltype(extended)::names();
    for (std::size_t i = 0; i < powers.size(); ++i) std::printf("  %-22s %+.4e W\n", names[i].data(), powers[i]);
    return extended.flow_rate(0.3) < paper.flow_rate(0.3) ? 0 : 1;  // the extra loss slows the flow
}
