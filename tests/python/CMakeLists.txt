# The analysis package python/cardem (docs/analysis.md): its tools (cardem.cv, png, s2_search, tips, figures,
# xdmf, join) on synthetic outputs with known answers (s2_search against a stand-in cardem, fake_cardem.py), its
# library (io's format 2.0 metadata, biomarkers against the apd module), the install, and the guide's example.
set(CARDEM_PYTHON /usr/bin/python3)
foreach(t cv tissue_png s2_search)
  add_test(NAME python_${t}
           COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py)
  set_tests_properties(python_${t} PROPERTIES TIMEOUT 60 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()
# cardem.io's format 2.0 metadata on a synthetic file, and on a real file of the built cardem against the legacy
# re-evaluation of its pipeline
add_test(NAME python_meta COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_meta.py $<TARGET_FILE:cardem>)
set_tests_properties(python_meta PROPERTIES TIMEOUT 60 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cardem.tips (spiral tips, methods A and B, linker) on analytic spirals and waves
add_test(NAME python_tips COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_tips.py)
set_tests_properties(python_tips PROPERTIES TIMEOUT 120 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cardem.figures (traces, psd via cardem-psd, strain-range, all) and the XDMF sidecar cardem.xdmf (checked with
# h5py, and with pvpython when ParaView is installed)
add_test(NAME python_figures COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_figures.py $<TARGET_FILE:cardem-psd>)
set_tests_properties(python_figures PROPERTIES TIMEOUT 120 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cardem.join: a run made in three restored segments, joined, against the same run made at once (real cardem runs)
add_test(NAME python_join_segments COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_join_segments.py $<TARGET_FILE:cardem>)
set_tests_properties(python_join_segments PROPERTIES TIMEOUT 120 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cardem.biomarkers against the apd module on the probe trace of a paced cell (real cardem run)
add_test(NAME python_biomarkers COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_biomarkers.py
         $<TARGET_FILE:cardem> ${CMAKE_CURRENT_BINARY_DIR}/work_biomarkers ${PROJECT_SOURCE_DIR})
set_tests_properties(python_biomarkers PROPERTIES TIMEOUT 120 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cmake --install puts the package where python3 imports it from the prefix, and it finds the installed binaries
add_test(NAME python_install COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
         -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install -DPYTHON=${CARDEM_PYTHON}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/test_install.cmake)
set_tests_properties(python_install PROPERTIES TIMEOUT 120 LABELS "python")
# the worked example of docs/analysis.md, extracted from the doc and run on a short real run
add_test(NAME python_guide_example COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_guide_example.py
         $<TARGET_FILE:cardem> ${CMAKE_CURRENT_BINARY_DIR}/work_guide ${PROJECT_SOURCE_DIR})
set_tests_properties(python_guide_example PROPERTIES TIMEOUT 120 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cardem.modelgen's parser and unit checker (docs/model-format.md): the shipped fibroblast model, every kind of
# model error as one line with FILE:LINE
add_test(NAME python_modelgen_check COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_modelgen_check.py)
set_tests_properties(python_modelgen_check PROPERTIES TIMEOUT 60 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
# cardem-modelgen import-cellml on a CellML model written for the tests (tests/python/data/two_gate.cellml): unit
# conversion across a connection, time in s, the stimulus replaced; its generated module against scipy's solve_ivp;
# bad CellML as one line each
add_test(NAME python_modelgen_cellml COMMAND ${CARDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_modelgen_cellml.py
         $<TARGET_FILE:cardem> ${PROJECT_SOURCE_DIR}/include)
set_tests_properties(python_modelgen_cellml PROPERTIES TIMEOUT 120 LABELS "python" ENVIRONMENT "${CARDEM_TEST_ENV}")
