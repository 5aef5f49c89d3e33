grandis_add_test(test_rheology SOURCES test_rheology.cpp)
