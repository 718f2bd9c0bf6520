# The studies of studies/ (each regenerates a table or figure of docs/): four_cases on synthetic outputs of the four
# cases (--read and --dry-run), the calibration's fit on synthetic targets. They import the package from
# build/python and the tests' helpers from tests/python.
set(CARDEM_STUDY_ENV "OMP_WAIT_POLICY=passive;PYTHONPATH=${PROJECT_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/tests/python;PYTHONDONTWRITEBYTECODE=1")
add_test(NAME studies_four_cases COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_four_cases.py $<TARGET_FILE:cardem-psd>)
set_tests_properties(studies_four_cases PROPERTIES TIMEOUT 300 LABELS "studies" ENVIRONMENT "${CARDEM_STUDY_ENV}")
# calibrate_colman2013.py fit recovers known parameters from synthetic targets (real cardem runs, ~1 min)
add_test(NAME studies_calibrate COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrate.py ${PROJECT_SOURCE_DIR})
set_tests_properties(studies_calibrate PROPERTIES TIMEOUT 300 LABELS "studies" ENVIRONMENT "${CARDEM_STUDY_ENV}")
# Every study in its quick mode (a small, short scene; seconds to a minute each), into the build tree, docs/ untouched:
# cardem_study_quick(NAME FILES ARGS...): FILES the comma-separated outputs expected in the test's directory Q.
function(cardem_study_quick name files)
  set(q ${CMAKE_CURRENT_BINARY_DIR}/quick_${name})
  string(REPLACE "@Q@" "${q}" args "${ARGN}")
  add_test(NAME studies_quick_${name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_quick.py ${PROJECT_SOURCE_DIR} ${name} ${q} ${files}
                   ${args})
  set_tests_properties(studies_quick_${name} PROPERTIES TIMEOUT 300 LABELS "studies" ENVIRONMENT "${CARDEM_TEST_ENV}")
endfunction()
cardem_study_quick(single_cell_table single_cell.md,single_cell.png --quick --outdir @Q@)
cardem_study_quick(characterise_colman2013 colman2013.md,colman2013_af.png --quick --outdir @Q@)
cardem_study_quick(calibrate_colman2013 calibration.md report --quick --outdir @Q@)
cardem_study_quick(cv_study tissue_cv.md --quick --out @Q@/tissue_cv.md)
cardem_study_quick(dem_damping_study dem_damping_strip.csv,dem_damping_strip_top.csv --quick --outdir @Q@
                   --cardem $<TARGET_FILE:cardem>)
cardem_study_quick(dem_shortcut_study dem_shortcut.md --quick --keep @Q@ --cardem $<TARGET_FILE:cardem>)
cardem_study_quick(fibroblast_iv fibroblast_iv_table.md,fibroblast_maccannell2007_iv.png --quick --outdir @Q@
                   --cardem $<TARGET_FILE:cardem>)
cardem_study_quick(fibroblast_study fibroblasts.md,fibroblasts_single.png,fibroblasts_tissue.png all --quick
                   --outdir @Q@ --cardem $<TARGET_FILE:cardem>)
cardem_study_quick(scheme_study performance.md,performance_schemes.png --quick --outdir @Q@
                   --tool $<TARGET_FILE:crn_scheme_study>)
cardem_study_quick(plot_rice_fpca rice2008_fpca.png --quick --outdir @Q@ --bin $<TARGET_FILE_DIR:cardem>)
cardem_study_quick(four_cases tissue.md,tissue_four_quick_M_vm.png --quick --dir @Q@/runs --out @Q@/tissue.md
                   --cardem $<TARGET_FILE:cardem> --psd $<TARGET_FILE:cardem-psd>)
# the study at full size, in its quick mode: the five cases' S2 searches, segmented runs, joins, analysis, report
cardem_study_quick(study study.md,study.csv,figures/study_quick_M_fibre_strain.png --quick --dir @Q@
                   --cardem $<TARGET_FILE:cardem> --psd $<TARGET_FILE:cardem-psd>)
# study.py's judgement of the study's findings on rows of known values (no runs)
add_test(NAME studies_study_findings COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_study_findings.py)
set_tests_properties(studies_study_findings PROPERTIES TIMEOUT 60 LABELS "studies" ENVIRONMENT "${CARDEM_STUDY_ENV}")
