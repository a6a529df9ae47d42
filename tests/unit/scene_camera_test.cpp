// SPDX-License-Identifier: LGPL-3.0-or-later
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/scene.h>

#include <cmath>

namespace rg {
namespace {

constexpr double kPi = 3.14159265358979323846;

Bounds Box(Vec3 lo, Vec3 hi) {
  Bounds b;
  b.Extend(lo);
  b.Extend(hi);
  return b;
}

/// Checks every corner of `box` against the pinhole frustum of the camera
/// contract: forward, right = forward x up, true up = right x forward.
void ExpectBoxInFrustum(const Camera& camera, const Bounds& box, float aspect) {
  const Vec3 forward = Normalize(camera.target - camera.position);
  const Vec3 right = Normalize(Cross(forward, camera.up));
  const Vec3 trueUp = Cross(right, forward);
  const double tanY = std::tan(0.5 * camera.fovYDeg * kPi / 180.0);
  const double tanX = tanY * aspect;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p{(corner & 1) ? box.hi.x : box.lo.x, (corner & 2) ? box.hi.y : box.lo.y,
                 (corner & 4) ? box.hi.z : box.lo.z};
    const Vec3 d = p - camera.position;
    const double z = Dot(d, forward);
    ASSERT_GT(z, 0.0) << "corner " << corner << " is behind the camera";
    EXPECT_LE(std::abs(Dot(d, right)) / z, tanX * (1.0 + 1e-5)) << "corner " << corner << " aspect " << aspect;
    EXPECT_LE(std::abs(Dot(d, trueUp)) / z, tanY * (1.0 + 1e-5)) << "corner " << corner << " aspect " << aspect;
  }
}

TEST(FrameBounds, LooksAtTheCentreFromPlusZ) {
  const Bounds box = Box({-1, 2, -3}, {5, 4, 1});
  const Camera camera = FrameBounds(box, 45.0f, 4.0f / 3.0f);
  EXPECT_EQ(camera.target, box.Centre());
  EXPECT_EQ(camera.up, (Vec3{0, 1, 0}));
  EXPECT_FLOAT_EQ(camera.fovYDeg, 45.0f);
  const Vec3 forward = Normalize(camera.target - camera.position);
  EXPECT_NEAR(forward.x, 0.0f, 1e-6f);
  EXPECT_NEAR(forward.y, 0.0f, 1e-6f);
  EXPECT_NEAR(forward.z, -1.0f, 1e-6f) << "the camera must sit on the +Z side looking towards -Z";
  EXPECT_GT(camera.position.z, box.hi.z);
}

TEST(FrameBounds, WholeBoxInsideTheFrustum) {
  const Bounds boxes[] = {Box({0, 0, 0}, {556, 548.8f, 559.2f}), Box({-100, 0, -100}, {100, 3, 100}),
                          Box({-0.095f, 0.033f, -0.062f}, {0.061f, 0.187f, 0.059f}), Box({0, 0, 0}, {1, 10, 0})};
  for (const Bounds& box : boxes)
    for (float fov : {20.0f, 45.0f, 90.0f, 150.0f})
      for (float aspect : {0.25f, 0.75f, 1.0f, 16.0f / 9.0f, 4.0f}) {
        SCOPED_TRACE(testing::Message() << "fov " << fov << " aspect " << aspect);
        ExpectBoxInFrustum(FrameBounds(box, fov, aspect), box, aspect);
      }
}

TEST(FrameBounds, SphereTouchesTheNarrowerFieldOfView) {
  // A tight fit, not just any far-away camera: the distance is radius / sin(half-angle).
  const Bounds box = Box({-1, -1, -1}, {1, 1, 1});
  const float radius = std::sqrt(3.0f);
  const Camera wide = FrameBounds(box, 60.0f, 2.0f);
  EXPECT_NEAR(wide.position.z, radius / std::sin(30.0 * kPi / 180.0), 1e-4);
  const Camera tall = FrameBounds(box, 60.0f, 0.5f);
  const double halfX = std::atan(std::tan(30.0 * kPi / 180.0) * 0.5);
  EXPECT_NEAR(tall.position.z, radius / std::sin(halfX), 1e-4);
}

TEST(FrameBounds, EmptyBoxGivesTheDefaultCamera) {
  const Camera camera = FrameBounds(Bounds{}, 50.0f, 1.5f);
  EXPECT_EQ(camera.position, (Vec3{0, 0, 1}));
  EXPECT_EQ(camera.target, (Vec3{0, 0, 0}));
  EXPECT_EQ(camera.up, (Vec3{0, 1, 0}));
  EXPECT_FLOAT_EQ(camera.fovYDeg, 50.0f);
}

TEST(FrameBounds, SinglePointStillGivesAUsableCamera) {
  const Bounds point = Box({3, 4, 5}, {3, 4, 5});
  const Camera camera = FrameBounds(point, 45.0f, 1.0f);
  EXPECT_EQ(camera.target, (Vec3{3, 4, 5}));
  EXPECT_GT(camera.position.z, 5.0f);
}

TEST(FrameBounds, RejectsImpossibleFieldOfViewAndAspect) {
  const Bounds box = Box({0, 0, 0}, {1, 1, 1});
  EXPECT_THROW(FrameBounds(box, 0.0f, 1.0f), Error);
  EXPECT_THROW(FrameBounds(box, 180.0f, 1.0f), Error);
  EXPECT_THROW(FrameBounds(box, 45.0f, 0.0f), Error);
  EXPECT_THROW(FrameBounds(box, 45.0f, std::nanf("")), Error);
}

}  // namespace
}  // namespace rg
