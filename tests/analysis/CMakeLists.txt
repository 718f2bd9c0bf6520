# The apd analysis module through the command line (test_apd.py): known
# answers on a prescribed Vm (test_vtrace), unfinished APs, restore bit for
# bit, and a paced colman2013 cell against cardem.biomarkers.probe_beat.
# Its test ionic module lands in its own directory.
add_library(testmod_test_vtrace MODULE test_vtrace.c)
target_include_directories(testmod_test_vtrace PRIVATE ${PROJECT_SOURCE_DIR}/include)
set_target_properties(testmod_test_vtrace PROPERTIES PREFIX "" OUTPUT_NAME test_vtrace C_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/modules)
target_link_libraries(testmod_test_vtrace PRIVATE m)
target_link_options(testmod_test_vtrace PRIVATE -Wl,--no-undefined)
foreach(case known every unfinished restore colman)
  add_test(NAME apd_${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_apd.py ${case}
                   $<TARGET_FILE:cardem> ${CMAKE_CURRENT_BINARY_DIR}/modules ${CMAKE_CURRENT_BINARY_DIR}/work_${case}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(apd_${case} PROPERTIES TIMEOUT 300 ENVIRONMENT "${CARDEM_TEST_ENV}")
endforeach()
