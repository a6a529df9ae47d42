// SPDX-License-Identifier: LGPL-3.0-or-later
// The closest hit must not depend on the order a mode visits instances in. A
// fuzzed scene found the case: a sliver reaching 1e6 from the origin, five
// translated instances of it, and a grazing ray from 7e5 away. The triangle
// test's t rounded to before the ray enters the sliver's box (by 2e-5), so
// paper mode, visiting another instance first and culling by its t, kept a
// farther instance than sah and ordered did.
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include "support/cpu_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace rg {
namespace {

TEST(TraverseVisitOrder, FarGrazingSliverInstancesGiveOneHitInEveryMode) {
  Scene scene;
  const Vec3 v[] = {{1000000, -1, 1.56761265f}, {-1, -5.48323107f, 9.99999935e-39f}, {1.40129846e-45f, 0, 0.00245593954f}};
  scene.AddVertices(v);
  const Triangle t[] = {Triangle{{0, 1, 2}}};
  const uint32_t mesh = scene.AddMesh("sliver", t);
  for (int i = 0; i < 4; ++i) scene.AddInstance(mesh, Mat4::Translate({-1.68627453f, -1.68627453f, -1.68627453f}));
  scene.AddInstance(mesh, Mat4::Translate({-1.68627453f, -1.68627453f, -4.88653564f}));
  scene.AddInstance(mesh, Mat4::Identity());
  RgRay ray{};
  ray.ox = -739657.5f, ray.oy = -26289.1328f, ray.oz = -413221.375f;
  ray.dx = 1239657.0f, ray.dy = 26285.8906f, ray.dz = 413222.156f;
  ray.tmin = 0.0f, ray.tmax = INFINITY;

  SnapshotBuilder builder;
  RgHit hits[4];
  const BvhMode modes[] = {BvhMode::Sah, BvhMode::Paper, BvhMode::Ordered, BvhMode::Wide};
  for (int m = 0; m < 4; ++m) hits[m] = test::CpuTrace(builder.Build(scene, modes[m]), std::span(&ray, 1))[0];
  ASSERT_NE(hits[0].triangle, RG_INVALID_ID);
  for (int m = 1; m < 4; ++m) {
    SCOPED_TRACE(BvhModeName(modes[m]));
    EXPECT_EQ(hits[m].triangle, hits[0].triangle);
    EXPECT_EQ(hits[m].instance, hits[0].instance);
    EXPECT_EQ(0, std::memcmp(&hits[m].t, &hits[0].t, sizeof(float))) << hits[m].t << " against sah's " << hits[0].t;
  }
  // The nearer box is the z-lower instance's (4): its hit, not the first-visited one's.
  EXPECT_EQ(hits[0].instance, 4u);
}

TEST(TraverseVisitOrder, NegativeTminCountsAsZeroInEveryMode) {
  // The margins that keep culling conservative widen non-negative distances
  // only; a fuzzed ray with tmin = -1.7 made sah and paper keep different
  // instances of a triangle behind its origin. Nothing behind the origin is hit.
  Scene scene;
  const Vec3 v[] = {{-1, -1, -2}, {1, -1, -2}, {0, 1, -2}};
  scene.AddVertices(v);
  const Triangle t[] = {Triangle{{0, 1, 2}}};
  const uint32_t mesh = scene.AddMesh("behind", t);
  for (int i = 0; i < 8; ++i) scene.AddInstance(mesh, Mat4::Translate({0.0f, 0.0f, -0.001f * static_cast<float>(i)}));
  RgRay ray{};
  ray.dz = 1.0f;  // from the origin along +z: every instance lies behind it
  ray.tmin = -10.0f, ray.tmax = INFINITY;
  RgRay ahead = ray;
  ahead.dz = -1.0f;
  SnapshotBuilder builder;
  for (BvhMode mode : kBvhModes) {
    SCOPED_TRACE(BvhModeName(mode));
    const SceneSnapshot snap = builder.Build(scene, mode);
    EXPECT_EQ(test::CpuTrace(snap, std::span(&ray, 1))[0].triangle, RG_INVALID_ID) << "a hit behind the origin";
    const RgHit hit = test::CpuTrace(snap, std::span(&ahead, 1))[0];
    EXPECT_EQ(hit.instance, 0u);  // the nearest copy ahead, at t = 2
    EXPECT_EQ(hit.t, 2.0f);
  }
}

}  // namespace
}  // namespace rg
