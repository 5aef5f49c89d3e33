# The grandis program's contract: JSON keys and values, exit status 2 with one line on
# stderr naming the flag and nothing on stdout.
add_test(NAME cli_predict
    COMMAND ${CMAKE_COMMAND} -DGRANDIS=$<TARGET_FILE:grandis_cli> -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_predict.cmake)
set_tests_properties(cli_predict PROPERTIES LABELS cli)
