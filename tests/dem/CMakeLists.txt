# The DEM kernel's tests: closed-form contact limits, conservation, neighbour search,
# protocol bookkeeping, checkpoint identity, time-step refusal. Each runs in seconds.
grandis_add_test(test_dem_contact SOURCES test_contact.cpp LIBS grandis::dem LABELS dem)
grandis_add_test(test_dem_kernel SOURCES test_kernel.cpp LIBS grandis::dem LABELS dem)
grandis_add_test(test_dem_silo SOURCES test_silo.cpp LIBS grandis::dem LABELS dem TIMEOUT 600)
# Threads that sleep at barriers: on a loaded 2-core CI machine, spinning OpenMP threads
# would steal the core from the thread they wait for (a 20x slowdown seen here).
set_tests_properties(test_dem_contact test_dem_kernel test_dem_silo PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
