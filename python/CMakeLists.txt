# The grandis Python module: python/grandis_module.cpp with pybind11 (Debian's
# pybind11-dev) for the interpreter Python3_EXECUTABLE (default: the first python3 found;
# scripts/test.sh passes /usr/bin/python3, Debian's, where python3-numpy lives).
if(GRANDIS_SANITIZE)
    message(FATAL_ERROR "GRANDIS_PYTHON with GRANDIS_SANITIZE: a module built with -fsanitize cannot be loaded "
                        "by an uninstrumented python3; configure the sanitizer build with -DGRANDIS_PYTHON=OFF")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG)
if(NOT pybind11_FOUND)
    message(FATAL_ERROR "GRANDIS_PYTHON needs pybind11 (Debian: apt-get install pybind11-dev)")
endif()
if(NOT TARGET grandis::dynamics)
    message(FATAL_ERROR "GRANDIS_PYTHON needs SUNDIALS (grandis::dynamics); Debian: apt-get install libsundials-dev")
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy"
                RESULT_VARIABLE grandis_numpy_missing OUTPUT_QUIET ERROR_QUIET)
if(grandis_numpy_missing)
    message(FATAL_ERROR "GRANDIS_PYTHON needs NumPy for ${Python3_EXECUTABLE} (Debian: apt-get install "
                        "python3-numpy, and -DPython3_EXECUTABLE=/usr/bin/python3 if another python3 comes first on PATH)")
endif()

# The package as pip installs it: <build>/python/grandis/ holds __init__.py, the stubs,
# py.typed and the compiled extension _grandis, so PYTHONPATH=<build>/python imports it.
# NO_EXTRAS: no link-time optimisation (its late -Wstringop-overflow false positives in
# libstdc++ would break -Werror, and it doubles the build time on two cores).
pybind11_add_module(grandis_python MODULE NO_EXTRAS grandis_module.cpp)
set(grandis_python_package_dir ${PROJECT_BINARY_DIR}/python/grandis)
set_target_properties(grandis_python PROPERTIES OUTPUT_NAME _grandis
    LIBRARY_OUTPUT_DIRECTORY ${grandis_python_package_dir})
set(grandis_python_files __init__.py __init__.pyi py.typed)
foreach(file IN LISTS grandis_python_files)
    configure_file(grandis/${file} ${grandis_python_package_dir}/${file} COPYONLY)
endforeach()
# A module grandis.*.so left in <build>/python by an older build would sit beside the package.
file(GLOB grandis_stale_module ${PROJECT_BINARY_DIR}/python/grandis.*.so)
if(grandis_stale_module)
    file(REMOVE ${grandis_stale_module})
endif()
# pybind11's and Python's headers come from imported targets, hence as SYSTEM: -Werror
# applies to grandis' own code only.
target_link_libraries(grandis_python PRIVATE grandis::grandis grandis::dynamics grandis::dem grandis::study)
if(TARGET grandis_project_options)
    target_link_libraries(grandis_python PRIVATE grandis_project_options)
endif()

if(GRANDIS_BUILD_TESTS)
    # The suite (python -m unittest) with the module on PYTHONPATH and the grandis program
    # it compares against in GRANDIS_CLI; the guide's example script runs in it too.
    add_test(NAME python_grandis
             COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/tests -v)
    set_tests_properties(python_grandis PROPERTIES
        ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;GRANDIS_CLI=$<TARGET_FILE:grandis_cli>;MPLBACKEND=Agg;GRANDIS_EXAMPLES=${CMAKE_CURRENT_SOURCE_DIR}/examples;GRANDIS_PYTHON_DOC=${PROJECT_SOURCE_DIR}/docs/python.md;PYTHONDONTWRITEBYTECODE=1"
        LABELS "python;slow" TIMEOUT 300)

    # The package the Python way: a wheel built offline (python3 -m build --no-isolation,
    # one compile of the module), installed into a fresh venv that sees the system's NumPy;
    # the venv's interpreter imports it, checks its version against the project's and runs
    # the docs' example. Label `package` (with the install and export tests).
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import build, ensurepip, pybind11, setuptools, venv, wheel"
                    RESULT_VARIABLE grandis_python_build_missing OUTPUT_QUIET ERROR_QUIET)
    if(grandis_python_build_missing)
        # Without them the test fails, saying what to install, rather than being skipped.
        message(WARNING "${Python3_EXECUTABLE} lacks build, setuptools, wheel, pybind11 or venv (Debian: "
                        "apt-get install python3-build python3-setuptools python3-wheel python3-pybind11 "
                        "python3-venv python3-pip, as scripts/setup.sh does): the test python_package will fail")
        add_test(NAME python_package COMMAND ${CMAKE_COMMAND} -E echo
                 "python_package FAILED: ${Python3_EXECUTABLE} lacks build, setuptools, wheel, pybind11 or venv; run scripts/setup.sh and configure again")
        set_tests_properties(python_package PROPERTIES WILL_FAIL TRUE)
    else()
        add_test(NAME python_package
                 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/package.sh ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}
                         ${PROJECT_VERSION})
    endif()
    set_tests_properties(python_package PROPERTIES LABELS "python;package;slow" TIMEOUT 1200)
endif()

# Installed where Debian's python3 looks for site packages under the prefix
# (/usr/local/lib/python3.X/dist-packages by default); GRANDIS_PYTHON_INSTALL_DIR moves it.
set(GRANDIS_PYTHON_INSTALL_DIR "lib/python3.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where `cmake --install` puts the grandis Python module (relative to the prefix, or absolute)")
if(NOT DEFINED GRANDIS_INSTALL OR GRANDIS_INSTALL)
    install(TARGETS grandis_python LIBRARY DESTINATION ${GRANDIS_PYTHON_INSTALL_DIR}/grandis)
    list(TRANSFORM grandis_python_files PREPEND grandis/ OUTPUT_VARIABLE grandis_python_sources)
    install(FILES ${grandis_python_sources} DESTINATION ${GRANDIS_PYTHON_INSTALL_DIR}/grandis)
endif()
