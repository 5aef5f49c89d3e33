cmake_minimum_required(VERSION 3.25)
# The version is written once, in include/grandis/core/version.hpp; the project takes it from there.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/grandis/core/version.hpp grandis_version_lines
     REGEX "^#define GRANDIS_VERSION_(MAJOR|MINOR|PATCH) [0-9]+$")
foreach(part MAJOR MINOR PATCH)
    string(REGEX MATCH "GRANDIS_VERSION_${part} ([0-9]+)" _ "${grandis_version_lines}")
    if(CMAKE_MATCH_1 STREQUAL "")
        message(FATAL_ERROR "include/grandis/core/version.hpp: no '#define GRANDIS_VERSION_${part} <number>'")
    endif()
    set(grandis_version_${part} ${CMAKE_MATCH_1})
endforeach()
project(grandis VERSION ${grandis_version_MAJOR}.${grandis_version_MINOR}.${grandis_version_PATCH}
        DESCRIPTION "Granular silo discharge theory" LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GRANDIS_WARNINGS_AS_ERRORS "Treat warnings in grandis' own targets as errors" OFF)
# What a build compiles besides the headers-only library. A user's build (the defaults)
# compiles the grandis program and the examples; the tests and the benchmarks are for the
# project's own checks (scripts/test.sh turns both on), as CMake's BUILD_TESTING.
option(GRANDIS_BUILD_PROGRAMS "Build the grandis program (apps/) and the examples" ${PROJECT_IS_TOP_LEVEL})
option(GRANDIS_BUILD_TESTS "Build the tests and register them with CTest (needs GRANDIS_BUILD_PROGRAMS)" OFF)
option(GRANDIS_BUILD_BENCHMARKS "Build the benchmarks (needs GRANDIS_BUILD_PROGRAMS)" OFF)
if((GRANDIS_BUILD_TESTS OR GRANDIS_BUILD_BENCHMARKS) AND NOT GRANDIS_BUILD_PROGRAMS)
    message(FATAL_ERROR "GRANDIS_BUILD_TESTS and GRANDIS_BUILD_BENCHMARKS need GRANDIS_BUILD_PROGRAMS=ON "
                        "(the tests run the grandis program and the examples)")
endif()
option(GRANDIS_SANITIZE "Build tests and examples with -fsanitize=address,undefined" OFF)
option(GRANDIS_PYTHON "Build the grandis Python module (pybind11, NumPy) and its tests" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(SUNDIALS 6.4 CONFIG)
find_package(OpenMP COMPONENTS CXX)

# ---- grandis::grandis: the closed forms; headers only, Eigen and Boost headers -------
add_library(grandis INTERFACE)
add_library(grandis::grandis ALIAS grandis)
target_include_directories(grandis INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(grandis INTERFACE cxx_std_20)
target_link_libraries(grandis INTERFACE Eigen3::Eigen Boost::headers)

# ---- grandis::dynamics: the M(t) models on CVODE -------------------------------------
if(SUNDIALS_FOUND)
    add_library(grandis_dynamics INTERFACE)
    add_library(grandis::dynamics ALIAS grandis_dynamics)
    set_target_properties(grandis_dynamics PROPERTIES EXPORT_NAME dynamics)
    target_link_libraries(grandis_dynamics INTERFACE grandis
        SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
        SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
endif()

# ---- grandis::dem: the DEM kernel (OpenMP when available) ----------------------------
add_library(grandis_dem INTERFACE)
add_library(grandis::dem ALIAS grandis_dem)
set_target_properties(grandis_dem PROPERTIES EXPORT_NAME dem)
target_link_libraries(grandis_dem INTERFACE grandis)
if(OpenMP_CXX_FOUND)
    target_link_libraries(grandis_dem INTERFACE OpenMP::OpenMP_CXX)
endif()

# ---- grandis::study: the validation study (study files, sealed point files, the
# scheduler, the report's aggregation): grandis::dem and grandis::dynamics, and
# nlohmann-json (Debian: nlohmann-json3-dev) for the points' JSON.
find_package(nlohmann_json 3.11 QUIET)
if(nlohmann_json_FOUND AND TARGET grandis_dynamics)
    add_library(grandis_study INTERFACE)
    add_library(grandis::study ALIAS grandis_study)
    set_target_properties(grandis_study PROPERTIES EXPORT_NAME study)
    target_link_libraries(grandis_study INTERFACE grandis_dem grandis_dynamics nlohmann_json::nlohmann_json)
endif()

# ---- install and package export ------------------------------------------------------
# A parent project that uses add_subdirectory(grandis) and does not want grandis' headers,
# CMake package and pkg-config file in its own install sets this OFF.
option(GRANDIS_INSTALL "Install grandis (headers, CMake package, grandis.pc, LICENSE)" ON)
# One export set per component, so that a consumer lacking SUNDIALS (or OpenMP) still
# gets grandis::grandis and a message naming what grandis::dynamics (grandis::dem) needs.
set(GRANDIS_HAS_DYNAMICS OFF)
set(GRANDIS_DEM_USES_OPENMP OFF)
set(GRANDIS_HAS_STUDY OFF)
if(TARGET grandis_dynamics)
    set(GRANDIS_HAS_DYNAMICS ON)
endif()
if(TARGET grandis_study)
    set(GRANDIS_HAS_STUDY ON)
endif()
if(OpenMP_CXX_FOUND)
    set(GRANDIS_DEM_USES_OPENMP ON)
endif()
if(GRANDIS_INSTALL)
    set(grandis_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/grandis)
    install(DIRECTORY include/grandis DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    install(TARGETS grandis EXPORT grandisTargets)
    install(EXPORT grandisTargets NAMESPACE grandis:: DESTINATION ${grandis_cmake_dir})
    if(TARGET grandis_dynamics)
        install(TARGETS grandis_dynamics EXPORT grandisDynamicsTargets)
        install(EXPORT grandisDynamicsTargets NAMESPACE grandis:: DESTINATION ${grandis_cmake_dir})
    endif()
    install(TARGETS grandis_dem EXPORT grandisDemTargets)
    install(EXPORT grandisDemTargets NAMESPACE grandis:: DESTINATION ${grandis_cmake_dir})
    if(TARGET grandis_study)
        install(TARGETS grandis_study EXPORT grandisStudyTargets)
        install(EXPORT grandisStudyTargets NAMESPACE grandis:: DESTINATION ${grandis_cmake_dir})
    endif()
    configure_package_config_file(cmake/grandisConfig.cmake.in
        ${CMAKE_CURRENT_BINARY_DIR}/grandisConfig.cmake
        INSTALL_DESTINATION ${grandis_cmake_dir})
    write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/grandisConfigVersion.cmake
        COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
    install(FILES ${CMAKE_CURRENT_BINARY_DIR}/grandisConfig.cmake
                  ${CMAKE_CURRENT_BINARY_DIR}/grandisConfigVersion.cmake
            DESTINATION ${grandis_cmake_dir})
    # pkg-config: grandis.pc (the closed forms: headers only; Eigen through its own eigen3.pc,
    # Boost's headers from a folder outside /usr/include only), grandis-dynamics.pc (SUNDIALS'
    # libraries, which Debian ships without .pc files) and grandis-dem.pc (OpenMP). No -std:
    # the headers need C++20 or later, the consumer picks its level (cxx_standard variable).
    set(GRANDIS_PC_CFLAGS "-I\${includedir}")
    foreach(dir IN LISTS Boost_INCLUDE_DIRS)
        if(dir AND NOT dir STREQUAL "/usr/include")
            string(APPEND GRANDIS_PC_CFLAGS " -I${dir}")
        endif()
    endforeach()
    set(grandis_pc_files grandis)
    if(TARGET grandis_dynamics)
        set(GRANDIS_PC_DYNAMICS_CFLAGS "")
        set(GRANDIS_PC_DYNAMICS_LIBS "")
        get_target_property(grandis_sundials_includes SUNDIALS::cvode_shared INTERFACE_INCLUDE_DIRECTORIES)
        foreach(dir IN LISTS grandis_sundials_includes)
            if(dir AND NOT dir STREQUAL "/usr/include")
                string(APPEND GRANDIS_PC_DYNAMICS_CFLAGS " -I${dir}")
            endif()
        endforeach()
        foreach(lib cvode nvecserial sunmatrixdense sunlinsoldense)
            get_target_property(location SUNDIALS::${lib}_shared LOCATION)
            get_filename_component(dir "${location}" DIRECTORY)
            if(dir AND NOT dir IN_LIST CMAKE_CXX_IMPLICIT_LINK_DIRECTORIES AND NOT GRANDIS_PC_DYNAMICS_LIBS MATCHES "-L${dir} ")
                string(APPEND GRANDIS_PC_DYNAMICS_LIBS "-L${dir} -Wl,-rpath,${dir} ")
            endif()
            string(APPEND GRANDIS_PC_DYNAMICS_LIBS "-lsundials_${lib} ")
        endforeach()
        string(STRIP "${GRANDIS_PC_DYNAMICS_LIBS}" GRANDIS_PC_DYNAMICS_LIBS)
        string(STRIP "${GRANDIS_PC_DYNAMICS_CFLAGS}" GRANDIS_PC_DYNAMICS_CFLAGS)
        list(APPEND grandis_pc_files grandis-dynamics)
    endif()
    set(GRANDIS_PC_DEM_FLAGS "")
    if(OpenMP_CXX_FOUND)
        set(GRANDIS_PC_DEM_FLAGS "${OpenMP_CXX_FLAGS}")
    endif()
    list(APPEND grandis_pc_files grandis-dem)
    foreach(pc IN LISTS grandis_pc_files)
        configure_file(cmake/${pc}.pc.in ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc @ONLY)
        install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
    endforeach()
    install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
endif()

# ---- the project's own programs: by default only when grandis is the top-level project
if(GRANDIS_BUILD_PROGRAMS)
    if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
        set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
    endif()
    # Every program of the project (the grandis program, examples, benchmarks, tests)
    # lands in one folder of the build tree.
    set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
    # Warnings and sanitizers for grandis' own targets only (not for consumers).
    add_library(grandis_project_options INTERFACE)
    target_compile_options(grandis_project_options INTERFACE -Wall -Wextra -Wpedantic
        $<$<BOOL:${GRANDIS_WARNINGS_AS_ERRORS}>:-Werror>)
    if(GRANDIS_SANITIZE)
        # GCC 12's -Wmaybe-uninitialized reports false positives inside libstdc++ (std::regex,
        # std::function) once the sanitizers' instrumentation is inlined: off for this build only.
        target_compile_options(grandis_project_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
            -fno-sanitize-recover=undefined $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
        target_link_options(grandis_project_options INTERFACE -fsanitize=address,undefined)
    endif()
    if(GRANDIS_BUILD_TESTS)
        find_package(doctest REQUIRED)
        enable_testing()
        add_subdirectory(tests)
    endif()
    add_subdirectory(apps)
    add_subdirectory(examples)
    add_subdirectory(docs)
    if(GRANDIS_BUILD_BENCHMARKS)
        add_subdirectory(benchmarks)
    endif()
endif()

# ---- the Python module (python/): optional, needs pybind11, NumPy and grandis::dynamics
if(GRANDIS_PYTHON)
    add_subdirectory(python)
endif()
