# SPDX-License-Identifier: LGPL-3.0-or-later
# libFuzzer targets. The whole build should use clang with
# -fsanitize=fuzzer-no-link,address,undefined (scripts/fuzz.sh does) so the
# core is instrumented for coverage; the targets themselves link the fuzzer.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RG_BUILD_FUZZ needs clang as the C++ compiler (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()

function(rg_fuzz_target name)
  # The CPU run of the kernel headers is the tests' (support/cpu_reference.cpp, no gtest).
  add_executable(${name} ${ARGN} ${PROJECT_SOURCE_DIR}/tests/support/cpu_reference.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/core/internal ${PROJECT_SOURCE_DIR}/core/src
                                              ${PROJECT_SOURCE_DIR}/kernels
                                              ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE rendergirl_core)
endfunction()

rg_fuzz_target(rg_fuzz_obj fuzz_obj.cpp fuzz_common.cpp)
rg_fuzz_target(rg_fuzz_scene fuzz_scene.cpp fuzz_common.cpp)
rg_fuzz_target(rg_fuzz_program_cache fuzz_program_cache.cpp fuzz_common.cpp)
rg_fuzz_target(rg_fuzz_mtl_path fuzz_mtl_path.cpp fuzz_common.cpp)
