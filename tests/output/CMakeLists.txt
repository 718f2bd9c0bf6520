# The output file's layout on files the built cardem writes
# (test_output_format.py): /meta resolved (instances, populations, stimuli
# and their pulses, probes; the same after a restore) and a unit on every
# dataset (output_meta), and docs/output-format.md against the writer
# (output_format_doc).
set(CARDEM_PYTHON /usr/bin/python3)
foreach(mode meta doc)
  set(name output_${mode})
  if(mode STREQUAL doc)
    set(name output_format_doc)
  endif()
  add_test(NAME ${name}
           COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_output_format.py $<TARGET_FILE:cardem>
                   ${PROJECT_SOURCE_DIR} ${mode})
  set_tests_properties(${name} PROPERTIES TIMEOUT 120 LABELS "output" ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()
