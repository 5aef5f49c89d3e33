# A tiny out-of-tree consumer, built against an installed grandis (find_package, with and
# without COMPONENTS, pkg-config) and with add_subdirectory (and with GRANDIS_INSTALL=OFF);
# a component whose dependency is hidden must fail naming it. Runs as one CTest test that drives CMake.
add_test(NAME package_consumer
    COMMAND ${CMAKE_COMMAND}
        -DGRANDIS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
        -DGRANDIS_BUILD_DIR=${PROJECT_BINARY_DIR}
        -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
        -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
        -DGRANDIS_VERSION=${PROJECT_VERSION}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
set_tests_properties(package_consumer PROPERTIES TIMEOUT 600 LABELS "package;slow")

# The version header against the CMake project version, and `grandis --version`.
grandis_add_test(test_version SOURCES test_version.cpp)
target_compile_definitions(test_version PRIVATE GRANDIS_CMAKE_VERSION="${PROJECT_VERSION}"
    GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_version grandis_cli)

# The folders of include/grandis/ in layers, without cycles (docs/architecture.md).
add_test(NAME include_layers COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
set_tests_properties(include_layers PROPERTIES LABELS "package;fast")
