# SPDX-License-Identifier: LGPL-3.0-or-later
# Blender tests (label blender): every case of run.py in each Blender found,
# Debian's blender (3.4, Python 3.11) and the bpy wheel (4.5 LTS, installed into
# a virtual environment by scripts/install_deps.sh). They need the native
# module, which the default preset builds (RG_BUILD_PYTHON).
if(NOT TARGET _rendergirl)
  message(STATUS "Blender tests: skipped (RG_BUILD_PYTHON is OFF)")
  return()
endif()

find_program(RG_BLENDER blender)
set(RG_BPY_PYTHON "$ENV{HOME}/.cache/rendergirl/bpy-venv/bin/python" CACHE FILEPATH
    "Python 3.11 with the bpy wheel installed (scripts/install_deps.sh makes it)")

set(cases default_cube instances camera_tilted_rolled camera_shifted camera_sensor_fit
    light_point light_sun light_spot light_area materials smooth_normals animation incremental_export cancel
    engine_errors rerender_and_unregister error_path install_zip)
set(run ${CMAKE_CURRENT_SOURCE_DIR}/run.py)
set(zip ${CMAKE_CURRENT_BINARY_DIR}/rendergirl-addon.zip)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME blender.devices_menu
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/devices_menu_test.py ${PROJECT_SOURCE_DIR}/blender_addon/rendergirl)
set_tests_properties(blender.devices_menu PROPERTIES LABELS blender PASS_REGULAR_EXPRESSION "PASS devices_menu")

add_test(NAME blender.addon_zip
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/build_addon.sh --skip-build --build-dir ${PROJECT_BINARY_DIR} --output ${zip})
set_tests_properties(blender.addon_zip PROPERTIES LABELS blender FIXTURES_SETUP rg_addon_zip)

function(rg_blender_cases flavour)
  foreach(c ${cases})
    set(work ${CMAKE_CURRENT_BINARY_DIR}/${flavour}/${c})
    set(args -- ${c} --work ${work} --zip ${zip})
    if(TARGET rendergirl)  # the console renders the OBJ exports the framing cases compare with
      list(APPEND args --console $<TARGET_FILE:rendergirl>)
    endif()
    add_test(NAME blender.${flavour}.${c} COMMAND ${ARGN} ${run} ${args})
    set_tests_properties(blender.${flavour}.${c} PROPERTIES LABELS blender TIMEOUT 180
      PASS_REGULAR_EXPRESSION "PASS ${c}" FAIL_REGULAR_EXPRESSION "Traceback|CaseFailure")
    if(c STREQUAL "install_zip")
      # Installing writes to Blender's user folders: keep them inside the build.
      set_tests_properties(blender.${flavour}.${c} PROPERTIES FIXTURES_REQUIRED rg_addon_zip
        ENVIRONMENT "HOME=${CMAKE_CURRENT_BINARY_DIR}/${flavour}/home")
    endif()
  endforeach()
endfunction()

# The module alone, in the Python 3.11 of each Blender: Debian's for 3.4, the venv's for the wheel;
# module_thread_test.py checks its thread contract (each case in a subprocess of its own).
find_program(RG_DEBIAN_PYTHON311 python3.11 PATHS /usr/bin NO_DEFAULT_PATH)
set(addon_pkg ${PROJECT_SOURCE_DIR}/blender_addon/rendergirl)
if(RG_DEBIAN_PYTHON311)
  add_test(NAME blender.module.python311 COMMAND ${RG_DEBIAN_PYTHON311} ${CMAKE_CURRENT_SOURCE_DIR}/module_test.py ${addon_pkg})
  set_tests_properties(blender.module.python311 PROPERTIES LABELS blender TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS module")
  add_test(NAME blender.module_thread.python311
    COMMAND ${RG_DEBIAN_PYTHON311} ${CMAKE_CURRENT_SOURCE_DIR}/module_thread_test.py ${addon_pkg})
  set_tests_properties(blender.module_thread.python311 PROPERTIES LABELS blender TIMEOUT 180
    PASS_REGULAR_EXPRESSION "PASS module_thread")
endif()
if(EXISTS ${RG_BPY_PYTHON})
  add_test(NAME blender.module.bpy_venv COMMAND ${RG_BPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/module_test.py ${addon_pkg})
  set_tests_properties(blender.module.bpy_venv PROPERTIES LABELS blender TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS module")
  add_test(NAME blender.module_thread.bpy_venv
    COMMAND ${RG_BPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/module_thread_test.py ${addon_pkg})
  set_tests_properties(blender.module_thread.bpy_venv PROPERTIES LABELS blender TIMEOUT 180
    PASS_REGULAR_EXPRESSION "PASS module_thread")
endif()

if(RG_BLENDER)
  rg_blender_cases(blender34 ${RG_BLENDER} -b --factory-startup -noaudio --python-exit-code 1 --python)
else()
  message(STATUS "Blender tests: no blender binary found")
endif()
if(EXISTS ${RG_BPY_PYTHON})
  rg_blender_cases(bpy ${RG_BPY_PYTHON})
else()
  message(STATUS "Blender tests: no bpy environment at ${RG_BPY_PYTHON} (scripts/install_deps.sh creates it)")
endif()
