# gap_junction and static_grid against closed forms (the discrete cable),
# conservation, D = 0, isolated cells, the stability bound, thread bit-identity
# (also of colman2013's vector step).
set(coupling_cases cable_along cable_across conservation d_zero isolated unstable threads threads_simd
    plane_wave)
foreach(case ${coupling_cases})
  add_test(NAME coupling_${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_coupling.py ${case}
                   $<TARGET_FILE:cardem> ${CMAKE_BINARY_DIR}/tests/modules ${CMAKE_CURRENT_BINARY_DIR}/work_${case})
  set_tests_properties(coupling_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()

# gap_junction with fibroblast cells: pair conductance by kind (bit for bit),
# conservation, closed forms through the fibroblast's voltage clamp, the
# refusals (G unset, the bound), tissue.edges and the random selector.
set(fibroblast_cases kinds_formula conservation closed_form unset bound edges_bad random stim_region)
foreach(case ${fibroblast_cases})
  add_test(NAME coupling_fibroblast_${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_fibroblast_coupling.py ${case}
                   $<TARGET_FILE:cardem> ${CMAKE_BINARY_DIR}/tests/modules ${CMAKE_CURRENT_BINARY_DIR}/work_fib_${case}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(coupling_fibroblast_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()
