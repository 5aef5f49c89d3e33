// Work-precision diagram of grandis::dynamics: for each model, solver and tolerance, the
// error of the discharge time and of M(t) on a 50-point grid against a reference, and
// the time per solve (best of 5 repetitions of a batch lasting >= 20 ms, solver re-used).
// Then the throughput of a quasi-static sweep over a grid of (Ds, Do, Mp) on 1 and 2
// threads. Writes work_precision.csv and sweep_throughput.csv (header line first, a unit
// in every column name) into --out; docs/figures/work_precision.gp renders them.
//
//   bench_dynamics_work_precision [--out DIR]     (default: the current directory)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <grandis/dynamics/discharge.hpp>

#include "program_support.hpp"

using namespace grandis;
using namespace grandis::dynamics;

namespace {

struct reference {
    double time;
    std::vector<double> grid, mass;
};

struct case_ {
    std::string name;
    scene<double> s;
    double m0;
    model m;
    start from;
};

scene<double> make_scene(double ds, double d0, double mp) {
    scene<double> s;
    s.silo.silo_diameter = ds;
    s.silo.orifice_diameter = d0;
    s.piston_mass = mp;
    return s;
}

reference make_reference(const case_& c) {
    reference ref;
    if (c.m != model::inertial) {
        quadrature_solver<long double> q;
        const auto r = q.solve(c.s.cast<long double>(), c.m0, c.m == model::orifice_plate, 1e-9L);
        ref.time = static_cast<double>(r.discharge_time);
        for (int i = 0; i < 50; ++i) ref.grid.push_back(ref.time * i / 50.0);
        std::vector<long double> g(ref.grid.begin(), ref.grid.end());
        for (auto m : q.mass_on_grid(g, r.discharge_time)) ref.mass.push_back(static_cast<double>(m));
    } else {
        // A tight dopri5 run (explicit, independent of CVODE) for the inertial model.
        discharge_solver ds;
        discharge_options o;
        o.chosen = model::inertial;
        o.from = c.from;
        o.method = solver::dopri5;
        o.rtol = 1e-13;
        const auto r0 = ds.solve(c.s, c.m0, o);
        ref.time = r0.discharge_time;
        for (int i = 0; i < 50; ++i) ref.grid.push_back(ref.time * i / 50.0);
        o.grid = ref.grid;
        ref.mass = ds.solve(c.s, c.m0, o).mass;
    }
    return ref;
}

template <class F>
double seconds_per_call(F&& f) {
    using clock = std::chrono::steady_clock;
    long n = 1;
    for (;;) {  // batch size: >= 20 ms
        const auto t0 = clock::now();
        for (long i = 0; i < n; ++i) f();
        const double dt = std::chrono::duration<double>(clock::now() - t0).count();
        if (dt >= 0.02) break;
        n *= 2;
    }
    double best = 1e300;
    for (int rep = 0; rep < 5; ++rep) {
        const auto t0 = clock::now();
        for (long i = 0; i < n; ++i) f();
        best = std::min(best, std::chrono::duration<double>(clock::now() - t0).count() / static_cast<double>(n));
    }
    return best;
}

volatile double sink = 0;

} // namespace

// The program, run by main() under the parser's error contract (exit 2 naming the flag).
static int run(int argc, char** argv) {
    std::string out = ".";
    cli::options opts("bench_dynamics_work_precision",
                      "Work-precision diagram of grandis::dynamics (error against time per solve, each model and\n"
                      "solver over rtol 1e-3..1e-12) and the throughput of a quasi-static sweep on 1 and 2 threads.\n"
                      "Writes work_precision.csv and sweep_throughput.csv into --out; takes minutes.");
    opts.add("out", out, "DIR", "folder for the CSV files (created if missing)");
    bool sweep_only = false;
    opts.add_switch("sweep-only", sweep_only, "only the sweep throughput (quadrature and CVODE, 1 and 2 threads; seconds)");
    if (!opts.parse(argc, argv)) return 0;
    const std::string dir = cli::prepare_output_folder(out).string();
    std::vector<case_> cases = {
        {"quasi-static free (Ds=30mm Do=6mm Mp=0 M0=1kg)", make_scene(0.03, 0.006, 0), 1.0, model::quasi_static, start::rest},
        {"quasi-static forced (Ds=30mm Do=6mm Mp=6kg M0=1kg)", make_scene(0.03, 0.006, 6), 1.0, model::quasi_static, start::rest},
        {"inertial forced (Ds=30mm Do=6mm Mp=6kg M0=1kg, rest)", make_scene(0.03, 0.006, 6), 1.0, model::inertial, start::rest},
        {"inertial free (Ds=30mm Do=6mm Mp=0 M0=0.2kg, rest)", make_scene(0.03, 0.006, 0), 0.2, model::inertial, start::rest},
    };
    if (!sweep_only) {
    std::ofstream csv(dir + "/work_precision.csv");
    csv << "case_index,solver,rtol_relative,solve_time_only_us,solve_with_grid_us,error_time_relative,"
           "error_mass_over_M0,rhs_evaluations_count\n";
    std::printf("%-55s %-12s %8s %10s %10s %10s %10s %9s\n", "case", "solver", "rtol", "us(time)", "us(grid)", "err_t", "err_M",
                "rhs");
    for (std::size_t ci = 0; ci < cases.size(); ++ci) {
        const auto& c = cases[ci];
        const auto ref = make_reference(c);
        std::vector<solver> solvers = {solver::cvode_bdf, solver::cvode_adams, solver::dopri5, solver::rk4};
        if (c.m != model::inertial) solvers.insert(solvers.begin(), solver::quadrature);
        solvers.push_back(solver::automatic);  // the default: its own curve ("auto"), whatever it picks
        for (auto method : solvers) {
            for (double rtol : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12}) {
                if (method == solver::rk4 && rtol < 1e-10) continue;
                if (method == solver::dopri5 && c.m == model::inertial && c.s.piston_mass == 0 && rtol < 1e-6) continue;
                if (method == solver::cvode_adams && c.m == model::inertial && c.s.piston_mass == 0 && rtol < 1e-8) continue;
                discharge_solver ds;
                discharge_options o;
                o.chosen = c.m;
                o.from = c.from;
                o.method = method;
                o.rtol = rtol;
                discharge_result r;
                try {
                    o.grid = ref.grid;
                    r = ds.solve(c.s, c.m0, o);
                } catch (const std::exception& e) {
                    std::printf("%-55s %-12s %8.0e failed: %s\n", c.name.c_str(), to_string(method), rtol, e.what());
                    continue;
                }
                double em = 0;
                for (std::size_t i = 0; i < ref.mass.size(); ++i) em = std::max(em, std::abs(r.mass[i] - ref.mass[i]) / c.m0);
                const double et = std::abs(r.discharge_time / ref.time - 1);
                const double us_grid = 1e6 * seconds_per_call([&] { sink = ds.solve(c.s, c.m0, o).discharge_time; });
                auto o_time = o;
                o_time.grid.clear();
                const double us_time = 1e6 * seconds_per_call([&] { sink = ds.solve(c.s, c.m0, o_time).discharge_time; });
                std::printf("%-55s %-12s %8.0e %10.2f %10.2f %10.2e %10.2e %9ld\n", c.name.c_str(), to_string(method), rtol,
                            us_time, us_grid, et, em, r.rhs_evaluations);
                csv << ci << "," << to_string(method) << "," << rtol << "," << us_time << "," << us_grid << ","
                    << std::max(et, 1e-17) << "," << std::max(em, 1e-17) << "," << r.rhs_evaluations << "\n";
            }
        }
        if (ci + 1 < cases.size()) csv << "\n\n";  // gnuplot index separator (csv readers skip blank lines)
    }
    // The bare quadrature (no driver): the time only.
    {
        quadrature_solver<double> q;
        const auto s = make_scene(0.03, 0.006, 6);
        const double us = 1e6 * seconds_per_call([&] { sink = q.solve(s, 1.0, false).discharge_time; });
        quadrature_solver<long double> ql;
        const double ref = static_cast<double>(ql.solve(s.cast<long double>(), 1.0L, false, 1e-9L).discharge_time);
        std::printf("bare quadrature_solver<double>::solve (forced): %.2f us, relative error %.2e\n", us,
                    std::abs(q.solve(s, 1.0, false).discharge_time / ref - 1));
        const auto f = make_scene(0.03, 0.006, 0);
        const double usf = 1e6 * seconds_per_call([&] { sink = q.solve(f, 1.0, false).discharge_time; });
        const double reff = static_cast<double>(ql.solve(f.cast<long double>(), 1.0L, false, 1e-9L).discharge_time);
        std::printf("bare quadrature_solver<double>::solve (free):   %.2f us, relative error %.2e\n", usf,
                    std::abs(q.solve(f, 1.0, false).discharge_time / reff - 1));
    }
    }  // !sweep_only
    // Sweep throughput: 10 x 10 x 10 scenes of (Ds, Do, Mp), quasi-static discharge time.
    std::vector<scene<double>> sweep;
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j)
            for (int k = 0; k < 10; ++k)
                sweep.push_back(make_scene(0.02 + 0.004 * i, 0.004 + 0.0006 * j, 2.0 * k));
    std::ofstream tcsv(dir + "/sweep_throughput.csv");
    tcsv << "solver,threads_count,scenes_per_s\n";
    for (auto method : {solver::quadrature, solver::cvode_bdf}) {
        for (unsigned threads : {1u, 2u}) {
            const int rounds = method == solver::quadrature ? 20 : 3;
            auto work = [&](unsigned id) {
                discharge_solver ds;
                discharge_options o;
                o.method = method;
                o.rtol = method == solver::quadrature ? 1e-12 : 1e-8;
                double acc = 0;
                for (int r = 0; r < rounds; ++r)
                    for (std::size_t n = id; n < sweep.size(); n += threads) acc += ds.solve(sweep[n], 1.0, o).discharge_time;
                sink = acc;
            };
            const auto t0 = std::chrono::steady_clock::now();
            std::vector<std::thread> pool;
            for (unsigned id = 0; id < threads; ++id) pool.emplace_back(work, id);
            for (auto& t : pool) t.join();
            const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double rate = rounds * static_cast<double>(sweep.size()) / dt;
            std::printf("sweep %-11s %u thread(s): %.3g scenes/s (%.3g per thread)\n", to_string(method), threads, rate,
                        rate / threads);
            tcsv << to_string(method) << "," << threads << "," << rate << "\n";
        }
    }
    return 0;
}

int main(int argc, char** argv) {
    return cli::guarded("bench_dynamics_work_precision", [&] { return run(argc, argv); });
}
