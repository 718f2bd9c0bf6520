cardem_add_module(cell_strain SOURCES cell_strain.c)
cardem_add_module(static_grid SOURCES static_grid.c)
# The 2-D bonded-particle DEM kernel (dem_kernel.h): a static library for
# the `dem` module and tests/dem. PIC (set project-wide) so it links into
# a module shared object.
# dem_implicit.c is its implicit step, whose linear solves use SuiteSparse
# CHOLMOD (Debian libsuitesparse-dev).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(cardem_dem_kernel STATIC dem_kernel.c dem_implicit.c dem_fsolve.c)
target_include_directories(cardem_dem_kernel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_include_directories(cardem_dem_kernel SYSTEM PUBLIC ${CHOLMOD_INCLUDE_DIR})
# dem_kernel.c places particles with libmvec's 8-lane cos and sin on x86-64 Linux.
set(DEM_SIMD_LIBS "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(DEM_SIMD_LIBS mvec)
endif()
target_link_libraries(cardem_dem_kernel PUBLIC m ${DEM_SIMD_LIBS} ${CHOLMOD_LIBRARY} ${CMAKE_DL_LIBS})
# The mechanics-stage module built on the kernel (docs/models/dem.md, "The dem module").
cardem_add_module(dem SOURCES dem.c LIBS cardem_dem_kernel)
