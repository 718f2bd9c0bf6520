# Tiny modules the core suites load. They land in their own directory
# (CARDEM_TEST_MODULE_DIR), never in the build tree's module directory, so
# neither `cardem inspect` nor the conformance suite sees them.
set(CARDEM_TEST_MODULE_OUTPUT_DIR ${CMAKE_BINARY_DIR}/tests/modules)

set(CARDEM_TEST_MODULES
  test_writer test_wrong_major test_newer_minor test_no_symbol test_bad_decl
  test_reader_mismatch test_needs_field test_writer_coupling test_analysis_writes test_sl_writer
  test_passive)

# Targets are prefixed (testmod_) so they cannot clash with other targets;
# the files keep the module names (test_writer.so, ...).
set(targets)
foreach(name ${CARDEM_TEST_MODULES})
  add_library(testmod_${name} MODULE ${name}.c)
  target_include_directories(testmod_${name} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  set_target_properties(testmod_${name} PROPERTIES PREFIX "" OUTPUT_NAME ${name} C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CARDEM_TEST_MODULE_OUTPUT_DIR})
  target_link_libraries(testmod_${name} PRIVATE m)
  target_link_options(testmod_${name} PRIVATE -Wl,--no-undefined)
  list(APPEND targets testmod_${name})
endforeach()

# Suites that load these depend on this target so the modules exist first.
add_custom_target(cardem_test_modules)
add_dependencies(cardem_test_modules ${targets})
