# SPDX-License-Identifier: LGPL-3.0-or-later
find_package(GTest REQUIRED)
find_package(embree 3 REQUIRED)
include(GoogleTest)

# Narrows the test sources compiled (for quick iteration on one module).
set(RG_TEST_GLOB "*_test.cpp" CACHE STRING "Glob of test sources to build")

# Helpers shared by the test binaries (Embree reference, image comparison, scene paths).
file(GLOB RG_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(rg_test_support STATIC ${RG_TEST_SUPPORT})
target_include_directories(rg_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/core/internal ${PROJECT_SOURCE_DIR}/core/src ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(rg_test_support PUBLIC rendergirl_core embree GTest::gtest)
target_compile_definitions(rg_test_support PUBLIC
  RG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RG_BINARY_DIR="${PROJECT_BINARY_DIR}"
  $<$<TARGET_EXISTS:rendergirl>:RG_CONSOLE_PATH="$<TARGET_FILE:rendergirl>">)

function(rg_test_binary name label dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${RG_TEST_GLOB})
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE rg_test_support GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE CL_TARGET_OPENCL_VERSION=120)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()

rg_test_binary(rg_unit_tests unit unit)
rg_test_binary(rg_device_tests device device)
rg_test_binary(rg_render_tests render render)
if(TARGET rendergirl AND TARGET rg_render_tests)
  add_dependencies(rg_render_tests rendergirl)
endif()
# The console tests parse `rendergirl bench` output as JSON.
if(TARGET rg_render_tests)
  target_link_libraries(rg_render_tests PRIVATE nlohmann_json::nlohmann_json)
endif()

# Front-end and reliability suites, each with its own CMakeLists.txt.
foreach(suite gui blender robustness)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()

# The path integrator against Mitsuba 3's cached converged images (label
# reference; scripts/install_mitsuba.sh makes the environment it runs in).
set(RG_MITSUBA_VENV "$ENV{HOME}/.cache/rendergirl/mitsuba-venv" CACHE PATH
    "Mitsuba 3 virtual environment (scripts/install_mitsuba.sh)")
if(TARGET rendergirl AND EXISTS "${RG_MITSUBA_VENV}/bin/python")
  add_test(NAME reference.path_against_mitsuba
    COMMAND ${RG_MITSUBA_VENV}/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/reference/compare_test.py
            $<TARGET_FILE:rendergirl> ${CMAKE_CURRENT_BINARY_DIR}/reference)
  add_test(NAME reference.mitsuba_orientation
    COMMAND ${RG_MITSUBA_VENV}/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/reference/mitsuba_render.py --check-orientation)
  set_tests_properties(reference.path_against_mitsuba reference.mitsuba_orientation PROPERTIES
    LABELS reference TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS reference|orientation" FAIL_REGULAR_EXPRESSION
    "CaseFailure|Traceback|FAIL")
else()
  message(STATUS "Reference tests: skipped (no Mitsuba environment at ${RG_MITSUBA_VENV})")
endif()
