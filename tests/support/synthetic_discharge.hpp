#pragma once
// A discharge with a known Q(M): dM/dt = -Q(M) integrated by RK4, for the tests of the
// programs that measure Q(M) from a log (grandis fit, grandis report).

#include <algorithm>
#include <vector>

namespace grandis_test {

/// Samples of M(t).
struct sampled_discharge {
    std::vector<double> t, M;  ///< s, kg
};

/// dM/dt = -Q(M) from M0 by RK4 (1e-4 s steps), sampled every 10 ms until t_end or
/// until M falls below mass_end (the last sample is the first one below).
template <class Law>
sampled_discharge integrate_discharge(const Law& law, double m0, double t_end, double mass_end = 0) {
    sampled_discharge s;
    double M = m0;
    const double h = 1e-4;
    const int per_sample = 100;
    for (int step = 0; step * h <= t_end + 1e-12; ++step) {
        if (step % per_sample == 0) {
            s.t.push_back(step * h);
            s.M.push_back(M);
            if (M < mass_end) break;
        }
        auto f = [&](double x) { return x > 0 ? -law(x) : 0.0; };
        const double k1 = f(M), k2 = f(M + 0.5 * h * k1), k3 = f(M + 0.5 * h * k2), k4 = f(M + h * k3);
        M = std::max(0.0, M + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4));
    }
    return s;
}

}  // namespace grandis_test
