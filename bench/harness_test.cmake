# SPDX-License-Identifier: LGPL-3.0-or-later
# Driver of the bench.* ctests: cmake -DCASE=smoke|rmse|accuracy -DPYTHON=...
# -DRENDERGIRL=... -DRG_BENCH=... -DSOURCE_DIR=... -DWORK_DIR=... -P harness_test.cmake
# The device is $ENV{RG_TEST_DEVICE} when set (as for the device tests), else cpu.
if(DEFINED ENV{RG_TEST_DEVICE} AND NOT "$ENV{RG_TEST_DEVICE}" STREQUAL "")
  set(DEVICE "$ENV{RG_TEST_DEVICE}")
else()
  set(DEVICE cpu)
endif()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(CHECK ${SOURCE_DIR}/bench/check_rows.py)
set(CORNELL ${SOURCE_DIR}/scenes/cornell_box/cornell_box.obj)

function(run)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY ${SOURCE_DIR} COMMAND_ECHO STDOUT COMMAND_ERROR_IS_FATAL ANY)
endfunction()

if(CASE STREQUAL "smoke")
  run(${PYTHON} ${SOURCE_DIR}/bench/run_matrix.py --smoke --device ${DEVICE}
      --rendergirl ${RENDERGIRL} --rg-bench ${RG_BENCH}
      --out-jsonl ${WORK_DIR}/rows.jsonl --out-csv ${WORK_DIR}/rows.csv)
  run(${PYTHON} ${CHECK} ${WORK_DIR}/rows.jsonl --experiment matrix --expect-rows 8 --csv ${WORK_DIR}/rows.csv)
elseif(CASE STREQUAL "rmse")
  # Two renders of the same scene and settings must be bit-identical.
  foreach(i 1 2)
    run(${RENDERGIRL} render ${CORNELL} -o ${WORK_DIR}/same_${i}.exr --width 32 --height 24 --spp 4
        --device ${DEVICE})
  endforeach()
  run(${RG_BENCH} rmse ${WORK_DIR}/same_1.exr ${WORK_DIR}/same_2.exr --out ${WORK_DIR}/rmse.jsonl)
  run(${PYTHON} ${CHECK} ${WORK_DIR}/rmse.jsonl --experiment rmse --expect-rows 1
      --expect rmse_linear=0 --expect rmse_srgb=0)
elseif(CASE STREQUAL "accuracy")
  run(${RG_BENCH} accuracy ${CORNELL} --width 32 --height 32 --device ${DEVICE} --out ${WORK_DIR}/accuracy.jsonl)
  run(${PYTHON} ${CHECK} ${WORK_DIR}/accuracy.jsonl --experiment accuracy --expect-rows 1
      --expect false_misses=0)
else()
  message(FATAL_ERROR "unknown CASE '${CASE}'")
endif()
