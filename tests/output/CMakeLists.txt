# The output file's layout on files the built cardem writes
# (test_output_format.py): /meta resolved (instances, populations, stimuli
# and their pulses, probes; the same after a restore) and a unit on every
# dataset.
set(CARDEM_PYTHON /usr/bin/python3)
add_test(NAME output_meta
         COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_output_format.py $<TARGET_FILE:cardem>
                 ${PROJECT_SOURCE_DIR} meta)
set_tests_properties(output_meta PROPERTIES TIMEOUT 120 LABELS "output" ENVIRONMENT "${CARDEM_TEST_ENV}")
