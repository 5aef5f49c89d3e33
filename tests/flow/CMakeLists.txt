grandis_add_test(test_flow SOURCES test_flow_laws.cpp)
# Least squares on centred data (core/least_squares.hpp) and the fits that use it; the
# timeout catches a fit that does not return.
grandis_add_test(test_least_squares SOURCES test_least_squares.cpp TIMEOUT 60)
