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
# Ionic modules generated at build time from models in cardem's model format
# (docs/model-format.md) by cardem-modelgen (python/cardem/modelgen, Debian's
# python3-sympy): cardem_generated_module(NAME MODEL) writes NAME.c into the
# build tree from modules/ionic/MODEL and builds it as any other module.
function(cardem_generated_module name model)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${name}.c)
  file(GLOB gen_py ${PROJECT_SOURCE_DIR}/python/cardem/modelgen/*.py)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_SOURCE_DIR}/python PYTHONDONTWRITEBYTECODE=1
            /usr/bin/python3 -m cardem.modelgen generate ${CMAKE_CURRENT_SOURCE_DIR}/${model} -o ${out}
            --name ${name} --source-path modules/ionic/${model}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${model} ${gen_py}
    COMMENT "cardem-modelgen: ${name} from ${model}" VERBATIM)
  cardem_add_module(${name} SOURCES ${out})
  # the vector kernel (simd: auto): -fno-math-errno and -fno-trapping-math let GCC vectorise the lanes loop
  # with glibc's libmvec; neither changes a value of the scalar code
  target_compile_options(${name} PRIVATE -fopenmp-simd -fno-math-errno -fno-trapping-math)
  target_compile_definitions(${name} PRIVATE CDM_OPENMP_SIMD)
  target_link_libraries(${name} PRIVATE ${CRN1998_SIMD_LIBS})
endfunction()
# The MacCannell fibroblast again, from its model file: checked against the
# hand-written module above (ctest modelgen_fibroblast_equivalence).
cardem_generated_module(fibroblast_maccannell2007_cdm cdm/fibroblast_maccannell2007.cdm)
# Courtemanche 1998 from its model file: checked against the hand-written
# courtemanche1998 (scheme rush_larsen, rates direct, ca_step free) on ten
# beats (ctest modelgen_crn_equivalence).
cardem_generated_module(courtemanche1998_cdm cdm/courtemanche1998.cdm)
