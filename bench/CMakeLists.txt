# SPDX-License-Identifier: LGPL-3.0-or-later
# rg_bench (the experiments behind docs/bench) and the tests of the harness.
# Included from the top level with add_subdirectory(bench); it uses no
# PROJECT_* paths, so it also works from a wrapper project.
find_package(embree 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Python3 COMPONENTS Interpreter)

get_filename_component(RG_BENCH_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

add_executable(rg_bench
  rg_bench.cpp bench_common.cpp procedural.cpp
  accuracy.cpp embree_compare.cpp paper.cpp scale.cpp rmse.cpp time.cpp
  # The console's --light syntax, so `rg_bench time` takes the lights `rendergirl bench` does.
  ${RG_BENCH_ROOT}/interfaces/console/options.cpp
  # The Embree reference and the hit comparison of the tests, so both judge hits alike.
  ${RG_BENCH_ROOT}/tests/support/embree_scene.cpp ${RG_BENCH_ROOT}/tests/support/embree_reference.cpp)
# The shared kernel headers (camera rays, surface, robust offsets) run on the
# host here exactly as in the kernels; the top level's -ffp-contract=off makes
# them round alike.
target_include_directories(rg_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${RG_BENCH_ROOT}/kernels ${RG_BENCH_ROOT}/tests
  ${RG_BENCH_ROOT}/core/internal ${RG_BENCH_ROOT}/core/src ${RG_BENCH_ROOT}/interfaces/cli
  ${RG_BENCH_ROOT}/interfaces/console)
target_compile_definitions(rg_bench PRIVATE RG_SOURCE_DIR="${RG_BENCH_ROOT}")
target_link_libraries(rg_bench PRIVATE rendergirl_core embree CLI11::CLI11 fmt::fmt)

if(TARGET rendergirl AND Python3_Interpreter_FOUND)
  # One driver script runs each case's commands in order and fails on the
  # first non-zero exit (ctest runs a single command per test).
  function(rg_bench_test name case)
    add_test(NAME bench.${name}
      COMMAND ${CMAKE_COMMAND}
        -DCASE=${case}
        -DPYTHON=${Python3_EXECUTABLE}
        -DRENDERGIRL=$<TARGET_FILE:rendergirl>
        -DRG_BENCH=$<TARGET_FILE:rg_bench>
        -DSOURCE_DIR=${RG_BENCH_ROOT}
        -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/test_${case}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/harness_test.cmake)
    set_tests_properties(bench.${name} PROPERTIES LABELS bench TIMEOUT 120)
  endfunction()
  rg_bench_test(HarnessSmoke smoke)
  rg_bench_test(RmseOfIdenticalRendersIsZero rmse)
  rg_bench_test(AccuracyCornellBoxNoFalseMisses accuracy)
  rg_bench_test(TimeUnderKernelOverrides time)
endif()
if(Python3_Interpreter_FOUND)
  # plot.py: medians over repeated runs, and a chart per experiment and device
  # from the rows under docs/bench (needs matplotlib: scripts/install_deps.sh).
  add_test(NAME bench.PlotsFromRows COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py)
  set_tests_properties(bench.PlotsFromRows PROPERTIES LABELS bench TIMEOUT 180)
endif()
