grandis_add_test(test_analysis SOURCES test_exponents.cpp)
# The study's fits (analysis/fits.hpp): interval coverage over seeded trials, exact
# recovery, degenerate data; fewer trials under the sanitizers (the band in the source).
grandis_add_test(test_analysis_fits SOURCES test_fits.cpp)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_analysis_fits PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
# Replicates (analysis/replicates.hpp): coverage of the mean, prediction and Welch ratio
# intervals over seeded normal replicates; Boost's t quantiles against a table.
grandis_add_test(test_analysis_replicates SOURCES test_replicates.cpp)
# Hold-out judging (analysis/holdout.hpp): the coverages against exact t probabilities over
# seeded log-normal replicates, cross-validation that never fits on the held-out group.
grandis_add_test(test_analysis_holdout SOURCES test_holdout.cpp)
