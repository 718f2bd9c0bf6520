# The fuzz harnesses (bench/run_fuzz.sh runs them under libFuzzer). In every
# build they are replayed over the seed corpus (every shipped pipeline) and
# the inputs that once failed (regressions/), so a fault found by fuzzing
# stays a test.
add_executable(fuzz_replay_pipeline fuzz_pipeline.c fuzz_replay.c)
target_compile_definitions(fuzz_replay_pipeline PRIVATE _GNU_SOURCE)
target_link_libraries(fuzz_replay_pipeline PRIVATE cardem_core)
add_dependencies(fuzz_replay_pipeline cardem)
file(GLOB_RECURSE fuzz_seeds ${PROJECT_SOURCE_DIR}/pipelines/*.yaml)
file(GLOB fuzz_regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/*)
add_test(NAME fuzz_replay_pipeline COMMAND fuzz_replay_pipeline ${fuzz_seeds} ${fuzz_regressions})
set_tests_properties(fuzz_replay_pipeline PROPERTIES TIMEOUT 300 LABELS "fuzz" ENVIRONMENT "${CARDEM_TEST_ENV}")

if(CARDEM_FUZZ)
  add_executable(fuzz_pipeline fuzz_pipeline.c)
  target_compile_definitions(fuzz_pipeline PRIVATE _GNU_SOURCE)
  target_compile_options(fuzz_pipeline PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_pipeline PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_pipeline PRIVATE cardem_core)
endif()
