# rice2008: accuracy of the step against a GSL reference, force-pCa
# validation against Rice 2008 and the paper, the refit command, and the
# module's dt refusal. All build on rice2008_analysis, the module's own
# equations (modules/myofilament).
add_library(rice2008_twitch STATIC rice2008_twitch.c)
target_link_libraries(rice2008_twitch PUBLIC rice2008_analysis rice_tools_common)
target_include_directories(rice2008_twitch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

cardem_add_check_test(test_rice2008 SOURCES test_rice2008.c
  LIBS rice2008_twitch rice_tools_common TIMEOUT 120)
set_tests_properties(test_rice2008 PROPERTIES LABELS "myofilament")

# The 4- and 8-lane vector steps against the scalar step.
cardem_add_check_test(test_rice2008_simd SOURCES test_rice2008_simd.c
  LIBS rice2008_twitch rice_tools_common TIMEOUT 120)
set_tests_properties(test_rice2008_simd PROPERTIES LABELS "myofilament")
# ... and in a pipeline: 1 and 2 threads bit-identical, against simd: off.
add_test(NAME rice2008_simd_threads
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_rice2008_simd_threads.py
          $<TARGET_FILE:cardem> ${CMAKE_BINARY_DIR}/tests/modules ${CMAKE_CURRENT_BINARY_DIR}/work_simd_threads)
set_tests_properties(rice2008_simd_threads PROPERTIES LABELS "myofilament" TIMEOUT 300
  ENVIRONMENT "OMP_WAIT_POLICY=passive;PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/tests/coupling")

# The refit command recovers a known parameter set from model data.
add_test(NAME rice2008_refit COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/refit_test.sh
  $<TARGET_FILE:rice-fpca> $<TARGET_FILE:cardem-fit-rice> $<TARGET_FILE:cardem>
  ${PROJECT_SOURCE_DIR})
set_tests_properties(rice2008_refit PROPERTIES LABELS "myofilament" TIMEOUT 120
  ENVIRONMENT "${CARDEM_TEST_ENV}")

# Not a test: the dt study of docs/models/rice2008.md.
add_executable(rice2008-dt-study rice2008_dt_study.c)
target_link_libraries(rice2008-dt-study PRIVATE rice2008_twitch rice_tools_common)
