# SPDX-License-Identifier: LGPL-3.0-or-later
add_executable(rendergirl main.cpp options.cpp)
target_compile_definitions(rendergirl PRIVATE RG_CONSOLE_VERSION="${PROJECT_VERSION}")
# interfaces/cli: what the console shares with rg_bench (parsing, log sink).
target_include_directories(rendergirl PRIVATE ${PROJECT_SOURCE_DIR}/interfaces/cli)
target_link_libraries(rendergirl PRIVATE rendergirl_core CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS rendergirl)
