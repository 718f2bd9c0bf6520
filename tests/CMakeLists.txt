# Check suites per core file and per module, the conformance suite every
# module passes, and command-line tests. Each subdirectory adds its tests.
if(NOT CHECK_FOUND)
  message(FATAL_ERROR "the Check unit-test library is missing: apt-get install check")
endif()

# ctest runs two tests at once on two cores: OpenMP threads that spin while
# waiting would steal the core the other test needs (measured: 13.4 s
# instead of 1.8 s), so tests wait passively. The analysis package is the
# build tree's (build/python/cardem), imported without writing bytecode.
set(CARDEM_TEST_ENV "OMP_WAIT_POLICY=passive;PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")

# cardem_add_check_test(NAME SOURCES... [LIBS ...]): one Check executable.
function(cardem_add_check_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_definitions(${name} PRIVATE _GNU_SOURCE
    CARDEM_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CARDEM_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}"
    CARDEM_TEST_MODULE_DIR="${CMAKE_BINARY_DIR}/tests/modules")
  target_link_libraries(${name} PRIVATE PkgConfig::CHECK ${T_LIBS} m)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${CARDEM_TEST_ENV}")
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()

foreach(dir modules core ionic fibroblast myofilament sac single_cell coupling tissue dem analysis python studies output
            conformance cli tools sdk fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
