// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/shared_renderer.h"

#include <gtest/gtest.h>
#include <rendergirl/device.h>

#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>

namespace rg::test {
namespace {

std::unique_ptr<Renderer>& Slot() {
  static std::unique_ptr<Renderer> renderer;
  return renderer;
}

// Releases the OpenCL objects after the last test, while the ICD loader is
// still loaded (static destruction order would not guarantee that).
class RendererEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    if (Slot()) Slot()->Shutdown();
  }
};

[[maybe_unused]] ::testing::Environment* const kEnvironment =
    ::testing::AddGlobalTestEnvironment(new RendererEnvironment);

}  // namespace

Renderer* SharedRenderer() {
  static std::once_flag once;
  static bool available = false;
  std::call_once(once, [] {
    if (ListDevices().empty()) return;
    const char* spec = std::getenv("RG_TEST_DEVICE");
    auto renderer = std::make_unique<Renderer>();
    renderer->Open(spec ? spec : "");
    std::cout << "[ device   ] " << renderer->Device().name << " (" << renderer->Device().platform << ")\n";
    Slot() = std::move(renderer);
    available = true;
  });
  // A failed Open() throws out of call_once and leaves it unset, so the next
  // test tries again and fails with the same message rather than skipping.
  return available ? Slot().get() : nullptr;
}

}  // namespace rg::test
