# The DEM kernel's tests: closed-form contact limits, conservation, neighbour search,
# protocol bookkeeping, checkpoint identity, time-step refusal. Each runs in seconds.
grandis_add_test(test_dem_contact SOURCES test_contact.cpp LIBS grandis::dem LABELS dem)
grandis_add_test(test_dem_kernel SOURCES test_kernel.cpp LIBS grandis::dem LABELS dem)
grandis_add_test(test_dem_silo SOURCES test_silo.cpp LIBS grandis::dem LABELS dem TIMEOUT 600)
# Threads that sleep at barriers: on a loaded 2-core CI machine, spinning OpenMP threads
# would steal the core from the thread they wait for (a 20x slowdown seen here).
set_tests_properties(test_dem_contact test_dem_kernel test_dem_silo PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# `grandis dem` contract: a tiny run prints the JSON summary; bad input exits 2 with the
# flag named on stderr (WILL_FAIL: the non-zero status is the expected outcome).
add_test(NAME dem_cli_json COMMAND $<TARGET_FILE:grandis_cli> dem --grains 80 --Ds 0.006 --Do 0.004 --t-max 0.05 --json)
set_tests_properties(dem_cli_json PROPERTIES LABELS dem ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE"
    PASS_REGULAR_EXPRESSION "\"grains\": 80, .*\"bulk_density\": .*\"base_pressure_static\": .*\"Q_mean\": .*\"discharge_time\": .*\"particle_steps_per_second\": .*\"threads\": 1}")
add_test(NAME dem_cli_bad_dt COMMAND $<TARGET_FILE:grandis_cli> dem --dt 1e-3)
set_tests_properties(dem_cli_bad_dt PROPERTIES LABELS dem WILL_FAIL TRUE)
add_test(NAME dem_cli_bad_dt_message COMMAND $<TARGET_FILE:grandis_cli> dem --dt 1e-3)
set_tests_properties(dem_cli_bad_dt_message PROPERTIES LABELS dem PASS_REGULAR_EXPRESSION "--dt = 0.001 is invalid")

# Checkpoints: bit flips, truncations, foreign files, impossible states and scene
# mismatches are refused; interrupted runs restart to the same files.
grandis_add_test(test_dem_checkpoint SOURCES test_checkpoint.cpp LIBS grandis::dem LABELS dem TIMEOUT 300)
set_tests_properties(test_dem_checkpoint PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
grandis_add_test(test_dem_interrupt SOURCES test_interrupt.cpp LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_interrupt PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_interrupt grandis_cli)

# The thread split follows the team OpenMP starts: once under OMP_THREAD_LIMIT=1, once
# nested in a parallel region (no limit, only that case).
grandis_add_test(test_dem_threads SOURCES test_threads.cpp LIBS grandis::dem LABELS dem)
set_tests_properties(test_dem_threads PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OMP_THREAD_LIMIT=1")
add_test(NAME test_dem_threads_nested COMMAND test_dem_threads --test-case=nested*)
set_tests_properties(test_dem_threads_nested PROPERTIES LABELS dem ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# A run records the threads that ran it (fewer under OMP_THREAD_LIMIT, not fewer under
# OMP_DYNAMIC); a restart on another count is refused by `grandis dem`.
grandis_add_test(test_dem_thread_record SOURCES test_thread_record.cpp LIBS grandis::dem LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_thread_record PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_thread_record grandis_cli)
set_tests_properties(test_dem_thread_record PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# A full disk (a file-size limit) stops `grandis dem` with exit status 3 naming the file
# and no temporary left; the restart from the last checkpoint writes the uninterrupted
# files. Atomic files keep the previous file when a write fails.
grandis_add_test(test_dem_io_failure SOURCES test_io_failure.cpp LIBS grandis::dem LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_io_failure PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_io_failure grandis_cli)
set_tests_properties(test_dem_io_failure PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# The Hooke law (hooke.hpp) through the kernel's loops: LIGGGHTS' coefficients, the force
# linear in the overlap, energy and restitution in collisions at any speed, a restart.
grandis_add_test(test_dem_hooke SOURCES test_hooke.cpp LIBS grandis::dem LABELS dem)
set_tests_properties(test_dem_hooke PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
# The Hooke law against LIGGGHTS on one small scene (skipped without liggghts on PATH).
grandis_add_test(test_dem_hooke_liggghts SOURCES test_hooke_liggghts.cpp LIBS grandis::dem LABELS dem TIMEOUT 120)
set_tests_properties(test_dem_hooke_liggghts PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# Histories advance once per step; a re-evaluation between steps keeps them.
grandis_add_test(test_dem_history SOURCES test_history.cpp LIBS grandis::dem LABELS dem)
set_tests_properties(test_dem_history PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# Run-time guards (non-finite, escaped, through a wall, overlap, lost grains) and the
# rules before the start (stiffness, load, dt).
grandis_add_test(test_dem_guards SOURCES test_guards.cpp LIBS grandis::dem LABELS dem)
set_tests_properties(test_dem_guards PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# `grandis dem` refusals before the start (flag named, exit 2, nothing on stdout).
grandis_add_test(test_dem_cli SOURCES test_dem_cli.cpp LABELS dem)
target_compile_definitions(test_dem_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_cli grandis_cli)
set_tests_properties(test_dem_cli PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# The files other tools read: VTK collections and geometry, one time origin, progress
# lines in logs, the bulk density of short columns, the fill flag.
grandis_add_test(test_dem_outputs SOURCES test_outputs.cpp LIBS grandis::dem LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_outputs PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_outputs grandis_cli)
set_tests_properties(test_dem_outputs PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
# A t_max whose step count the clock cannot count (beyond 2^50 dt) is refused by name.
add_test(NAME dem_cli_t_max_bound COMMAND $<TARGET_FILE:grandis_cli> dem --t-max 1e50 --reinsert)
set_tests_properties(dem_cli_t_max_bound PROPERTIES LABELS dem WILL_FAIL TRUE)
add_test(NAME dem_cli_t_max_bound_message COMMAND $<TARGET_FILE:grandis_cli> dem --t-max 1e50 --reinsert)
set_tests_properties(dem_cli_t_max_bound_message PROPERTIES LABELS dem
    PASS_REGULAR_EXPRESSION "--t-max = 1e\\+50 is invalid: valid range is \\[0, [0-9.e+]+\\] s: at most 2\\^50 steps of dt")

# --piston-end-height: a negative height is refused naming the flag.
add_test(NAME dem_cli_piston_end_height_message COMMAND $<TARGET_FILE:grandis_cli> dem --Mp 0.01 --piston-end-height -0.001)
set_tests_properties(dem_cli_piston_end_height_message PROPERTIES LABELS dem
    PASS_REGULAR_EXPRESSION "--piston-end-height = -0.001 is invalid: valid range is \\[0, inf\\) m")

# The LIGGGHTS deck with the heavy piston: what it writes, and (when `liggghts` is on
# PATH) that Debian's LIGGGHTS 3.8 runs it with the piston's dynamics right.
grandis_add_test(test_dem_liggghts SOURCES test_liggghts.cpp LIBS grandis::dem LABELS dem TIMEOUT 120)
# `grandis liggghts` writes the deck of a scene given with `grandis dem`'s flags and says
# how to run it; a bad scene flag exits 2 naming it.
add_test(NAME dem_cli_liggghts COMMAND $<TARGET_FILE:grandis_cli> liggghts --grains 80 --Ds 0.006 --Do 0.004 --Mp 0.01
         --t-max 0.05 --out ${CMAKE_CURRENT_BINARY_DIR}/liggghts_deck)
set_tests_properties(dem_cli_liggghts PROPERTIES LABELS dem
    PASS_REGULAR_EXPRESSION "wrote the LIGGGHTS deck .*/in.silo \\(80 grains, piston M_p = 0.01 kg, M_p g / A_s = 3469.5[0-9]* Pa.*mpirun -np N liggghts -in in.silo")
add_test(NAME dem_cli_liggghts_bad_mp COMMAND $<TARGET_FILE:grandis_cli> liggghts --Mp -1 --out ${CMAKE_CURRENT_BINARY_DIR}/liggghts_bad)
set_tests_properties(dem_cli_liggghts_bad_mp PROPERTIES LABELS dem WILL_FAIL TRUE)
add_test(NAME dem_cli_liggghts_bad_mp_message COMMAND $<TARGET_FILE:grandis_cli> liggghts --Mp -1 --out ${CMAKE_CURRENT_BINARY_DIR}/liggghts_bad)
set_tests_properties(dem_cli_liggghts_bad_mp_message PROPERTIES LABELS dem PASS_REGULAR_EXPRESSION "--Mp = -1 is invalid")

# A settled column held before the piston and continued with one equals the run of that
# piston from the start (the study runner shares one column per geometry and seed).
grandis_add_test(test_dem_settled SOURCES test_settled.cpp LIBS grandis::dem LABELS dem TIMEOUT 300)
set_tests_properties(test_dem_settled PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# `grandis study`: resumed after SIGKILL and SIGTERM to the uninterrupted results,
# finished points skipped, damaged ones run again, bad study files refused by line; the
# committed study files parse and the committed points are finished points of their scenes.
grandis_add_test(test_dem_study SOURCES test_study.cpp LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_study PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>"
                           GRANDIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_dem_study grandis_cli)
set_tests_properties(test_dem_study PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# The CLI checks above that are plain add_test() calls: fast (see tests/CMakeLists.txt).
set_property(TEST dem_cli_json dem_cli_bad_dt dem_cli_bad_dt_message test_dem_threads_nested
    dem_cli_t_max_bound dem_cli_t_max_bound_message dem_cli_piston_end_height_message
    dem_cli_liggghts dem_cli_liggghts_bad_mp dem_cli_liggghts_bad_mp_message APPEND PROPERTY LABELS fast)

# `grandis dem --scene summary.json` reruns a run to the same files byte for byte; flags
# override its fields; a missing, damaged or incomplete summary is refused naming the field.
grandis_add_test(test_dem_scene SOURCES test_scene.cpp LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_scene PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_scene grandis_cli)
set_tests_properties(test_dem_scene PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# ParaView's own PVD reader opens dem.pvd and geometry.pvd of a tiny run: time steps, point
# counts against the run's series.csv, discharged.csv and summary, the grain fields and
# their components, the walls, plug and piston. pvpython comes with python3-paraview
# (scripts/setup.sh installs it): without it the test fails, saying so, rather than
# being skipped.
find_program(GRANDIS_PVPYTHON NAMES pvpython pvbatch DOC "ParaView's Python (python3-paraview), for dem_paraview")
if(GRANDIS_PVPYTHON)
    add_test(NAME dem_paraview COMMAND ${GRANDIS_PVPYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_paraview.py
             $<TARGET_FILE:grandis_cli> ${CMAKE_CURRENT_BINARY_DIR}/paraview_run)
else()
    message(WARNING "pvpython not found (Debian: python3-paraview, installed by scripts/setup.sh): the test dem_paraview will fail")
    add_test(NAME dem_paraview COMMAND ${CMAKE_COMMAND} -E echo
             "dem_paraview FAILED: pvpython not found; install python3-paraview (scripts/setup.sh) and configure again")
    set_tests_properties(dem_paraview PROPERTIES WILL_FAIL TRUE)
endif()
set_tests_properties(dem_paraview PROPERTIES LABELS "dem;fast" TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# `grandis plot RUN_DIR`: the quick-look PNG of a tiny run (gnuplot, which scripts/setup.sh
# installs), and its refusals of what is not a run.
grandis_add_test(test_dem_plot SOURCES test_plot.cpp LABELS dem TIMEOUT 300)
target_compile_definitions(test_dem_plot PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dem_plot grandis_cli)
set_tests_properties(test_dem_plot PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
