grandis_add_test(test_stress SOURCES test_walters.cpp test_janssen.cpp)
