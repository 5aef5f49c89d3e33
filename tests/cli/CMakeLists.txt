# The grandis program's contract: JSON keys and values, exit status 2 with one line on
# stderr naming the flag and nothing on stdout, --help with units and defaults.
grandis_add_test(test_cli SOURCES test_cli.cpp)
target_compile_definitions(test_cli PRIVATE GRANDIS_CLI="$<TARGET_FILE:grandis_cli>")
add_dependencies(test_cli grandis_cli)
