# The code shown in README.md, docs/*.md and docs/reports/*.md: each file here is built and run by CTest,
# and test_doc_snippets checks that the documents show these files verbatim.
function(grandis_add_snippet name)
    add_executable(snippet_${name} ${name}.cpp)
    target_link_libraries(snippet_${name} PRIVATE grandis_project_options ${ARGN})
    if(GRANDIS_BUILD_TESTS)
        add_test(NAME snippet_${name} COMMAND snippet_${name})
        set_tests_properties(snippet_${name} PROPERTIES LABELS "snippet;fast" TIMEOUT 120)
    endif()
endfunction()

grandis_add_snippet(closed_forms grandis::grandis)
grandis_add_snippet(invalid_input grandis::grandis)
grandis_add_snippet(custom_term grandis::grandis)
if(TARGET grandis::dynamics)
    grandis_add_snippet(discharge grandis::dynamics)
    grandis_add_snippet(choose_model grandis::dynamics)
    grandis_add_snippet(solver_reuse grandis::dynamics)
    grandis_add_snippet(custom_model grandis::dynamics)
    grandis_add_snippet(custom_term_discharge grandis::dynamics)
endif()
grandis_add_snippet(dem_silo grandis::dem)

# The documents show exactly these files (```cpp blocks tagged with the file's path).
if(NOT GRANDIS_BUILD_TESTS)
    return()
endif()
add_test(NAME doc_snippets COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_snippets.cmake)
set_tests_properties(doc_snippets PROPERTIES LABELS "snippet;fast")
