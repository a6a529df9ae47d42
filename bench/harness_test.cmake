# SPDX-License-Identifier: LGPL-3.0-or-later
# Driver of the bench.* ctests: cmake -DCASE=smoke|rmse|accuracy|time -DPYTHON=...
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
elseif(CASE STREQUAL "time")
  # `rg_bench time` under kernel overrides (the harness's own, never the
  # library's environment): trace-only with three of them, then shaded with none.
  run(${RG_BENCH} --kernel-per-mode 1 --vector-loads 0 --cpu-tuning 0 time ${CORNELL} --width 32 --height 24
      --trace-only --repeat 2 --device ${DEVICE} --out ${WORK_DIR}/time_overrides.jsonl)
  run(${PYTHON} ${CHECK} ${WORK_DIR}/time_overrides.jsonl --experiment time --expect-rows 1 --expect trace_only=true
      --expect "kernel_overrides=--kernel-per-mode=1 --vector-loads=0 --cpu-tuning=0")
  run(${RG_BENCH} time ${CORNELL} --width 32 --height 24 --spp 2 --light point:0,1,0 --repeat 2 --device ${DEVICE}
      --out ${WORK_DIR}/time.jsonl)
  run(${PYTHON} ${CHECK} ${WORK_DIR}/time.jsonl --experiment time --expect-rows 1 --expect trace_only=false
      --expect spp=2)
  # A register cap that is not one is refused with its name and value.
  execute_process(COMMAND ${RG_BENCH} --nv-maxrregcount 300 time ${CORNELL} --width 8 --height 8 --device ${DEVICE}
                  RESULT_VARIABLE code ERROR_VARIABLE err OUTPUT_QUIET)
  if(code EQUAL 0 OR NOT err MATCHES "--nv-maxrregcount=300 is not a register count")
    message(FATAL_ERROR "--nv-maxrregcount 300: exit ${code}, stderr: ${err}")
  endif()
else()
  message(FATAL_ERROR "unknown CASE '${CASE}'")
endif()
