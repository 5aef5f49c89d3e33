// The report's aggregation (study/report.hpp) on a synthetic study whose points follow
// known laws (dM/dt = -Q(M), the paper's exponential Q(M), Q_end = chi sqrt(rho_b P) D_e^3 / D_s:
// an exact power law in P with exponent 1/2, plus a little white noise on M): the
// exponent of Fig. 3 is the least-squares slope of ln Q_end on ln P over the same points,
// computed here anew, and near 1/2; a scene's replicate intervals are Student's over its
// seeds, computed here anew; Q_free is the mean of the free discharges' mean rates; a
// study against itself as its twin has ratios 1 and exponent differences 0; bad input is
// a report_error naming its setting.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/flow/empirical.hpp>
#include <grandis/study/report.hpp>

#include "synthetic_discharge.hpp"

namespace {

namespace fs = std::filesystem;
using namespace grandis;

constexpr double ds = 0.012, d_o = 0.006, d = 0.001, k_beverloo = 1.72, g = 9.81, phi = 0.6, chi_true = 0.3;
constexpr double free_rate = 3.5e-3, decay_mass = 2e-3, height = 0.054;

// One point as grandis study writes it (study::write_point), with the fields the report reads.
void write_point(const fs::path& dir, const std::string& geometry, double pressure, int seed, double chi, double q_ini,
                 std::mt19937_64& rng) {
    const double rho = 2500, area = M_PI * ds * ds / 4, rho_b = phi * rho;
    const double m0 = height * rho_b * area, mp = pressure * area / g, de = d_o - k_beverloo * d;
    const double q_end = pressure > 0 ? chi * std::sqrt(rho_b * pressure) * de * de * de / ds : q_ini;
    const flow::exponential_rate<double> law{q_ini, q_end, decay_mass};
    const auto s = grandis_test::integrate_discharge(law, m0, 30, 0.08 * m0);
    std::normal_distribution<double> noise(0, 2e-6);
    std::ostringstream csv;
    csv.precision(12);
    csv << "t_s,M_kg,discharged_mass_kg\n";
    for (std::size_t i = 0; i < s.t.size(); ++i) {
        const double M = s.M[i] + (i ? noise(rng) : 0.0);
        csv << s.t[i] << ',' << M << ',' << m0 - M << '\n';
    }
    const std::string text = csv.str();
    const std::string id = geometry + "_P" + std::to_string(static_cast<int>(pressure)) + "_s" + std::to_string(seed);
    study::json_object scene;
    scene.add("Ds_m", ds).add("Do_m", d_o).add("d_m", d).add("rho_kg_per_m3", rho).add("Mp_kg", mp).add("P_Pa", pressure)
        .add("seed", seed).add("mu", 0.5).add("mu_wall", 0.5).add("g_m_per_s2", g);
    study::json_object j;
    j.add("format", study::point_format).add("id", id).add("geometry", geometry).add("scene", scene)
        .add("outcome", pressure > 0 ? "piston_down" : "emptied").add("bulk_density_kg_per_m3", rho_b).add("wall_time_s", 60.0)
        .add("threads", 1).add("resumed", false).add("csv", id + ".csv").add("csv_fnv1a64", study::hex64(dem::fnv1a64(text.data(), text.size())));
    study::write_point(dir, id, text, j);
}

struct synthetic_study {
    fs::path dir = fs::temp_directory_path() / "grandis-test-study-report";
    synthetic_study() {
        fs::remove_all(dir);
        std::mt19937_64 rng(20261225);
        write_point(dir, "g12", 0, 1, chi_true, free_rate * 0.98, rng);
        write_point(dir, "g12", 0, 2, chi_true, free_rate * 1.02, rng);
        for (double P : {1e4, 2e4, 8e4}) write_point(dir, "g12", P, 1, chi_true, free_rate, rng);
        // three seeds at 40 kPa, their chi apart (the scatter between seeds)
        write_point(dir, "g12", 4e4, 1, chi_true * 0.97, free_rate, rng);
        write_point(dir, "g12", 4e4, 2, chi_true, free_rate, rng);
        write_point(dir, "g12", 4e4, 3, chi_true * 1.04, free_rate, rng);
    }
    ~synthetic_study() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

const study::exponent_row& row(const study::study_report& r, const std::string& figure_start, const std::string& quantity) {
    for (const auto& e : r.exponents)
        if (e.figure.rfind(figure_start, 0) == 0 && e.quantity == quantity) return e;
    FAIL("no exponent row " << figure_start << " / " << quantity);
    return r.exponents.front();
}

}  // namespace

TEST_CASE("the exponent of an exact power law, and the replicate intervals, against an independent computation") {
    synthetic_study study;
    const auto r = study::make_report(study.dir.string(), {});
    REQUIRE(r.points->size() == 8);
    CHECK(r.not_points.empty());
    CHECK(r.left_out.empty());

    // Q_free: the mean of the two free discharges' mean rates
    REQUIRE(r.free_reference.size() == 2);
    CHECK(r.q_free.value == rel((r.free_reference[0]->mean_rate.value + r.free_reference[1]->mean_rate.value) / 2).epsilon(1e-15));
    CHECK(r.q_free.value == rel(free_rate).epsilon(5e-3));

    // Fig. 3, P >= 10 kPa: ordinary least squares of ln Q_end on ln P over the fitted points
    std::vector<double> lx, ly;
    for (const auto& p : *r.points)
        if (p.pressure >= 1e4 && p.source == "exponential") {
            lx.push_back(std::log(p.pressure));
            ly.push_back(std::log(p.q_end.value));
        }
    REQUIRE(lx.size() == 6);
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < lx.size(); ++i) {
        mx += lx[i] / lx.size();
        my += ly[i] / ly.size();
    }
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < lx.size(); ++i) {
        sxy += (lx[i] - mx) * (ly[i] - my);
        sxx += (lx[i] - mx) * (lx[i] - mx);
    }
    const auto& e = row(r, "Fig. 3", "Q_end vs P");
    REQUIRE(e.fit.estimates);
    CHECK(e.points == 6);
    CHECK(e.fit.estimates->exponent.value == rel(sxy / sxx).epsilon(1e-9));
    CHECK(e.fit.estimates->exponent.lower <= 0.5);
    CHECK(0.5 <= e.fit.estimates->exponent.upper);
    CHECK(std::abs(e.fit.estimates->exponent.value - 0.5) < 0.03);
    CHECK(e.paper_dem == 0.5);

    // the scene at 40 kPa: mean +- t_{0.975, 2} s / sqrt(3) over its three seeds
    const study::scene_group* at40 = nullptr;
    for (const auto& s : r.scenes)
        if (s.geometry == "g12" && s.pressure == 4e4) at40 = &s;
    REQUIRE(at40);
    REQUIRE(at40->seeds.size() == 3);
    CHECK(at40->fitted == 3);
    double mean = 0, ss = 0;
    for (const auto* p : at40->seeds) mean += p->q_end.value / 3;
    for (const auto* p : at40->seeds) ss += (p->q_end.value - mean) * (p->q_end.value - mean);
    const double sd = std::sqrt(ss / 2), t2 = 4.302652729911275;
    CHECK(at40->q_end.mean == rel(mean).epsilon(1e-14));
    CHECK(at40->q_end.standard_deviation == rel(sd).epsilon(1e-12));
    CHECK(at40->q_end.mean_lower == rel(mean - t2 * sd / std::sqrt(3.0)).epsilon(1e-9));
    CHECK(at40->q_end.mean_upper == rel(mean + t2 * sd / std::sqrt(3.0)).epsilon(1e-9));
    CHECK(at40->q_end.prediction_upper == rel(mean + t2 * sd * std::sqrt(1 + 1 / 3.0)).epsilon(1e-9));
    // the seeds' chi were 0.97, 1 and 1.04 of chi_true: the mean is within its interval of their mean
    const double de = d_o - k_beverloo * d;
    const double law_mean = (0.97 + 1 + 1.04) / 3 * chi_true * std::sqrt(phi * 2500 * 4e4) * de * de * de / ds;
    CHECK(at40->q_end.mean_lower <= law_mean);
    CHECK(law_mean <= at40->q_end.mean_upper);
    // the coverage count is over this scene only (the only one of at least 3 fitted seeds)
    CHECK(r.coverage.cases == 3);

    // chi of Eq. (eq:scaling) over every forced point
    REQUIRE(r.chi_all.chi);
    CHECK(r.chi_all.chi->value == rel(chi_true).epsilon(0.03));
    CHECK(r.fig7.size() == 6);
    // the costs: every point 60 s, on one thread
    CHECK(r.costs.back().name == "all points");
    CHECK(r.costs.back().points == 8);
    CHECK(r.costs.back().hours == rel(8 * 60 / 3600.0));
    CHECK(r.costs.back().core_hours == rel(8 * 60 / 3600.0));
    // fits.json's object is JSON and holds the same exponent
    const auto j = nlohmann::json::parse(r.fits.str());
    CHECK(j["fig3_pressure"]["Q_end_high_pressure"]["exponent"]["value"].get<double>() == e.fit.estimates->exponent.value);
}

TEST_CASE("a study against itself as its twin: ratios 1, exponent differences 0") {
    synthetic_study study;
    const auto r = study::make_report(study.dir.string(), {});
    const auto c = study::compare_twin(r, r);
    CHECK(c.scenes.size() == r.scenes.size());
    for (const auto& s : c.scenes) {
        if (s.q_fast3) CHECK(s.q_fast3->value == rel(1).epsilon(1e-14));
        if (s.q_end) CHECK(s.q_end->value == rel(1).epsilon(1e-14));
    }
    bool any = false;
    for (const auto& e : c.exponents)
        if (e.difference) {
            any = true;
            CHECK(e.difference->value == 0);
            CHECK(e.difference->lower <= 0);
        }
    CHECK(any);
}

TEST_CASE("bad input is a report_error naming its setting") {
    synthetic_study study;
    auto setting = [&](const std::string& dir, const study::report_settings& s) {
        try {
            (void)study::make_report(dir, s);
        } catch (const study::report_error& e) {
            return e.setting();
        }
        return std::string("none");
    };
    CHECK(setting("/nonexistent", {}) == "study");
    study::report_settings s;
    s.reference = "nope";
    CHECK(setting(study.dir.string(), s) == "reference");
    s = {};
    s.skip = 100;
    CHECK(setting(study.dir.string(), s) == "skip");
    // a damaged point is refused naming its file
    const auto json = study::point_paths(study.dir).front();
    std::string text = study::read_file(json);
    text[text.find("emptied")] = 'E';
    std::ofstream(json) << text;
    try {
        (void)study::make_report(study.dir.string(), {});
        FAIL("a damaged point was read");
    } catch (const study::report_error& e) {
        CHECK(e.setting() == "study");
        CHECK(std::string(e.what()).find(json.string() + "': its JSON does not match its check (damaged)") != std::string::npos);
    }
}
