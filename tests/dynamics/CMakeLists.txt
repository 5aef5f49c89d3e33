# grandis::dynamics tests: each program runs in seconds (Release) so that the sanitizer
# run of CI stays short; they count right-hand-side evaluations, never time.
if(NOT TARGET grandis::dynamics)
    message(STATUS "grandis: SUNDIALS not found, dynamics tests skipped")
    return()
endif()
grandis_add_test(test_dynamics_models SOURCES test_models.cpp LIBS grandis::dynamics LABELS dynamics)
grandis_add_test(test_dynamics_cvode SOURCES test_cvode.cpp LIBS grandis::dynamics LABELS dynamics)
grandis_add_test(test_dynamics_quadrature SOURCES test_quadrature.cpp LIBS grandis::dynamics LABELS dynamics)
grandis_add_test(test_dynamics_solvers SOURCES test_solvers.cpp LIBS grandis::dynamics LABELS dynamics)
grandis_add_test(test_dynamics_inertial SOURCES test_inertial.cpp LIBS grandis::dynamics LABELS dynamics)
# `grandis discharge` (apps/grandis/discharge.cpp); grandis_cli is defined later, in
# apps/, which the generator expression and the dependency allow.
grandis_add_test(test_dynamics_cli SOURCES test_cli_discharge.cpp LIBS grandis::dynamics LABELS "dynamics;cli")
target_compile_definitions(test_dynamics_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_dynamics_cli grandis_cli)
grandis_add_test(test_dynamics_multiprecision SOURCES test_multiprecision.cpp LIBS grandis::dynamics LABELS dynamics)
# Where a column stops, against a brute-force scan of H over random scenes.
grandis_add_test(test_dynamics_arrest SOURCES test_arrest.cpp LIBS grandis::dynamics LABELS dynamics)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_dynamics_arrest PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
# Models of one and three components through the same solvers (the state size is a
# template parameter).
grandis_add_test(test_dynamics_state_size SOURCES test_state_size.cpp LIBS grandis::dynamics LABELS dynamics)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_dynamics_state_size PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
grandis_add_test(test_dynamics_random_scenes SOURCES test_random_scenes.cpp LIBS grandis::dynamics LABELS dynamics)
# solver::automatic (the default): its choice, its fallbacks and its accuracy over wide scenes.
grandis_add_test(test_dynamics_automatic SOURCES test_automatic.cpp LIBS grandis::dynamics LABELS dynamics)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_dynamics_automatic PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
# Any balance (extended with plus(), a final-stage variant) through every solver.
grandis_add_test(test_dynamics_balances SOURCES test_balances.cpp LIBS grandis::dynamics LABELS dynamics)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_dynamics_balances PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
# The sweep runs 2500 scenes in Release; the sanitizer build runs a tenth of them.
grandis_add_test(test_dynamics_sweep SOURCES test_sweep.cpp LIBS grandis::dynamics LABELS dynamics)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_dynamics_sweep PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
# Scenes over the whole range of the flags: dopri5 and the quadrature against the
# long-double quadrature and dopri5 at 1e-11.
# The timeout turns a solver that never returns (an underflowing outflow) into a failure.
grandis_add_test(test_dynamics_wide_scenes SOURCES test_wide_scenes.cpp LIBS grandis::dynamics LABELS dynamics TIMEOUT 120)
# A rate-dependent balance (mu(I) on the side wall) in time: every solver against the
# quadrature of its own Q(M); a constant friction gives the paper's discharge; arrests.
grandis_add_test(test_dynamics_rate_dependent SOURCES test_rate_dependent_discharge.cpp LIBS grandis::dynamics LABELS dynamics)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_dynamics_rate_dependent PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
