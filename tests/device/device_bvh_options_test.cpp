// SPDX-License-Identifier: LGPL-3.0-or-later
// The acceleration structure's choices apart from the presets: every layout
// with and without merging gives the sah preset's hits bit for bit, on the
// device and in the CPU run of the same kernel headers; choices the kernels
// cannot walk are refused with a reason.
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <cstring>
#include <string>
#include <vector>

#include "support/cpu_reference.h"
#include "support/shared_renderer.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

bool SameHit(const RgHit& a, const RgHit& b) {
  return a.triangle == b.triangle && a.instance == b.instance && std::memcmp(&a.t, &b.t, sizeof(float)) == 0 &&
         std::memcmp(&a.u, &b.u, sizeof(float)) == 0 && std::memcmp(&a.v, &b.v, sizeof(float)) == 0;
}

// The Cornell box's eight untransformed objects (merged when asked) and a
// mesh placed twice by transforms (never merged).
void BuildScene(Scene& scene) {
  LoadObj(BundledScene("cornell_box/cornell_box.obj"), scene);
  const uint32_t ball = AddToScene(scene, Icosphere(2, 60.0f), Mat4::Translate({150.0f, 100.0f, 200.0f}), "ball");
  scene.AddInstance(scene.Instances()[ball].mesh, Mat4::Translate({400.0f, 300.0f, 300.0f}), "ball2");
}

TEST(BvhOptions, EveryLayoutAndMergeGivesTheSameHits) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  BuildScene(scene);
  const Camera camera{{278.0f, 273.0f, -800.0f}, {278.0f, 273.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, 39.0f};
  const std::vector<RgRay> rays = PixelCentreRays(camera, 96, 96);
  SnapshotBuilder builder;
  const SceneSnapshot reference = builder.Build(scene, BvhPreset(BvhMode::Sah));
  const std::vector<RgHit> expected = renderer->Trace(reference, rays);
  size_t hits = 0;
  for (const RgHit& h : expected) hits += h.triangle != RG_INVALID_ID;
  ASSERT_GT(hits, rays.size() / 2) << "the camera sees the box";

  for (BvhLayout layout : {BvhLayout::Stackless, BvhLayout::Ordered, BvhLayout::Wide})
    for (bool merge : {false, true})
      for (bool spatial : {false, true}) {
        BvhOptions o;
        o.layout = layout;
        o.mergeSingleUse = merge;
        o.spatialSplits = spatial;
        SCOPED_TRACE(DescribeBvh(o));
        const SceneSnapshot snap = builder.Build(scene, o);
        // Merging joins the eight objects into one level; the two balls stay apart.
        EXPECT_EQ(snap.instances.size(), scene.Instances().size() + (merge ? 1u : 0u));
        const std::vector<RgHit> device = renderer->Trace(snap, rays);
        const std::vector<RgHit> cpu = CpuTrace(snap, rays);
        size_t differ = 0, differCpu = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
          differ += !SameHit(device[i], expected[i]);
          differCpu += !SameHit(cpu[i], device[i]);
        }
        EXPECT_EQ(differ, 0u) << "hits that differ from the sah preset's";
        EXPECT_EQ(differCpu, 0u) << "hits that differ between the device and the CPU run";
        const std::vector<RgHit> anyDevice = renderer->Trace(snap, rays, true);
        const std::vector<RgHit> anyExpected = renderer->Trace(reference, rays, true);
        for (size_t i = 0; i < rays.size(); ++i)
          ASSERT_EQ(anyDevice[i].triangle == RG_INVALID_ID, anyExpected[i].triangle == RG_INVALID_ID) << i;
      }
}

TEST(BvhOptions, PresetsAreTheDocumentedChoices) {
  EXPECT_EQ(BvhPreset(BvhMode::Sah), (BvhOptions{BvhBuild::Sah, BvhLayout::Stackless, false, false}));
  EXPECT_EQ(BvhPreset(BvhMode::Ordered), (BvhOptions{BvhBuild::Sah, BvhLayout::Ordered, true, false}));
  EXPECT_EQ(BvhPreset(BvhMode::Wide, true), (BvhOptions{BvhBuild::Sah, BvhLayout::Wide, true, true}));
  EXPECT_EQ(BvhPreset(BvhMode::Paper, true), (BvhOptions{BvhBuild::Paper, BvhLayout::Stackless, false, false}))
      << "the paper build has no bottom level to split";
  RenderSettings s;
  s.bvh = BvhMode::Wide;
  s.mergeSingleUse = false;
  EXPECT_EQ(s.Bvh(), (BvhOptions{BvhBuild::Sah, BvhLayout::Wide, false, false}));
  s.bvhLayout = BvhLayout::Stackless;
  RenderSettings back;
  back.SetBvh(s.Bvh());
  EXPECT_EQ(back.Bvh(), s.Bvh());
  EXPECT_EQ(ParseBvhLayout("ordered"), BvhLayout::Ordered);
  EXPECT_THROW(ParseBvhLayout("quad"), Error);
}

TEST(BvhOptions, ThePaperBuildWalksStacklessOnly) {
  BvhOptions o = BvhPreset(BvhMode::Paper);
  o.layout = BvhLayout::Wide;
  EXPECT_THROW(ValidateBvhOptions(o), Error);
  o.layout = BvhLayout::Stackless;
  o.mergeSingleUse = true;
  EXPECT_THROW(ValidateBvhOptions(o), Error);
  RenderSettings s;
  s.bvh = BvhMode::Paper;
  s.bvhLayout = BvhLayout::Ordered;
  EXPECT_THROW(ValidateSettings(s), Error);
  Scene scene;
  BuildScene(scene);
  SnapshotBuilder builder;
  EXPECT_THROW(builder.Build(scene, o), Error);
}

}  // namespace
}  // namespace rg::test
