# Benchmarks measure speed as ratios taken in one run; they are built, not run, by CI.
foreach(part dynamics dem closed_form)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
        add_subdirectory(${part})
    endif()
endforeach()
