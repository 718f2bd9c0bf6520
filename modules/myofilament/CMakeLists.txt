# Myofilament (active force) modules.
# rice2008_simd.c, the 4- and 8-lane vector steps, calls glibc's libmvec
# (exp, expm1, pow) on x86-64 Linux (RICE2008_SIMD in rice2008_simd.h).
set(RICE2008_SIMD_LIBS "" CACHE INTERNAL "libraries of rice2008_simd.c")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(RICE2008_SIMD_LIBS mvec CACHE INTERNAL "libraries of rice2008_simd.c")
endif()
cardem_add_module(rice2008 SOURCES rice2008.c rice2008_model.c rice2008_simd.c)
target_link_libraries(rice2008 PRIVATE ${RICE2008_SIMD_LIBS})

# The Rice 2008 equations with the steady-state, Hill-fit and refit code
# (GSL), for tools/ and tests/myofilament: the same rice2008_model.c the
# module runs, never a copy.
add_library(rice2008_analysis STATIC rice2008_model.c rice2008_fpca.c rice2008_simd.c)
target_include_directories(rice2008_analysis PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(rice2008_analysis PUBLIC GSL::gsl m ${RICE2008_SIMD_LIBS})
