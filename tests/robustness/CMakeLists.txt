# SPDX-License-Identifier: LGPL-3.0-or-later
# Robustness suite (label robustness): counted failure rates of our tracer
# beside a deliberately naive one, resource limits, recovery after device
# failures, repeated renders and facade concurrency.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${RG_TEST_GLOB})
if(sources)
  add_executable(rg_robustness_tests ${sources} naive_tracer.cpp robust_util.cpp)
  target_include_directories(rg_robustness_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(rg_robustness_tests PRIVATE rg_test_support GTest::gtest_main)
  target_compile_definitions(rg_robustness_tests PRIVATE CL_TARGET_OPENCL_VERSION=120)
  # The low-memory tests run the console under ulimit -v.
  if(TARGET rendergirl)
    add_dependencies(rg_robustness_tests rendergirl)
  endif()
  gtest_discover_tests(rg_robustness_tests PROPERTIES LABELS robustness DISCOVERY_TIMEOUT 60
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
