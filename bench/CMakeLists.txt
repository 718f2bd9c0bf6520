# bench/: benchmarks, run by hand (bench/run_crn_bench.sh); never ctest tests,
# and not built by default (`cmake --build build --target bench`).
#
#   membw      STREAM-style copy/triad bandwidth, OpenMP, 1 and N threads
#   mathbench  ns per scalar exp/expm1/log/sqrt call and per division
add_executable(membw EXCLUDE_FROM_ALL membw.c)
# Keep the copy loop a loop: a memcpy call would use non-temporal stores
# for large sizes and so measure something other than ordinary stores.
target_compile_options(membw PRIVATE -fno-tree-loop-distribute-patterns)
target_link_libraries(membw PRIVATE OpenMP::OpenMP_C)

add_executable(mathbench EXCLUDE_FROM_ALL mathbench.c)
# Scalar calls, as the module makes them (same flags, no -ffast-math, no
# vector math; sqrt inlined as sqrtsd as in the module).
target_compile_options(mathbench PRIVATE -fno-tree-vectorize)
target_link_libraries(mathbench PRIVATE m)

target_compile_definitions(membw PRIVATE _GNU_SOURCE)
target_compile_definitions(mathbench PRIVATE _GNU_SOURCE)
set_target_properties(membw mathbench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_custom_target(bench DEPENDS membw mathbench cardem courtemanche1998 colman2013)

# dem_kernel_bench: the DEM kernel alone on M.yaml's tissue (1 and 2
# threads, bond-steps/s; bench/README.md). Built by default: ctest
# dem_bench_kernel_quick runs it through run_bond_kernel_bench.sh --quick.
add_executable(dem_kernel_bench dem_kernel_bench.c)
target_include_directories(dem_kernel_bench PRIVATE ${PROJECT_SOURCE_DIR}/core ${PROJECT_SOURCE_DIR}/modules/dem)
target_link_libraries(dem_kernel_bench PRIVATE cardem_dem_kernel cardem_core OpenMP::OpenMP_C)
set_target_properties(dem_kernel_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_dependencies(bench dem_kernel_bench)
