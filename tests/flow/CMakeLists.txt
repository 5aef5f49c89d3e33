grandis_add_test(test_flow SOURCES test_flow_laws.cpp)
