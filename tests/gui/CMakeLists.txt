# SPDX-License-Identifier: LGPL-3.0-or-later
# The desktop app driven through its scripted command line under Xvfb, its
# images checked against the console's for the same settings.
if(NOT TARGET rendergirl-wx OR NOT TARGET rendergirl)
  return()
endif()
find_program(RG_XVFB_RUN xvfb-run)
if(NOT RG_XVFB_RUN)
  message(WARNING "xvfb-run not found: the gui tests are not registered (install xvfb and xauth)")
  return()
endif()

# wxImage reads the JPEG and BMP files the app writes.
find_package(wxWidgets 3.2 REQUIRED COMPONENTS core base)
include(${wxWidgets_USE_FILE})

# camera_control.cpp is the app's pure camera math, tested here without a display.
add_executable(rg_gui_tests gui_app_test.cpp ${PROJECT_SOURCE_DIR}/interfaces/wx/camera_control.cpp)
target_include_directories(rg_gui_tests PRIVATE ${PROJECT_SOURCE_DIR}/interfaces/wx)
target_link_libraries(rg_gui_tests PRIVATE rg_test_support GTest::gtest_main ${wxWidgets_LIBRARIES})
target_compile_definitions(rg_gui_tests PRIVATE RG_WX_APP_PATH="$<TARGET_FILE:rendergirl-wx>")
add_dependencies(rg_gui_tests rendergirl-wx rendergirl)

# A 24-bit screen (xvfb-run's default is 8-bit) large enough for the window.
# Each test names its own X authority file: xvfb-run then makes no temporary
# folder of its own, whose removal at exit can fail and turn a pass into exit 5.
foreach(suite WxSession WxErrors WxSettings WxCancel WxMouse)
  add_test(NAME gui_${suite}
    COMMAND ${RG_XVFB_RUN} -a -f ${CMAKE_CURRENT_BINARY_DIR}/xauthority_${suite} -s "-screen 0 1280x1024x24"
            $<TARGET_FILE:rg_gui_tests> --gtest_filter=${suite}.*
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(gui_${suite} PROPERTIES LABELS gui TIMEOUT 120)
endforeach()
add_test(NAME gui_WxCamera COMMAND rg_gui_tests --gtest_filter=WxCamera.*)
set_tests_properties(gui_WxCamera PROPERTIES LABELS gui)
