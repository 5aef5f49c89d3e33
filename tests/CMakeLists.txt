# Each test program is one doctest executable registered with CTest. Folders mirror
# include/grandis/. Sub-projects add themselves with grandis_add_test().

# Every test carries the label `fast` or `slow`. `ctest -L fast` runs the whole suite but
# the tests below in under two minutes of CPU (2 cores: about one minute); `ctest -L slow`
# runs these (seconds of a release build's run on 2 cores, the suite run with -j2):
#   package_consumer 49 (CMake configures and builds a consumer), test_dynamics_sweep 47
#   (2500 scenes), test_examples 13, python_grandis 11, test_dem_settled 11,
#   test_dem_outputs 10, test_dem_study 8; python_package builds and installs a wheel.
# A test added with grandis_add_test() is fast unless its name is in this list; tests added
# with add_test() set their label beside it.
set(GRANDIS_SLOW_TESTS test_dynamics_sweep test_examples test_dem_settled test_dem_outputs test_dem_study)
# GRANDIS_BUILD_SLOW_TESTS=OFF leaves the slow test programs out of the default build and
# disables their tests (ctest lists them as "Not Run (Disabled)"): scripts/test.sh's
# sanitizer pass runs the fast suite only, the release pass before it runs everything.
option(GRANDIS_BUILD_SLOW_TESTS "Build and run the tests labelled slow" ON)

function(grandis_add_test name)
    cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
    target_link_libraries(${name} PRIVATE grandis::grandis grandis_project_options grandis_doctest_main ${ARG_LIBS})
    add_test(NAME ${name} COMMAND ${name})
    if(ARG_TIMEOUT)
        set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
    endif()
    if(name IN_LIST GRANDIS_SLOW_TESTS)
        list(APPEND ARG_LABELS slow)
        if(NOT GRANDIS_BUILD_SLOW_TESTS)
            set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL TRUE)
            set_tests_properties(${name} PROPERTIES DISABLED TRUE)
        endif()
    else()
        list(APPEND ARG_LABELS fast)
    endif()
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

add_library(grandis_doctest_main STATIC doctest_main.cpp)
target_link_libraries(grandis_doctest_main PUBLIC doctest::doctest)

foreach(part core stress rheology energy flow analysis dynamics dem study cli package)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
        add_subdirectory(${part})
    endif()
endforeach()
