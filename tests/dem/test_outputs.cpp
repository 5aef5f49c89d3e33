// The DEM run's files as other tools read them:
// - dem.pvd and geometry.pvd: ParaView collections whose every DataSet file exists, with
//   timesteps ascending and equal to the frames' times (the series' sample times, as the
//   intervals are equal); a restart from a checkpoint continues them, and the frames,
//   into those of the uninterrupted run byte for byte. Each frame is VTK XML PolyData
//   (.vtp, binary arrays) whose counts agree; a grain frame carries every field with its
//   components (diameter twice the radius, a grain without contact has no horizontal
//   force), a geometry frame its piston disc at the run's piston height of that frame.
//   A run with frames is the run without them (snapshots only read the state).
//   (tests/dem/test_paraview.py opens the same collections with ParaView itself.)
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
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <grandis/dem/dem.hpp>
#include "files.hpp"

using namespace grandis::dem;
using grandis_test::run_program;

namespace {

constexpr auto slurp = &grandis_test::read_bytes;  // the whole file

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

// A VTK XML PolyData file (.vtp) as grandis writes it: the counts of its Piece, the
// TimeValue, and each binary DataArray decoded (base64 of a UInt64 byte count and the
// little-endian values), by name.
struct vtp_array {
    std::string type;
    int components{1};
    std::string bytes;
    template <class T>
    [[nodiscard]] std::vector<T> values() const {
        REQUIRE(bytes.size() % sizeof(T) == 0);
        std::vector<T> v(bytes.size() / sizeof(T));
        if (!v.empty()) std::memcpy(v.data(), bytes.data(), bytes.size());
        return v;
    }
};
struct vtp_file {
    std::size_t points{0}, verts{0}, polys{0};
    double time{0};
    std::map<std::string, vtp_array> arrays;
};

std::string base64_decode(const std::string& text) {
    std::string out;
    unsigned buffer = 0;
    int bits = 0;
    for (char ch : text) {
        int v = -1;
        if (ch >= 'A' && ch <= 'Z') v = ch - 'A';
        else if (ch >= 'a' && ch <= 'z') v = ch - 'a' + 26;
        else if (ch >= '0' && ch <= '9') v = ch - '0' + 52;
        else if (ch == '+') v = 62;
        else if (ch == '/') v = 63;
        else if (ch == '=') break;
        REQUIRE(v >= 0);
        buffer = (buffer << 6) | static_cast<unsigned>(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out += static_cast<char>((buffer >> bits) & 0xff);
        }
    }
    return out;
}

vtp_file read_vtp(const fs::path& p) {
    const std::string text = slurp(p);
    REQUIRE(text.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
                       "header_type=\"UInt64\">\n  <PolyData>\n",
                       0) == 0);
    REQUIRE(text.ends_with("    </Piece>\n  </PolyData>\n</VTKFile>\n"));
    vtp_file v;
    std::smatch m;
    static const std::regex piece(R"re(<Piece NumberOfPoints="(\d+)" NumberOfVerts="(\d+)" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="(\d+)">)re");
    REQUIRE(std::regex_search(text, m, piece));
    v.points = std::stoul(m[1].str());
    v.verts = std::stoul(m[2].str());
    v.polys = std::stoul(m[3].str());
    static const std::regex time(R"re(<DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">([^<]+)</DataArray>)re");
    REQUIRE(std::regex_search(text, m, time));
    v.time = std::stod(m[1].str());
    static const std::regex array(R"re(<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")? format="binary">([^<]*)</DataArray>)re");
    std::size_t elements = 0;
    for (auto pos = text.find("<DataArray"); pos != std::string::npos; pos = text.find("<DataArray", pos + 1)) ++elements;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), array); it != std::sregex_iterator(); ++it) {
        const auto& a = *it;
        const std::string raw = base64_decode(a[4].str());
        REQUIRE(raw.size() >= 8);
        std::uint64_t bytes = 0;
        std::memcpy(&bytes, raw.data(), 8);
        CHECK(bytes == raw.size() - 8); // the header counts the bytes that follow
        CHECK(v.arrays.count(a[2].str()) == 0);
        v.arrays[a[2].str()] = {a[1].str(), a[3].matched ? std::stoi(a[3].str()) : 1, raw.substr(8)};
    }
    CHECK(v.arrays.size() + 1 == elements); // every array matched, besides TimeValue
    return v;
}

// A geometry frame: counts consistent; returns the z of the piston polygon's points
// (part 3), or nothing.
std::vector<double> check_geometry(const fs::path& p) {
    const vtp_file g = read_vtp(p);
    REQUIRE(g.arrays.count("Points") == 1);
    REQUIRE(g.arrays.count("part") == 1);
    CHECK(g.verts == 0);
    const auto pts = g.arrays.at("Points").values<double>();
    CHECK(g.arrays.at("Points").components == 3);
    REQUIRE(pts.size() == 3 * g.points);
    const auto connectivity = g.arrays.at("connectivity").values<std::int64_t>();
    const auto offsets = g.arrays.at("offsets").values<std::int64_t>();
    const auto part = g.arrays.at("part").values<std::int32_t>();
    CHECK(g.arrays.at("part").type == "Int32");
    REQUIRE(offsets.size() == g.polys);
    REQUIRE(part.size() == g.polys);
    REQUIRE(!offsets.empty());
    CHECK(offsets.back() == static_cast<std::int64_t>(connectivity.size()));
    for (auto i : connectivity) CHECK((i >= 0 && i < static_cast<std::int64_t>(g.points)));
    int walls = 0, bases = 0;
    std::vector<double> piston_z;
    std::int64_t begin = 0;
    for (std::size_t c = 0; c < g.polys; ++c) {
        CHECK(offsets[c] > begin);
        walls += part[c] == 0;
        bases += part[c] == 1;
        if (part[c] == 0 || part[c] == 1) CHECK(offsets[c] - begin == 4);
        if (part[c] == 3)
            for (auto k = begin; k < offsets[c]; ++k) piston_z.push_back(pts[3 * static_cast<std::size_t>(connectivity[static_cast<std::size_t>(k)]) + 2]);
        begin = offsets[c];
    }
    CHECK(walls == 48);
    CHECK(bases == walls);
    return piston_z;
}

// A grain frame: every field with its components and one value per grain; returns its time.
double check_grains(const fs::path& p) {
    const vtp_file f = read_vtp(p);
    const std::size_t n = f.points;
    CHECK(f.verts == n);
    CHECK(f.polys == 0);
    const std::pair<const char*, int> fields[] = {{"id", 1}, {"radius", 1}, {"diameter", 1}, {"mass", 1}, {"velocity", 3},
                                                  {"angular_velocity", 3}, {"force", 3}, {"torque", 3},
                                                  {"contact_count", 1}, {"wall_contact_count", 1}, {"Points", 3}};
    for (const auto& [name, components] : fields) {
        INFO(p.filename().string() << " " << name);
        REQUIRE(f.arrays.count(name) == 1);
        const auto& a = f.arrays.at(name);
        CHECK(a.components == components);
        const std::size_t size = a.type == "Float64" ? 8 : 4;
        CHECK(a.bytes.size() == n * static_cast<std::size_t>(components) * size);
    }
    CHECK(f.arrays.at("id").type == "UInt32");
    CHECK(f.arrays.at("contact_count").type == "Int32");
    const auto radius = f.arrays.at("radius").values<double>(), diameter = f.arrays.at("diameter").values<double>();
    const auto force = f.arrays.at("force").values<double>();
    const auto pairs = f.arrays.at("contact_count").values<std::int32_t>();
    const auto walls = f.arrays.at("wall_contact_count").values<std::int32_t>();
    const auto connectivity = f.arrays.at("connectivity").values<std::int64_t>();
    const auto offsets = f.arrays.at("offsets").values<std::int64_t>();
    REQUIRE(connectivity.size() == n);
    REQUIRE(offsets.size() == n);
    long long pair_ends = 0;
    for (std::size_t i = 0; i < n; ++i) {
        CHECK(connectivity[i] == static_cast<std::int64_t>(i));
        CHECK(offsets[i] == static_cast<std::int64_t>(i + 1));
        CHECK(diameter[i] == 2 * radius[i]);
        CHECK((pairs[i] >= 0 && walls[i] >= 0 && walls[i] <= 3));
        pair_ends += pairs[i];
        // No contact: gravity alone, no horizontal force.
        if (pairs[i] == 0 && walls[i] == 0) CHECK((force[3 * i] == 0 && force[3 * i + 1] == 0));
    }
    CHECK(pair_ends % 2 == 0); // each pair counted at both grains
    return f.time;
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
            CHECK(grains[k].file.ends_with(".vtp"));
            CHECK(check_grains(out / grains[k].file) == grains[k].t); // both with 17 digits
            CHECK(read_vtp(out / walls[k].file).time == walls[k].t);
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
    std::map<std::string, std::string> frames;
    for (const auto& e : fs::directory_iterator(out))
        if (e.path().extension() == ".vtp") frames[e.path().filename().string()] = slurp(e.path());
    REQUIRE(frames.size() >= 10);
    silo_simulation::restart((out / "checkpoint.bin").string(), c).run();
    CHECK(slurp(out / "dem.pvd") == whole);
    CHECK(slurp(out / "geometry.pvd") == whole_walls);
    CHECK(!fs::exists(out / "dem.pvd.tmp"));
    for (const auto& [name, bytes] : frames) {
        INFO(name);
        CHECK(slurp(out / name) == bytes);
    }
}

TEST_CASE("a run with frames is the run without them: snapshots only read the state") {
    const fs::path with = fs::temp_directory_path() / "grandis_dem_frames_with";
    const fs::path without = fs::temp_directory_path() / "grandis_dem_frames_without";
    fs::remove_all(with);
    fs::remove_all(without);
    silo_config a = small(120, 0.01, with.string());
    a.vtk_every = 0.002; // a frame every 400 steps
    silo_config b = small(120, 0.01, without.string());
    b.vtk_every = 0;
    silo_simulation(a).run();
    silo_simulation(b).run();
    REQUIRE(fs::exists(with / "dem_000010.vtp"));
    CHECK(!fs::exists(without / "dem.pvd"));
    for (const char* name : {"series.csv", "wall_profile.csv", "discharged.csv"}) {
        INFO(name);
        CHECK(slurp(with / name) == slurp(without / name));
    }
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
        R"re(grandis dem: t=([0-9.]+) s phase=(settling|static|piston_settling|discharging|done) grains=[0-9]+ discharged=([0-9.]+)% speed=[0-9.e+]+ particle-steps/s ETA=([0-9]+ s|\?))re");
    std::stringstream ss(r.err);
    int n = 0;
    double t_prev = -1, share_prev = 0;
    for (std::string s; std::getline(ss, s);) {
        std::smatch m;
        if (s.rfind("grandis dem: t=", 0) != 0) continue;
        REQUIRE(std::regex_match(s, m, line));
        const double t = std::stod(m[1].str()), share = std::stod(m[3].str());
        CHECK(t >= t_prev);
        CHECK((share >= share_prev && share <= 100)); // the share discharged only grows
        t_prev = t;
        share_prev = share;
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
    CHECK(r.out.find("\"bulk_density_note\": \"the settled column is ") != std::string::npos);
    CHECK(r.out.find(" d tall, short of the 9 d the measurement needs (a slab of 3 d between margins of 3 d") !=
          std::string::npos);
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
