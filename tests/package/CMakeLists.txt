# A tiny out-of-tree consumer, built both against an installed grandis (find_package)
# and with add_subdirectory. Runs as one CTest test that drives CMake.
add_test(NAME package_consumer
    COMMAND ${CMAKE_COMMAND}
        -DGRANDIS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
        -DGRANDIS_BUILD_DIR=${PROJECT_BINARY_DIR}
        -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
        -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
set_tests_properties(package_consumer PROPERTIES TIMEOUT 600 LABELS package)
