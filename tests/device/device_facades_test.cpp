// SPDX-License-Identifier: LGPL-3.0-or-later
// The 2016 design's singletons as facades: idempotent lifecycle, a render
// through them, and a failed load that keeps the previous scene.
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/facades.h>
#include <rendergirl/renderer.h>

#include "support/io_test_util.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace rg {
namespace {

std::string DeviceSpec() {
  const char* spec = std::getenv("RG_TEST_DEVICE");
  return spec ? spec : "";
}

TEST(Facades, UseBeforeInitializeIsAnError) {
  SceneManager::Get().Shutdown();
  RenderGirlShared::Get().Shutdown();
  EXPECT_FALSE(SceneManager::Get().IsInitialized());
  EXPECT_NE(test::ErrorMessage([] { SceneManager::Get().GetScene(); }).find("not initialized"), std::string::npos);
  EXPECT_NE(test::ErrorMessage([] { RenderGirlShared::Get().GetRenderer(); }).find("not initialized"),
            std::string::npos);
}

TEST(Facades, InitializeAndShutdownAreIdempotentAndRender) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  SceneManager& sm = SceneManager::Get();
  RenderGirlShared& rg = RenderGirlShared::Get();
  sm.Initialize();
  sm.Initialize();
  rg.Initialize(DeviceSpec());
  Renderer* first = &rg.GetRenderer();
  rg.Initialize(DeviceSpec());
  EXPECT_EQ(first, &rg.GetRenderer()) << "a second Initialize with the same device keeps the renderer";

  sm.LoadObj(test::BundledScene("teapot/teapot.obj"));
  RenderSettings s;
  s.width = 32;
  s.height = 24;
  s.aovs = kAovTriangle;
  Frame f = rg.Render(s);
  ASSERT_EQ(f.triangle.size(), 32u * 24u);
  size_t hits = 0;
  for (uint32_t id : f.triangle) hits += id != 0xFFFFFFFFu;
  EXPECT_GT(hits, 40u) << "the framing camera sees the teapot (about 11% of the frame)";
  EXPECT_FLOAT_EQ(rg.Progress(), 1.0f);

  // A failed load leaves the loaded scene in place.
  EXPECT_THROW(sm.LoadObj("/nonexistent.obj"), Error);
  EXPECT_EQ(sm.GetScene().Triangles().size(), 6320u);

  rg.Shutdown();
  rg.Shutdown();
  sm.Shutdown();
  sm.Shutdown();
  EXPECT_FALSE(rg.IsInitialized());
  EXPECT_FALSE(sm.IsInitialized());
}

}  // namespace
}  // namespace rg
