grandis_add_test(test_stress SOURCES test_walters.cpp test_janssen.cpp)
# The stresses over the whole range of finite inputs (extreme tan(delta), columns up to
# 1e308 m, negative depths refused).
grandis_add_test(test_walters_range SOURCES test_walters_range.cpp)
