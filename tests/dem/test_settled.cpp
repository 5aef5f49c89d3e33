// A settled column shared by several piston masses (the paper's protocol, and the study
// runner's): a run held once the column is measured (hold_settled), then continued by
// from_settled() with a piston, writes byte for byte the files of the run of that piston
// from the start with the same time step, and ends in the same state. A held column
// restarted from its checkpoint is held again unchanged, and saved_scene() reads its
// scene back; a checkpoint that is not a
// held column, or a piston the grains cannot carry, is refused.
//
// Ranges (seeded random scenes): 40-110 grains (150-200 for piston_end_height), D_s 6-9 mm, D_o 3-5 mm, d = 1 mm, rho
// 1000-8000 kg/m^3, polydispersity 0-8 %, fill seed 1-1000, piston 0 (free) or 1e-3 to
// 5e-2 kg, discharge limited to 0.1-0.2 s, 1 thread (2 in one scene); dt 5e-6 s.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include <grandis/dem/dem.hpp>
#include "files.hpp"

using namespace grandis::dem;
namespace fs = std::filesystem;

namespace {

using grandis_test::read_bytes;

const char* const outputs[] = {"series.csv", "wall_profile.csv", "discharged.csv"};

silo_config random_scene(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
    silo_config c;
    c.physics.silo.silo_diameter = in(6e-3, 9e-3);
    c.physics.silo.orifice_diameter = in(3e-3, 5e-3);
    c.physics.grains.material_density = in(1000, 8000);
    c.polydispersity = in(0, 0.08);
    c.grains = static_cast<std::size_t>(in(40, 110));
    c.seed = static_cast<std::uint64_t>(in(1, 1000));
    c.dt = 5e-6;
    c.ke_threshold = 1e-9;
    c.static_window = 2e-3;
    c.stall_time = 0.05;
    c.t_max = in(0.1, 0.2);
    c.sample_interval = 2e-3;
    c.progress = false;
    return c;
}

} // namespace

TEST_CASE("a held settled column continued with a piston equals the run of that piston from the start") {
    std::mt19937_64 rng(20261218);
    const fs::path root = fs::temp_directory_path() / ("grandis_settled_" + std::to_string(::getpid()));
    const int scenes =
#ifdef GRANDIS_SANITIZE_BUILD
        2;
#else
        4;
#endif
    for (int k = 0; k < scenes; ++k) {
        silo_config c = random_scene(rng);
        c.threads = k == 1 ? 2 : 1;
        std::uniform_real_distribution<double> u(0, 1);
        const double piston = k == 0 ? 0.0 : std::exp(std::log(1e-3) + (std::log(5e-2) - std::log(1e-3)) * u(rng));
        c.physics.piston_mass = piston;
        const fs::path fresh_dir = root / ("fresh" + std::to_string(k)), column_dir = root / ("column" + std::to_string(k)),
                       point_dir = root / ("point" + std::to_string(k));
        fs::remove_all(root / ("fresh" + std::to_string(k)));
        INFO("scene " << k << ": " << c.grains << " grains, D_s " << c.physics.silo.silo_diameter << ", D_o "
                      << c.physics.silo.orifice_diameter << ", rho " << c.physics.grains.material_density << ", M_p "
                      << piston << " kg, seed " << c.seed << ", " << c.threads << " thread(s)");
        // The run from the start.
        silo_config a = c;
        a.out_dir = fresh_dir.string();
        auto fresh = std::make_unique<silo_simulation>(a);
        const silo_result ra = fresh->run();
        REQUIRE((ra.outcome == "t_max" || ra.outcome == "emptied" || ra.outcome == "clogged"));

        // The column, held before the piston (no piston in its scene).
        silo_config col = c;
        col.physics.piston_mass = 0;
        col.hold_settled = true;
        col.out_dir = column_dir.string();
        silo_simulation column(col);
        const silo_result rc = column.run();
        REQUIRE(rc.outcome == "settled");
        CHECK(rc.checkpoint == (column_dir / "checkpoint.bin").string());
        CHECK(column.ph == phase::static_measure);
        CHECK(rc.base_pressure_static == ra.base_pressure_static);

        // saved_scene reads the column's scene back into a default configuration: every
        // scene field equals the column run's (its configuration as run: a skin of 0 is
        // saved as the 0.1 d it stands for; the random scenes vary D_s, D_o, the grain
        // count, the density, the polydispersity and the seed).
        {
            const silo_config back = silo_simulation::saved_scene((column_dir / "checkpoint.bin").string(), silo_config{});
            std::vector<std::pair<std::string, double>> want, got;
            silo_simulation::scene_fields(column.cfg, [&want](const char* n, const auto& v) { want.emplace_back(n, static_cast<double>(v)); });
            silo_simulation::scene_fields(back, [&got](const char* n, const auto& v) { got.emplace_back(n, static_cast<double>(v)); });
            REQUIRE(got.size() == want.size());
            for (std::size_t k = 0; k < got.size(); ++k) {
                INFO(want[k].first);
                CHECK(got[k].second == want[k].second);
            }
            CHECK(back.physics.silo.silo_diameter == col.physics.silo.silo_diameter);
        }

        // Restarted with hold_settled, a held column stays held and saves the same state.
        const std::string held = read_bytes(column_dir / "checkpoint.bin");
        {
            silo_simulation again = silo_simulation::restart((column_dir / "checkpoint.bin").string(), col);
            CHECK(again.run().outcome == "settled");
            CHECK(read_bytes(column_dir / "checkpoint.bin") == held);
        }

        // Continued with the piston, in a folder holding the column's files.
        fs::create_directories(point_dir);
        for (const char* f : outputs) fs::copy_file(column_dir / f, point_dir / f, fs::copy_options::overwrite_existing);
        silo_config p = c;
        p.out_dir = point_dir.string();
        auto point = std::make_unique<silo_simulation>(silo_simulation::from_settled((column_dir / "checkpoint.bin").string(), p));
        CHECK(point->ph == (piston > 0 ? phase::piston_settling : phase::discharging));
        const silo_result rp = point->run();
        CHECK(rp.outcome == ra.outcome);
        CHECK(rp.discharged_grains == ra.discharged_grains);
        CHECK(rp.discharged_mass == ra.discharged_mass);
        CHECK(rp.base_pressure_piston == ra.base_pressure_piston);
        CHECK(rp.t_unplug == ra.t_unplug);
        CHECK(point->sys.x == fresh->sys.x);
        CHECK(point->sys.vz == fresh->sys.vz);
        CHECK(point->sys.shear == fresh->sys.shear);
        CHECK(point->sys.piston_z == fresh->sys.piston_z);
        fresh.reset(); // closes the files
        point.reset();
        for (const char* f : outputs) {
            const std::string want = read_bytes(fresh_dir / f), got = read_bytes(point_dir / f);
            INFO(f << ": " << want.size() << " bytes from the start, " << got.size() << " from the column");
            CHECK(want.size() > 30); // more than the header
            CHECK(got == want);
        }
    }
    fs::remove_all(root);
}

TEST_CASE("from_settled refuses what is not a held column, and a piston the grains cannot carry") {
    const fs::path root = fs::temp_directory_path() / ("grandis_settled_refusal_" + std::to_string(::getpid()));
    fs::create_directories(root);
    std::mt19937_64 rng(7);
    silo_config c = random_scene(rng);
    c.out_dir = root.string();
    // A checkpoint of the pouring phase, and a held column.
    {
        silo_simulation s(c);
        for (int k = 0; k < 2000; ++k) s.advance();
        s.save((root / "pouring.bin").string());
    }
    silo_config col = c;
    col.hold_settled = true;
    REQUIRE(silo_simulation(col).run().outcome == "settled");
    silo_config p = c;
    p.physics.piston_mass = 0.01;
    try {
        (void)silo_simulation::from_settled((root / "pouring.bin").string(), p);
        FAIL("a pouring column was taken for a settled one");
    } catch (const checkpoint_error& e) {
        CHECK(std::string(e.what()).find("not a settled column held before the piston (phase settling") != std::string::npos);
    }
    // The grains of this scene carry at most a few kg (load_overlap_fraction): 1e4 kg is refused by name.
    p.physics.piston_mass = 1e4;
    try {
        (void)silo_simulation::from_settled((root / "checkpoint.bin").string(), p);
        FAIL("a piston of 1e4 kg was accepted");
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == "piston_mass");
    }
    // A scene that differs in anything but the piston is a mismatch.
    p.physics.piston_mass = 0.01;
    p.seed = c.seed + 1;
    try {
        (void)silo_simulation::from_settled((root / "checkpoint.bin").string(), p);
        FAIL("a column of another seed was accepted");
    } catch (const scene_mismatch& e) {
        CHECK(e.parameter() == "seed");
    }
    fs::remove_all(root);
}

TEST_CASE("piston_end_height ends a forced discharge once the piston is that close to the base, and changes nothing before") {
    const fs::path root = fs::temp_directory_path() / ("grandis_piston_down_" + std::to_string(::getpid()));
    std::mt19937_64 rng(11);
#ifdef GRANDIS_SANITIZE_BUILD
    const int scenes = 1;
#else
    const int scenes = 2;
#endif
    for (int k = 0; k < scenes; ++k) {
        silo_config c = random_scene(rng);
        c.grains = 150 + 50 * static_cast<std::size_t>(k);
        c.physics.piston_mass = 0.005 + 0.01 * k;
        c.t_max = 0.4;
        INFO("scene " << k << ": " << c.grains << " grains, D_s " << c.physics.silo.silo_diameter << ", D_o "
                      << c.physics.silo.orifice_diameter << ", M_p " << c.physics.piston_mass);
        silo_config a = c, b = c;
        a.out_dir = (root / ("full" + std::to_string(k))).string();
        double h = 0, z_start = 0;
        {
            silo_simulation full(a);
            REQUIRE(full.run().outcome != "piston_down");
            // The height the piston passes half way through its descent.
            z_start = full.res.fill_height;
            h = 0.5 * (z_start + full.sys.piston_z);
            REQUIRE(full.sys.piston_z < h);
        }
        b.out_dir = (root / ("cut" + std::to_string(k))).string();
        b.piston_end_height = h;
        std::string cut_series;
        {
            silo_simulation cut(b);
            const silo_result r = cut.run();
            CHECK(r.outcome == "piston_down");
            CHECK(cut.sys.piston_z < h);
            CHECK(cut.sys.piston_z > h - 0.01); // within a check interval's descent
            CHECK(r.remaining_grains > 0);
        }
        const std::string full_series = read_bytes(fs::path(a.out_dir) / "series.csv");
        cut_series = read_bytes(fs::path(b.out_dir) / "series.csv");
        CHECK(cut_series.size() > 100);
        CHECK(cut_series.size() < full_series.size());
        CHECK(full_series.compare(0, cut_series.size(), cut_series) == 0); // the same run up to the end
    }
    fs::remove_all(root);
    silo_config bad = random_scene(rng);
    bad.piston_end_height = -1e-3;
    try {
        silo_simulation s(bad);
        FAIL("a negative piston_end_height was accepted");
    } catch (const grandis::invalid_parameter& e) {
        CHECK(e.parameter() == "piston_end_height");
    }
}
