# SPDX-License-Identifier: LGPL-3.0-or-later
add_executable(rendergirl main.cpp options.cpp)
target_compile_definitions(rendergirl PRIVATE RG_CONSOLE_VERSION="${PROJECT_VERSION}")
target_link_libraries(rendergirl PRIVATE rendergirl_core CLI11::CLI11)
install(TARGETS rendergirl)
