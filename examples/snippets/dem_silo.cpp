#include <grandis/dem/dem.hpp>        // links grandis::dem (OpenMP)
#include <grandis/dem/liggghts.hpp>   // the LIGGGHTS deck writer
#include <cstdio>
#include <filesystem>

int main() {
    grandis::dem::silo_config c;                // the paper's glass, d = 1 mm, D_s = 12 mm
    c.grains = 120;                             // a tiny column: two lattice layers
    c.physics.silo.orifice_diameter = 0.005;    // D_o = 5 d
    c.pour = false;                             // drop the whole lattice (LIGGGHTS reads this state)
    c.ke_threshold = 1e-8;                      // J per grain: settled sooner than the default 1e-10
    c.t_max = 0.1;                              // s of discharge
    c.progress = false;
    c.out_dir = "dem_silo_run";                 // series.csv, wall_profile.csv, discharged.csv
    grandis::dem::silo_simulation sim(c);       // checks every parameter (invalid_parameter)
    const grandis::dem::silo_result r = sim.run();
    std::printf("dt %.3g s, settled %s after %.3f s, static base pressure %.1f Pa\n", r.dt,
                r.settled ? "yes" : "no", r.settle_time, r.base_pressure_static);
    std::printf("%s after %.2f s of discharge: %zu grains (%.3g kg) discharged, %zu remain\n",
                r.outcome.c_str(), r.discharge_time, r.discharged_grains, r.discharged_mass, r.remaining_grains);

    // The same scene for LIGGGHTS: the same seed gives the same lattice, written before a run.
    grandis::dem::silo_simulation fresh(c);
    grandis::dem::liggghts_case lc;
    lc.settle_time = r.settle_time;             // settle as long as grandis did
    lc.static_window = c.static_window;
    lc.discharge_time = c.t_max;
    lc.slab_lo = r.slab_lo;
    lc.slab_hi = r.slab_hi;
    std::filesystem::create_directories("dem_silo_liggghts");
    grandis::dem::write_liggghts_case("dem_silo_liggghts", fresh, lc);   // in.silo, data.grains, 2 STL
    return r.settled && r.discharged_grains > 0 ? 0 : 1;
}
