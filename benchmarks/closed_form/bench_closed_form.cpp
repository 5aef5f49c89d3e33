// Cost of the closed forms, per evaluation, in one run (ratios are what to compare).
// Usage: bench_closed_form [--calls N]
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <boost/multiprecision/cpp_bin_float.hpp>

#include <grandis/grandis.hpp>

#include "program_support.hpp"

using namespace grandis;

namespace {

volatile double sink = 0;

template <class F>
double ns_per_call(long n, F&& f) {
    // best of 5 repetitions: the machine is shared, the minimum is the least disturbed
    double best = 1e300;
    for (int rep = 0; rep < 5; ++rep) {
        const auto t0 = std::chrono::steady_clock::now();
        double acc = 0;
        for (long i = 0; i < n; ++i) acc += f(i);
        const auto t1 = std::chrono::steady_clock::now();
        sink = sink + acc;
        best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(n));
    }
    return best;
}

}  // namespace

// The program, run by main() under the parser's error contract (exit 2 naming the flag).
static int run(int argc, char** argv) {
    int n = 2000000;
    cli::options opts("bench_closed_form",
                      "Cost of the closed forms per evaluation (best of 5 repetitions), printed on stdout; writes no file.");
    opts.add("calls", n, "count", "evaluations per repetition of the cheapest forms, >= 1000");
    if (!opts.parse(argc, argv)) return 0;
    if (n < 1000) throw cli::usage_error("flag --calls: " + std::to_string(n) + " is below 1000");
    scene<double> s;
    const flow::quasi_static_model<double> model(s);
    const double m_max = 0.5;
    auto mass = [&](long i) { return m_max * static_cast<double>(i % 1000) / 1000.0; };

    const double t_rate = ns_per_call(n, [&](long i) { return model.rate(mass(i)).flow_rate; });
    const double t_model = ns_per_call(n / 10, [&](long i) {
        scene<double> si = s;
        si.piston_mass = 1 + static_cast<double>(i % 100);
        return flow::quasi_static_model<double>(si).prefactor();
    });
    const double t_mean = ns_per_call(n, [&](long i) { return stress::mean_sigma_rr(model.walters(), mass(i) / model.mass_per_height()); });
    const double t_b = ns_per_call(n, [&](long i) { return stress::walters_B(0.204, 0.2 * static_cast<double>(i % 1000) / 1000.0); });
    const double t_end = ns_per_call(n, [&](long i) {
        scene<double> si = s;
        si.piston_mass = 1 + static_cast<double>(i % 100);
        return flow::final_rate(si).flow_rate;
    });
    const double t_exp = ns_per_call(n / 100, [&](long i) {
        scene<double> si = s;
        si.piston_mass = 1 + static_cast<double>(i % 100);
        return analysis::scaling_exponent(si, analysis::scene_parameter::orifice_diameter,
                                          [](const auto& sc) { return flow::final_rate(sc).flow_rate; });
    });
    using mp50 = boost::multiprecision::cpp_bin_float_50;
    const flow::quasi_static_model<mp50> model50(s.cast<mp50>());
    const double t_rate50 = ns_per_call(n / 1000, [&](long i) { return static_cast<double>(model50.rate(mp50(mass(i))).flow_rate); });

    std::printf("closed forms, ns per evaluation (best of 5, %d calls)\n", n);
    std::printf("  %-52s %10.1f\n", "Q(M), Eq. (diff), quasi_static_model::rate", t_rate);
    std::printf("  %-52s %10.1f\n", "quasi_static_model construction", t_model);
    std::printf("  %-52s %10.1f\n", "<sigma_rr>(z), Eq. (eq-walters3)", t_mean);
    std::printf("  %-52s %10.1f\n", "B, Eq. (eq-B)", t_b);
    std::printf("  %-52s %10.1f\n", "Q_end, Eq. (eq-q-inf), from a scene", t_end);
    std::printf("  %-52s %10.1f\n", "d ln Q_end / d ln D_o by autodiff", t_exp);
    std::printf("  %-52s %10.1f\n", "Q(M) in 50-digit multiprecision", t_rate50);
    std::printf("ratio multiprecision / double for Q(M): %.0f\n", t_rate50 / t_rate);
    return 0;
}

int main(int argc, char** argv) {
    return cli::guarded("bench_closed_form", [&] { return run(argc, argv); });
}
