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
