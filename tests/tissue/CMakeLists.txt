# The tissue layout, bonding rule and neighbour graph (core/tissue.c).
cardem_add_check_test(test_tissue SOURCES test_tissue.c LIBS cardem_core TIMEOUT 120)
target_include_directories(test_tissue PRIVATE ${PROJECT_SOURCE_DIR}/core)
