# libcardem: pipeline loading, module loading, fields, scheduler, output.
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} describe --always --dirty
                OUTPUT_VARIABLE CARDEM_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CARDEM_GIT_REVISION)
  set(CARDEM_GIT_REVISION unknown)
endif()

add_library(cardem_core SHARED
  error.c strset.c yaml_tree.c module_loader.c pipeline.c selector.c tissue.c host.c sim.c run.c check.c output.c output_layout.c checkpoint.c h5util.c params.c)
set_target_properties(cardem_core PROPERTIES OUTPUT_NAME cardem VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(cardem_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_include_directories(cardem_core PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(cardem_core PRIVATE _GNU_SOURCE
  CARDEM_VERSION="${PROJECT_VERSION}" CARDEM_GIT_REVISION="${CARDEM_GIT_REVISION}"
  CARDEM_BUILD_MODULE_DIR="${CARDEM_BUILD_MODULE_DIR}"
  CARDEM_INSTALL_MODULE_DIR="${CARDEM_INSTALL_MODULE_DIR}"
  CARDEM_SOURCE_PARAMS_DIR="${PROJECT_SOURCE_DIR}/pipelines/params"
  CARDEM_INSTALL_PARAMS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/cardem/params")
target_link_libraries(cardem_core PUBLIC PkgConfig::YAML ${HDF5_C_LIBRARIES} OpenMP::OpenMP_C dl m)

if(CARDEM_SANITIZE)
  # GCC 12's LeakSanitizer (Debian 12) records a bogus dynamic-TLS range once enough modules whose
  # libraries carry thread-local storage are dlopen()ed (the dem module's CHOLMOD -> libmetis,
  # libopenblas, libgfortran) and its leak-check tracer then faults ("Tracer caught signal 11",
  # fuzz_replay_pipeline over the shipped pipelines). Loaded with the core, their TLS is static.
  find_library(CARDEM_SANITIZE_CHOLMOD cholmod REQUIRED)
  target_link_libraries(cardem_core PRIVATE -Wl,--no-as-needed ${CARDEM_SANITIZE_CHOLMOD} -Wl,--as-needed)
endif()

add_executable(cardem cli.c)
target_compile_definitions(cardem PRIVATE _GNU_SOURCE CARDEM_VERSION="${PROJECT_VERSION}")
target_link_libraries(cardem PRIVATE cardem_core)
set_target_properties(cardem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
  BUILD_RPATH "$<TARGET_FILE_DIR:cardem_core>" INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}")

install(TARGETS cardem_core cardem LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/include/cardem/module.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cardem)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/pipelines/params/ DESTINATION ${CMAKE_INSTALL_DATADIR}/cardem/params
        OPTIONAL)
