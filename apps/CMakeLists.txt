# The programs: `grandis` (apps/grandis/, one file per subcommand, flags -> library calls)
# and what every program of the project shares (apps/program_support.hpp and the flag
# parser apps/grandis/cli.hpp), which examples and benchmarks reach as
# grandis_program_support.
add_library(grandis_program_support INTERFACE)
target_include_directories(grandis_program_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# The grandis program: every apps/grandis/*.cpp is a subcommand (or main.cpp). It reads
# JSON (`grandis dem --scene summary.json`) with nlohmann-json (Debian: nlohmann-json3-dev),
# a dependency of the program only, not of the library's exported package.
find_package(nlohmann_json 3.11 REQUIRED)
file(GLOB grandis_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grandis/*.cpp)
add_executable(grandis_cli ${grandis_cli_sources})
set_target_properties(grandis_cli PROPERTIES OUTPUT_NAME grandis)
target_link_libraries(grandis_cli PRIVATE grandis::grandis grandis_project_options grandis_program_support
                      nlohmann_json::nlohmann_json)
if(TARGET grandis::dynamics)
    target_link_libraries(grandis_cli PRIVATE grandis::dynamics)
endif()
target_link_libraries(grandis_cli PRIVATE grandis::dem)
if(TARGET grandis::study)
    target_link_libraries(grandis_cli PRIVATE grandis::study)
endif()
if(GRANDIS_INSTALL)
    install(TARGETS grandis_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

