# Installs grandis into a temporary prefix, then configures, builds and runs the consumer
# twice: through find_package(grandis CONFIG REQUIRED) and through add_subdirectory.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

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
if(NOT EXISTS ${prefix}/include/grandis/grandis.hpp)
    message(FATAL_ERROR "install did not place include/grandis/grandis.hpp")
endif()

foreach(mode find_package subdirectory)
    set(build ${WORK_DIR}/consumer-${mode})
    run(${CMAKE_COMMAND} -S ${CMAKE_CURRENT_LIST_DIR}/consumer -B ${build}
        -DCONSUMER_MODE=${mode} -DGRANDIS_SOURCE_DIR=${GRANDIS_SOURCE_DIR}
        -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
    run(${CMAKE_COMMAND} --build ${build})
    run(${build}/consumer)
    message(STATUS "consumer via ${mode}: ok")
endforeach()
