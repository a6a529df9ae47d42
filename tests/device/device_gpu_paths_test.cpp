// SPDX-License-Identifier: LGPL-3.0-or-later
// Kernels built with RG_VECTOR_LOADS (nodes and triangles in 16-byte loads,
// the default) against field reads, with the CPU tuning against without, a
// program per BVH mode against one for all (each path chosen through the
// harness's KernelOverrides, render/program_options.h), and frames rendered
// into a caller's Frame against fresh ones: each must give the same bits as
// the other path, so both are run here, on whatever device this host has.
#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/renderer.h>
#include <rendergirl/snapshot.h>

#include "render/program_options.h"
#include "support/kernel_values.h"
#include "support/shared_renderer.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rg {
namespace {

bool SameHit(const RgHit& a, const RgHit& b) {
  return a.triangle == b.triangle && a.instance == b.instance && a.slot == b.slot && test::SameBits(a.t, b.t) &&
         test::SameBits(a.u, b.u) && test::SameBits(a.v, b.v);
}

// Traces the bunny in every mode with one switch of the kernel build off and
// on; the hits must be the same bits, and the two programs must differ where
// the switch applies to this device.
void ExpectSameHitsWithSwitch(const Renderer& shared, std::optional<bool> KernelOverrides::*knob, bool applies,
                              const char* what) {
  Scene scene;
  LoadObj(test::BundledScene("stanford_bunny/stanford-bunny.obj"), scene);
  const Camera camera = FrameBounds(scene.WorldBounds(), 40.0f, 1.0f);
  SnapshotBuilder builder;
  constexpr size_t kModes = std::size(kBvhModes);
  std::vector<RgHit> hits[2][kModes];
  std::vector<RgRay> rays[kModes];
  for (size_t m = 0; m < kModes; ++m) {  // paper mode tests every triangle a ray's object box admits: fewer rays
    const uint32_t side = kBvhModes[m] == BvhMode::Paper ? 24 : 96;
    rays[m] = PixelCentreRays(camera, side, side);
  }
  std::string options[2];
  for (int on = 0; on < 2; ++on) {
    KernelOverrides overrides;
    overrides.*knob = on != 0;
    ScopedKernelOverrides scope(overrides);
    options[on] = KernelBuildOptions(shared.Device(), RG_BVH_SAH);
    Renderer r;
    r.Open(shared.Device().name);
    for (size_t m = 0; m < kModes; ++m) hits[on][m] = r.Trace(builder.Build(scene, kBvhModes[m]), rays[m]);
    r.Shutdown();
  }
  EXPECT_FALSE(GetKernelOverrides().*knob) << "the scope must restore the shipped rule";
  if (applies) EXPECT_NE(options[0], options[1]) << "the switch must reach the build options";
  else EXPECT_EQ(options[0], options[1]) << "the switch does not apply to this device";
  for (size_t m = 0; m < kModes; ++m) {
    SCOPED_TRACE(BvhModeName(kBvhModes[m]));
    ASSERT_EQ(hits[0][m].size(), hits[1][m].size());
    size_t differ = 0, hit = 0;
    for (size_t i = 0; i < rays[m].size(); ++i) {
      differ += !SameHit(hits[0][m][i], hits[1][m][i]);
      hit += hits[0][m][i].triangle != RG_INVALID_ID;
    }
    EXPECT_GT(hit, rays[m].size() / 8) << "the camera must see the bunny";
    EXPECT_EQ(differ, 0u) << what;
  }
}

TEST(DeviceVectorLoads, SameHitsAsFieldReadsInEveryMode) {
  RG_REQUIRE_RENDERER(shared);
  ExpectSameHitsWithSwitch(*shared, &KernelOverrides::vectorLoads, true,
                           "16-byte loads and field reads traced different hits");
}

TEST(DeviceCpuTuning, SameHitsWithPlainMinMax) {
  // RG_FAST_MINMAX applies to CPU devices only; elsewhere
  // both runs build the same program, and must agree all the more.
  RG_REQUIRE_RENDERER(shared);
  ExpectSameHitsWithSwitch(*shared, &KernelOverrides::cpuTuning, shared->Device().type == "cpu",
                           "the CPU tuning changed hits");
}

TEST(DeviceKernelPerMode, SameHitsAsTheProgramWithEveryMode) {
  // GPUs build a program per BVH mode (RG_KERNEL_MODE), CPUs one for all: both
  // are run here on this host's device, one renderer switching between modes.
  RG_REQUIRE_RENDERER(shared);
  ExpectSameHitsWithSwitch(*shared, &KernelOverrides::perMode, true, "a program per mode traced different hits");
}

TEST(DeviceFrameReuse, RenderingIntoAFrameGivesTheSameBitsAndKeepsItsBuffers) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  LoadObj(test::BundledScene("teapot/teapot.obj"), scene);
  const Camera camera = FrameBounds(scene.WorldBounds(), 40.0f, 1.0f);
  scene.AddLight(DefaultLight(camera, scene.WorldBounds()));
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  RenderSettings s;
  s.width = 40;
  s.height = 30;
  s.spp = 3;  // 1/3 is inexact: the device's division must be the host's to the bit
  s.aovs = kAovDepth | kAovObject;
  const Frame fresh = renderer->Render(snap, camera, s);
  Frame reused;
  renderer->Render(snap, camera, s, reused);
  const float* storage = reused.rgba.data();
  renderer->Render(snap, camera, s, reused);
  EXPECT_EQ(reused.rgba.data(), storage) << "an image of the same size must reuse the frame's buffer";
  ASSERT_EQ(reused.rgba.size(), fresh.rgba.size());
  EXPECT_EQ(0, std::memcmp(reused.rgba.data(), fresh.rgba.data(), fresh.rgba.size() * sizeof(float)));
  EXPECT_EQ(reused.depth.size(), fresh.depth.size());
  EXPECT_EQ(0, std::memcmp(reused.depth.data(), fresh.depth.data(), fresh.depth.size() * sizeof(float)));
  EXPECT_EQ(reused.object, fresh.object);
  EXPECT_TRUE(reused.normal.empty() && reused.triangle.empty());
  EXPECT_TRUE(reused.complete);
  double sum = 0.0;
  for (float v : fresh.rgba) sum += v;
  EXPECT_GT(sum, 0.0) << "the frame must not be black";

  s.width = 24;  // another size: resized, still the same image as a fresh render
  s.aovs = kAovNone;
  renderer->Render(snap, camera, s, reused);
  const Frame fresh2 = renderer->Render(snap, camera, s);
  ASSERT_EQ(reused.rgba.size(), fresh2.rgba.size());
  EXPECT_EQ(reused.width, 24u);
  EXPECT_EQ(0, std::memcmp(reused.rgba.data(), fresh2.rgba.data(), fresh2.rgba.size() * sizeof(float)));
  EXPECT_TRUE(reused.depth.empty() && reused.object.empty());
}

TEST(DeviceTraceReuse, TracingIntoAVectorGivesTheSameBitsAndKeepsItsStorage) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  LoadObj(test::BundledScene("stanford_bunny/stanford-bunny.obj"), scene);
  const Camera camera = FrameBounds(scene.WorldBounds(), 40.0f, 1.0f);
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Wide);
  const std::vector<RgRay> rays = PixelCentreRays(camera, 64, 48);
  const std::vector<RgHit> fresh = renderer->Trace(snap, rays);
  std::vector<RgHit> reused;
  renderer->Trace(snap, rays, reused);
  const RgHit* storage = reused.data();
  renderer->Trace(snap, rays, reused);
  EXPECT_EQ(reused.data(), storage) << "a batch of the same size must reuse the vector's storage";
  ASSERT_EQ(reused.size(), fresh.size());
  size_t differ = 0, hit = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    differ += !SameHit(reused[i], fresh[i]);
    hit += fresh[i].triangle != RG_INVALID_ID;
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(hit, rays.size() / 8) << "the camera must see the bunny";

  // A smaller batch (any-hit) resizes the vector and matches a fresh trace.
  const std::span<const RgRay> part(rays.data(), 100);
  renderer->Trace(snap, part, reused, true);
  const std::vector<RgHit> freshPart = renderer->Trace(snap, part, true);
  ASSERT_EQ(reused.size(), 100u);
  for (size_t i = 0; i < part.size(); ++i) EXPECT_TRUE(SameHit(reused[i], freshPart[i])) << i;

  // A trace that throws (here: the scene does not fit a 1-byte memory limit)
  // leaves the vector empty rather than holding stale hits.
  renderer->SetMemoryLimit(1);
  EXPECT_THROW(renderer->Trace(snap, rays, reused), Error);
  renderer->SetMemoryLimit(0);
  EXPECT_TRUE(reused.empty());
  EXPECT_TRUE(renderer->IsOpen()) << "an error that is not OpenCL's keeps the device";
}

}  // namespace
}  // namespace rg
