// Local scaling exponents by autodiff: the exact exponents of the closed forms.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>

#include <grandis/analysis/scaling_exponents.hpp>
#include <grandis/flow/asymptotic.hpp>
#include <grandis/flow/beverloo.hpp>
#include <grandis/flow/quasi_static.hpp>

namespace an = grandis::analysis;
namespace fl = grandis::flow;
using sp = an::scene_parameter;

TEST_CASE("reduced Q_end: 1/2 in P and rho_b, -1/2 in D_s at fixed P, 5/2 in D_e") {
    auto law = [](const auto& s) { return fl::final_rate_reduced(s); };
    for (double ds : {0.02, 0.03, 0.08}) {
        grandis::scene<double> s;
        s.silo.silo_diameter = ds;
        CHECK(an::scaling_exponent(s, sp::piston_pressure, law) == rel(0.5).epsilon(1e-14));
        CHECK(an::scaling_exponent(s, sp::bulk_density, law) == rel(0.5).epsilon(1e-14));
        CHECK(an::scaling_exponent(s, sp::silo_diameter_at_fixed_pressure, law) == rel(-0.5).epsilon(1e-14));
        CHECK(an::scaling_exponent(s, sp::effective_orifice_diameter, law) == rel(2.5).epsilon(1e-14));
        // at fixed piston mass, P ~ D_s^-2 adds -1
        CHECK(an::scaling_exponent(s, sp::silo_diameter, law) == rel(-1.5).epsilon(1e-14));
    }
    // the explicit-argument form through log_derivative
    const double e = an::log_derivative([](const auto& p) { return fl::final_rate_reduced<std::decay_t<decltype(p)>>(1500.0, p, 0.00428, 0.03, 0.7); }, 8e4);
    CHECK(e == rel(0.5).epsilon(1e-14));
}

TEST_CASE("Beverloo: 5/2 in D_o - k d, 1 in rho") {
    auto law = [](const auto& s) { return fl::beverloo_rate(s); };
    grandis::scene<double> s;
    CHECK(an::scaling_exponent(s, sp::effective_orifice_diameter, law) == rel(2.5).epsilon(1e-14));
    CHECK(an::scaling_exponent(s, sp::material_density, law) == rel(1.0).epsilon(1e-14));
    // with respect to D_o itself: 5/2 D_o/(D_o - k d)
    CHECK(an::scaling_exponent(s, sp::orifice_diameter, law) == rel(2.5 * 0.006 / 0.00428).epsilon(1e-13));
    // and with respect to d: -5/2 k d/(D_o - k d)
    CHECK(an::scaling_exponent(s, sp::grain_diameter, law) == rel(-2.5 * 0.00172 / 0.00428).epsilon(1e-13));
}

TEST_CASE("Q_ini does not depend on M_p or D_s under the Hagen relations") {
    for (double mp : {0.5, 6.0, 60.0}) {
        grandis::scene<double> s;
        s.piston_mass = mp;
        auto law = [](const auto& sc) {
            using S = std::decay_t<decltype(sc.piston_mass)>;
            return fl::initial_rate(sc, S(0.3), fl::hagen_closure(S(0.2), S(0.7))).flow_rate;
        };
        CHECK(std::abs(an::scaling_exponent(s, sp::piston_mass, law)) < 1e-11);
        CHECK(std::abs(an::scaling_exponent(s, sp::silo_diameter, law)) < 1e-11);
        CHECK(an::scaling_exponent(s, sp::effective_orifice_diameter, law) == rel(2.5).epsilon(1e-12));
        CHECK(an::scaling_exponent(s, sp::material_density, law) == rel(1.0).epsilon(1e-12));
    }
}

TEST_CASE("autodiff exponents agree with a central difference of the same law") {
    grandis::scene<double> s;
    auto law = [](const auto& sc) {
        using S = std::decay_t<decltype(sc.piston_mass)>;
        return fl::quasi_static_model<S>(sc).rate(S(0.2)).flow_rate;
    };
    const double ad = an::scaling_exponent(s, sp::piston_mass, law);
    const double h = 1e-5;
    grandis::scene<double> up = s, dn = s;
    up.piston_mass *= std::exp(h);
    dn.piston_mass *= std::exp(-h);
    const double fd = (std::log(law(up)) - std::log(law(dn))) / (2 * h);
    CHECK(ad == rel(fd).epsilon(1e-7));
}

TEST_CASE("an exponent of a vanishing law is refused, not NaN") {
    grandis::scene<double> s;
    s.piston_mass = 0;
    auto law = [](const auto& sc) { return fl::final_rate(sc).flow_rate; };
    CHECK_THROWS_AS(an::scaling_exponent(s, sp::silo_diameter, law), grandis::model_breakdown);
}
