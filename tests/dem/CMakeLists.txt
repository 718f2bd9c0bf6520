# The DEM kernel (modules/dem/dem_kernel.[ch]): the six verification cases
# of ../shared/reference/dem.md, clump geometry, breaking, conservation,
# split independence; built from core/tissue.c's layout.
cardem_add_check_test(test_dem_kernel SOURCES test_dem_kernel.c LIBS cardem_dem_kernel cardem_core OpenMP::OpenMP_C TIMEOUT 120)
target_include_directories(test_dem_kernel PRIVATE ${PROJECT_SOURCE_DIR}/core)
