# DEM benchmarks: speed (particle-steps per second) of grandis against LIGGGHTS in one
# run, and the physical comparison on the reference scene. Built by CI, run by hand
# (see docs/reports/dem_speed.md and docs/reports/dem_liggghts.md for the commands).
add_executable(dem_compare compare_liggghts.cpp)
target_link_libraries(dem_compare PRIVATE grandis::dem grandis_project_options)
add_executable(dem_sweep sweep.cpp)
target_link_libraries(dem_sweep PRIVATE grandis::dem grandis_project_options)
add_executable(dem_kernel_speed kernel_speed.cpp)
target_link_libraries(dem_kernel_speed PRIVATE grandis::dem grandis_project_options)
add_executable(dem_analyze analyze.cpp)
target_link_libraries(dem_analyze PRIVATE grandis::grandis grandis_project_options)
foreach(program dem_compare dem_sweep dem_kernel_speed dem_analyze)
    target_link_libraries(${program} PRIVATE grandis_program_support)
endforeach()
