# fibroblast_maccannell2007 against the published equations and the paper's
# resting potential (studies/fibroblast_iv.py --check, about 7 s), and the
# negative control: with the pump off the rest check must fail.
add_test(NAME fibroblast_iv
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/studies/fibroblast_iv.py --check
                 --cardem $<TARGET_FILE:cardem> --outdir ${CMAKE_CURRENT_BINARY_DIR}/work_iv)
add_test(NAME fibroblast_iv_negative
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/studies/fibroblast_iv.py --check
                 --cardem $<TARGET_FILE:cardem> --outdir ${CMAKE_CURRENT_BINARY_DIR}/work_neg
                 --set stages.ionic.I_NaK_max=0)
set_tests_properties(fibroblast_iv fibroblast_iv_negative PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
# The negative control passes when the check fails on the rest (exit 1).
set_tests_properties(fibroblast_iv_negative PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL: rest -4[0-9.]+ mV is more than 1.5 mV from the paper's -49.6")

# One colman2013 myocyte with one and two fibroblasts (G_mf 3 nS, 10 beats at
# 1 Hz): the rest depolarises by an amount inside the dynamic-clamp range for
# a 6.3 pF virtual fibroblast (+0.2 to +2.8 mV, PMC3258652 Table 1), more
# with two (studies/fibroblast_study.py check, about 5 s).
add_test(NAME fibroblast_single_rest
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/studies/fibroblast_study.py check
                 --cardem $<TARGET_FILE:cardem> --workdir ${CMAKE_CURRENT_BINARY_DIR}/work_single)
set_tests_properties(fibroblast_single_rest PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}"
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The fibroblast generated from modules/ionic/cdm/fibroblast_maccannell2007.cdm by cardem-modelgen against the
# hand-written module in one run (coupled and pulsed, 1000 ms): V, r, s within 1e-9 relative at every step
# (they are bit for bit the same today); scheme fe must move the gates.
add_test(NAME modelgen_fibroblast_equivalence
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_modelgen_equivalence.py $<TARGET_FILE:cardem>)
set_tests_properties(modelgen_fibroblast_equivalence PROPERTIES TIMEOUT 120 ENVIRONMENT "${CARDEM_TEST_ENV}")
