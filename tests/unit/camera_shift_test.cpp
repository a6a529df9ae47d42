// SPDX-License-Identifier: LGPL-3.0-or-later
// Lens shift (rg::Camera::shiftX/shiftY): an off-centre projection whose rays
// are those of a wider centred camera, cropped; no shift leaves rays unchanged.
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <cmath>
#include <limits>

namespace rg::test {
namespace {

Camera TiltedCamera() {
  Camera c;
  c.position = {1.0f, 2.0f, 5.0f};
  c.target = {0.2f, -0.3f, 0.0f};
  c.up = {0.1f, 1.0f, 0.0f};
  c.fovYDeg = 40.0f;
  return c;
}

void ExpectSameDirection(const RgRay& a, const RgRay& b) {
  EXPECT_NEAR(a.dx, b.dx, 1e-5f);
  EXPECT_NEAR(a.dy, b.dy, 1e-5f);
  EXPECT_NEAR(a.dz, b.dz, 1e-5f);
  EXPECT_EQ(a.ox, b.ox);
  EXPECT_EQ(a.oy, b.oy);
  EXPECT_EQ(a.oz, b.oz);
}

TEST(CameraShift, ZeroShiftKeepsRaysBitForBit) {
  Camera c = TiltedCamera();
  Camera s = c;
  s.shiftX = 0.0f;
  s.shiftY = -0.0f;
  auto a = PixelCentreRays(c, 16, 8);
  auto b = PixelCentreRays(s, 16, 8);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].dx, b[i].dx);
    EXPECT_EQ(a[i].dy, b[i].dy);
    EXPECT_EQ(a[i].dz, b[i].dz);
  }
}

// A 20x10 image shifted by half its width right and half its height down is
// the lower-right quarter of a 40x20 image with twice the field (in tangent).
TEST(CameraShift, ShiftedImageIsACropOfAWiderCamera) {
  Camera shifted = TiltedCamera();
  shifted.shiftX = 0.5f;
  shifted.shiftY = -0.5f;
  Camera wide = TiltedCamera();
  const double pi = 3.14159265358979323846;
  wide.fovYDeg = static_cast<float>(2.0 * std::atan(2.0 * std::tan(shifted.fovYDeg * pi / 360.0)) * 180.0 / pi);
  auto crop = PixelCentreRays(shifted, 20, 10);
  auto full = PixelCentreRays(wide, 40, 20);
  for (uint32_t y = 0; y < 10; ++y)
    for (uint32_t x = 0; x < 20; ++x) ExpectSameDirection(crop[y * 20 + x], full[(y + 10) * 40 + (x + 20)]);
}

TEST(CameraShift, NonFiniteShiftIsRejectedByName) {
  Camera c = TiltedCamera();
  c.shiftY = std::numeric_limits<float>::quiet_NaN();
  try {
    (void)MakeDeviceCamera(c, 4, 4);
    FAIL() << "expected rg::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lens shift"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rg::test
