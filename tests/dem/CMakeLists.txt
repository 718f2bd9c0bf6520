# The DEM kernel (modules/dem/dem_kernel.[ch]): the six verification cases
# of docs/models/dem.md, clump geometry, breaking, conservation,
# split independence; built from core/tissue.c's layout.
cardem_add_check_test(test_dem_kernel SOURCES test_dem_kernel.c LIBS cardem_dem_kernel cardem_core OpenMP::OpenMP_C TIMEOUT 120)
target_include_directories(test_dem_kernel PRIVATE ${PROJECT_SOURCE_DIR}/core)

# The kernel side of the LAMMPS comparison (bench/dem_vs_lammps.sh); the
# test skips (77) when LAMMPS's lmp is not installed.
add_executable(dem_vs_lammps ${PROJECT_SOURCE_DIR}/bench/dem_vs_lammps.c)
target_link_libraries(dem_vs_lammps PRIVATE cardem_dem_kernel)
set_target_properties(dem_vs_lammps PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_test(NAME dem_vs_lammps COMMAND bash ${PROJECT_SOURCE_DIR}/bench/dem_vs_lammps.sh
  --kernel $<TARGET_FILE:dem_vs_lammps> --nx 16 --ny 14 --steps 2000 --dump-every 100)
set_tests_properties(dem_vs_lammps PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 ENVIRONMENT "${CARDEM_TEST_ENV}")

# The dem module through the command line (test_dem_module.py): rest,
# a shortened cell pulls, the modulus, the critical step, breaking, threads.
# Its test myofilament module lands in its own directory.
add_library(testmod_test_dem_sl MODULE test_dem_sl.c)
target_include_directories(testmod_test_dem_sl PRIVATE ${PROJECT_SOURCE_DIR}/include)
set_target_properties(testmod_test_dem_sl PROPERTIES PREFIX "" OUTPUT_NAME test_dem_sl C_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/modules)
target_link_options(testmod_test_dem_sl PRIVATE -Wl,--no-undefined)
foreach(case rest shorten modulus unstable breaking threads multirate massscale squeeze badlength zeroshear electrics implicit damping)
  add_test(NAME dem_${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_dem_module.py ${case}
                   $<TARGET_FILE:cardem> "${CMAKE_CURRENT_BINARY_DIR}/modules:${CMAKE_BINARY_DIR}/tests/modules"
                   ${CMAKE_CURRENT_BINARY_DIR}/work_${case})
  set_tests_properties(dem_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()
