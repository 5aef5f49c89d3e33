grandis_add_test(test_rheology SOURCES test_rheology.cpp)
grandis_add_test(test_rheology_flat_base SOURCES test_flat_base.cpp)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_rheology_flat_base PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
# The friction hill (rheology/friction_hill.hpp): the load identity against Gauss-Kronrod
# quadrature over seeded layers, the thick- and thin-layer limits.
grandis_add_test(test_rheology_friction_hill SOURCES test_friction_hill.cpp)
if(GRANDIS_SANITIZE)
    target_compile_definitions(test_rheology_friction_hill PRIVATE GRANDIS_SANITIZE_BUILD=1)
endif()
