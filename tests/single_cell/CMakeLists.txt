# Single-cell electro-mechanics (colman2013 + sac + rice2008 + cell_strain):
# ablation of the SAC without recompiling, and stability over 100 beats at
# 1 and 3 Hz at the default dt. The load-time refusal of a SAC with no
# strain provider is tests/sac (sac_without_strain_is_refused_at_load).
set(SC_DEPS colman2013 sac rice2008 cell_strain)

add_test(NAME single_cell_ablation
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ablation.sh $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR} true)
add_test(NAME single_cell_ablation_dynamic
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ablation.sh $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR} false)
set_tests_properties(single_cell_ablation single_cell_ablation_dynamic PROPERTIES
                     TIMEOUT 60 LABELS "single_cell" ENVIRONMENT "${CARDEM_TEST_ENV}")

# NAME SET PERIOD_MS BEATS CLAMP: 100 beats each (about 7 s at 1 Hz, 2.5 s
# at 3 Hz on one core; docs/results/single_cell.md).
foreach(spec "control;1000;100;true" "control;333.333;100;true" "af3;1000;100;true" "af3;333.333;100;true"
             "control;1000;100;false" "control;333.333;100;false")
  list(GET spec 0 set_)
  list(GET spec 1 period)
  list(GET spec 3 clamp)
  if(clamp)
    set(tag clamped)
  else()
    set(tag dynamic)
  endif()
  if(period EQUAL 1000)
    set(hz 1hz)
  else()
    set(hz 3hz)
  endif()
  set(name single_cell_stability_${set_}_${hz}_${tag})
  add_test(NAME ${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stability.sh $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR}
                   ${set_} ${period} 100 ${clamp})
  set_tests_properties(${name} PROPERTIES TIMEOUT 90 LABELS "single_cell" ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()

# The SAC's charge split in the CRN-family kernel (docs/results/single_cell.md,
# "SAC charge split"); compiles
# the kernel source like tests/ionic.
add_executable(test_sac_charge test_sac_charge.c ${PROJECT_SOURCE_DIR}/modules/ionic/crn1998_model.c)
target_include_directories(test_sac_charge PRIVATE ${PROJECT_SOURCE_DIR}/modules/ionic)
target_link_libraries(test_sac_charge PRIVATE PkgConfig::CHECK m)
add_test(NAME sac_charge_split COMMAND test_sac_charge)
set_tests_properties(sac_charge_split PROPERTIES TIMEOUT 60 LABELS "single_cell")

# Two-way troponin Ca2+ coupling (docs/models/rice2008.md): the charge invariant with
# Rice's troponin in the balance is constant to rounding, one-way too.
add_test(NAME troponin_coupling_conserves_ca
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_troponin_coupling.py $<TARGET_FILE:cardem>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(troponin_coupling_conserves_ca PROPERTIES TIMEOUT 60 LABELS "single_cell"
                     ENVIRONMENT "${CARDEM_TEST_ENV}")

# The calibrated control (docs/models/calibration.md): beat-101 biomarkers in bounds, 4 Hz pacing and the
# shortest capturing S1-S2 stable, control and AF3 (real cardem runs, about 2 min on one core).
add_test(NAME single_cell_calibrated
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrated.py ${PROJECT_SOURCE_DIR})
set_tests_properties(single_cell_calibrated PROPERTIES TIMEOUT 400 LABELS "single_cell"
                     ENVIRONMENT "${CARDEM_TEST_ENV}")
