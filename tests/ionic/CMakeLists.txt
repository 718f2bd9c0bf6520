# courtemanche1998: reference accuracy test and the pacing tool used for
# docs/models/courtemanche1998.md. Both compile the model source directly,
# so they measure the very step the module runs.
set(CRN1998_SOURCE_DIR ${PROJECT_SOURCE_DIR}/modules/ionic)

if(TARGET PkgConfig::CHECK)
  # The module source is compiled in too: its ops are driven by a fake host
  # and compared bit for bit with crn1998_step.
  add_executable(test_crn1998_reference test_crn1998_reference.c crn_reference.c
    ${CRN1998_SOURCE_DIR}/crn1998_model.c ${CRN1998_SOURCE_DIR}/crn1998_simd.c
    ${CRN1998_SOURCE_DIR}/crn_family_module.c
    ${CRN1998_SOURCE_DIR}/courtemanche1998.c)
  target_include_directories(test_crn1998_reference PRIVATE
    ${PROJECT_SOURCE_DIR}/include ${CRN1998_SOURCE_DIR})
  target_link_libraries(test_crn1998_reference PRIVATE PkgConfig::CHECK GSL::gsl m ${CRN1998_SIMD_LIBS})
  add_test(NAME crn1998_reference COMMAND test_crn1998_reference)
  # About 4 s in Release on one core; the GSL reference is most of it.
  set_tests_properties(crn1998_reference PROPERTIES TIMEOUT 300 LABELS "ionic")
endif()

# Not a test: paces one cell (module step or GSL reference) and prints
# biomarkers per beat and the final state.
add_executable(crn1998_pace crn1998_pace.c crn_reference.c ${CRN1998_SOURCE_DIR}/crn1998_model.c
  ${CRN1998_SOURCE_DIR}/crn1998_simd.c)
target_include_directories(crn1998_pace PRIVATE ${CRN1998_SOURCE_DIR})
target_link_libraries(crn1998_pace PRIVATE GSL::gsl m ${CRN1998_SIMD_LIBS})

# Not a test: error and cost of the time-stepping schemes against the GSL
# reference, for studies/scheme_study.py (docs/performance.md).
add_executable(crn_scheme_study crn_scheme_study.c crn_reference.c
  ${CRN1998_SOURCE_DIR}/crn1998_model.c ${CRN1998_SOURCE_DIR}/crn1998_simd.c)
target_include_directories(crn_scheme_study PRIVATE ${CRN1998_SOURCE_DIR})
target_link_libraries(crn_scheme_study PRIVATE GSL::gsl m ${CRN1998_SIMD_LIBS})

# colman2013: numerical stability (rapid pacing, S1-S2, singular points,
# long run, dt refusal); compiles the module source like the test above.
if(TARGET PkgConfig::CHECK)
  add_executable(test_colman2013 test_colman2013.c crn_reference.c
    ${CRN1998_SOURCE_DIR}/crn1998_model.c ${CRN1998_SOURCE_DIR}/crn1998_simd.c
    ${CRN1998_SOURCE_DIR}/crn_family_module.c
    ${CRN1998_SOURCE_DIR}/colman2013.c)
  target_include_directories(test_colman2013 PRIVATE
    ${PROJECT_SOURCE_DIR}/include ${CRN1998_SOURCE_DIR})
  target_link_libraries(test_colman2013 PRIVATE PkgConfig::CHECK GSL::gsl m ${CRN1998_SIMD_LIBS})
  add_test(NAME colman2013_stability COMMAND test_colman2013)
  set_tests_properties(colman2013_stability PROPERTIES TIMEOUT 300 LABELS "ionic")
endif()

# Time-stepping schemes: accuracy of the default (rl2 at 0.02 ms) against
# the GSL reference (docs/performance.md).
if(TARGET PkgConfig::CHECK)
  add_executable(test_crn_schemes test_crn_schemes.c crn_reference.c
    ${CRN1998_SOURCE_DIR}/crn1998_model.c ${CRN1998_SOURCE_DIR}/crn1998_simd.c)
  target_include_directories(test_crn_schemes PRIVATE ${CRN1998_SOURCE_DIR})
  target_link_libraries(test_crn_schemes PRIVATE PkgConfig::CHECK GSL::gsl m ${CRN1998_SIMD_LIBS})
  add_test(NAME crn_schemes COMMAND test_crn_schemes)
  set_tests_properties(crn_schemes PROPERTIES TIMEOUT 300 LABELS "ionic")
endif()

# colman2013 paced initial state: a short pacing run writes a state file
# that a tissue pipeline starts from exactly.
add_test(NAME colman2013_initial_state
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/colman2013_initial_state.sh
                 $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR})
set_tests_properties(colman2013_initial_state PROPERTIES TIMEOUT 120 LABELS "ionic"
                     ENVIRONMENT "${CARDEM_TEST_ENV}")
# courtemanche1998_cdm, generated from its model file by cardem-modelgen, against the hand-written module on the
# same scheme over ten beats: every state within 1e-9 relative, each beat's biomarkers within 1e-6
add_test(NAME modelgen_crn_equivalence
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_modelgen_crn.py $<TARGET_FILE:cardem>)
set_tests_properties(modelgen_crn_equivalence PROPERTIES TIMEOUT 120 LABELS "ionic" ENVIRONMENT "${CARDEM_TEST_ENV}")
# a model with a removable 0/0 rate and a pole through cardem-modelgen: both reported, the module compiled with
# -Werror and run from V at the 0/0 point exactly steps the gate with the rate's limit
add_test(NAME modelgen_singular
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_modelgen_singular.py $<TARGET_FILE:cardem>
                 ${PROJECT_SOURCE_DIR}/include)
set_tests_properties(modelgen_singular PROPERTIES TIMEOUT 120 LABELS "ionic" ENVIRONMENT "${CARDEM_TEST_ENV}")
