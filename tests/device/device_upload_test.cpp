// SPDX-License-Identifier: LGPL-3.0-or-later
// The renderer's upload cache: a snapshot it has uploaded is not sent again,
// but edits to its lights and materials, and new builds, always reach the device.
#include <rendergirl/defaults.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/snapshot.h>

#include "support/shared_renderer.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <numeric>

namespace rg {
namespace {

double Sum(const Frame& f) { return std::accumulate(f.rgba.begin(), f.rgba.end(), 0.0); }

TEST(DeviceUpload, EditedLightsAndMaterialsReachTheDevice) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  LoadObj(test::BundledScene("teapot/teapot.obj"), scene);
  const Camera camera = FrameBounds(scene.WorldBounds(), 45.0f, 1.0f);
  scene.AddLight(DefaultLight(camera, scene.WorldBounds()));
  SnapshotBuilder builder;
  SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  EXPECT_NE(snap.geometryId, 0u);
  RenderSettings s;
  s.width = 32;
  s.height = 32;
  const double base = Sum(renderer->Render(snap, camera, s));

  snap.lights[0].intensity *= 4.0f;
  const double brighter = Sum(renderer->Render(snap, camera, s));
  EXPECT_GT(brighter, base * 1.5) << "a light edit must not be served from the previous upload";

  for (RgMaterial& m : snap.materials) m.kd_r = m.kd_g = m.kd_b = 0.0f;
  const double black = Sum(renderer->Render(snap, camera, s));
  EXPECT_LT(black, base) << "a material edit must not be served from the previous upload";

  // A hand-made snapshot (geometryId 0) is compared by content.
  SceneSnapshot copy = builder.Build(scene, BvhMode::Sah);
  copy.geometryId = 0;
  EXPECT_DOUBLE_EQ(Sum(renderer->Render(copy, camera, s)), base);
  for (RgTriangle& t : copy.triangles) t.ay += 1000.0f;  // move every triangle's first corner away
  EXPECT_NE(Sum(renderer->Render(copy, camera, s)), base);
}

}  // namespace
}  // namespace rg
