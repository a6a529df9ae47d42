// SPDX-License-Identifier: LGPL-3.0-or-later
// Host runs of rg_offset_ray (Waechter and Binder): secondary ray origins land
// on the requested side of the surface at every scale, so shadow, reflection
// and refraction rays do not hit the triangle they leave.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "shared/rg_intersect.h"
#include "support/kernel_values.h"

namespace rg::test {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

rg_float3 RandomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  for (;;) {
    const rg_float3 v = rg_make_float3(g(rng), g(rng), g(rng));
    if (rg_length(v) > 1e-3f) return rg_normalize3(v);
  }
}

TEST(OffsetRay, MovesThePointToTheNormalSide) {
  // Positions whose components range over 1e-3 .. 1e6 in magnitude with
  // either sign, and unit normals of every orientation, including the axes
  // and normals with components too small to move a coordinate: the offset
  // point lies strictly on the normal's side of the plane through p, and no
  // coordinate moves against the normal.
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> exponent(-3.0f, 6.0f);
  std::uniform_int_distribution<int> coin(0, 1);
  const rg_float3 special[] = {rg_make_float3(1, 0, 0),
                               rg_make_float3(0, -1, 0),
                               rg_make_float3(0, 0, 1),
                               rg_make_float3(-0.0f, 0, -1),
                               rg_make_float3(0.999f, 0.001f, -0.0447f),
                               rg_make_float3(0.577f, -0.577f, 0.578f)};
  for (int k = 0; k < 200000; ++k) {
    auto coord = [&] { return (coin(rng) ? -1.0f : 1.0f) * std::pow(10.0f, exponent(rng)); };
    const rg_float3 p = rg_make_float3(coord(), coord(), coord());
    const rg_float3 n = k % 10 < 6 ? rg_normalize3(special[k % 6]) : RandomUnit(rng);
    const rg_float3 q = rg_offset_ray(p, n);
    ASSERT_TRUE(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z)) << Str(p);
    double side = 0.0;  // (q - p) . n, exact differences in double
    for (int c = 0; c < 3; ++c)
      side += (static_cast<double>(rg_component(q, c)) - rg_component(p, c)) * rg_component(n, c);
    ASSERT_GT(side, 0.0) << "p " << Str(p) << " n " << Str(n) << " -> " << Str(q);
    for (int c = 0; c < 3; ++c) {
      const double moved = static_cast<double>(rg_component(q, c)) - rg_component(p, c);
      ASSERT_GE(moved * rg_component(n, c), 0.0)
          << "component " << c << " moved against the normal: p " << Str(p) << " n " << Str(n) << " -> " << Str(q);
    }
    // The opposite normal (refraction) goes the other way.
    const rg_float3 back = rg_offset_ray(p, -n);
    double backSide = 0.0;
    for (int c = 0; c < 3; ++c)
      backSide += (static_cast<double>(rg_component(back, c)) - rg_component(p, c)) * rg_component(n, c);
    ASSERT_LT(backSide, 0.0) << "p " << Str(p) << " n " << Str(-n);
  }
}

TEST(OffsetRay, SecondaryRaysDoNotHitTheTriangleTheyLeave) {
  // A triangle whose vertex coordinates are all of the order of `scale`
  // (1e-3 .. 1e6; the method's premise: a point's error is relative to its own
  // coordinates), hit by rays from near and far; the hit point is
  // computed as rg_surface does (from the barycentrics), pushed off along the
  // geometric normal facing the ray, and must lie on that side of the
  // triangle's plane (in double). Rays leaving it into that hemisphere, and
  // rays leaving the point pushed the other way into the other hemisphere,
  // must not hit the triangle again.
  std::mt19937 rng(43);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  uint64_t hits = 0;
  for (float scale : {1e-3f, 1e-2f, 1e-1f, 1.0f, 10.0f, 1e3f, 1e4f, 1e5f, 1e6f}) {
    for (int k = 0; k < 20000; ++k) {
      auto around = [&] { return (unit(rng) < 0.0f ? -1.0f : 1.0f) * (0.75f + 0.25f * unit(rng)) * scale; };
      const rg_float3 centre = rg_make_float3(around(), around(), around());
      auto vertex = [&] { return centre + rg_make_float3(unit(rng), unit(rng), unit(rng)) * (0.2f * scale); };
      const rg_float3 a = vertex(), b = vertex(), c = vertex();
      // Near and far origins: the barycentric hit point does not depend on them.
      const rg_float3 org = centre + RandomUnit(rng) * ((k % 2 ? 0.5f : 50.0f) * scale);
      const float u0 = 0.5f * (unit(rng) + 1.0f), v0 = 0.5f * (unit(rng) + 1.0f) * (1.0f - u0);
      const rg_float3 dir = rg_normalize3(a + (b - a) * u0 + (c - a) * v0 - org);
      const RgRayPre r = rg_ray_prepare(org, dir);
      float t, u, v;
      if (!rg_intersect_triangle(&r, a, b, c, 0.0f, kInf, &t, &u, &v)) continue;
      rg_float3 ng = rg_normalize3(rg_cross(b - a, c - a));
      if (!(rg_length(ng) > 0.5f)) continue;
      if (rg_dot(ng, dir) > 0.0f) ng = -ng;
      ++hits;
      const rg_float3 p = a * (1.0f - u - v) + b * u + c * v;
      // Plane through a with normal ng, evaluated in double.
      auto side = [&](rg_float3 q) {
        const double e1[3] = {double(b.x) - a.x, double(b.y) - a.y, double(b.z) - a.z};
        const double e2[3] = {double(c.x) - a.x, double(c.y) - a.y, double(c.z) - a.z};
        double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2],
               nz = e1[0] * e2[1] - e1[1] * e2[0];
        if (nx * ng.x + ny * ng.y + nz * ng.z < 0.0) nx = -nx, ny = -ny, nz = -nz;
        return nx * (double(q.x) - a.x) + ny * (double(q.y) - a.y) + nz * (double(q.z) - a.z);
      };
      for (float sense : {1.0f, -1.0f}) {
        const rg_float3 n = ng * sense;
        const rg_float3 q = rg_offset_ray(p, n);
        ASSERT_GT(side(q) * sense, 0.0) << "scale " << scale << ": offset point " << Str(q) << " from " << Str(p)
                                        << " is not on the " << (sense > 0 ? "front" : "back") << " side";
        for (int j = 0; j < 4; ++j) {
          rg_float3 w = RandomUnit(rng);
          if (rg_dot(w, n) < 0.0f) w = -w;
          if (!(rg_dot(w, n) > 1e-3f)) continue;
          const RgRayPre s = rg_ray_prepare(q, w);
          float t2, u2, v2;
          ASSERT_FALSE(rg_intersect_triangle(&s, a, b, c, 0.0f, kInf, &t2, &u2, &v2))
              << "scale " << scale << ": ray from " << Str(q) << " along " << Str(w) << " hit its own triangle at t "
              << t2;
        }
      }
    }
  }
  EXPECT_GT(hits, 50000u);
}

}  // namespace
}  // namespace rg::test
