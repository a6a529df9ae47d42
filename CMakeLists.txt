# SPDX-License-Identifier: LGPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
project(RenderGirl VERSION 0.1.0 LANGUAGES C CXX)

option(RG_BUILD_CONSOLE "Build the rendergirl console front end" ON)
option(RG_BUILD_TESTS "Build the test suite (needs GoogleTest and Embree)" ON)
option(RG_BUILD_WX_APP "Build the wxWidgets desktop app" OFF)
option(RG_BUILD_PYTHON "Build the pybind11 module for the Blender add-on" OFF)
option(RG_BUILD_FUZZ "Build the libFuzzer targets (needs clang as the C++ compiler)" OFF)
option(RG_BUILD_BENCH "Build rg_bench and the benchmark harness tests (needs Embree; the tests need Python 3)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The shared kernel headers run on the host too; the host must round like the
# device, which compiles them with FP_CONTRACT OFF.
add_compile_options(-Wall -Wextra -ffp-contract=off)

find_package(OpenCL REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(PNG REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(fmt REQUIRED)
# JSON the console writes (bench rows) and the tests read (Debian nlohmann-json3-dev).
find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(core)
if(RG_BUILD_CONSOLE)
  find_package(CLI11 REQUIRED)
  add_subdirectory(interfaces/console)
endif()
# The front ends register their own tests (labels gui, blender) next to their code.
if(RG_BUILD_WX_APP AND EXISTS ${PROJECT_SOURCE_DIR}/interfaces/wx/CMakeLists.txt)
  enable_testing()
  add_subdirectory(interfaces/wx)
endif()
if(RG_BUILD_PYTHON AND EXISTS ${PROJECT_SOURCE_DIR}/interfaces/python/CMakeLists.txt)
  enable_testing()
  add_subdirectory(interfaces/python)
endif()
if(RG_BUILD_FUZZ AND EXISTS ${PROJECT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
if(RG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# After the console: bench/ registers its harness tests only when `rendergirl` exists.
if(RG_BUILD_BENCH)
  enable_testing()
  add_subdirectory(bench)
endif()
