# SPDX-License-Identifier: LGPL-3.0-or-later
# rendergirl-wx: the wxWidgets 3.2 desktop app (Debian's libwxgtk3.2-dev),
# glue over the core's public API, which it links statically.
find_package(wxWidgets 3.2 REQUIRED COMPONENTS core base)
find_package(Threads REQUIRED)
include(${wxWidgets_USE_FILE})

add_executable(rendergirl-wx
  app.cpp
  camera_control.cpp
  command_line.cpp
  image_export.cpp
  image_view.cpp
  main_frame.cpp
  render_worker.cpp)
target_link_libraries(rendergirl-wx PRIVATE rendergirl_core ${wxWidgets_LIBRARIES} Threads::Threads)
install(TARGETS rendergirl-wx)
