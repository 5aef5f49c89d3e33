# `docs`: the API reference by Doxygen (Debian: doxygen), defined when doxygen is found.
find_package(Doxygen QUIET)
if(NOT DOXYGEN_FOUND)
    message(STATUS "doxygen not found: no `docs` target (Debian: doxygen)")
    return()
endif()
# Folders or headers of include/grandis (relative paths) whose undocumented public API is
# reported but does not fail the target yet; each leaves this list once its warnings are fixed.
# Empty: every header is checked.
set(GRANDIS_DOCS_UNCHECKED)

set(include_root ${PROJECT_SOURCE_DIR}/include/grandis)
file(GLOB_RECURSE headers RELATIVE ${include_root} ${include_root}/*.hpp)
list(SORT headers)
set(checked "")
foreach(header IN LISTS headers)
    set(exempt FALSE)
    foreach(entry IN LISTS GRANDIS_DOCS_UNCHECKED)
        if(header STREQUAL entry OR header MATCHES "^${entry}/")
            set(exempt TRUE)
        endif()
    endforeach()
    if(NOT exempt)
        list(APPEND checked "${include_root}/${header}")
    endif()
endforeach()

list(JOIN checked " " GRANDIS_DOXYGEN_INPUT)
set(GRANDIS_DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
set(GRANDIS_DOCS_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/check)
set(GRANDIS_DOXYGEN_MAINPAGE "")
configure_file(Doxyfile.in ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile-check @ONLY)

# The reference: every header, with docs/api_mainpage.md as its main page.
set(GRANDIS_DOXYGEN_INPUT ${include_root})
set(GRANDIS_DOXYGEN_MAINPAGE ${CMAKE_CURRENT_SOURCE_DIR}/api_mainpage.md)
set(GRANDIS_DOXYGEN_WARN_AS_ERROR NO)
set(GRANDIS_DOCS_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/api)
configure_file(Doxyfile.in ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile @ONLY)

if(GRANDIS_DOCS_UNCHECKED)
    set(docs_scope "undocumented public API fails, except in (reported only): ${GRANDIS_DOCS_UNCHECKED}")
else()
    set(docs_scope "undocumented public API anywhere in include/grandis fails")
endif()
add_custom_target(docs
    COMMAND ${CMAKE_COMMAND} -E echo "docs: ${docs_scope}"
    COMMAND Doxygen::doxygen ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile-check
    COMMAND Doxygen::doxygen ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile
    COMMAND ${CMAKE_COMMAND} -E echo "docs: ${CMAKE_CURRENT_BINARY_DIR}/api/html/index.html"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    COMMENT "API reference (Doxygen)" VERBATIM)
