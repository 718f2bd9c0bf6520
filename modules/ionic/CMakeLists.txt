# crn1998_simd.c, the rl2 table step on 4 cells per AVX2 vector, calls
# glibc's libmvec (exp, log) on x86-64 Linux (CRN1998_SIMD in
# crn1998_simd.h); tests/ionic links it the same way.
set(CRN1998_SIMD_LIBS "" CACHE INTERNAL "libraries of crn1998_simd.c")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(CRN1998_SIMD_LIBS mvec CACHE INTERNAL "libraries of crn1998_simd.c")
endif()
foreach(crn_module courtemanche1998 colman2013)
  cardem_add_module(${crn_module} SOURCES ${crn_module}.c crn_family_module.c
                    crn1998_model.c crn1998_simd.c)
  target_link_libraries(${crn_module} PRIVATE ${CRN1998_SIMD_LIBS})
endforeach()
# The MacCannell et al. 2007 fibroblast is an out-of-tree example
# (examples/fibroblast/, built there against the installed SDK by the
# sdk_fibroblast test); the same source is built here too, so that tissue
# pipelines with fibroblasts, the conformance suite and the studies find it
# without CARDEM_MODULE_PATH (which, when set, is searched first).
cardem_add_module(fibroblast_maccannell2007 SOURCES ${PROJECT_SOURCE_DIR}/examples/fibroblast/fibroblast_maccannell2007.c)
