cmake_minimum_required(VERSION 3.18)
project(cardem VERSION 0.1.0 LANGUAGES C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Messages are built in fixed buffers on purpose: truncating one is fine.
add_compile_options(-Wall -Wextra -Wno-format-truncation)
option(CARDEM_WERROR "Treat warnings as errors" OFF)
if(CARDEM_WERROR)
  add_compile_options(-Werror)
endif()
# ASan + UBSan on every target, modules included (scripts/test.sh --sanitize).
option(CARDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(CARDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer coverage on every target and the harnesses of tests/fuzz
# (bench/run_fuzz.sh; clang only).
option(CARDEM_FUZZ "Build the libFuzzer harnesses of tests/fuzz (needs clang)" OFF)
if(CARDEM_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CARDEM_FUZZ needs clang: CC=clang cmake -DCARDEM_FUZZ=ON ...")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
pkg_check_modules(CHECK IMPORTED_TARGET check)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenMP REQUIRED COMPONENTS C)

# Every module lands in one directory of the build tree, searched by the core.
set(CARDEM_BUILD_MODULE_DIR ${CMAKE_BINARY_DIR}/lib/cardem/modules)
# Where modules install, relative to the prefix (so that cmake --install
# --prefix P puts them under P), and the full path the loader searches by
# default: the two agree when P is the CMAKE_INSTALL_PREFIX configured.
set(CARDEM_INSTALL_MODULE_RELDIR ${CMAKE_INSTALL_LIBDIR}/cardem/modules)
set(CARDEM_INSTALL_MODULE_DIR ${CMAKE_INSTALL_FULL_LIBDIR}/cardem/modules)
include(${PROJECT_SOURCE_DIR}/cmake/cardemModuleTarget.cmake)

# cardem_add_module(NAME SOURCES... [LIBS ...]): one shared object per module,
# exporting only its descriptor, linked against nothing of the core.
# (cmake/cardemModuleTarget.cmake, shared with the installed SDK.)
function(cardem_add_module name)
  cardem_module_target(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CARDEM_BUILD_MODULE_DIR})
  install(TARGETS ${name} LIBRARY DESTINATION ${CARDEM_INSTALL_MODULE_RELDIR})
  set_property(GLOBAL APPEND PROPERTY CARDEM_MODULES ${name})
endfunction()

add_subdirectory(core)
add_subdirectory(modules)
add_subdirectory(tools)
# The module SDK: pkg-config file and CMake package (cmake/cardemInstall.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/cardemInstall.cmake)
# The analysis package (python/cardem), in the build tree and installed.
add_subdirectory(python)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
