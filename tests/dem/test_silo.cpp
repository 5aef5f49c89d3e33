// The silo protocol: a short discharge accounts for every grain; a restart from a
// checkpoint continues the identical trajectory; bad input is refused.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cstdio>
#include <filesystem>
#include <set>

#include <grandis/dem/dem.hpp>

using namespace grandis::dem;

namespace {
silo_config small(std::size_t n) {
    silo_config c;
    c.physics.silo.silo_diameter = 8e-3;
    c.physics.silo.orifice_diameter = 5e-3;
    c.grains = n;
    c.dt = 5e-6;
    c.ke_threshold = 1e-9;
    c.static_window = 2e-3;
    c.stall_time = 0.1;
    c.progress = false;
    return c;
}
} // namespace

TEST_CASE("a short discharge ends with every grain in the silo or logged once") {
    silo_config c = small(250);
    silo_simulation s(c);
    const silo_result r = s.run();
    INFO("outcome " << r.outcome << " discharged " << r.discharged_grains << " remaining " << r.remaining_grains);
    CHECK(r.settled);
    CHECK(r.discharged_grains + r.remaining_grains == 250);
    std::set<std::uint32_t> ids;
    double mass = 0;
    for (const auto& rec : s.sys.removed_log) {
        CHECK(ids.insert(rec.id).second); // logged once
        mass += rec.mass;
    }
    for (std::size_t i = 0; i < s.sys.size(); ++i) CHECK(ids.insert(s.sys.id[i]).second); // not logged and present
    CHECK(ids.size() == 250);
    CHECK(*ids.rbegin() == 249);
    CHECK(mass == rel(r.discharged_mass).epsilon(1e-12));
    CHECK(r.discharged_grains > 150); // most of the silo emptied
    CHECK((r.outcome == "emptied" || r.outcome == "clogged"));
    // The bulk density of a settled random packing of spheres.
    CHECK(r.packing_fraction > 0.4); // a narrow silo (8 d): the wall layer is loose
    CHECK(r.packing_fraction < 0.66);
    // The static base carries at most the weight of the grains (the wall takes the rest).
    const double weight = 250 * grandis::grain_mass(c.physics) * 9.81;
    CHECK(r.base_pressure_static * grandis::silo_area(c.physics) < 1.02 * weight);
    CHECK(r.base_pressure_static * grandis::silo_area(c.physics) > 0.3 * weight);
}

TEST_CASE("restart from a checkpoint continues the identical trajectory") {
    for (int threads : {1, 2}) {
        silo_config c = small(120);
        c.threads = threads;
        c.physics.piston_mass = 0.01; // exercise the piston state too
        const std::string path = (std::filesystem::temp_directory_path() /
                                  ("grandis_dem_ckpt_" + std::to_string(threads) + ".bin")).string();
        silo_simulation a(c);
        const std::uint64_t k_save = 30000, k_end = 45000; // across settling, piston and discharge
        while (a.sys.step_count < k_save) a.advance();
        a.save(path);
        while (a.sys.step_count < k_end && a.ph != phase::done) a.advance();
        silo_simulation b = silo_simulation::restart(path, c);
        CHECK(b.sys.step_count == k_save);
        while (b.sys.step_count < a.sys.step_count) b.advance();
        INFO("phase " << phase_name(a.ph) << " removed " << a.sys.removed_log.size());
        CHECK(a.ph == b.ph);
        CHECK(a.sys.x == b.sys.x);
        CHECK(a.sys.z == b.sys.z);
        CHECK(a.sys.vz == b.sys.vz);
        CHECK(a.sys.wx == b.sys.wx);
        CHECK(a.sys.shear == b.sys.shear);
        CHECK(a.sys.piston_z == b.sys.piston_z);
        CHECK(a.sys.removed_log.size() == b.sys.removed_log.size());
        std::filesystem::remove(path);
    }
}

TEST_CASE("bad configurations are refused with the parameter named") {
    silo_config c = small(50);
    auto refuses = [&](const std::string& name, auto edit) {
        silo_config d = c;
        edit(d);
        try {
            silo_simulation s(d);
            FAIL("accepted a bad " << name);
        } catch (const grandis::invalid_parameter& e) {
            CHECK(e.parameter() == name);
        }
    };
    refuses("grains", [](silo_config& d) { d.grains = 0; });
    refuses("threads", [](silo_config& d) { d.threads = 0; });
    refuses("dt", [](silo_config& d) { d.dt = 1e-4; });
    refuses("dt", [](silo_config& d) { d.dt = -1; });
    refuses("silo_diameter", [](silo_config& d) { d.physics.silo.silo_diameter = 1.0e-3; d.physics.silo.orifice_diameter = 0.5e-3; d.physics.constants.k = 0; });
    refuses("restitution", [](silo_config& d) { d.physics.grains.restitution = 0; });
    refuses("piston_mass", [](silo_config& d) { d.reinsert = true; d.physics.piston_mass = 1; });
}
