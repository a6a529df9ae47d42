# SPDX-License-Identifier: LGPL-3.0-or-later
# The pybind11 module the Blender add-on loads. Built for the Python of the
# target Blender (3.11 for Blender 3.4 to 4.5) and copied into the add-on
# package, so the add-on folder (and its zip) carries everything it needs.
find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_rendergirl MODULE module.cpp)
target_link_libraries(_rendergirl PRIVATE rendergirl_core)
# Only PyInit__rendergirl leaves the module: the core's and fmt's symbols stay
# private, so nothing clashes with libraries Blender itself has loaded.
set_target_properties(_rendergirl PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(_rendergirl PRIVATE -Wl,--exclude-libs,ALL -static-libstdc++ -static-libgcc)

set(RG_ADDON_DIR ${PROJECT_SOURCE_DIR}/blender_addon/rendergirl CACHE PATH
    "Add-on package the module is copied into after each build")
# libstdc++ is linked in; fmt is a shared library on Debian, so it travels
# beside the module, which finds it through $ORIGIN. OpenCL's ICD loader is
# the one library the user's system must provide.
set_target_properties(_rendergirl PROPERTIES BUILD_RPATH "$ORIGIN" INSTALL_RPATH "$ORIGIN")
add_custom_command(TARGET _rendergirl POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:_rendergirl> ${RG_ADDON_DIR}/$<TARGET_FILE_NAME:_rendergirl>
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_SONAME_FILE:fmt::fmt> ${RG_ADDON_DIR}/$<TARGET_SONAME_FILE_NAME:fmt::fmt>
  COMMENT "Copying the module and libfmt into the add-on package")
target_compile_definitions(_rendergirl PRIVATE RG_PY_VERSION="${PROJECT_VERSION}")
