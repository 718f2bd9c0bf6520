# Command-line tests: what a user sees (exit status, one-line errors, files
# left behind), restore bit-exactness of traces, clean stop on SIGINT.
set(cli_cases bad_input hostile_input run_faults crash_consistency numeric_faults tissue_bad_input population_bad_input keeps_existing_output inspect restore_trace restore_unwritten_field checkpoint_end broken_pipe sigint read_trace_example snapshots initial_state probe_two_analyses predict)
foreach(case ${cli_cases})
  add_test(NAME cli_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh ${case}
                   $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()

# Every shipped pipeline validates and links (initial_state files removed:
# they are made by scripts/make-initial-states.sh).
add_test(NAME cli_pipelines_check
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_pipelines.py $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_pipelines_check PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
