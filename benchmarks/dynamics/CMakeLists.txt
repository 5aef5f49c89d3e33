# Work-precision and sweep-throughput benchmarks of grandis::dynamics (built by CI, run
# by hand: see docs/performance.md).
if(NOT TARGET grandis::dynamics)
    return()
endif()
find_package(Threads REQUIRED)
add_executable(bench_dynamics_work_precision work_precision.cpp)
target_link_libraries(bench_dynamics_work_precision PRIVATE grandis::dynamics grandis_project_options Threads::Threads)
target_link_libraries(bench_dynamics_work_precision PRIVATE grandis_program_support)
