// SPDX-License-Identifier: LGPL-3.0-or-later
// Whole renders on the device against the CPU run of the same kernel headers,
// and the renderer's behaviour at the edges: empty scenes, absurd sizes, cancel.
#include <gtest/gtest.h>
#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>
#include <string>
#include <thread>

#include "support/kernel_values.h"
#include "support/cpu_reference.h"
#include "support/shared_renderer.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

std::string Bundled(const std::string& relative) {
  const std::string p = BundledScene(relative);
  return std::filesystem::exists(p) ? p : SharedScene(relative);
}

// A bundled scene with a point light. The Cornell box is closed (it has a
// front wall), so its camera and light go inside; the rest get the framing
// camera and the default light.
struct LitScene {
  Scene scene;
  Camera camera;
};

void Load(const std::string& relative, float aspect, LitScene& out) {
  const std::string path = Bundled(relative);
  ASSERT_FALSE(path.empty()) << relative << " is missing";
  LoadObj(path, out.scene);
  const Bounds b = out.scene.WorldBounds();
  out.camera = FrameBounds(b, 45.0f, aspect);
  out.scene.ClearLights();
  if (relative.find("cornell") != std::string::npos) {
    const Vec3 centre = b.Centre();
    out.camera = Camera{centre + Vec3{0.0f, 0.0f, 0.45f * b.Extent().z}, centre, {0.0f, 1.0f, 0.0f}, 70.0f};
    Light light;
    light.position = b.Centre() + Vec3{0.0f, 0.4f * b.Extent().y, 0.0f};
    light.intensity = AutoPointIntensity(light.position, b);
    out.scene.AddLight(light);
  } else {
    out.scene.AddLight(DefaultLight(out.camera, b));
  }
}

class DeviceRender : public ::testing::TestWithParam<const char*> {};

TEST_P(DeviceRender, MatchesTheCpuReference) {
  // Colour: the same code runs on both sides in IEEE single precision with
  // contraction off and correctly rounded division and square root, so most
  // pixels are bit-identical; pow() in the specular term is not required to be
  // correctly rounded by OpenCL (16 ulp) nor by libm, and a few ulp there can
  // move a pixel by a few ulp of its value. 1e-3 of max(1, value) is far above
  // that and far below anything visible (or any real divergence: a different
  // hit or a lost shadow changes a pixel by much more).
  // AOVs come from the same ray and the same hit: depth, object and triangle
  // must be identical, normals within 1e-6.
  RG_REQUIRE_RENDERER(renderer);
  const float aspect = 64.0f / 48.0f;
  LitScene lit;
  ASSERT_NO_FATAL_FAILURE(Load(GetParam(), aspect, lit));
  SnapshotBuilder builder;
  for (BvhMode mode : kBvhModes)
    for (uint32_t spp : {1u, 4u}) {
      SCOPED_TRACE(std::string(GetParam()) + ", " + BvhModeName(mode) + ", spp " + std::to_string(spp));
      const SceneSnapshot snap = builder.Build(lit.scene, mode);
      RenderSettings s;
      s.width = 64;
      s.height = 48;
      s.spp = spp;
      s.maxDepth = 4;
      s.bvh = mode;
      s.aovs = kAovDepth | kAovNormal | kAovObject | kAovTriangle;
      const Frame device = renderer->Render(snap, lit.camera, s);
      const Frame cpu = CpuRender(snap, lit.camera, s);
      ASSERT_TRUE(device.complete);
      ASSERT_EQ(device.rgba.size(), cpu.rgba.size());
      double maxDiff = 0.0, maxValue = 0.0;
      size_t differentBits = 0, worst = 0;
      for (size_t i = 0; i < cpu.rgba.size(); ++i) {
        ASSERT_TRUE(std::isfinite(device.rgba[i])) << "pixel " << i / 4 << " channel " << i % 4;
        const double d = std::fabs(static_cast<double>(device.rgba[i]) - cpu.rgba[i]) /
                         std::max(1.0, std::fabs(static_cast<double>(cpu.rgba[i])));
        if (d > maxDiff) maxDiff = d, worst = i;
        if (i % 4 != 3) maxValue = std::max(maxValue, static_cast<double>(cpu.rgba[i]));
        differentBits += !SameBits(device.rgba[i], cpu.rgba[i]);
      }
      std::cout << "[ render   ] " << GetParam() << " " << BvhModeName(mode) << " spp " << spp
                << ": max relative difference " << maxDiff << " (brightest colour value " << maxValue << "), "
                << differentBits << " of " << cpu.rgba.size() << " channels not bit-identical\n";
      EXPECT_LE(maxDiff, 1e-3) << "worst pixel " << worst / 4 << " (x " << (worst / 4) % 64 << ", y "
                               << (worst / 4) / 64 << ") channel " << worst % 4 << ": device " << device.rgba[worst]
                               << " cpu " << cpu.rgba[worst];
      EXPECT_GT(maxValue, 0.05) << "the image is black: the comparison says nothing";

      ASSERT_EQ(device.depth.size(), cpu.depth.size());
      ASSERT_EQ(device.object.size(), cpu.object.size());
      ASSERT_EQ(device.triangle.size(), cpu.triangle.size());
      ASSERT_EQ(device.normal.size(), cpu.normal.size());
      size_t aovDiffer = 0, hits = 0;
      for (size_t i = 0; i < cpu.depth.size(); ++i) {
        aovDiffer += !SameBits(device.depth[i], cpu.depth[i]) || device.object[i] != cpu.object[i] ||
                     device.triangle[i] != cpu.triangle[i];
        hits += cpu.triangle[i] != RG_INVALID_ID;
      }
      EXPECT_EQ(aovDiffer, 0u) << "pixels whose depth, object or triangle differ";
      EXPECT_GT(hits, cpu.depth.size() / 10);
      for (size_t i = 0; i < cpu.normal.size(); ++i)
        ASSERT_NEAR(device.normal[i], cpu.normal[i], 1e-6f) << "normal of pixel " << i / 3;
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, DeviceRender, ::testing::Values("cornell_box/cornell_box.obj", "teapot/teapot.obj"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('/'));
                         });

TEST(DeviceRenderEdges, EmptySceneIsTheWorldColourEverywhere) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  scene.SetWorldColor({0.25f, 0.5f, 0.125f});
  SnapshotBuilder builder;
  for (BvhMode mode : kBvhModes) {
    const SceneSnapshot snap = builder.Build(scene, mode);
    RenderSettings s;
    s.width = 17;
    s.height = 9;
    s.spp = 2;
    s.bvh = mode;
    s.aovs = kAovDepth | kAovObject | kAovTriangle;
    const Frame f = renderer->Render(snap, Camera{}, s);
    ASSERT_EQ(f.rgba.size(), 17u * 9u * 4u);
    for (size_t p = 0; p < 17u * 9u; ++p) {
      ASSERT_EQ(f.rgba[p * 4 + 0], 0.25f) << "pixel " << p;
      ASSERT_EQ(f.rgba[p * 4 + 1], 0.5f) << "pixel " << p;
      ASSERT_EQ(f.rgba[p * 4 + 2], 0.125f) << "pixel " << p;
      ASSERT_EQ(f.rgba[p * 4 + 3], 1.0f) << "pixel " << p;
      ASSERT_EQ(f.depth[p], std::numeric_limits<float>::infinity());
      ASSERT_EQ(f.object[p], RG_INVALID_ID);
      ASSERT_EQ(f.triangle[p], RG_INVALID_ID);
    }
  }
}

TEST(DeviceRenderEdges, ImpossibleSizesThrowBeforeRendering) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  auto settings = [](uint32_t w, uint32_t h, uint32_t spp = 1) {
    RenderSettings s;
    s.width = w;
    s.height = h;
    s.spp = spp;
    return s;
  };
  for (const RenderSettings& s :
       {settings(0, 48), settings(64, 0), settings(100000, 100000), settings(30000, 30000), settings(64, 48, 0)}) {
    try {
      renderer->Render(snap, Camera{}, s);
      ADD_FAILURE() << s.width << "x" << s.height << " spp " << s.spp << " rendered";
    } catch (const Error& e) {
      EXPECT_EQ(e.ClCode(), 0) << "rejected by OpenCL, not by the settings check: " << e.what();
      EXPECT_NE(std::string(e.what()), "");
    }
  }
  // The renderer is still usable afterwards.
  const Frame f = renderer->Render(snap, Camera{}, settings(8, 8));
  EXPECT_TRUE(f.complete);
  EXPECT_EQ(f.rgba.size(), 8u * 8u * 4u);
}

TEST(DeviceRenderEdges, CancelFromAnotherThreadReturnsAnIncompleteFrame) {
  // The progress callback (on the render thread) wakes a second thread and
  // waits until that thread has called Cancel(), so the cancel lands while the
  // render is surely in progress; only the outcome is checked, never the time.
  RG_REQUIRE_RENDERER(renderer);
  LitScene lit;
  ASSERT_NO_FATAL_FAILURE(Load("teapot/teapot.obj", 1.0f, lit));
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(lit.scene, BvhMode::Sah);
  RenderSettings s;
  s.width = 512;
  s.height = 512;
  s.spp = 16;
  s.maxDepth = 4;

  std::mutex m;
  std::condition_variable cv;
  bool started = false, cancelled = false;
  std::thread canceller([&] {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return started; });
    renderer->Cancel();
    cancelled = true;
    cv.notify_all();
  });
  std::atomic<int> reports{0};
  float lastFraction = 0.0f;
  const Frame f = renderer->Render(snap, lit.camera, s, [&](float fraction) {
    lastFraction = fraction;
    if (reports++ > 0) return;
    std::unique_lock lock(m);
    started = true;
    cv.notify_all();
    cv.wait(lock, [&] { return cancelled; });
  });
  canceller.join();
  EXPECT_FALSE(f.complete);
  EXPECT_LT(lastFraction, 1.0f);
  EXPECT_LT(renderer->LastStats().primaryRays, uint64_t{512} * 512 * 16);
  ASSERT_EQ(f.rgba.size(), 512u * 512u * 4u);
  for (float v : f.rgba) ASSERT_TRUE(std::isfinite(v));
  // A later render is not affected by the old cancel.
  RenderSettings small = s;
  small.width = 16;
  small.height = 16;
  small.spp = 1;
  EXPECT_TRUE(renderer->Render(snap, lit.camera, small).complete);
}

}  // namespace
}  // namespace rg::test
