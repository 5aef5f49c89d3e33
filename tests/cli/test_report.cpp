// `grandis report` on a synthetic study folder whose points follow known laws: the free
// discharges a constant Q_free, the forced ones the paper's exponential Q(M) with
// Q_ini = Q_free (rho / 2500 kg/m^3) and Q_end = chi sqrt(rho_b P) (D_o - k d)^3 / D_s
// (Eq. eq:scaling, chi = 0.3), integrated by RK4 and written as grandis study writes its
// points (sealed JSON, CSV named by its FNV-1a hash), with seeded white noise on M. The
// report must give back Q_free, the exponents 1/2 in P and in rho, 1 for Q_ini in rho, and
// chi, within its 95 % intervals; a damaged point is refused naming its file; and
// grandis fit reads a point's CSV with its JSON as the summary.
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"
#include "synthetic_discharge.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/flow/empirical.hpp>

namespace {

namespace fs = std::filesystem;
using grandis_test::json_number;

grandis_test::program_result run(const std::string& args) { return grandis_test::run_program(GRANDIS_CLI, args); }

constexpr double silo_diameter = 0.012, orifice_diameter = 0.006, grain_diameter = 0.001, k_beverloo = 1.72;
constexpr double free_rate_glass = 3.5e-3, chi_true = 0.3, decay_mass = 2e-3, g = 9.81, phi = 0.6;
constexpr double column_height = 0.054;  // m: M0 = 9.2 g of glass at phi = 0.6

// FNV-1a, 64 bits (the hash grandis study seals its files with), written here anew.
std::uint64_t fnv1a64(const std::string& text) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (unsigned char c : text) {
        h ^= c;
        h *= 0x100000001b3ULL;
    }
    return h;
}

std::string hex64(std::uint64_t h) {
    char buf[20];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

// One point as grandis study writes it: points/ID.csv and the sealed points/ID.json.
// threads: the point's OpenMP threads as grandis study records them (0: not recorded, as
// in points written before the field existed)
// damage: "" a sound point; "cell" a CSV cell that is no number (sealed as it is);
// "no_bulk" the bulk density null, as grandis study writes it for a column too short to measure;
// "clogged" the outcome clogged (its rate is no rate of the scene); "stuck" clogged at the
// unplugging (no grain leaves)
void write_point(const fs::path& points, const std::string& geometry, double rho, double pressure, int seed, double free_rate,
                 std::mt19937_64& rng, int threads = 0, const std::string& damage = "") {
    const double area = M_PI * silo_diameter * silo_diameter / 4, rho_b = phi * rho;
    const double m0 = column_height * rho_b * area, mp = pressure * area / g;
    const double de = orifice_diameter - k_beverloo * grain_diameter;
    const double q_ini = free_rate * rho / 2500;
    const double q_end = pressure > 0 ? chi_true * std::sqrt(rho_b * pressure) * de * de * de / silo_diameter : q_ini;
    const grandis::flow::exponential_rate<double> law{q_ini, q_end, decay_mass * rho / 2500};
    const auto s = grandis_test::integrate_discharge(law, m0, 30, 0.08 * m0);
    std::normal_distribution<double> noise(0, 2e-6 * rho / 2500);
    std::ostringstream csv;
    csv.precision(12);
    csv << "t_s,M_kg,discharged_mass_kg,Q_kg_per_s\n";
    for (std::size_t i = 0; i < s.t.size(); ++i) {
        const double M = s.M[i] + (i ? noise(rng) : 0.0);
        if (damage == "stuck") csv << s.t[i] << ',' << m0 << ",0,0\n";  // an arch at the unplugging: nothing leaves
        else if (damage == "cell" && i == 5) csv << s.t[i] << ",abc," << m0 - M << ",0\n";
        else csv << s.t[i] << ',' << M << ',' << m0 - M << ",0\n";
    }
    const std::string text = csv.str();
    std::ostringstream idos;
    idos << geometry << "_Mp" << mp << "_s" << seed;
    const std::string id = idos.str();
    std::ostringstream j;
    j.precision(17);
    j << "{\"format\": \"grandis-study-point 1\", \"id\": \"" << id << "\", \"geometry\": \"" << geometry << "\", \"scene\": {\"Ds_m\": "
      << silo_diameter << ", \"Do_m\": " << orifice_diameter << ", \"d_m\": " << grain_diameter << ", \"rho_kg_per_m3\": " << rho
      << ", \"Mp_kg\": " << mp << ", \"P_Pa\": " << pressure << ", \"grains\": 7000, \"seed\": " << seed
      << ", \"mu\": 0.5, \"mu_wall\": 0.5, \"g_m_per_s2\": " << g << "}, \"outcome\": \"" << (damage == "clogged" || damage == "stuck" ? "clogged" : pressure > 0 ? "piston_down" : "emptied")
      << "\", \"wall_time_s\": 600, " << (threads ? "\"threads\": " + std::to_string(threads) + ", " : std::string())
      << "\"column_wall_time_s\": 0.05, \"bulk_density_kg_per_m3\": " << (damage == "no_bulk" ? std::string("null") : std::to_string(rho_b))
      << ", \"csv\": \"" << id << ".csv\", \"csv_fnv1a64\": \""
      << hex64(fnv1a64(text)) << "\"";
    const std::string body = j.str();
    std::ofstream(points / (id + ".csv")) << text;
    std::ofstream(points / (id + ".json")) << body << ", \"check\": \"" << hex64(fnv1a64(body)) << "\"}\n";
}

struct study_folder {
    fs::path dir = fs::temp_directory_path() / "grandis-report-study";
    study_folder() {
        fs::remove_all(dir);
        fs::create_directories(dir / "points");
        std::mt19937_64 rng(20261218);
        write_point(dir / "points", "g12", 2500, 0, 1, free_rate_glass * 0.98, rng, 2);
        write_point(dir / "points", "g12", 2500, 0, 2, free_rate_glass * 1.02, rng, 2);
        for (double P : {1e4, 2e4, 4e4, 8e4}) write_point(dir / "points", "g12", 2500, P, 1, free_rate_glass, rng, 3);
        write_point(dir / "points", "g12_rho1250", 1250, 4e4, 1, free_rate_glass, rng);
        write_point(dir / "points", "g12_rho5000", 5000, 4e4, 1, free_rate_glass, rng);
    }
    ~study_folder() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

std::string read(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// The object after "key": { in a JSON text.
std::string object(const std::string& json, const std::string& key) {
    const auto pos = json.find("\"" + key + "\": {");
    REQUIRE(pos != std::string::npos);
    return json.substr(pos);
}

}  // namespace

TEST_CASE("report: a synthetic study's laws come back with their intervals") {
    study_folder study;
    const fs::path out = study.dir / "figures";
    const auto r = run("report --study " + study.dir.string() + " --out " + out.string());
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.empty());
    const std::string fits = read(out / "fits.json");
    // Q_free: the mean of the two free discharges' mean rates
    CHECK(json_number(object(fits, "Q_free_kg_per_s"), "value") == rel(free_rate_glass).epsilon(5e-3));
    // width: three points leave one degree of freedom (t = 12.7), four two (t = 4.3)
    auto check_exponent = [&](const std::string& figure, const std::string& quantity, double truth, double width) {
        CAPTURE(figure);
        CAPTURE(quantity);
        const std::string e = object(object(object(fits, figure), quantity), "exponent");
        const double b = json_number(e, "value"), lo = json_number(e, "lower_95"), hi = json_number(e, "upper_95");
        CHECK(lo <= truth);
        CHECK(truth <= hi);
        CHECK(std::abs(b - truth) < 0.05);
        CHECK(hi - lo < width);
    };
    check_exponent("fig3_pressure", "Q_end_high_pressure", 0.5, 0.2);
    check_exponent("fig4_density", "Q_end", 0.5, 0.6);
    check_exponent("fig4_density", "Q_ini", 1.0, 0.6);
    // chi of Eq. (eq:scaling) over every forced point
    const std::string chi = object(object(object(fits, "fig7_scaling"), "all"), "chi");
    CHECK(json_number(chi, "lower_95") <= chi_true);
    CHECK(chi_true <= json_number(chi, "upper_95"));
    CHECK(json_number(chi, "value") == rel(chi_true).epsilon(0.03));
    // every point has its row; Fig. 3's table the four forced pressures
    std::ifstream pts(out / "points.csv");
    std::string line;
    int rows = -1;
    while (std::getline(pts, line)) ++rows;
    CHECK(rows == 8);
    // results.md: the cost of the 8 points of 600.05 s each; cores' time where every point of
    // a row records its threads (g12: 2 x 2 + 4 x 3 threads, 16 x 600.05 s = 2.67 h)
    const std::string md = read(out / "results.md");
    CHECK(md.find("| all points | 8 | 1.3 | - | 0 |") != std::string::npos);  // none resumed; two without threads
    CHECK(md.find("| Figs. 2-3 (g12, every P) | 6 | 1 | 2.7 | 0 |") != std::string::npos);
    for (const char* f : {"results.md", "fig2_dem.csv", "fig2_theory.csv", "fig3_pressure.csv", "fig3_theory.csv", "fig4_density.csv",
                          "fig4_density_theory.csv", "fig5_orifice.csv", "fig6_silo.csv", "fig7_scaling.csv"})
        CHECK(fs::exists(out / f));
}

TEST_CASE("report: bad input exits 2 naming it, with nothing on stdout") {
    study_folder study;
    const fs::path out = study.dir / "figures";
    SUBCASE("a damaged CSV") {
        fs::path csv;
        for (const auto& e : fs::directory_iterator(study.dir / "points"))
            if (e.path().extension() == ".csv") csv = e.path();
        std::ofstream(csv, std::ios::app) << "1,2,3,4\n";
        const auto r = run("report --study " + study.dir.string() + " --out " + out.string());
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find(csv.filename().string()) != std::string::npos);
        CHECK(r.err.find("damaged") != std::string::npos);
    }
    SUBCASE("no free discharge for Q_free") {
        for (const auto& e : fs::directory_iterator(study.dir / "points"))
            if (e.path().filename().string().find("_Mp0_") != std::string::npos) fs::remove(e.path());
        const auto r = run("report --study " + study.dir.string() + " --out " + out.string());
        CHECK(r.status == 2);
        CHECK(r.out.empty());
        CHECK(r.err.find("Q_free") != std::string::npos);
    }
    SUBCASE("flags") {
        for (const std::string& args : std::vector<std::string>{"--study /nonexistent --out " + out.string(), "--study " + study.dir.string(),
                                       "--study " + study.dir.string() + " --out " + out.string() + " --window -1",
                                       "--study " + study.dir.string() + " --out " + out.string() + " --plateau-fraction 1",
                                       "--study " + study.dir.string() + " --out " + out.string() + " --min-windows -1",
                                       "--study " + study.dir.string() + " --out " + out.string() + " --window-spread 1"}) {
            CAPTURE(args);
            const auto r = run("report " + args);
            CHECK(r.status == 2);
            CHECK(r.out.empty());
            CHECK(r.err.find("flag --") != std::string::npos);
        }
    }
}

TEST_CASE("fit: a study point's CSV is read with its JSON as the summary") {
    study_folder study;
    fs::path csv;
    for (const auto& e : fs::directory_iterator(study.dir / "points"))
        if (e.path().filename().string().rfind("g12_Mp0.46", 0) == 0 && e.path().extension() == ".csv") csv = e.path();
    REQUIRE(!csv.empty());
    const auto r = run("fit --log " + csv.string() + " --window 0.05 --json");
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(json_number(r.out, "Ds") == rel(silo_diameter).epsilon(1e-15));
    CHECK(json_number(r.out, "packing_fraction") == rel(phi).epsilon(1e-12));
    CHECK(json_number(r.out, "Mp") == rel(4e4 * M_PI * silo_diameter * silo_diameter / 4 / g).epsilon(1e-5));
    const double de = orifice_diameter - k_beverloo * grain_diameter;
    const double q_end = chi_true * std::sqrt(phi * 2500 * 4e4) * de * de * de / silo_diameter;
    const auto fit = object(r.out, "fit");
    CHECK(json_number(object(fit, "Q_end_kg_per_s"), "value") == rel(q_end).epsilon(0.05));
}

namespace {

// Columns of a CSV file by header name: rows of strings.
std::vector<std::vector<std::string>> csv_rows(const fs::path& p, std::vector<std::string>& header) {
    std::ifstream f(p);
    std::string line;
    std::vector<std::vector<std::string>> rows;
    auto cells = [](const std::string& l) {
        std::vector<std::string> out;
        std::stringstream ss(l);
        std::string c;
        while (std::getline(ss, c, ',')) out.push_back(c);
        return out;
    };
    std::getline(f, line);
    header = cells(line);
    while (std::getline(f, line))
        if (!line.empty()) rows.push_back(cells(line));
    return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    REQUIRE_MESSAGE(it != header.end(), name);
    return static_cast<std::size_t>(it - header.begin());
}

}  // namespace

TEST_CASE("report: a scene's seeds together, its measured rates, and a study against its twin") {
    const fs::path dir = fs::temp_directory_path() / "grandis-report-seeds";
    fs::remove_all(dir);
    fs::create_directories(dir / "points");
    std::mt19937_64 rng(77);
    for (int seed = 1; seed <= 3; ++seed) {
        write_point(dir / "points", "g12", 2500, 0, seed, free_rate_glass * (1 + 0.02 * (seed - 2)), rng);
        for (double P : {2e4, 4e4, 8e4}) write_point(dir / "points", "g12", 2500, P, seed, free_rate_glass, rng);
    }
    // a clogged free discharge at twice the rate: left out of Q_free and of the scene; one
    // clogged at the unplugging, which has no rate to analyse
    write_point(dir / "points", "g12", 2500, 0, 4, 2 * free_rate_glass, rng, 0, "clogged");
    write_point(dir / "points", "g12", 2500, 0, 5, free_rate_glass, rng, 0, "stuck");
    const fs::path out = dir / "figures";
    const auto r = run("report --study " + dir.string() + " --out " + out.string() + " --twin " + dir.string());
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    std::vector<std::string> ph, sh;
    const auto points = csv_rows(out / "points.csv", ph);
    const auto scenes = csv_rows(out / "scenes.csv", sh);
    REQUIRE(scenes.size() == 4);
    const std::string fits = read(out / "fits.json");
    CHECK(json_number(object(fits, "Q_free_kg_per_s"), "seeds") == 3);
    CHECK(json_number(object(fits, "Q_free_kg_per_s"), "value") == rel(free_rate_glass).epsilon(0.02));
    const double area = M_PI * silo_diameter * silo_diameter / 4, rho_b = phi * 2500;
    for (const auto& sc : scenes) {
        const double P = std::stod(sc[column(sh, "P_Pa")]);
        CAPTURE(P);
        REQUIRE(sc[column(sh, "seeds_count")] == "3");
        // the scene's mean is the mean of its points' values (two outputs, two code paths)
        double sum = 0;
        for (const auto& p : points)
            if (std::stod(p[column(ph, "P_Pa")]) == P && p[column(ph, "outcome")] != "clogged")
                sum += std::stod(p[column(ph, "Q_end_kg_per_s")]) / 3;
        CHECK(std::stod(sc[column(sh, "Q_end_mean_kg_per_s")]) == rel(sum).epsilon(1e-8));
        // n = 3: the new seed's interval is sqrt(1 + n) = 2 times the mean's
        const double mean = std::stod(sc[column(sh, "Q_end_mean_kg_per_s")]);
        const double half_mean = std::stod(sc[column(sh, "Q_end_mean_upper_kg_per_s")]) - mean;
        const double half_new = std::stod(sc[column(sh, "Q_end_prediction_upper_kg_per_s")]) - mean;
        CHECK(half_new == rel(2 * half_mean).epsilon(1e-6));
        if (P == 0) continue;
        // the measured rate at 1 D_s is the synthetic law's there (noise of a few per cent)
        const double de = orifice_diameter - k_beverloo * grain_diameter;
        const double q_end = chi_true * std::sqrt(rho_b * P) * de * de * de / silo_diameter;
        const grandis::flow::exponential_rate<double> law{free_rate_glass, q_end, decay_mass};
        const double Mh = 1.0 * silo_diameter * rho_b * area;
        CHECK(std::stod(sc[column(sh, "Q_at_1_Ds_mean_kg_per_s")]) == rel(law(Mh)).epsilon(0.05));
        // the fastest measured windows lie below the law's end: an extrapolation factor above 1
        CHECK(std::stod(sc[column(sh, "Q_end_over_Q_fast3_mean")]) > 1.0);
    }
    // a study against itself: every ratio 1, every exponent difference 0, both inside their intervals
    const std::string md = read(out / "results.md");
    // the clog table: 5 free runs, 2 clogged (one mid-flow), 2/5 = 0.4 with Clopper-Pearson's
    // [0.0527, 0.853] (bisection on the exact binomial sums, computed elsewhere)
    CHECK(md.find("| g12 | 0 | 5 | 2 | 1 | 0.4 [0.053, 0.85] |") != std::string::npos);
    CHECK(md.find("## Against the twin study") != std::string::npos);
    CHECK(md.find("| g12 | 40 | 3, 3 | 1 [") != std::string::npos);
    CHECK(md.find("| Q_end vs P | ") != std::string::npos);
    CHECK(md.find("| 0 [-") != std::string::npos);
    CHECK(!fs::exists(out / "twin"));
    // a stray JSON file is left out with a note; a point without a bulk density is listed as left out
    std::ofstream(dir / "points" / "notes.json") << "{\"comment\": \"not a point\"}\n";
    write_point(dir / "points", "g12", 2500, 6e4, 1, free_rate_glass, rng, 0, "no_bulk");
    const fs::path out3 = dir / "with_extras";
    const auto extras = run("report --study " + dir.string() + " --out " + out3.string());
    CAPTURE(extras.err);
    REQUIRE(extras.status == 0);
    CHECK(extras.err.find("notes.json is not a study point; left out") != std::string::npos);
    CHECK(read(out3 / "results.md").find("## Left out") != std::string::npos);
    CHECK(read(out3 / "results.md").find("(no bulk density") != std::string::npos);
    // a CSV cell that is no number is refused naming the file, the line and the column
    write_point(dir / "points", "g12", 2500, 7e4, 1, free_rate_glass, rng, 0, "cell");
    const auto cell = run("report --study " + dir.string() + " --out " + (dir / "cell").string());
    CHECK(cell.status == 2);
    CHECK(cell.out.empty());
    CHECK(cell.err.find("line 7, column M_kg: 'abc' is not a finite number") != std::string::npos);
    // a twin folder without points is refused and leaves no --out behind
    const fs::path out2 = dir / "refused";
    const auto bad = run("report --study " + dir.string() + " --out " + out2.string() + " --twin " + (dir / "none").string());
    CHECK(bad.status == 2);
    CHECK(bad.out.empty());
    CHECK(!fs::exists(out2));
    std::error_code ec;
    fs::remove_all(dir, ec);
}
