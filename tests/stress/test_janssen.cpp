#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>

#include <boost/math/quadrature/tanh_sinh.hpp>

#include <grandis/stress/janssen.hpp>

namespace st = grandis::stress;

TEST_CASE("Janssen: hydrostatic near the surface, saturation at depth, ODE satisfied") {
    st::janssen_parameters<double> p{1500, 0.03, 0.5, 0.4, 9.81, 0.0};
    const double lambda = st::janssen_length(p);
    // lambda is the e-folding depth of the approach to saturation (its value follows from
    // the slice balance checked below, whose coefficient is 4 K mu_w / D_s)
    CHECK(1 - st::janssen_vertical_stress(p, lambda) / st::janssen_saturation_stress(p) == rel(std::exp(-1.0)).epsilon(1e-14));
    // near the surface: rho_b g h (1 - x/2), x = 4 K mu_w h / D_s
    CHECK(st::janssen_vertical_stress(p, 1e-9) == rel(1500 * 9.81 * 1e-9 * (1 - 2 * 0.5 * 0.4 * 1e-9 / 0.03)).epsilon(1e-15));
    CHECK(st::janssen_vertical_stress(p, 40 * lambda) == rel(st::janssen_saturation_stress(p)).epsilon(1e-15));
    // d sigma/dh = rho_b g - 4 K mu_w sigma / D_s (Janssen's slice balance), by central differences
    for (double h : {0.01, 0.05, 0.2}) {
        const double eps = 1e-6;
        const double ds = (st::janssen_vertical_stress(p, h + eps) - st::janssen_vertical_stress(p, h - eps)) / (2 * eps);
        CHECK(ds == rel(1500 * 9.81 - 4 * 0.5 * 0.4 * st::janssen_vertical_stress(p, h) / 0.03).epsilon(1e-7));
    }
    const double h95 = st::janssen_depth_for_fraction(p, 0.95);
    CHECK(st::janssen_vertical_stress(p, h95) == rel(0.95 * st::janssen_saturation_stress(p)).epsilon(1e-14));
    // a surcharge decays over the same length
    st::janssen_parameters<double> q = p;
    q.surcharge = 1e4;
    CHECK(st::janssen_vertical_stress(q, lambda) - st::janssen_vertical_stress(p, lambda) == rel(1e4 / M_E).epsilon(1e-13));
}
