# cmake --install puts the package where Debian's python3 imports it from the prefix
# (PREFIX/lib/python3/dist-packages/cardem), a copy rather than the build tree's link, and the installed
# package finds the installed cardem-psd (PREFIX/bin) by itself; PREFIX/bin/cardem-modelgen runs the installed package.
# cmake -DBUILD=... -DPREFIX=... -DPYTHON=... -P test_install.cmake
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX} RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "cmake --install ${BUILD} --prefix ${PREFIX}: exit ${rc}")
endif()
set(site ${PREFIX}/lib/python3/dist-packages)
if(IS_SYMLINK ${site}/cardem OR NOT EXISTS ${site}/cardem/biomarkers.py OR EXISTS ${site}/cardem/__pycache__)
  message(FATAL_ERROR "${site}/cardem is not a clean copy of python/cardem")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=CARDEM_BIN PYTHONPATH=${site} PYTHONDONTWRITEBYTECODE=1
                ${PYTHON} -c "import cardem, cardem.io, cardem.biomarkers, cardem.psd, cardem.cv, cardem.tips, cardem._bin as b
assert cardem.__file__.startswith('${site}/cardem/'), cardem.__file__
p = b.find_binary('cardem-psd')
assert p == '${PREFIX}/bin/cardem-psd', p
print('imported', cardem.__file__, 'and found', p)"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc)
  message(FATAL_ERROR "the installed package: ${out}${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${site} PYTHONDONTWRITEBYTECODE=1 ${PYTHON} -m cardem.cv --help
                RESULT_VARIABLE rc OUTPUT_VARIABLE help ERROR_VARIABLE err)
if(rc OR NOT help MATCHES "conduction velocity")
  message(FATAL_ERROR "python3 -m cardem.cv --help from the install: exit ${rc}: ${err}")
endif()
get_filename_component(src ${CMAKE_CURRENT_LIST_DIR}/../.. ABSOLUTE)
execute_process(COMMAND ${PREFIX}/bin/cardem-modelgen check ${src}/modules/ionic/cdm/fibroblast_maccannell2007.cdm
                RESULT_VARIABLE rc OUTPUT_VARIABLE gen ERROR_VARIABLE err)
if(rc OR NOT gen MATCHES "Rush-Larsen \\(2\\): r, s")
  message(FATAL_ERROR "${PREFIX}/bin/cardem-modelgen check: exit ${rc}: ${gen}${err}")
endif()
message(STATUS "${out}ok: installed under ${site}; python3 -m cardem.cv --help and ${PREFIX}/bin/cardem-modelgen run from there")
