# Installs grandis into a temporary prefix, then configures, builds and runs the consumer:
#  - through find_package(grandis CONFIG REQUIRED) and through add_subdirectory;
#  - through find_package(grandis 0.2 CONFIG REQUIRED COMPONENTS dynamics dem study), and the
#    guide's minimal consumer (examples/consumer/CMakeLists.txt);
#  - with SUNDIALS (OpenMP, nlohmann-json) hidden: COMPONENTS dynamics (dem, study) must fail
#    with a message that names it;
#  - through pkg-config: `-std=c++20 $(pkg-config --cflags grandis)` compiles the closed-form
#    consumer (Eigen's flags through Requires: eigen3, no -std of its own), grandis-dynamics
#    and grandis-dem compile and link the discharge and DEM snippets;
#  - as add_subdirectory with GRANDIS_INSTALL=OFF: the parent's install holds nothing of grandis.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
set(consumer_src ${CMAKE_CURRENT_LIST_DIR}/consumer)

function(run)
    execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
        message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
    endif()
endfunction()

# 1. install: a fresh configure of the headers-only install (no tests), into the prefix
run(${CMAKE_COMMAND} -S ${GRANDIS_SOURCE_DIR} -B ${WORK_DIR}/grandis-build -DCMAKE_INSTALL_PREFIX=${prefix} -DGRANDIS_BUILD_PROGRAMS=OFF
    -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
run(${CMAKE_COMMAND} --install ${WORK_DIR}/grandis-build)
foreach(f include/grandis/grandis.hpp include/grandis/core/version.hpp share/doc/grandis/LICENSE
          share/pkgconfig/grandis.pc lib/cmake/grandis/grandisConfig.cmake)
    if(NOT EXISTS ${prefix}/${f})
        message(FATAL_ERROR "install did not place ${f}")
    endif()
endforeach()

# 2. the consumer through find_package (with and without components) and add_subdirectory
foreach(mode find_package components subdirectory)
    set(build ${WORK_DIR}/consumer-${mode})
    set(extra "")
    if(mode STREQUAL "components")
        set(extra "-DCONSUMER_COMPONENTS=dynamics,dem,study")  # commas: a list would split in run()
    endif()
    set(cmode ${mode})
    if(mode STREQUAL "components")
        set(cmode find_package)
    endif()
    run(${CMAKE_COMMAND} -S ${consumer_src} -B ${build}
        -DCONSUMER_MODE=${cmode} -DGRANDIS_SOURCE_DIR=${GRANDIS_SOURCE_DIR} ${extra}
        -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
    run(${CMAKE_COMMAND} --build ${build})
    run(${build}/consumer)
    if(mode STREQUAL "components")
        execute_process(COMMAND ${build}/study_consumer WORKING_DIRECTORY ${build} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
        if(NOT rc EQUAL 0 OR NOT out MATCHES "1 geometry, g12")
            message(FATAL_ERROR "the study consumer (grandis::study): (${rc}) ${out} ${err}")
        endif()
    endif()
    message(STATUS "consumer via ${mode}: ok")
endforeach()

# 2b. the guide's minimal consumer (examples/consumer/CMakeLists.txt with the discharge
#     snippet as its main.cpp), against the installed grandis
set(guide_src ${WORK_DIR}/guide-consumer)
file(COPY ${GRANDIS_SOURCE_DIR}/examples/consumer/CMakeLists.txt DESTINATION ${guide_src})
configure_file(${GRANDIS_SOURCE_DIR}/examples/snippets/discharge.cpp ${guide_src}/main.cpp COPYONLY)
run(${CMAKE_COMMAND} -S ${guide_src} -B ${guide_src}/build -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
run(${CMAKE_COMMAND} --build ${guide_src}/build)
run(${guide_src}/build/silo)
message(STATUS "the guide's consumer (examples/consumer): ok")

# 3. a requested component whose dependency is hidden: the configure fails and names it
foreach(case "dynamics;SUNDIALS" "dem;OpenMP" "study;nlohmann_json")
    list(GET case 0 comp)
    list(GET case 1 dep)
    set(build ${WORK_DIR}/consumer-no-${dep})
    execute_process(COMMAND ${CMAKE_COMMAND} -S ${consumer_src} -B ${build}
            -DCONSUMER_MODE=find_package -DCONSUMER_COMPONENTS=${comp} -DCMAKE_DISABLE_FIND_PACKAGE_${dep}=ON
            -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
        RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(rc EQUAL 0)
        message(FATAL_ERROR "COMPONENTS ${comp} with ${dep} hidden: the configure succeeded\n${out}\n${err}")
    endif()
    if(NOT err MATCHES "${comp}: grandis::${comp} needs ${dep}")
        message(FATAL_ERROR "COMPONENTS ${comp} with ${dep} hidden: the message does not name ${dep}:\n${err}")
    endif()
    message(STATUS "consumer with ${dep} hidden: fails naming ${dep}: ok")
endforeach()

# 4. pkg-config: compile and run the closed-form consumer with `pkg-config --cflags grandis`
find_program(PKG_CONFIG_EXECUTABLE pkg-config)
if(PKG_CONFIG_EXECUTABLE)
    set(ENV{PKG_CONFIG_PATH} ${prefix}/share/pkgconfig)
    execute_process(COMMAND ${PKG_CONFIG_EXECUTABLE} --cflags grandis RESULT_VARIABLE rc
        OUTPUT_VARIABLE cflags ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
    separate_arguments(cflags_list UNIX_COMMAND "${cflags}")
    set(grandis_include "")
    foreach(flag IN LISTS cflags_list)
        if(flag MATCHES "^-I(.*)")
            set(dir "${CMAKE_MATCH_1}")
            if(EXISTS "${dir}/grandis/grandis.hpp")
                file(REAL_PATH "${dir}" grandis_include)
            endif()
        endif()
    endforeach()
    file(REAL_PATH "${prefix}/include" prefix_include)
    if(NOT rc EQUAL 0 OR cflags MATCHES "-std=" OR NOT cflags MATCHES "-I[^ ]*eigen3" OR NOT grandis_include STREQUAL prefix_include)
        message(FATAL_ERROR "pkg-config --cflags grandis: '${cflags}' (${rc}) ${err}: wants -I${prefix_include} and "
                            "Eigen's -I (Requires: eigen3), and no -std (the consumer picks C++20 or later)")
    endif()
    execute_process(COMMAND ${PKG_CONFIG_EXECUTABLE} --modversion grandis OUTPUT_VARIABLE pc_version
        OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT pc_version STREQUAL GRANDIS_VERSION)
        message(FATAL_ERROR "pkg-config --modversion grandis: '${pc_version}', the project's version is ${GRANDIS_VERSION}")
    endif()
    execute_process(COMMAND ${PKG_CONFIG_EXECUTABLE} --variable=cxx_standard grandis OUTPUT_VARIABLE pc_std
        OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT pc_std STREQUAL "20")
        message(FATAL_ERROR "pkg-config --variable=cxx_standard grandis: '${pc_std}', expected 20")
    endif()
    run(${CMAKE_CXX_COMPILER} -std=c++20 ${cflags_list} ${consumer_src}/main.cpp -o ${WORK_DIR}/consumer-pkgconfig)
    run(${WORK_DIR}/consumer-pkgconfig)
    message(STATUS "consumer via pkg-config (${cflags}): ok")
    # the parts: the discharge snippet (CVODE) runs; the DEM snippet (OpenMP) compiles and links
    foreach(case "grandis-dynamics;discharge;run" "grandis-dem;dem_silo;link")
        list(GET case 0 pc)
        list(GET case 1 snippet)
        list(GET case 2 what)
        execute_process(COMMAND ${PKG_CONFIG_EXECUTABLE} --cflags --libs ${pc} RESULT_VARIABLE rc
            OUTPUT_VARIABLE flags ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
        if(NOT rc EQUAL 0)
            message(FATAL_ERROR "pkg-config --cflags --libs ${pc}: (${rc}) ${err}")
        endif()
        separate_arguments(flags_list UNIX_COMMAND "${flags}")
        run(${CMAKE_CXX_COMPILER} -std=c++20 ${GRANDIS_SOURCE_DIR}/examples/snippets/${snippet}.cpp ${flags_list}
            -o ${WORK_DIR}/consumer-${pc})
        if(what STREQUAL "run")
            run(${WORK_DIR}/consumer-${pc})
        endif()
        message(STATUS "consumer via pkg-config ${pc} (${flags}): ok")
    endforeach()
else()
    message(FATAL_ERROR "pkg-config not found (Debian: pkg-config)")
endif()

# 5. add_subdirectory with GRANDIS_INSTALL=OFF: the parent's install has its program only
set(build ${WORK_DIR}/consumer-noinstall)
set(parent_prefix ${WORK_DIR}/parent-prefix)
run(${CMAKE_COMMAND} -S ${consumer_src} -B ${build} -DCONSUMER_MODE=subdirectory -DGRANDIS_INSTALL=OFF
    -DGRANDIS_SOURCE_DIR=${GRANDIS_SOURCE_DIR} -DCMAKE_INSTALL_PREFIX=${parent_prefix}
    -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
run(${CMAKE_COMMAND} --build ${build})
run(${CMAKE_COMMAND} --install ${build})
file(GLOB_RECURSE installed RELATIVE ${parent_prefix} ${parent_prefix}/*)
if(NOT installed STREQUAL "bin/consumer")
    message(FATAL_ERROR "GRANDIS_INSTALL=OFF: the parent's install holds more than bin/consumer: ${installed}")
endif()
message(STATUS "add_subdirectory with GRANDIS_INSTALL=OFF installs nothing of grandis: ok")
