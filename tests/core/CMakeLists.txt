grandis_add_test(test_core SOURCES test_validation.cpp)
# The summed series: convergence to working precision, an error naming the function
# when the budget of terms is not enough.
grandis_add_test(test_series SOURCES test_series.cpp)
# Inputs that overflow together: the input named and its range given the others.
grandis_add_test(test_combined_rules SOURCES test_combined_rules.cpp)
# The portable uniform numbers of the DEM's insertion: the standard's engine check value,
# exact values at chosen bits, the uniform law's moments, and (libstdc++) the distribution.
grandis_add_test(test_random SOURCES test_random.cpp)
# The one CSV reader: header, rows and their lines, cells, numbers, unreadable files.
grandis_add_test(test_csv SOURCES test_csv.cpp)
# The paper's labels and printed numbers (core/equations.hpp) against docs/theory.md's label map.
grandis_add_test(test_equations SOURCES test_equations.cpp)
target_compile_definitions(test_equations PRIVATE GRANDIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The scene's parameter table (core/scene_parameters.hpp): every field once, unique names,
# flags and keys, each field's range in validate(), the checkpoint's order.
grandis_add_test(test_scene_parameters SOURCES test_scene_parameters.cpp)
