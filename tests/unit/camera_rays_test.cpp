// SPDX-License-Identifier: LGPL-3.0-or-later
// The camera contract, checked on the host through the shared camera code
// (kernels/shared/rg_camera.h) and MakeDeviceCamera: pixel centres, y = 0 at
// the top, right-handed, field of view, and the stratified sample positions.
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "shared/rg_camera.h"
#include "support/cpu_reference.h"

namespace rg::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct D3 {
  double x, y, z;
};
D3 ToD(Vec3 v) {
  return {v.x, v.y, v.z};
}
D3 ToD(rg_float3 v) {
  return {v.x, v.y, v.z};
}
double Dot(D3 a, D3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
D3 Cross(D3 a, D3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
D3 Unit(D3 a) {
  const double l = std::sqrt(Dot(a, a));
  return {a.x / l, a.y / l, a.z / l};
}
double AngleDeg(D3 a, D3 b) {
  return std::acos(std::clamp(Dot(Unit(a), Unit(b)), -1.0, 1.0)) * 180.0 / kPi;
}

// The contract's frame, in double: forward, right = forward x up, true up.
struct Frame3 {
  D3 forward, right, up;
};
Frame3 ContractFrame(const Camera& c) {
  Frame3 f;
  f.forward =
      Unit({double(c.target.x) - c.position.x, double(c.target.y) - c.position.y, double(c.target.z) - c.position.z});
  f.right = Unit(Cross(f.forward, ToD(c.up)));
  f.up = Cross(f.right, f.forward);
  return f;
}

std::vector<Camera> Cameras() {
  std::vector<Camera> cams;
  cams.push_back(Camera{});  // at +z looking at the origin
  cams.push_back(Camera{{3, 2, -5}, {0.5f, -1, 2}, {0, 1, 0}, 60.0f});
  cams.push_back(Camera{{0, 10, 0}, {0, 0, 0}, {0, 0, -1}, 30.0f});                     // looking straight down
  cams.push_back(Camera{{-1, 0.5f, 0.25f}, {4, 0.5f, 0.25f}, {0.2f, 1, 0.1f}, 90.0f});  // up not orthogonal
  cams.push_back(Camera{{1e5f, -2e5f, 3e4f}, {1e5f + 3, -2e5f, 3e4f + 1}, {0, 0, 1}, 10.0f});
  return cams;
}

TEST(CameraRays, CentrePixelOfOddImageLooksForward) {
  for (const Camera& c : Cameras())
    for (auto [w, h] : {std::pair{1u, 1u}, std::pair{101u, 51u}, std::pair{33u, 99u}, std::pair{257u, 257u}}) {
      const RgCamera cam = MakeDeviceCamera(c, w, h);
      const rg_float3 d = rg_camera_direction(&cam, static_cast<float>(w / 2) + 0.5f, static_cast<float>(h / 2) + 0.5f);
      EXPECT_LT(AngleDeg(ToD(d), ContractFrame(c).forward), 1e-4) << w << "x" << h;
      EXPECT_NEAR(rg_length(d), 1.0f, 1e-6f);
    }
}

TEST(CameraRays, TopRowLooksUpAndXGoesRight) {
  const uint32_t w = 64, h = 48;
  for (const Camera& c : Cameras()) {
    const RgCamera cam = MakeDeviceCamera(c, w, h);
    const Frame3 f = ContractFrame(c);
    // Rows: y = 0 is the top, so the up component falls monotonically with y,
    // is positive in the top half, and the top row has a positive dot with the
    // given up too (which need not be orthogonal to forward).
    double previous = std::numeric_limits<double>::infinity();
    for (uint32_t y = 0; y < h; ++y) {
      const D3 d = ToD(rg_camera_direction(&cam, w / 2.0f, static_cast<float>(y) + 0.5f));
      const double up = Dot(d, f.up);
      EXPECT_LT(up, previous) << "row " << y;
      previous = up;
      if (y < h / 2) {
        EXPECT_GT(up, 0.0) << "row " << y << " of the top half looks down";
        if (y == 0) {
          EXPECT_GT(Dot(d, ToD(c.up)), 0.0) << "top row";
        }
      } else {
        EXPECT_LT(up, 0.0) << "row " << y << " of the bottom half looks up";
      }
    }
    // Columns: x increasing goes along cross(forward, up) (right-handed).
    previous = -std::numeric_limits<double>::infinity();
    for (uint32_t x = 0; x < w; ++x) {
      const D3 d = ToD(rg_camera_direction(&cam, static_cast<float>(x) + 0.5f, h / 2.0f));
      const double right = Dot(d, Cross(f.forward, ToD(c.up)));
      EXPECT_GT(right, previous) << "column " << x;
      previous = right;
      EXPECT_EQ(right > 0.0, x >= w / 2) << "column " << x;
    }
  }
}

TEST(CameraRays, FieldOfViewSpansTheImage) {
  // The top edge (centre column) is fovY / 2 from forward; the left edge
  // (centre row) is atan(tan(fovY / 2) * aspect).
  for (const Camera& c : Cameras()) {
    const uint32_t w = 80, h = 40;
    const RgCamera cam = MakeDeviceCamera(c, w, h);
    const Frame3 f = ContractFrame(c);
    const double half = c.fovYDeg / 2.0;
    const double halfX = std::atan(std::tan(half * kPi / 180.0) * w / h) * 180.0 / kPi;
    EXPECT_NEAR(AngleDeg(ToD(rg_camera_direction(&cam, w / 2.0f, 0.0f)), f.forward), half, 1e-3);
    EXPECT_NEAR(AngleDeg(ToD(rg_camera_direction(&cam, w / 2.0f, static_cast<float>(h))), f.forward), half, 1e-3);
    EXPECT_NEAR(AngleDeg(ToD(rg_camera_direction(&cam, 0.0f, h / 2.0f)), f.forward), halfX, 1e-3);
    EXPECT_NEAR(AngleDeg(ToD(rg_camera_direction(&cam, static_cast<float>(w), h / 2.0f)), f.forward), halfX, 1e-3);
  }
}

TEST(CameraRays, CameraRaysAreRowMajorPixelCentres) {
  const Camera c = Cameras()[1];
  const uint32_t w = 7, h = 5;
  const RgCamera cam = MakeDeviceCamera(c, w, h);
  const std::vector<RgRay> rays = CameraRays(c, w, h);
  ASSERT_EQ(rays.size(), static_cast<size_t>(w) * h);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const RgRay& r = rays[y * w + x];
      const rg_float3 d = rg_camera_direction(&cam, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
      EXPECT_EQ(r.ox, c.position.x);
      EXPECT_EQ(r.oy, c.position.y);
      EXPECT_EQ(r.oz, c.position.z);
      EXPECT_EQ(r.dx, d.x);
      EXPECT_EQ(r.dy, d.y);
      EXPECT_EQ(r.dz, d.z);
      EXPECT_EQ(r.tmin, 0.0f);
      EXPECT_EQ(r.tmax, std::numeric_limits<float>::infinity());
    }
}

TEST(CameraRays, SamplesAreStratifiedInsideThePixel) {
  // One sample is the pixel centre. N samples are a Hammersley set shifted per
  // pixel: along x they are exactly 1/N apart (mod 1), along y too when N is a
  // power of two, for any N, and the shift differs between pixels.
  float sx, sy;
  rg_sample_position(5, 9, 0, 1, 0x5EEDu, &sx, &sy);
  EXPECT_EQ(sx, 5.5f);
  EXPECT_EQ(sy, 9.5f);
  for (uint32_t spp : {2u, 3u, 4u, 9u, 16u, 17u, 32u}) {
    std::vector<double> xs, ys;
    for (uint32_t s = 0; s < spp; ++s) {
      rg_sample_position(3, 4, s, spp, 0x5EEDu, &sx, &sy);
      ASSERT_GE(sx, 3.0f);
      ASSERT_LT(sx, 4.0f);
      ASSERT_GE(sy, 4.0f);
      ASSERT_LT(sy, 5.0f);
      xs.push_back(sx - 3.0);
      ys.push_back(sy - 4.0);
    }
    auto expectEvenlySpaced = [&](std::vector<double> v, const char* axis) {
      std::sort(v.begin(), v.end());
      for (size_t k = 0; k < v.size(); ++k) {
        const double next = k + 1 < v.size() ? v[k + 1] : v[0] + 1.0;
        EXPECT_NEAR(next - v[k], 1.0 / spp, 1e-5) << spp << " samples, " << axis;
      }
    };
    expectEvenlySpaced(xs, "x");
    if ((spp & (spp - 1)) == 0) expectEvenlySpaced(ys, "y");
    float ox, oy;
    rg_sample_position(4, 4, 0, spp, 0x5EEDu, &ox, &oy);
    rg_sample_position(3, 4, 0, spp, 0x5EEDu, &sx, &sy);
    EXPECT_NE(ox - 4.0f, sx - 3.0f) << "neighbouring pixels jitter identically";
  }
}

TEST(CameraRays, SamplesAreUnbiasedForAnyCount) {
  // Averaged over many pixels, sample offsets are uniform in the pixel: mean
  // 1/2 and variance 1/12 on each axis, whatever the count (a grid that leaves
  // cells empty for non-square counts would pull the mean off the centre).
  for (uint32_t spp : {2u, 3u, 5u, 8u, 17u, 32u}) {
    double mx = 0, my = 0, vx = 0, vy = 0;
    const int pixels = 4096;
    for (int p = 0; p < pixels; ++p)
      for (uint32_t s = 0; s < spp; ++s) {
        float sx, sy;
        const uint32_t x = static_cast<uint32_t>(p % 64), y = static_cast<uint32_t>(p / 64);
        rg_sample_position(x, y, s, spp, 0x5EEDu, &sx, &sy);
        const double ux = sx - x, uy = sy - y;
        mx += ux;
        my += uy;
        vx += (ux - 0.5) * (ux - 0.5);
        vy += (uy - 0.5) * (uy - 0.5);
      }
    const double n = static_cast<double>(pixels) * spp;
    EXPECT_NEAR(mx / n, 0.5, 0.01) << spp;
    EXPECT_NEAR(my / n, 0.5, 0.01) << spp;
    EXPECT_NEAR(vx / n, 1.0 / 12.0, 0.005) << spp;
    EXPECT_NEAR(vy / n, 1.0 / 12.0, 0.005) << spp;
  }
}

TEST(CameraRays, DegenerateCamerasThrow) {
  EXPECT_THROW(MakeDeviceCamera(Camera{{1, 2, 3}, {1, 2, 3}, {0, 1, 0}, 45.0f}, 8, 8), Error);
  EXPECT_THROW(MakeDeviceCamera(Camera{{0, 5, 0}, {0, 0, 0}, {0, 1, 0}, 45.0f}, 8, 8), Error);  // up along view
  EXPECT_THROW(MakeDeviceCamera(Camera{{0, 0, 5}, {0, 0, 0}, {0, 0, 0}, 45.0f}, 8, 8), Error);  // zero up
  EXPECT_THROW(MakeDeviceCamera(Camera{{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 0.0f}, 8, 8), Error);
  EXPECT_THROW(MakeDeviceCamera(Camera{{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 180.0f}, 8, 8), Error);
  EXPECT_THROW(MakeDeviceCamera(Camera{}, 0, 8), Error);
  EXPECT_THROW(MakeDeviceCamera(Camera{}, 8, 0), Error);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(MakeDeviceCamera(Camera{{nan, 0, 5}, {0, 0, 0}, {0, 1, 0}, 45.0f}, 8, 8), Error);
}

TEST(CameraRays, FrameBoundsLooksFromPlusZAndSeesTheWholeBox) {
  Bounds b;
  b.Extend(Vec3{-3, 1, -2});
  b.Extend(Vec3{5, 4, 7});
  for (float aspect : {0.5f, 1.0f, 16.0f / 9.0f}) {
    const Camera c = FrameBounds(b, 45.0f, aspect);
    EXPECT_EQ(c.target, b.Centre());
    EXPECT_GT(c.position.z, b.hi.z);
    EXPECT_EQ(c.position.x, b.Centre().x);
    EXPECT_EQ(c.position.y, b.Centre().y);
    // Every corner projects inside the image.
    const uint32_t h = 100, w = static_cast<uint32_t>(std::lround(100 * aspect));
    EXPECT_NO_THROW(MakeDeviceCamera(c, w, h));
    const Frame3 f = ContractFrame(c);
    const double tanY = std::tan(22.5 * kPi / 180.0), tanX = tanY * w / h;
    for (int corner = 0; corner < 8; ++corner) {
      const D3 p{(corner & 1) ? b.hi.x : b.lo.x, (corner & 2) ? b.hi.y : b.lo.y, (corner & 4) ? b.hi.z : b.lo.z};
      const D3 d{p.x - c.position.x, p.y - c.position.y, p.z - c.position.z};
      const double depth = Dot(d, f.forward);
      ASSERT_GT(depth, 0.0);
      EXPECT_LE(std::fabs(Dot(d, f.right) / depth), tanX * (1 + 1e-6)) << "corner " << corner;
      EXPECT_LE(std::fabs(Dot(d, f.up) / depth), tanY * (1 + 1e-6)) << "corner " << corner;
    }
  }
}

}  // namespace
}  // namespace rg::test
