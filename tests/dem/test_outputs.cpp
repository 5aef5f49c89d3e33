// The DEM run's files as other tools read them:
// - dem.pvd and geometry.pvd: ParaView collections whose every DataSet file exists, with
//   timesteps ascending and equal to the frames' times (the series' sample times, as the
//   intervals are equal); a restart from a checkpoint continues them into the collection
//   of the uninterrupted run. Each geometry file is well-formed (point and cell counts
//   agree) and its piston disc lies at the run's piston height of that frame.
// - One time origin (the start of the run): the rows of discharged.csv fall at the mass
//   drops of series.csv, whose discharged mass equals the sum of the logged masses.
// - Progress lines on a stderr that is not a terminal, a bulk density that is reported as
//   not measurable for a short column, and the --fill flag.
// - energy_balance = false: the same run, with the contacts' energy columns nan.
// Scenes: a 120-grain column in an 8 mm silo (d = 1 mm, D_o = 5 mm) with and without a
// 10 g piston; the CLI's reference silo (D_s = 12 mm) with 80 and 300 grains.
#include <doctest/doctest.h>

#include "relative.hpp"
#include "run_program.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>

using namespace grandis::dem;
using grandis_test::run_program;

namespace {

namespace fs = std::filesystem;

silo_config small(std::size_t n, double piston_mass, const std::string& out) {
    silo_config c;
    c.physics.silo.silo_diameter = 8e-3;
    c.physics.silo.orifice_diameter = 5e-3;
    c.physics.piston_mass = piston_mass;
    c.grains = n;
    c.dt = 5e-6;
    c.ke_threshold = 1e-9;
    c.static_window = 2e-3;
    c.stall_time = 0.1;
    c.t_max = 0.05;
    c.progress = false;
    c.out_dir = out;
    c.sample_interval = 0.01;
    c.vtk_every = 0.01;
    return c;
}

std::string slurp(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// A CSV as columns by header name.
std::map<std::string, std::vector<std::string>> read_csv(const fs::path& p) {
    std::ifstream f(p);
    std::string line;
    REQUIRE(std::getline(f, line));
    std::vector<std::string> names;
    std::stringstream hs(line);
    for (std::string s; std::getline(hs, s, ',');) names.push_back(s);
    std::map<std::string, std::vector<std::string>> cols;
    while (std::getline(f, line)) {
        std::stringstream ls(line);
        std::size_t k = 0;
        for (std::string s; std::getline(ls, s, ','); ++k) cols[names.at(k)].push_back(s);
        REQUIRE(k == names.size());
    }
    return cols;
}

// The column whose name is `base` or starts with `base_` (a unit suffix).
std::vector<double> column(const std::map<std::string, std::vector<std::string>>& cols, const std::string& base) {
    for (const auto& [name, v] : cols)
        if (name == base || name.rfind(base + "_", 0) == 0) {
            std::vector<double> out;
            for (const auto& s : v) out.push_back(std::stod(s));
            return out;
        }
    FAIL("no column " << base);
    return {};
}

struct pvd_frame {
    double t;
    std::string file;
};

// A small XML check of a .pvd: the root, a Collection of self-closed DataSets.
std::vector<pvd_frame> parse_pvd(const fs::path& p) {
    const std::string text = slurp(p);
    REQUIRE(text.rfind("<?xml version=\"1.0\"?>", 0) == 0);
    REQUIRE(text.find("<VTKFile type=\"Collection\"") != std::string::npos);
    REQUIRE(text.find("<Collection>") < text.find("</Collection>"));
    REQUIRE(text.find("</VTKFile>") != std::string::npos);
    std::vector<pvd_frame> frames;
    const std::regex ds(R"re(<DataSet timestep="([^"]+)" part="0" file="([^"]+)"/>)re");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), ds); it != std::sregex_iterator(); ++it)
        frames.push_back({std::stod((*it)[1].str()), (*it)[2].str()});
    // Every DataSet element was matched whole.
    std::size_t elements = 0;
    for (auto pos = text.find("<DataSet"); pos != std::string::npos; pos = text.find("<DataSet", pos + 1)) ++elements;
    CHECK(elements == frames.size());
    return frames;
}

// A legacy VTK PolyData geometry file: counts consistent; returns the z of the piston
// polygon's points (part 3), or nothing.
std::vector<double> check_geometry(const fs::path& p) {
    std::ifstream f(p);
    std::string line;
    std::getline(f, line);
    CHECK(line == "# vtk DataFile Version 3.0");
    std::getline(f, line);
    std::getline(f, line);
    CHECK(line == "ASCII");
    std::getline(f, line);
    CHECK(line == "DATASET POLYDATA");
    std::string word, type;
    std::size_t n_points = 0, n_cells = 0, size = 0;
    f >> word >> n_points >> type;
    REQUIRE(word == "POINTS");
    std::vector<std::array<double, 3>> pts(n_points);
    for (auto& q : pts) f >> q[0] >> q[1] >> q[2];
    f >> word >> n_cells >> size;
    REQUIRE(word == "POLYGONS");
    std::vector<std::vector<std::size_t>> cells(n_cells);
    std::size_t entries = 0;
    for (auto& c : cells) {
        std::size_t k = 0;
        f >> k;
        c.resize(k);
        for (auto& i : c) {
            f >> i;
            CHECK(i < n_points);
        }
        entries += k + 1;
    }
    CHECK(entries == size);
    std::size_t n_data = 0;
    f >> word >> n_data;
    CHECK(word == "CELL_DATA");
    CHECK(n_data == n_cells);
    std::getline(f, line);
    std::getline(f, line);
    CHECK(line == "SCALARS part int 1");
    std::getline(f, line);
    std::vector<int> part(n_cells);
    for (auto& q : part) f >> q;
    REQUIRE(static_cast<bool>(f));
    f >> word;
    CHECK(f.eof()); // nothing after the data
    int walls = 0, bases = 0;
    std::vector<double> piston_z;
    for (std::size_t c = 0; c < n_cells; ++c) {
        walls += part[c] == 0;
        bases += part[c] == 1;
        if (part[c] == 3)
            for (auto i : cells[c]) piston_z.push_back(pts[i][2]);
    }
    CHECK(walls > 0);
    CHECK(bases == walls);
    return piston_z;
}

// The frame times of the grain files (their header line "grandis dem t=...").
double vtk_time(const fs::path& p) {
    std::ifstream f(p);
    std::string line;
    std::getline(f, line);
    std::getline(f, line);
    REQUIRE(line.rfind("grandis dem t=", 0) == 0);
    return std::stod(line.substr(14));
}

}  // namespace

TEST_CASE("the VTK snapshots form collections ParaView opens in one step, with the walls and the piston") {
    for (double piston_mass : {0.0, 0.01}) {
        const fs::path out = fs::temp_directory_path() / ("grandis_dem_pvd_" + std::to_string(piston_mass > 0));
        fs::remove_all(out);
        silo_config c = small(120, piston_mass, out.string());
        silo_simulation(c).run();
        const auto series = read_csv(out / "series.csv");
        const auto t = column(series, "t");
        const auto pz = column(series, "piston_z");
        const auto grains = parse_pvd(out / "dem.pvd");
        const auto walls = parse_pvd(out / "geometry.pvd");
        INFO("piston " << piston_mass << " frames " << grains.size() << " rows " << t.size());
        REQUIRE(grains.size() >= 10);
        REQUIRE(walls.size() == grains.size());
        REQUIRE(grains.size() <= t.size());
        bool piston_seen = false;
        for (std::size_t k = 0; k < grains.size(); ++k) {
            CHECK(fs::exists(out / grains[k].file));
            CHECK(fs::exists(out / walls[k].file));
            if (k > 0) CHECK(grains[k].t > grains[k - 1].t);
            CHECK(walls[k].t == grains[k].t);
            // The frames and the samples share the interval: frame k is row k.
            CHECK(grains[k].t == rel(t[k]).epsilon(1e-9));
            CHECK(vtk_time(out / grains[k].file) == rel(grains[k].t).epsilon(1e-5));
            const auto disc = check_geometry(out / walls[k].file);
            if (pz[k] == 0) {
                CHECK(disc.empty());
            } else {
                piston_seen = true;
                REQUIRE(!disc.empty());
                for (double z : disc) CHECK(z == rel(pz[k]).epsilon(1e-8));
            }
        }
        CHECK(piston_seen == (piston_mass > 0));
    }
}

TEST_CASE("a restart continues the collections into those of the uninterrupted run") {
    const fs::path out = fs::temp_directory_path() / "grandis_dem_pvd_restart";
    fs::remove_all(out);
    silo_config c = small(120, 0.01, out.string());
    c.checkpoint_every = 0.07;
    silo_simulation(c).run();
    const std::string whole = slurp(out / "dem.pvd"), whole_walls = slurp(out / "geometry.pvd");
    REQUIRE(fs::exists(out / "checkpoint.bin"));
    silo_simulation::restart((out / "checkpoint.bin").string(), c).run();
    CHECK(slurp(out / "dem.pvd") == whole);
    CHECK(slurp(out / "geometry.pvd") == whole_walls);
    CHECK(!fs::exists(out / "dem.pvd.tmp"));
}

TEST_CASE("series.csv, discharged.csv and the summary share the start of the run as time origin") {
    const fs::path out = fs::temp_directory_path() / "grandis_dem_time_origin";
    fs::remove_all(out);
    silo_config c = small(120, 0.0, out.string());
    c.t_max = 0.08;
    const silo_result r = silo_simulation(c).run();
    const auto series = read_csv(out / "series.csv");
    const auto t = column(series, "t");
    const auto discharged = column(series, "discharged_mass");
    const auto log = read_csv(out / "discharged.csv");
    REQUIRE(log.count("t_s") == 1); // seconds from the start of the run
    const auto t_out = column(log, "t");
    const auto m_out = column(log, "mass");
    REQUIRE(t_out.size() > 20);
    CHECK(r.t_unplug > 0.05); // the fill and settling came first
    CHECK(t_out.front() >= r.t_unplug);
    // Every row falls inside the series and its mass is in the series' next sample.
    std::size_t j = 0;
    double cum = 0;
    for (std::size_t k = 1; k < t.size(); ++k) {
        const double before = cum;
        for (; j < t_out.size() && t_out[j] <= t[k] + 1e-12; ++j) {
            CHECK(t_out[j] > t[k - 1]);
            cum += m_out[j];
        }
        CHECK(std::abs(discharged[k] - cum) <= 1e-9 * cum); // exact zero before the first grain leaves
        if (cum > before) CHECK(discharged[k] > discharged[k - 1]);
    }
    CHECK(j > t_out.size() / 2); // most rows are inside the series
    for (; j < t_out.size(); ++j) CHECK(t_out[j] <= t.back() + c.sample_interval);
}

TEST_CASE("progress lines on a stderr that is not a terminal") {
    const auto r = run_program(GRANDIS_CLI, "dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.05 --json --progress-every 0.02");
    INFO("stderr: " << r.err);
    REQUIRE(r.status == 0);
    const std::regex line(
        R"re(grandis dem: t=([0-9.]+) s phase=(settling|static|piston_settling|discharging|done) grains=[0-9]+ speed=[0-9.e+]+ particle-steps/s ETA=([0-9]+ s|\?))re");
    std::stringstream ss(r.err);
    int n = 0;
    double t_prev = -1;
    for (std::string s; std::getline(ss, s);) {
        std::smatch m;
        if (s.rfind("grandis dem: t=", 0) != 0) continue;
        REQUIRE(std::regex_match(s, m, line));
        const double t = std::stod(m[1].str());
        CHECK(t >= t_prev);
        t_prev = t;
        ++n;
    }
    CHECK(n >= 2);
    CHECK(r.err.find('\r') == std::string::npos);
    const auto bad = run_program(GRANDIS_CLI, "dem --progress-every 0");
    CHECK(bad.status == 2);
    CHECK(bad.out.empty());
    CHECK(bad.err.find("--progress-every") != std::string::npos);
}

TEST_CASE("a column too short for a bulk density says so") {
    // 300 grains in the 12 d reference silo: the highest centre at 2.8 d.
    const auto r = run_program(GRANDIS_CLI, "dem --grains 300 --t-max 0.01 --json");
    INFO("stdout: " << r.out << "\nstderr: " << r.err);
    REQUIRE(r.status == 0);
    CHECK(r.out.find("\"bulk_density\": null") != std::string::npos);
    CHECK(r.out.find("\"packing_fraction\": null") != std::string::npos);
    CHECK(r.out.find("\"bulk_density_note\": \"the settled column") != std::string::npos);
    CHECK(r.err.find("warning: no bulk density measured") != std::string::npos);
    // A tall column in a narrow silo (5 d wide, about 13 d tall) is measured.
    silo_config tall = small(300, 0.0, "");
    tall.physics.silo.silo_diameter = 5e-3;
    tall.physics.silo.orifice_diameter = 3e-3;
    tall.t_max = 0.005;
    tall.vtk_every = 0;
    const silo_result rt = silo_simulation(tall).run();
    CHECK(rt.bulk_density_measured);
    CHECK(rt.bulk_density_note.empty());
    CHECK(rt.slab_hi - rt.slab_lo >= 3e-3);
    CHECK(rt.packing_fraction > 0.4);
    CHECK(rt.packing_fraction < 0.66);
    silo_config low = tall;
    low.grains = 60; // about 2.6 d
    const silo_result rl = silo_simulation(low).run();
    CHECK(!rl.bulk_density_measured);
    CHECK(!rl.bulk_density_note.empty());
}

TEST_CASE("--fill poured|lattice picks the fill protocol") {
    const std::string scene = "dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.02 --json --progress-every 100";
    const auto poured = run_program(GRANDIS_CLI, scene + " --fill poured");
    const auto lattice = run_program(GRANDIS_CLI, scene + " --fill lattice");
    const auto plain = run_program(GRANDIS_CLI, scene);
    INFO("poured: " << poured.out << poured.err << "\nlattice: " << lattice.out << lattice.err);
    REQUIRE(poured.status == 0);
    REQUIRE(lattice.status == 0);
    REQUIRE(plain.status == 0);
    // The default pours; the lattice drop is another packing history.
    const double t_p = grandis_test::json_number(poured.out, "t_unplug_s");
    const double t_l = grandis_test::json_number(lattice.out, "t_unplug_s");
    CHECK(grandis_test::json_number(plain.out, "t_unplug_s") == t_p);
    CHECK(t_l != t_p);
    CHECK(t_l < t_p); // no layer-by-layer pouring schedule to wait for
    const auto bad = run_program(GRANDIS_CLI, scene + " --fill sand");
    CHECK(bad.status == 2);
    CHECK(bad.out.empty());
    CHECK(bad.err.find("--fill") != std::string::npos);
}

TEST_CASE("energy_balance = false gives the same run, with the contacts' energy terms nan") {
    // Seeds 1-3 of the 120-grain column, free and under a 10 g piston: the tally does not feed
    // back into the dynamics, so every other column and the removal log agree to the digit.
    const std::vector<std::string> energy = {"E_el_J", "E_el_t_J", "W_d_W", "dE_el_dt_W", "balance_residual_W", "cum_W_d_J"};
    for (std::uint64_t seed = 1; seed <= 3; ++seed)
        for (double piston_mass : {0.0, 0.01}) {
            INFO("seed " << seed << ", piston " << piston_mass << " kg");
            std::vector<std::vector<std::vector<std::string>>> rows(2);
            std::string removals[2];
            for (int on = 0; on < 2; ++on) {
                const fs::path out = fs::temp_directory_path() / ("grandis_dem_energy_" + std::to_string(on));
                fs::remove_all(out);
                silo_config c = small(120, piston_mass, out.string());
                c.seed = seed;
                c.vtk_every = 0;
                c.energy_balance = on == 1;
                const silo_result r = silo_simulation(c).run();
                CHECK(r.discharged_mass > 0);
                std::istringstream in(slurp(out / "series.csv"));
                for (std::string line; std::getline(in, line);) {
                    std::vector<std::string> cells;
                    std::stringstream ls(line);
                    for (std::string cell; std::getline(ls, cell, ',');) cells.push_back(cell);
                    rows[static_cast<std::size_t>(on)].push_back(cells);
                }
                removals[on] = slurp(out / "discharged.csv");
            }
            CHECK(removals[0] == removals[1]);
            REQUIRE(rows[0].size() == rows[1].size());
            REQUIRE(rows[0].size() > 5);
            const auto& header = rows[0].front();
            REQUIRE(header == rows[1].front());
            std::size_t energy_columns = 0;
            for (std::size_t k = 0; k < header.size(); ++k) {
                const bool is_energy = std::find(energy.begin(), energy.end(), header[k]) != energy.end();
                energy_columns += is_energy;
                std::size_t nonzero = 0;
                for (std::size_t r = 1; r < rows[0].size(); ++r) {
                    INFO("column " << header[k] << ", row " << r);
                    REQUIRE(rows[0][r].size() == header.size());
                    if (!is_energy) {
                        CHECK(rows[0][r][k] == rows[1][r][k]);
                        continue;
                    }
                    CHECK(rows[0][r][k] == "nan");
                    const double v = std::stod(rows[1][r][k]);
                    CHECK(std::isfinite(v));
                    nonzero += v != 0.0;
                }
                if (is_energy && header[k] != "balance_residual_W") CHECK(nonzero > 0); // the tally ran
            }
            CHECK(energy_columns == energy.size());
        }
}

TEST_CASE("a restart that switches the energy tally on books from there and leaves the unbooked total nan") {
    // The 120-grain column under a 10 g piston: run A books throughout; run B runs without
    // the tally to 17.3 ms into the discharge (between two samples), is saved there and
    // restarted with the tally on. After the restart B's rows equal A's except the contact
    // terms of the first row (its interval was partly unbooked, its starting elastic energy
    // unknown) and the cumulative dissipation (unknown once a piece was unbooked).
    auto rows_of = [](const fs::path& file) {
        std::vector<std::vector<std::string>> rows;
        std::istringstream in(slurp(file));
        for (std::string line; std::getline(in, line);) {
            std::vector<std::string> cells;
            std::stringstream ls(line);
            for (std::string cell; std::getline(ls, cell, ',');) cells.push_back(cell);
            rows.push_back(cells);
        }
        return rows;
    };
    const fs::path a_dir = fs::temp_directory_path() / "grandis_dem_tally_a", b_dir = fs::temp_directory_path() / "grandis_dem_tally_b";
    fs::remove_all(a_dir);
    fs::remove_all(b_dir);
    silo_config a = small(120, 0.01, a_dir.string());
    a.vtk_every = 0;
    const silo_result r_a = silo_simulation(a).run();
    silo_config b = small(120, 0.01, b_dir.string());
    b.vtk_every = 0;
    b.energy_balance = false;
    b.checkpoint_every = r_a.t_unplug + 0.0173; // one checkpoint, 17.3 ms into the discharge (between samples)
    silo_simulation(b).run();
    b.checkpoint_every = 0;
    b.energy_balance = true;
    silo_simulation restarted = silo_simulation::restart((b_dir / "checkpoint.bin").string(), b);
    const double t_restart = restarted.sys.time;
    CHECK(t_restart > r_a.t_unplug + 0.01); // the periodic checkpoint of the discharge
    const silo_result rb = restarted.run();
    CHECK(rb.energy_balance);
    const auto ra = rows_of(a_dir / "series.csv"), rr = rows_of(b_dir / "series.csv");
    REQUIRE(ra.size() == rr.size());
    const auto& header = ra.front();
    auto col = [&](const std::string& name) {
        const auto it = std::find(header.begin(), header.end(), name);
        REQUIRE(it != header.end());
        return static_cast<std::size_t>(it - header.begin());
    };
    const std::size_t t_c = col("t_s"), wd = col("W_d_W"), de = col("dE_el_dt_W"), res = col("balance_residual_W"),
                      cum = col("cum_W_d_J"), eel = col("E_el_J");
    std::size_t after = 0;
    for (std::size_t r = 1; r < ra.size(); ++r) {
        INFO("row " << r << ", t = " << ra[r][t_c]);
        REQUIRE(rr[r].size() == header.size());
        const bool restarted_part = std::stod(rr[r][t_c]) > t_restart;
        for (std::size_t k = 0; k < header.size(); ++k) {
            INFO("column " << header[k]);
            const bool contact_term = k == wd || k == de || k == res || k == cum || k == eel || header[k] == "E_el_t_J";
            if (!contact_term) CHECK(rr[r][k] == ra[r][k]); // the same run
            else if (!restarted_part || k == cum) CHECK(rr[r][k] == "nan");
            else if (after == 0 && (k == wd || k == de || k == res)) CHECK(rr[r][k] == "nan");
            else CHECK(rr[r][k] == ra[r][k]);
        }
        after += restarted_part;
    }
    CHECK(after >= 3);
}
