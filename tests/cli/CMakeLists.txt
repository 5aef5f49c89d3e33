# The grandis program's contract: JSON keys and values, exit status 2 with one line on
# stderr naming the flag and nothing on stdout, --help with units and defaults.
grandis_add_test(test_cli SOURCES test_cli.cpp)
target_compile_definitions(test_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_cli grandis_cli)
# predict over the whole range of accepted input (seeded property test through the
# program) and the contract for extreme inputs; fewer scenes under the sanitizers.
grandis_add_test(test_predict_input SOURCES test_predict_input.cpp)
target_compile_definitions(test_predict_input PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_predict_input PRIVATE GRANDIS_PROPERTY_SCENES=200)
endif()
add_dependencies(test_predict_input grandis_cli)
# The example and benchmark programs' contract (--help, --out, flags named in errors) and
# the CSV files' headers (first line, a unit in every numeric column).
grandis_add_test(test_examples SOURCES test_examples.cpp LABELS cli TIMEOUT 300)
target_compile_definitions(test_examples PRIVATE GRANDIS_SCALING_LAWS="$<TARGET_FILE:scaling_laws>"
    GRANDIS_CLI="$<TARGET_FILE:grandis_cli>" GRANDIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_examples scaling_laws grandis_cli)
if(TARGET grandis::dynamics)
    target_compile_definitions(test_examples PRIVATE GRANDIS_FIG2_DISCHARGE="$<TARGET_FILE:fig2_discharge>")
    add_dependencies(test_examples fig2_discharge)
endif()
if(GRANDIS_BUILD_BENCHMARKS)
    target_compile_definitions(test_examples PRIVATE GRANDIS_DEM_SWEEP="$<TARGET_FILE:dem_sweep>"
        GRANDIS_DEM_COMPARE="$<TARGET_FILE:dem_compare>" GRANDIS_DEM_ANALYZE="$<TARGET_FILE:dem_analyze>"
        GRANDIS_BENCH_CLOSED_FORM="$<TARGET_FILE:bench_closed_form>")
    add_dependencies(test_examples dem_sweep dem_compare dem_analyze bench_closed_form)
    if(TARGET grandis::dynamics)
        target_compile_definitions(test_examples PRIVATE
            GRANDIS_WORK_PRECISION="$<TARGET_FILE:bench_dynamics_work_precision>")
        add_dependencies(test_examples bench_dynamics_work_precision)
    endif()
endif()
# grandis fit on synthetic discharge logs (series.csv, the LIGGGHTS fix-print file).
grandis_add_test(test_fit_cli SOURCES test_fit.cpp LABELS cli)
target_compile_definitions(test_fit_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_fit_cli grandis_cli)
# grandis report on a synthetic study whose points follow known laws; grandis fit on a
# study point.
grandis_add_test(test_report_cli SOURCES test_report.cpp LABELS cli)
target_compile_definitions(test_report_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_report_cli grandis_cli)
# grandis fields on synthetic study points made from the theory's inertial discharge.
if(TARGET grandis::dynamics)
    grandis_add_test(test_fields_cli SOURCES test_fields.cpp LIBS grandis::dynamics LABELS cli)
    target_compile_definitions(test_fields_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
    if(GRANDIS_SANITIZE)
        target_compile_definitions(test_fields_cli PRIVATE GRANDIS_SANITIZE_BUILD=1)
    endif()
    add_dependencies(test_fields_cli grandis_cli)
endif()
# final_stage_dem on synthetic points (its fits recover the constants that made them).
grandis_add_test(test_final_stage_dem SOURCES test_final_stage_dem.cpp LABELS cli)
target_compile_definitions(test_final_stage_dem PRIVATE GRANDIS_FINAL_STAGE_DEM="$<TARGET_FILE:final_stage_dem>")
add_dependencies(test_final_stage_dem final_stage_dem)
# Output that cannot be written (a full disk, as a file-size limit; /dev/full): exit
# status 3 naming the file, no partial file left under its name.
grandis_add_test(test_cli_io_failure SOURCES test_io_failure.cpp LABELS cli)
target_compile_definitions(test_cli_io_failure PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_cli_io_failure grandis_cli)
