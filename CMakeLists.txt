cmake_minimum_required(VERSION 3.25)
project(grandis VERSION 0.1.0 DESCRIPTION "Granular silo discharge theory" LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GRANDIS_WARNINGS_AS_ERRORS "Treat warnings in grandis' own targets as errors" OFF)
option(GRANDIS_BUILD_PROGRAMS "Build tests, examples and benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(GRANDIS_BUILD_BENCHMARKS "Build the benchmarks (with the programs)" ON)
option(GRANDIS_SANITIZE "Build tests and examples with -fsanitize=address,undefined" OFF)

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
set(grandis_export_targets grandis)

# ---- grandis::dynamics: the M(t) models on CVODE -------------------------------------
if(SUNDIALS_FOUND)
    add_library(grandis_dynamics INTERFACE)
    add_library(grandis::dynamics ALIAS grandis_dynamics)
    set_target_properties(grandis_dynamics PROPERTIES EXPORT_NAME dynamics)
    target_link_libraries(grandis_dynamics INTERFACE grandis
        SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
        SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
    list(APPEND grandis_export_targets grandis_dynamics)
endif()

# ---- grandis::dem: the DEM kernel (OpenMP when available) ----------------------------
add_library(grandis_dem INTERFACE)
add_library(grandis::dem ALIAS grandis_dem)
set_target_properties(grandis_dem PROPERTIES EXPORT_NAME dem)
target_link_libraries(grandis_dem INTERFACE grandis)
if(OpenMP_CXX_FOUND)
    target_link_libraries(grandis_dem INTERFACE OpenMP::OpenMP_CXX)
endif()
list(APPEND grandis_export_targets grandis_dem)

# ---- install and package export ------------------------------------------------------
install(DIRECTORY include/grandis DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ${grandis_export_targets} EXPORT grandisTargets)
install(EXPORT grandisTargets NAMESPACE grandis:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grandis)
configure_package_config_file(cmake/grandisConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/grandisConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grandis)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/grandisConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/grandisConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/grandisConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grandis)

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
        target_compile_options(grandis_project_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
            -fno-sanitize-recover=undefined)
        target_link_options(grandis_project_options INTERFACE -fsanitize=address,undefined)
    endif()
    find_package(doctest REQUIRED)
    enable_testing()
    add_subdirectory(tests)
    add_subdirectory(examples)
    if(GRANDIS_BUILD_BENCHMARKS)
        add_subdirectory(benchmarks)
    endif()
endif()
