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

# checkpoint restore: edits of a valid checkpoint (fuzz_checkpoint.c);
# the seeds are a few edit lists, regressions/checkpoint/ what once failed
add_executable(fuzz_replay_checkpoint fuzz_checkpoint.c fuzz_replay.c)
target_compile_definitions(fuzz_replay_checkpoint PRIVATE _GNU_SOURCE)
target_include_directories(fuzz_replay_checkpoint PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(fuzz_replay_checkpoint PRIVATE cardem_core ${HDF5_C_LIBRARIES})
add_dependencies(fuzz_replay_checkpoint cardem)
file(GLOB fuzz_ckpt_inputs ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_seeds/* ${CMAKE_CURRENT_SOURCE_DIR}/regressions/checkpoint/*)
add_test(NAME fuzz_replay_checkpoint COMMAND fuzz_replay_checkpoint ${fuzz_ckpt_inputs})
set_tests_properties(fuzz_replay_checkpoint PROPERTIES TIMEOUT 300 LABELS "fuzz" ENVIRONMENT "${CARDEM_TEST_ENV}")

if(CARDEM_FUZZ)
  add_executable(fuzz_checkpoint fuzz_checkpoint.c)
  target_compile_definitions(fuzz_checkpoint PRIVATE _GNU_SOURCE)
  target_include_directories(fuzz_checkpoint PRIVATE ${HDF5_INCLUDE_DIRS})
  target_compile_options(fuzz_checkpoint PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_checkpoint PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_checkpoint PRIVATE cardem_core ${HDF5_C_LIBRARIES})
  add_executable(fuzz_pipeline fuzz_pipeline.c)
  target_compile_definitions(fuzz_pipeline PRIVATE _GNU_SOURCE)
  target_compile_options(fuzz_pipeline PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_pipeline PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_pipeline PRIVATE cardem_core)
endif()
