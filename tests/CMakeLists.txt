# Each test program is one doctest executable registered with CTest. Folders mirror
# include/grandis/. Sub-projects add themselves with grandis_add_test().

function(grandis_add_test name)
    cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
    target_link_libraries(${name} PRIVATE grandis::grandis grandis_project_options grandis_doctest_main ${ARG_LIBS})
    add_test(NAME ${name} COMMAND ${name})
    if(ARG_TIMEOUT)
        set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
    endif()
    if(ARG_LABELS)
        set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
    endif()
endfunction()

add_library(grandis_doctest_main STATIC doctest_main.cpp)
target_link_libraries(grandis_doctest_main PUBLIC doctest::doctest)

foreach(part core stress rheology energy flow analysis dynamics dem cli package)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
        add_subdirectory(${part})
    endif()
endforeach()
