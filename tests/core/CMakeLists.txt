grandis_add_test(test_core SOURCES test_validation.cpp)
