// `grandis predict` over the whole range of accepted input: every number it prints is
// finite, or the input is refused (exit 2, nothing on stdout, one line on stderr naming
// the flag and its valid range). Documented outcomes that are not numbers: a rate with
// no real solution is 0 with its *_flowing false; an exponent of such a rate is listed in
// "exponents_undefined"; the Hagen-closure rate of a scene it does not apply to (beta > 1)
// is absent with "Q_ini_hagen_closure_applicable": false. Plus the contract for the
// inputs that used to print nan/inf/null or name the wrong flag.
//
// Property test (seeded): each scene starts from a moderate one drawn log-uniformly over
// D_s 0.01-1 m, D_o/D_s 0.03-0.9, d 0.1-5 mm (with D_o - k d > 0), rho 500-1e4 kg/m^3,
// phi 0.3-0.74, M_p 0 (20 %) or 1e-3-1e3 kg, M0 1e-3-1e3 kg, g 1-30 m/s^2, k 0-3,
// beta 0.1-1, mu_o 0.05-1, alpha 0.5-10, gamma 0.1-5, tan(delta) 0.05-2, mu_wall 0.05-1,
// C 0.4-0.7, chi 0.1-1, rho_o/rho_b 0.2-1, 25 % Hagen closure; then 1 to 3 of its flags
// are drawn log-uniformly over their whole accepted range, [4.9e-324, 1.8e308] (phi up
// to 0.74, rho_o/rho_b up to 1; 10 % exactly 0 where 0 is accepted, 10 % exactly at an
// end of the range).
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <regex>
#include <string>
#include <vector>

#ifndef GRANDIS_PROPERTY_SCENES
#define GRANDIS_PROPERTY_SCENES 600
#endif

namespace {

using grandis_test::json_number;
using grandis_test::program_result;

program_result run(const std::string& args) { return grandis_test::run_program(GRANDIS_CLI, args); }

std::string number(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

// JSON null (the writer's non-finite number) or a printed nan/inf as a word of its own
// (labels such as "eq-q-asint-inf" are not numbers)
bool prints_non_number(const std::string& out) {
    static const std::regex non_number(R"((^|[\s:\[,])[-+]?(nan|inf|infinity|null)($|[\s,\]}]))", std::regex::icase);
    return std::regex_search(out, non_number);
}

// An input refused by the program's contract, naming `flag`.
void expect_refused(const std::string& args, const std::string& flag) {
    CAPTURE(args);
    const auto r = run(args);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(flag + " ") != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

// An input accepted: exit 0 and every printed number finite.
std::string expect_finite(const std::string& args) {
    CAPTURE(args);
    const auto r = run(args);
    CHECK(r.status == 0);
    CHECK(r.err.empty());
    CHECK_FALSE(prints_non_number(r.out));
    return r.out;
}

struct flag_range {
    const char* flag;
    double lo, hi;   // the accepted range (lo = 0: 0 itself accepted)
    bool zero_ok;
    bool walters_only;  // refused with --closure hagen (it overrides them)
};

}  // namespace

TEST_CASE("the inputs that printed nan/inf/null: refused by the flag given, or computed") {
    // rejected, naming the flag that was passed and a range "given the other parameters"
    expect_refused("predict --json --rho 1e-308", "--rho");
    expect_refused("predict --json --packing-fraction 1e-308", "--packing-fraction");
    expect_refused("predict --json --beta 1e308", "--beta");
    expect_refused("predict --json --C 1e308", "--C");
    expect_refused("predict --json --chi 1e308", "--chi");
    expect_refused("predict --json --mu-wall 1e-308", "--mu-wall");
    expect_refused("predict --json --closure hagen --mu-o 1e-320", "--mu-o");
    expect_refused("predict --json --tan-delta 1e-308", "--tan-delta");
    expect_refused("predict --json --g 1e308", "--g");
    const auto r = run("predict --json --rho 1e-308");
    CHECK(r.err.find("at least") != std::string::npos);
    CHECK(r.err.find("given the other parameters") != std::string::npos);
    // not the flag derived from it
    CHECK(run("predict --tan-delta 1e308").err.find("--mu-wall") == std::string::npos);
    CHECK(run("predict --g 1e308").err.find("--Mp") == std::string::npos);
}

TEST_CASE("predict and discharge take one range of --mu-wall, the library's [0, inf): a frictionless wall has no Q_ini") {
    const std::string out = expect_finite("predict --json --mu-wall 0");
    CHECK(out.find("\"Q_ini_tall_column_limit\": false") != std::string::npos);
    CHECK(out.find("\"Q_ini\": ") == std::string::npos);
    CHECK(out.find("\"exponents_undefined\": [\"Q_ini_vs_Mp\", \"Q_ini_vs_Ds\", \"Q_ini_vs_De\"]") != std::string::npos);
    CHECK(json_number(out, "tan_phi") == 0);
    CHECK(json_number(out, "B") == 0);
    CHECK(expect_finite("predict --json").find("\"Q_ini_tall_column_limit\": true") != std::string::npos);
    const auto table = run("predict --mu-wall 0");
    CHECK(table.status == 0);
    CHECK(table.out.find("no tall-column limit") != std::string::npos);
    const auto d = run("discharge --json --mu-wall 0");
    CHECK(d.status == 0);
    expect_refused("predict --json --mu-wall -1", "--mu-wall");
    expect_refused("discharge --json --mu-wall -1", "--mu-wall");
    CHECK(run("predict --mu-wall -1").err.find("[0, inf)") != std::string::npos);
}

TEST_CASE("an orifice wider than the silo names the silo where no orifice would fit it (D_s below k d)") {
    expect_refused("predict --json --Ds 1e-320", "--Ds");
    CHECK(run("predict --Ds 1e-320").err.find("the silo must be wider than the orifice") != std::string::npos);
    expect_refused("predict --json --Do 0.05", "--Do");  // an orifice fits (k d, D_s): the orifice is named
    expect_refused("predict --json --d 1", "--d");       // k d beyond D_s: the grains
    expect_refused("predict --json --k 100", "--k");
}

TEST_CASE("tall columns (M0 up to 1e308 kg) are arrested with the saturated stresses; tan(delta) = 1e308 is B = 2/tan(phi)") {
    for (const char* m0 : {"1e153", "1e200", "1e308"}) {
        const std::string out = expect_finite(std::string("predict --json --M0 ") + m0);
        // the column mean saturates at (B/tan phi) g rho_b D_s/(4B) = g rho_b D_s/(4 tan phi), Eq. (eq-asint-inf)
        const double tan_phi = json_number(out, "tan_phi");
        CHECK(json_number(out, "sigma_rr_mean") == rel(9.81 * 1500 * 0.03 / (4 * tan_phi)).epsilon(1e-12));
        CHECK(json_number(out, "sigma_zz_base") == rel(9.81 * 1500 * 0.03 / (4 * json_number(out, "B"))).epsilon(1e-12));
        // mu_o = 0.2 > tan(phi) = 0.1999: the wall holds a tall column (Eq. diff has no real rate)
        CHECK(out.find("\"Q_quasi_static_flowing\": false") != std::string::npos);
        CHECK(json_number(out, "Q_quasi_static") == 0);
        CHECK(out.find("\"Q_ini_flowing\": false") != std::string::npos);
    }
    const std::string out = expect_finite("predict --json --tan-delta 1e308");
    CHECK(json_number(out, "tan_phi") == 0.5);  // sin(delta) = 1 > mu_wall
    CHECK(json_number(out, "B") == rel(4.0).epsilon(1e-12));
}

TEST_CASE("the Hagen closure needs beta <= 1: predict and discharge name --beta, not the derived --gamma") {
    expect_refused("predict --closure hagen --beta 2", "--beta");
    expect_refused("discharge --closure hagen --beta 2", "--beta");
    CHECK(run("discharge --closure hagen --beta 2").err.find("--gamma") == std::string::npos);
    // with the Walters closure beta = 2 is accepted; the Hagen-closure row is absent, not -5
    const std::string out = expect_finite("predict --json --beta 2");
    CHECK(out.find("\"Q_ini_hagen_closure_applicable\": false") != std::string::npos);
    CHECK(out.find("\"Q_ini_hagen_closure\":") == std::string::npos);
    CHECK(out.find("\"gamma\": 1.5") != std::string::npos);
    const auto text = run("predict --beta 2");
    CHECK(text.status == 0);
    CHECK_FALSE(prints_non_number(text.out));
}

TEST_CASE("a flag's missing value is an error naming it, not the next flag taken as a value") {
    namespace fs = std::filesystem;
    fs::remove("--json");
    expect_refused("discharge --csv --json", "--csv");
    CHECK_FALSE(fs::exists("--json"));
    expect_refused("predict --M0 --json", "--M0");
    expect_refused("predict --closure --json", "--closure");
    // a negative number is still a value (and then out of range)
    expect_refused("predict --Mp -2", "--Mp");
}

TEST_CASE("property: random extreme accepted input gives finite output or a refusal naming a given flag") {
    const double tiny = std::numeric_limits<double>::denorm_min(), huge = std::numeric_limits<double>::max();
    const std::vector<flag_range> flags = {
        {"Ds", tiny, huge, false, false},           {"Do", tiny, huge, false, false},
        {"d", tiny, huge, false, false},            {"rho", tiny, huge, false, false},
        {"packing-fraction", tiny, 0.74, false, false}, {"Mp", tiny, huge, true, false},
        {"M0", tiny, huge, false, false},           {"g", tiny, huge, false, false},
        {"k", tiny, huge, true, false},             {"beta", tiny, huge, true, false},
        {"mu-o", tiny, huge, true, false},          {"alpha", tiny, huge, true, true},
        {"gamma", tiny, huge, true, true},          {"tan-delta", tiny, huge, false, true},
        {"mu-wall", tiny, huge, true, true},        {"C", tiny, huge, false, false},
        {"chi", tiny, huge, false, false},          {"outlet-density-ratio", tiny, 1.0, false, false},
    };
    std::mt19937_64 rng(20261214);
    std::uniform_real_distribution<double> u(0, 1);
    auto log_uniform = [&](double lo, double hi) { return std::exp(std::log(lo) + u(rng) * (std::log(hi) - std::log(lo))); };
    int accepted = 0, accepted_extreme = 0, refused = 0;
    const int n = GRANDIS_PROPERTY_SCENES;
    for (int i = 0; i < n; ++i) {
        const bool hagen = u(rng) < 0.25;
        std::vector<std::pair<std::string, double>> v;
        const double ds = log_uniform(0.01, 1), d_o = ds * log_uniform(0.03, 0.9), k = 3 * u(rng);
        const double d = std::min(log_uniform(1e-4, 5e-3), 0.5 * d_o / std::max(k, 1e-3));
        v = {{"Ds", ds}, {"Do", d_o}, {"d", d}, {"rho", log_uniform(500, 1e4)}, {"packing-fraction", 0.3 + 0.44 * u(rng)},
             {"Mp", u(rng) < 0.2 ? 0.0 : log_uniform(1e-3, 1e3)}, {"M0", log_uniform(1e-3, 1e3)}, {"g", log_uniform(1, 30)},
             {"k", k}, {"beta", log_uniform(0.1, 1)}, {"mu-o", log_uniform(0.05, 1)}, {"alpha", log_uniform(0.5, 10)},
             {"gamma", log_uniform(0.1, 5)}, {"tan-delta", log_uniform(0.05, 2)}, {"mu-wall", log_uniform(0.05, 1)},
             {"C", log_uniform(0.4, 0.7)}, {"chi", log_uniform(0.1, 1)}, {"outlet-density-ratio", log_uniform(0.2, 1)}};
        std::vector<std::string> extreme;
        bool far = false;  // a value beyond 1e+-100
        const int n_extreme = 1 + static_cast<int>(3 * u(rng));
        for (int e = 0; e < n_extreme; ++e) {
            const auto& f = flags[static_cast<std::size_t>(u(rng) * static_cast<double>(flags.size())) % flags.size()];
            if (hagen && f.walters_only) continue;
            const double r = u(rng);
            double x = r < 0.05 ? f.lo : r < 0.1 ? f.hi : log_uniform(f.lo, f.hi);
            if (f.zero_ok && u(rng) < 0.1) x = 0;
            for (auto& [name, value] : v)
                if (name == f.flag) value = x;
            extreme.push_back(std::string("--") + f.flag);
            far = far || (x != 0 && (x < 1e-100 || x > 1e100));
        }
        std::string args = "predict --json";
        if (hagen) args += " --closure hagen";
        for (const auto& [name, value] : v) {
            const bool overridden = hagen && (name == "alpha" || name == "gamma" || name == "tan-delta" || name == "mu-wall");
            if (!overridden) args += " --" + name + " " + number(value);
        }
        CAPTURE(args);
        const auto r = run(args);
        if (r.status == 0) {
            ++accepted;
            if (far) ++accepted_extreme;
            CHECK(r.err.empty());
            CHECK_FALSE(prints_non_number(r.out));
            continue;
        }
        ++refused;
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        // it names one of the flags drawn at an extreme, or the geometry rule D_o - k d > 0 < D_s - D_o
        // that an extreme D_s, D_o, d or k breaks through another flag
        bool named = false;
        for (const auto& f : extreme) named = named || r.err.find(f + " ") != std::string::npos;
        const bool geometry = r.err.find("orifice") != std::string::npos;
        CHECK_MESSAGE((named || geometry), r.err);
    }
    MESSAGE(accepted << " of " << n << " scenes accepted (" << accepted_extreme << " with a value beyond 1e+-100), " << refused
                     << " refused");
    CHECK(accepted > n / 4);
    CHECK(accepted_extreme > n / 50);
    CHECK(refused > n / 10);
}
