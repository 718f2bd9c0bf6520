# bench/: benchmarks, run by hand (bench/run_*.sh; bench/README.md). Their
# executables are built by default, and each script's --quick smoke run is a
# ctest test (label bench, below), so that the benches cannot rot; the
# numbers of those runs are not for the record.
#
#   membw      STREAM-style copy/triad bandwidth, OpenMP, 1 and N threads
#   mathbench  ns per scalar exp/expm1/log/sqrt call and per division
#   gather_bench  ns per 8-lane AVX-512 gather against eight scalar loads
add_executable(membw membw.c)
# Keep the copy loop a loop: a memcpy call would use non-temporal stores
# for large sizes and so measure something other than ordinary stores.
target_compile_options(membw PRIVATE -fno-tree-loop-distribute-patterns)
target_link_libraries(membw PRIVATE OpenMP::OpenMP_C)

add_executable(mathbench mathbench.c)
# Scalar calls, as the module makes them (same flags, no -ffast-math, no
# vector math; sqrt inlined as sqrtsd as in the module).
target_compile_options(mathbench PRIVATE -fno-tree-vectorize)
target_link_libraries(mathbench PRIVATE m)

add_executable(gather_bench gather_bench.c)

target_compile_definitions(membw PRIVATE _GNU_SOURCE)
target_compile_definitions(mathbench PRIVATE _GNU_SOURCE)
target_compile_definitions(gather_bench PRIVATE _GNU_SOURCE)
set_target_properties(membw mathbench gather_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_custom_target(bench DEPENDS membw mathbench gather_bench cardem courtemanche1998 colman2013 courtemanche1998_cdm)

# dem_kernel_bench: the DEM kernel alone on M.yaml's tissue (1 and 2
# threads, bond-steps/s; bench/README.md). ctest dem_bench_kernel_quick runs
# it through run_bond_kernel_bench.sh --quick.
add_executable(dem_kernel_bench dem_kernel_bench.c)
target_include_directories(dem_kernel_bench PRIVATE ${PROJECT_SOURCE_DIR}/core ${PROJECT_SOURCE_DIR}/modules/dem)
target_link_libraries(dem_kernel_bench PRIVATE cardem_dem_kernel cardem_core OpenMP::OpenMP_C)
set_target_properties(dem_kernel_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_dependencies(bench dem_kernel_bench)

# The --quick runs (bench/quick_test.sh: the script exits 0 and writes its
# report, with numbers and the rows named by --expect; --lammps rows only
# when lmp is installed). One bench at a time (RESOURCE_LOCK): each uses
# both cores; ~10-25 s each on 2 shared cores.
if(BUILD_TESTING)
  set(_bench_out ${CMAKE_BINARY_DIR}/bench)
  function(cardem_bench_quick_test name report)
    add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/quick_test.sh ${_bench_out}/${report} ${ARGN})
    set_tests_properties(${name} PROPERTIES LABELS bench TIMEOUT 300 RESOURCE_LOCK cardem_bench
                         ENVIRONMENT "CARDEM_BUILD=${CMAKE_BINARY_DIR};OMP_WAIT_POLICY=passive")
  endfunction()
  set(_b ${CMAKE_CURRENT_SOURCE_DIR})
  cardem_bench_quick_test(crn_bench_quick courtemanche1998-rush_larsen-direct_bench.md
    --expect "^\\| 2 \\| [0-9]+ \\| [0-9.e+]+ \\|" -- ${_b}/run_crn_bench.sh --quick --no-build)
  cardem_bench_quick_test(modelgen_bench_quick modelgen_bench.md
    --expect "^\\| 2 \\| [0-9.e+]+ \\| [0-9.e+]+ \\| [0-9.]+ \\| [0-9.e+]+ \\|" -- ${_b}/run_modelgen_bench.sh --quick)
  cardem_bench_quick_test(em_bench_quick em_bench.md
    --expect "^\\| rice2008 \\| em_drv_rice - em_drv \\| -?[0-9.]+ \\|" -- ${_b}/run_em_bench.sh --quick --no-build)
  cardem_bench_quick_test(rice_simd_bench_quick rice_simd_bench.md
    --expect "^auto +20000 +2 +[0-9.]+ " -- ${_b}/run_rice_simd_bench.sh --quick)
  cardem_bench_quick_test(simd_ab_quick simd_ab.md
    --expect "^\\| 60x20 \\| 2 \\| [0-9]+ \\| [0-9.]+ \\| [0-9.]+ \\|" -- ${_b}/run_simd_ab.sh --quick)
  cardem_bench_quick_test(tissue_bench_quick tissue_bench.md
    --expect "^\\| 2 \\| [0-9.e+]+ \\| [0-9]+ \\|" --expect "^all_identical=1"
    -- ${_b}/run_tissue_bench.sh --quick --no-build)
  cardem_bench_quick_test(dem_bench_kernel_quick bond_kernel_bench.md
    --expect "^\\| kernel \\| [0-9.e+]+ \\| [0-9.e+]+ \\|" --lammps "^\\| kernel / LAMMPS \\| [0-9.]+ \\| [0-9.]+ \\|"
    -- ${_b}/run_bond_kernel_bench.sh --quick --no-build)
  cardem_bench_quick_test(dem_bench_quick dem_bench.md
    --expect "^\\| explicit \\| 2 \\| [0-9.]+ \\([0-9]+ DEM step" --expect "^\\| implicit \\| 2 \\| 1 \\(1 DEM step"
    --expect "^\\| 2 \\| 2 \\| [0-9.]+ \\([0-9]+\\) \\| [0-9]+ \\([0-9.e+]+\\) \\| [0-9.e+-]+ \\|" --expect "^all_identical=1"
    --lammps "^\\| 2 \\| [0-9.e+]+ \\| [0-9.e+]+ \\| [0-9.]+ \\|"
    -- ${_b}/run_dem_bench.sh --quick --no-build)
endif()
