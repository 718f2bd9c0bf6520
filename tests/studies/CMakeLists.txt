# The studies of studies/ (each regenerates a table or figure of docs/): four_cases on synthetic outputs of the four
# cases (--read and --dry-run), the calibration's fit on synthetic targets. They import the package from
# build/python and the tests' helpers from tests/python.
set(CARDEM_STUDY_ENV "OMP_WAIT_POLICY=passive;PYTHONPATH=${PROJECT_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/tests/python;PYTHONDONTWRITEBYTECODE=1")
add_test(NAME studies_four_cases COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_four_cases.py $<TARGET_FILE:cardem-psd>)
set_tests_properties(studies_four_cases PROPERTIES TIMEOUT 300 LABELS "studies" ENVIRONMENT "${CARDEM_STUDY_ENV}")
# calibrate_colman2013.py fit recovers known parameters from synthetic targets (real cardem runs, ~1 min)
add_test(NAME studies_calibrate COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrate.py ${PROJECT_SOURCE_DIR})
set_tests_properties(studies_calibrate PROPERTIES TIMEOUT 300 LABELS "studies" ENVIRONMENT "${CARDEM_STUDY_ENV}")
