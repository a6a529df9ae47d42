// SPDX-License-Identifier: LGPL-3.0-or-later
// Host runs of the conservative slab test (kernels/shared/rg_intersect.h): it
// must never reject a box whose contained triangle the triangle test accepts,
// including rays with exactly zero direction components and origins exactly
// on the box planes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "shared/rg_intersect.h"
#include "support/kernel_values.h"

namespace rg::test {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

struct Box {
  rg_float3 lo, hi;
};

Box BoundsOf(rg_float3 a, rg_float3 b, rg_float3 c) {
  return {rg_min3(a, rg_min3(b, c)), rg_max3(a, rg_max3(b, c))};
}

int HitsBox(rg_float3 org, rg_float3 dir, const Box& box, float tmin = 0.0f, float tmax = kInf) {
  const RgRayPre r = rg_ray_prepare(org, dir);
  return rg_intersect_box(&r, box.lo, box.hi, tmin, tmax);
}

TEST(IntersectBox, RaysThroughTheInteriorAndMisses) {
  const Box box{rg_make_float3(-1, -1, -1), rg_make_float3(1, 1, 1)};
  EXPECT_TRUE(HitsBox(rg_make_float3(0, 0, 5), rg_make_float3(0.1f, -0.1f, -1), box));
  EXPECT_TRUE(HitsBox(rg_make_float3(0, 0, 0), rg_make_float3(0.3f, 0.2f, 0.1f), box));       // origin inside
  EXPECT_FALSE(HitsBox(rg_make_float3(0, 0, 5), rg_make_float3(0, 0, 1), box));               // pointing away
  EXPECT_FALSE(HitsBox(rg_make_float3(3, 0, 5), rg_make_float3(0, 0, -1), box));              // passes beside
  EXPECT_FALSE(HitsBox(rg_make_float3(0, 0, 5), rg_make_float3(0, 0, -1), box, 0.0f, 3.0f));  // ends before it
  EXPECT_FALSE(HitsBox(rg_make_float3(0, 0, 5), rg_make_float3(0, 0, -1), box, 7.0f, kInf));  // starts after it
  EXPECT_TRUE(HitsBox(rg_make_float3(0, 0, 5), rg_make_float3(0, 0, -1), box, 0.0f, 4.0f));   // reaches the face
}

// Exact answer for a ray along +-axis `k` (other components zero) against the
// closed box [lo, hi] and t in [0, inf): the line must lie within the box's
// extent on the other axes (faces included) and the box must lie ahead.
bool ExpectedAxisHit(rg_float3 org, int k, float sense, const Box& box) {
  for (int j = 0; j < 3; ++j) {
    if (j == k) continue;
    const float o = rg_component(org, j);
    if (o < rg_component(box.lo, j) || o > rg_component(box.hi, j)) return false;
  }
  const float o = rg_component(org, k);
  return sense > 0.0f ? o <= rg_component(box.hi, k) : o >= rg_component(box.lo, k);
}

TEST(IntersectBox, AxisAlignedRaysWithZeroComponentsAndOriginsOnPlanes) {
  // Every combination of: axis and sense of travel, sign of the zero
  // components (+0 and -0), and origins before, on each plane, inside and past
  // the box on every axis. A ray lying in a face plane touches the closed box:
  // a triangle with an edge in that face can be hit exactly on its edge (see
  // ContainedTriangleWithEdgeInAFacePlane), so the box must not be rejected.
  const Box box{rg_make_float3(0, 0, 0), rg_make_float3(2, 2, 2)};
  const float coords[] = {-1.0f, 0.0f, 1.0f, 2.0f, 3.0f};
  std::vector<std::string> wrong;
  int cases = 0;
  for (int k = 0; k < 3; ++k)
    for (float sense : {-1.0f, 1.0f})
      for (float zero : {0.0f, -0.0f})
        for (float x : coords)
          for (float y : coords)
            for (float z : coords) {
              const rg_float3 org = rg_make_float3(x, y, z);
              const rg_float3 dir = rg_make_float3(k == 0 ? sense : zero, k == 1 ? sense : zero, k == 2 ? sense : zero);
              const bool expected = ExpectedAxisHit(org, k, sense, box);
              const bool got = HitsBox(org, dir, box) != 0;
              ++cases;
              if (got != expected)
                wrong.push_back(Str(org) + " + t " + Str(dir) + (expected ? ": rejected" : ": accepted"));
            }
  std::ostringstream msg;
  for (size_t i = 0; i < std::min<size_t>(wrong.size(), 12); ++i) msg << "\n  " << wrong[i];
  EXPECT_TRUE(wrong.empty()) << wrong.size() << " of " << cases << " axis-aligned rays answered wrongly against "
                             << "the box [0,2]^3, e.g.:" << msg.str();
}

TEST(IntersectBox, ContainedTriangleWithEdgeInAFacePlane) {
  // The triangle's edge x = 1 lies in the face plane hi.x = 1 of its own
  // bounds. A ray along +z or -z exactly through that edge hits the triangle
  // (edge function exactly 0); the slab test must accept the box for both
  // signs of the zero x and y components.
  const rg_float3 a = rg_make_float3(1, 0, 0.5f), b = rg_make_float3(1, 1, 0.5f), c = rg_make_float3(0, 0.5f, 0.5f);
  const Box box = BoundsOf(a, b, c);
  for (float sense : {-1.0f, 1.0f})
    for (float zx : {0.0f, -0.0f})
      for (float zy : {0.0f, -0.0f}) {
        const rg_float3 dir = rg_make_float3(zx, zy, sense);
        const rg_float3 org = rg_make_float3(1.0f, 0.5f, 0.5f) - dir;
        const RgRayPre r = rg_ray_prepare(org, dir);
        float t, u, v;
        ASSERT_TRUE(rg_intersect_triangle(&r, a, b, c, 0.0f, kInf, &t, &u, &v)) << Str(dir);
        EXPECT_EQ(t, 1.0f);
        EXPECT_TRUE(rg_intersect_box(&r, box.lo, box.hi, 0.0f, kInf))
            << "box rejected, triangle hit at t " << t << ": ray " << Str(org) << " + t " << Str(dir);
      }
}

// Which ray segment the box test is asked about, once the triangle test has
// accepted t in (0, inf).
enum class Range {
  Whole,     // (0, inf): the first box tests of any traversal
  JustPast,  // (0, next float after t): the triangle test accepts t here, and
             // a traversal that shrank tmax to an equal-t hit asks just this
};

// Random triangles at scales from 1e-3 to 1e5 and random rays aimed at their
// vertices, edges and interiors (so entry points lie on the box planes),
// optionally along an axis with the other components exactly +0 or -0.
// Whenever the triangle test accepts t in the range, the slab test on the
// triangle's bounds must accept the same range.
void CheckRandomRays(bool axisAligned, Range range) {
  std::mt19937 rng(axisAligned ? 23 : 17);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_real_distribution<float> exponent(-3.0f, 5.0f);
  std::uniform_int_distribution<int> pick(0, 6);
  std::uniform_int_distribution<int> axis(0, 2);
  uint64_t hits = 0, rejected = 0;
  std::string first;
  for (int k = 0; k < 200000; ++k) {
    const float scale = std::pow(10.0f, exponent(rng));
    const rg_float3 centre = rg_make_float3(unit(rng), unit(rng), unit(rng)) * (scale * 4.0f);
    auto point = [&] { return centre + rg_make_float3(unit(rng), unit(rng), unit(rng)) * scale; };
    const rg_float3 a = point(), b = point(), c = point();
    rg_float3 target;
    switch (pick(rng)) {
      case 0:
        target = a;
        break;
      case 1:
        target = b;
        break;
      case 2:
        target = c;
        break;
      case 3:
        target = a + (b - a) * 0.5f;
        break;
      case 4:
        target = b + (c - b) * 0.25f;
        break;
      default: {
        const float u = 0.5f * (unit(rng) + 1.0f), v = 0.5f * (unit(rng) + 1.0f) * (1.0f - u);
        target = a + (b - a) * u + (c - a) * v;
      }
    }
    rg_float3 dir;
    rg_float3 org;
    if (axisAligned) {
      const int ax = axis(rng);
      dir = rg_make_float3(0.0f, 0.0f, 0.0f);
      if (unit(rng) < 0.0f) dir = -dir;  // both signs of zero
      const float sense = unit(rng) < 0.0f ? -1.0f : 1.0f;
      if (ax == 0) dir.x = sense;
      if (ax == 1) dir.y = sense;
      if (ax == 2) dir.z = sense;
      org = target - dir * (scale * 3.0f);  // exact on the two zero axes
    } else {
      org = point() + rg_make_float3(unit(rng), unit(rng), unit(rng)) * (scale * 3.0f);
      dir = target - org;
    }
    const RgRayPre r = rg_ray_prepare(org, dir);
    float t, u, v;
    if (!rg_intersect_triangle(&r, a, b, c, 0.0f, kInf, &t, &u, &v)) continue;
    ++hits;
    const Box box = BoundsOf(a, b, c);
    const float tmax = range == Range::Whole ? kInf : std::nextafter(t, kInf);
    if (rg_intersect_box(&r, box.lo, box.hi, 0.0f, tmax)) continue;
    if (rejected++ == 0) {
      std::ostringstream s;
      s.precision(9);
      s << "triangle " << Str(a) << " " << Str(b) << " " << Str(c) << " hit at t " << t << " by " << Str(org) << " + t "
        << Str(dir) << ", box rejected for t in (0, " << tmax << ")";
      first = s.str();
    }
  }
  EXPECT_GT(hits, 10000u);
  EXPECT_EQ(rejected, 0u) << rejected << " of " << hits << " triangle hits had their box rejected; first: " << first;
}

TEST(IntersectBox, NeverRejectsABoxWhoseTriangleIsHit) {
  CheckRandomRays(false, Range::Whole);
}

TEST(IntersectBox, NeverRejectsABoxWhoseTriangleIsHitAlongAnAxis) {
  CheckRandomRays(true, Range::Whole);
}

TEST(IntersectBox, AcceptsABoxWhoseTriangleIsHitJustBeforeTmax) {
  // rg_trace tests nodes against tmax = the best t so far and accepts
  // triangles up to that t (times RG_SLAB_SCALE) so that equal-t hits can be
  // ordered by id; a box rejected here hides such a tie from the traversal.
  CheckRandomRays(false, Range::JustPast);
}

TEST(IntersectBox, FlatBoxesOfAxisAlignedTriangles) {
  // A triangle in the plane z = c has a box of zero thickness, whose near and
  // far slab distances are the same number: the enlarged far distance must
  // keep it, from either side. (Ranges ending just past t: see
  // AcceptsABoxWhoseTriangleIsHitJustBeforeTmax.)
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  for (int k = 0; k < 20000; ++k) {
    const float c = unit(rng) * 100.0f;
    const rg_float3 a = rg_make_float3(unit(rng), unit(rng), c);
    const rg_float3 b = rg_make_float3(unit(rng), unit(rng), c);
    const rg_float3 d = rg_make_float3(unit(rng), unit(rng), c);
    const rg_float3 target = a + (b - a) * 0.25f + (d - a) * 0.25f;
    const rg_float3 org = rg_make_float3(unit(rng), unit(rng), unit(rng)) * 50.0f;
    const rg_float3 dir = target - org;
    const RgRayPre r = rg_ray_prepare(org, dir);
    float t, u, v;
    if (!rg_intersect_triangle(&r, a, b, d, 0.0f, kInf, &t, &u, &v)) continue;
    const Box box = BoundsOf(a, b, d);
    ASSERT_TRUE(rg_intersect_box(&r, box.lo, box.hi, 0.0f, kInf))
        << "flat box at z = " << c << " rejected; triangle hit at t " << t << " by " << Str(org) << " + t " << Str(dir);
  }
}

}  // namespace
}  // namespace rg::test
