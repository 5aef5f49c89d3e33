grandis_add_test(test_energy SOURCES test_balance.cpp test_components.cpp)
