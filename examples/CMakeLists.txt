# Example programs (each one file).
add_executable(scaling_laws scaling_laws.cpp)
target_link_libraries(scaling_laws PRIVATE grandis::grandis grandis_project_options grandis_program_support)

# The paper's Fig. 2 from the theory (grandis::dynamics); renders with docs/figures/fig2_theory.gp.
if(TARGET grandis::dynamics)
    add_executable(fig2_discharge fig2_discharge.cpp)
    target_link_libraries(fig2_discharge PRIVATE grandis::dynamics grandis_project_options grandis_program_support)
endif()

# Run only by the slow test test_examples: left out of a build without the slow tests.
if(DEFINED GRANDIS_BUILD_SLOW_TESTS AND NOT GRANDIS_BUILD_SLOW_TESTS)
    set_target_properties(scaling_laws PROPERTIES EXCLUDE_FROM_ALL TRUE)
    if(TARGET fig2_discharge)
        set_target_properties(fig2_discharge PROPERTIES EXCLUDE_FROM_ALL TRUE)
    endif()
endif()

# The code shown in README.md and docs/*.md (built and run by CTest).
add_subdirectory(snippets)

# The final-stage variants against DEM points (docs/figures/final_stage.sh runs it).
add_executable(final_stage_dem final_stage_dem.cpp)
target_link_libraries(final_stage_dem PRIVATE grandis::grandis grandis_project_options)
# The final-stage variants judged by prediction on held-out sweeps (docs/figures/final_stage_judge.sh).
add_executable(final_stage_judge final_stage_judge.cpp)
target_link_libraries(final_stage_judge PRIVATE grandis::grandis grandis_project_options)
