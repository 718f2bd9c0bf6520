# gap_junction and static_grid against closed forms (the discrete cable),
# conservation, D = 0, isolated cells, the stability bound, thread bit-identity.
set(coupling_cases cable_along cable_across conservation d_zero isolated unstable threads plane_wave)
foreach(case ${coupling_cases})
  add_test(NAME coupling_${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_coupling.py ${case}
                   $<TARGET_FILE:cardem> ${CMAKE_BINARY_DIR}/tests/modules ${CMAKE_CURRENT_BINARY_DIR}/work_${case})
  set_tests_properties(coupling_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()
