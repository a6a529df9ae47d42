# SPDX-License-Identifier: LGPL-3.0-or-later
file(GLOB RG_KERNEL_FILES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/kernels/*.cl ${PROJECT_SOURCE_DIR}/kernels/shared/*.h)
set(RG_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/kernels_embedded.cpp)
string(REPLACE ";" "|" RG_KERNEL_FILES_ARG "${RG_KERNEL_FILES}")
add_custom_command(
  OUTPUT ${RG_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${RG_EMBEDDED} -DROOT=${PROJECT_SOURCE_DIR}/kernels
          "-DFILES=${RG_KERNEL_FILES_ARG}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${RG_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)

file(GLOB_RECURSE RG_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(rendergirl_core STATIC ${RG_CORE_SOURCES} ${RG_EMBEDDED})
# include/: the public API (scene, settings, session, frame, errors), with no
# device layout; internal/: the snapshot and the renderer, in the shared
# device layout, for the core itself and for its tests and benchmarks.
target_include_directories(rendergirl_core
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/internal ${CMAKE_CURRENT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels)
target_compile_definitions(rendergirl_core PRIVATE
  CL_TARGET_OPENCL_VERSION=120 RG_VERSION="${PROJECT_VERSION}")
target_link_libraries(rendergirl_core
  PUBLIC fmt::fmt
  PRIVATE OpenCL::OpenCL tinyobjloader::tinyobjloader PNG::PNG OpenEXR::OpenEXR)
