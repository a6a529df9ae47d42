// SPDX-License-Identifier: LGPL-3.0-or-later
// Host runs of the watertight triangle test (kernels/shared/rg_intersect.h) and
// of rg_trace over real snapshots: rays exactly through shared edges and
// vertices never fall through, in-plane and degenerate cases never hit.
#include <gtest/gtest.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <array>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "shared/rg_traverse.h"
#include "support/kernel_values.h"
#include "support/cpu_reference.h"
#include "support/test_meshes.h"

namespace rg::test {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Direction offsets that are exact binary fractions, so that origin = point -
// direction is exact and the ray passes exactly through the point.
constexpr float kDyadic[] = {-1.0f, -0.5f, -0.125f, -0.0f, 0.0f, 0.125f, 0.375f, 1.0f};

struct TriHit {
  size_t index;
  float t, u, v;
};

// Every triangle of `m` that the ray hits, by brute force.
std::vector<TriHit> HitAll(const MeshData& m, rg_float3 org, rg_float3 dir, float tmin = 0.0f, float tmax = kInf) {
  const RgRayPre r = rg_ray_prepare(org, dir);
  std::vector<TriHit> hits;
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const Triangle& t = m.triangles[i];
    float th = kNaN, u = kNaN, v = kNaN;
    if (rg_intersect_triangle(&r, F3(m.vertices[t.v[0]]), F3(m.vertices[t.v[1]]), F3(m.vertices[t.v[2]]), tmin, tmax,
                              &th, &u, &v))
      hits.push_back({i, th, u, v});
  }
  return hits;
}

// The contract for a ray that crosses a surface once, at a shared edge or
// vertex: at least one triangle reports it, every report has finite values and
// they all name the same point. t of the triangles sharing the edge comes out
// of different sums, so "equal" means within a few ulp (relative 1e-6).
::testing::AssertionResult CrossesOnce(const std::vector<TriHit>& hits, rg_float3 org, rg_float3 dir,
                                       float expectedT = kNaN) {
  auto fail = [&] { return ::testing::AssertionFailure() << "ray " << Str(org) << " + t " << Str(dir) << ": "; };
  if (hits.empty()) return fail() << "fell through (no triangle hit)";
  const float t0 = std::isnan(expectedT) ? hits[0].t : expectedT;
  for (const TriHit& h : hits) {
    if (!std::isfinite(h.t) || !std::isfinite(h.u) || !std::isfinite(h.v))
      return fail() << "triangle " << h.index << " gave t " << h.t << " u " << h.u << " v " << h.v;
    if (std::fabs(static_cast<double>(h.t) - t0) > 1e-6 * std::fabs(t0))
      return fail() << "triangle " << h.index << " at t " << h.t << ", expected " << t0;
  }
  return ::testing::AssertionSuccess();
}

MeshData Quad(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  MeshData m;
  m.vertices = {a, b, c, d};
  m.Add(0, 1, 2);
  m.Add(0, 2, 3);
  return m;
}

// Snapshot of a one-mesh scene, kept with its scene so views stay valid.
struct Built {
  Scene scene;
  SceneSnapshot snapshot;
};

Built Build(const MeshData& mesh, BvhMode mode, const Mat4& transform = Mat4::Identity()) {
  Built b;
  AddToScene(b.scene, mesh, transform);
  SnapshotBuilder builder;
  b.snapshot = builder.Build(b.scene, mode);
  return b;
}

TEST(IntersectTriangle, QuadDiagonalRaysHitOneSideOrBoth) {
  // A flat quad and one in the tilted plane z = x, both split along
  // the diagonal (0,0) - (1,1); rays pass exactly through points of it.
  const MeshData flat = Quad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
  const MeshData tilted = Quad({0, 0, 0}, {1, 0, 1}, {1, 1, 1}, {0, 1, 0});
  uint64_t rays = 0, both = 0;
  for (const MeshData* m : {&flat, &tilted})
    for (int k = 1; k < 256; ++k) {
      const float s = static_cast<float>(k) / 256.0f;
      const rg_float3 p = m == &flat ? rg_make_float3(s, s, 0.0f) : rg_make_float3(s, s, s);
      for (float a : kDyadic)
        for (float b : kDyadic)
          for (float dz : {-1.0f, 1.0f}) {
            const rg_float3 dir = rg_make_float3(a, b, dz);
            if (m == &tilted && a == dz) continue;  // lies in the plane z = x
            const rg_float3 org = p - dir;
            const auto hits = HitAll(*m, org, dir);
            ASSERT_TRUE(CrossesOnce(hits, org, dir, 1.0f));
            ++rays;
            both += hits.size() == 2;
          }
    }
  std::cout << "[ info     ] " << rays << " rays through the diagonal, " << both << " reported by both triangles\n";
}

TEST(IntersectTriangle, FanCentreVertexAndSpokesNeverFallThrough) {
  // Twelve triangles around one vertex, flat and raised into a cone (its
  // sides stay flatter than every test ray, so each ray crosses it once).
  for (float apex : {0.0f, 0.25f}) {
    MeshData fan;
    const Vec3 centre{0.25f, -0.125f, apex};
    fan.vertices.push_back(centre);
    const int n = 12;
    for (int i = 0; i < n; ++i) {
      const double phi = 2.0 * 3.14159265358979323846 * i / n + 0.1;
      fan.vertices.push_back({static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)), 0.0f});
    }
    for (int i = 0; i < n; ++i) fan.Add(0, 1 + i, 1 + (i + 1) % n);

    // Exactly through the shared vertex, from above; every such ray enters the cone there.
    for (float a : kDyadic)
      for (float b : kDyadic) {
        const rg_float3 dir = rg_make_float3(a, b, -1.0f);
        const rg_float3 org = F3(centre) - dir;
        ASSERT_TRUE(CrossesOnce(HitAll(fan, org, dir), org, dir, 1.0f)) << "apex " << apex;
      }
    if (apex != 0.0f) continue;
    // Through points of the spokes (rounded to float: at, or within an ulp of, the shared edge).
    for (int i = 0; i < n; ++i)
      for (int k = 1; k < 16; ++k) {
        const Vec3 rim = fan.vertices[1 + i];
        const float s = static_cast<float>(k) / 16.0f;
        const rg_float3 p = F3(centre) + (F3(rim) - F3(centre)) * s;
        for (float a : kDyadic)
          for (float b : kDyadic) {
            const rg_float3 dir = rg_make_float3(a, b, -1.0f);
            const rg_float3 org = p - dir;
            ASSERT_TRUE(CrossesOnce(HitAll(fan, org, dir), org, dir)) << "spoke " << i << " at " << s;
          }
      }
  }
}

// A gently curved n x n height field.
MeshData BumpyGrid(int n, float step, Vec3 origin, float amplitude) {
  return Grid(n, step, origin,
              [=](int i, int j) { return amplitude * static_cast<float>(std::sin(0.37 * i) * std::cos(0.23 * j)); });
}

TEST(IntersectTriangle, FineGridVerticesAndEdgesNeverFallThrough) {
  const int n = 64;
  const float step = 1.0f / 64.0f;
  const MeshData grid = BumpyGrid(n, step, {0, 0, 0}, 0.01f);
  const Built built = Build(grid, BvhMode::Sah);
  std::vector<RgRay> rays;
  auto add = [&](rg_float3 org, rg_float3 dir) {
    rays.push_back(RgRay{org.x, org.y, org.z, 0.0f, dir.x, dir.y, dir.z, kInf});
  };
  // Vertical rays exactly through interior vertices, edge midpoints and diagonal midpoints.
  for (int j = 1; j < n; ++j)
    for (int i = 1; i < n; ++i)
      for (float di : {0.0f, 0.5f})
        for (float dj : {0.0f, 0.5f})
          add(rg_make_float3((static_cast<float>(i) + di) * step, (static_cast<float>(j) + dj) * step, 1.0f),
              rg_make_float3(0.0f, 0.0f, -1.0f));
  // Oblique rays aimed at interior vertices (steeper than the surface, so one crossing).
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> slope(-0.5f, 0.5f);
  std::uniform_int_distribution<int> cell(1, n - 1);
  for (int k = 0; k < 4000; ++k) {
    const Vec3 v = grid.vertices[static_cast<size_t>(cell(rng) * (n + 1) + cell(rng))];
    const rg_float3 dir = rg_make_float3(slope(rng), slope(rng), -1.0f);
    add(F3(v) - dir * 0.5f, dir);
  }
  for (const RgRay& r : rays) {
    const rg_float3 org = rg_make_float3(r.ox, r.oy, r.oz), dir = rg_make_float3(r.dx, r.dy, r.dz);
    ASSERT_TRUE(CrossesOnce(HitAll(grid, org, dir), org, dir));
  }
  // The same rays through the SAH BVH: its boxes must not cull what the triangles accept.
  const auto hits = CpuTrace(built.snapshot, rays);
  for (size_t i = 0; i < rays.size(); ++i)
    ASSERT_NE(hits[i].triangle, RG_INVALID_ID) << "ray " << i << " fell through the BVH";
}

// Rays exactly through every vertex, edge midpoint and diagonal midpoint of a
// grid whose coordinates are exact multiples of `step` around `origin`.
std::vector<RgRay> RaysThroughGridFeatures(const MeshData& grid, int n, float height) {
  std::vector<RgRay> rays;
  const int side = n + 1;
  auto vertex = [&](int i, int j) { return grid.vertices[static_cast<size_t>(j * side + i)]; };
  for (int j = 1; j < n; ++j)
    for (int i = 1; i < n; ++i) {
      const Vec3 v = vertex(i, j);
      // The cell's own diagonal, as Grid() splits it.
      const Vec3 diagonal =
          (i + j) % 2 == 0 ? (v + vertex(i + 1, j + 1)) * 0.5f : (vertex(i + 1, j) + vertex(i, j + 1)) * 0.5f;
      const Vec3 points[] = {v, (v + vertex(i + 1, j)) * 0.5f, (v + vertex(i, j + 1)) * 0.5f, diagonal};
      for (const Vec3& p : points)
        for (float a : {-0.5f, 0.0f, 0.375f})
          for (float b : {-0.25f, 0.0f, 0.5f}) {
            const Vec3 dir{a, b, -1.0f};
            const Vec3 org = p - dir * height;
            rays.push_back(RgRay{org.x, org.y, org.z, 0.0f, dir.x, dir.y, dir.z, kInf});
          }
    }
  return rays;
}

TEST(IntersectTriangle, FarFromOriginSharedEdgesStayClosed) {
  for (float offset : {1e3f, 1e4f, 1e5f, 1e6f}) {
    // Cells of 256 ulp of the offset and heights in quarter cells keep every
    // vertex, midpoint and ray origin exact, so rays pass exactly through edges.
    const float ulp = std::nextafter(offset, kInf) - offset;
    const float step = 256.0f * ulp;
    const int n = 16;
    const MeshData grid =
        Grid(n, step, {offset, offset, offset}, [&](int i, int j) { return step * 0.25f * ((i * j) % 3); });
    const float height = 4.0f * step;
    const auto rays = RaysThroughGridFeatures(grid, n, height);
    for (const RgRay& r : rays) {
      const rg_float3 org = rg_make_float3(r.ox, r.oy, r.oz), dir = rg_make_float3(r.dx, r.dy, r.dz);
      ASSERT_TRUE(CrossesOnce(HitAll(grid, org, dir), org, dir, height)) << "offset " << offset;
    }
    for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
      const auto hits = CpuTrace(Build(grid, mode).snapshot, rays);
      for (size_t i = 0; i < rays.size(); ++i)
        ASSERT_NE(hits[i].triangle, RG_INVALID_ID)
            << "offset " << offset << " ray " << i << " mode " << BvhModeName(mode);
    }
    // The same grid built near the origin and placed far away by its instance:
    // the ray goes to object space, where the edges are as exact as above.
    const MeshData local = Grid(n, step, {0, 0, 0}, [&](int i, int j) { return step * 0.25f * ((i * j) % 3); });
    const Built moved = Build(local, BvhMode::Sah, Mat4::Translate({offset, offset, offset}));
    const auto hits = CpuTrace(moved.snapshot, rays);
    for (size_t i = 0; i < rays.size(); ++i)
      ASSERT_NE(hits[i].triangle, RG_INVALID_ID) << "instanced, offset " << offset << " ray " << i;
  }
}

TEST(IntersectTriangle, AxisAlignedRaysThroughEdgesAndVertices) {
  // A quad in each axis plane, split along its diagonal; rays along that
  // plane's normal (both senses, other components +0 and -0) exactly through
  // the shared diagonal and its interior points.
  for (int axis = 0; axis < 3; ++axis) {
    auto place = [axis](float u, float v, float w) {
      Vec3 p;
      p[axis] = w;
      p[(axis + 1) % 3] = u;
      p[(axis + 2) % 3] = v;
      return p;
    };
    const MeshData quad = Quad(place(0, 0, 0.5f), place(1, 0, 0.5f), place(1, 1, 0.5f), place(0, 1, 0.5f));
    for (int k = 1; k < 64; ++k) {
      const float s = static_cast<float>(k) / 64.0f;
      for (float sense : {-1.0f, 1.0f})
        for (float zero : {0.0f, -0.0f}) {
          const Vec3 d = place(zero, zero, sense);
          const rg_float3 dir = F3(d);
          const rg_float3 org = F3(place(s, s, 0.5f)) - dir * 2.0f;
          ASSERT_TRUE(CrossesOnce(HitAll(quad, org, dir), org, dir, 2.0f)) << "axis " << axis;
        }
    }
  }
}

TEST(IntersectTriangle, InPlaneRaysNeverHit) {
  // Triangles in an axis plane and in planes that contain one axis; rays whose
  // origin and direction lie exactly in the plane (exact binary fractions).
  struct Case {
    MeshData tri;
    std::function<rg_float3(float, float)> point;  // exact point of the plane
  };
  std::vector<Case> cases;
  {
    Case c;
    c.tri.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    c.tri.Add(0, 1, 2);
    c.point = [](float a, float b) { return rg_make_float3(a, b, 0.0f); };
    cases.push_back(c);
  }
  {
    Case c;  // plane y = z
    c.tri.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 1}};
    c.tri.Add(0, 1, 2);
    c.point = [](float a, float b) { return rg_make_float3(a, b, b); };
    cases.push_back(c);
  }
  {
    Case c;  // plane x = 2 z, seen from a large offset
    c.tri.vertices = {{64, 0, 32}, {66, 0, 33}, {64, 2, 32}};
    c.tri.Add(0, 1, 2);
    c.point = [](float a, float b) { return rg_make_float3(64.0f + 2.0f * a, b, 32.0f + a); };
    cases.push_back(c);
  }
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> grid(-64, 192);
  for (const Case& c : cases)
    for (int k = 0; k < 20000; ++k) {
      auto q = [&] { return static_cast<float>(grid(rng)) / 128.0f; };
      const rg_float3 org = c.point(q(), q());
      const rg_float3 to = c.point(q(), q());
      const rg_float3 dir = to - org;  // exact: differences of nearby binary fractions
      if (dir.x == 0.0f && dir.y == 0.0f && dir.z == 0.0f) continue;
      const RgRayPre r = rg_ray_prepare(org, dir);
      float t = kNaN, u = kNaN, v = kNaN;
      const Vec3 a = c.tri.vertices[0], b = c.tri.vertices[1], cc = c.tri.vertices[2];
      ASSERT_FALSE(rg_intersect_triangle(&r, F3(a), F3(b), F3(cc), 0.0f, kInf, &t, &u, &v))
          << "in-plane ray " << Str(org) << " + t " << Str(dir) << " hit at t " << t << " u " << u << " v " << v;
      ASSERT_TRUE(std::isnan(t) && std::isnan(u) && std::isnan(v)) << "outputs written on a miss";
    }
  // And through rg_trace: a miss comes back as t = +inf with invalid ids, never NaN.
  MeshData floor = Quad({-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1});
  const Built built = Build(floor, BvhMode::Sah);
  const std::vector<RgRay> rays = {
      {-2, 0, 0, 0, 1, 0, 0, kInf}, {0, 0, 0, 0, 0.5f, 0, 0.25f, kInf}, {0.5f, 0, 0.5f, 0, -1, -0.0f, 0, kInf}};
  for (const RgHit& h : CpuTrace(built.snapshot, rays)) {
    EXPECT_EQ(h.triangle, RG_INVALID_ID);
    EXPECT_EQ(h.instance, RG_INVALID_ID);
    EXPECT_EQ(h.t, kInf);
  }
}

TEST(IntersectTriangle, GrazingRaysGiveFiniteAnswers) {
  // Rays meeting the plane z = 0 at ever smaller angles, down to subnormal
  // slopes: a reported hit has finite t, u, v inside the triangle; no NaN ever.
  const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> inside(0.05f, 0.45f);
  for (float slope : {1e-3f, 1e-8f, 1e-20f, 1e-30f, 1e-38f, 1e-40f, 1e-45f}) {
    for (int k = 0; k < 2000; ++k) {
      const rg_float3 dir = rg_make_float3(1.0f, inside(rng) - 0.25f, -slope);
      const rg_float3 target = rg_make_float3(inside(rng), inside(rng), 0.0f);
      const rg_float3 org = rg_make_float3(target.x - 2.0f, target.y - 2.0f * dir.y, 2.0f * slope);
      const RgRayPre r = rg_ray_prepare(org, dir);
      float t = kNaN, u = kNaN, v = kNaN;
      if (!rg_intersect_triangle(&r, F3(a), F3(b), F3(c), 0.0f, kInf, &t, &u, &v)) continue;
      ASSERT_TRUE(std::isfinite(t) && std::isfinite(u) && std::isfinite(v))
          << "slope " << slope << ": t " << t << " u " << u << " v " << v;
      EXPECT_GT(t, 0.0f);
      EXPECT_GE(u, 0.0f);
      EXPECT_GE(v, 0.0f);
      EXPECT_LE(u + v, 1.0f + 1e-6f);
    }
  }
}

// Rays through the segment a zero-area triangle spans (exact binary steps
// along it) and random rays passing near it; none may report a hit.
void ExpectNoHits(const std::vector<std::array<Vec3, 3>>& degenerate, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_int_distribution<int> along(0, 64);
  for (size_t k = 0; k < degenerate.size(); ++k) {
    const auto& d = degenerate[k];
    uint64_t hits = 0;
    std::string first;
    for (int i = 0; i < 5000; ++i) {
      const float s = static_cast<float>(along(rng)) / 64.0f;
      rg_float3 p = F3(d[0]) + (F3(d[2]) - F3(d[0])) * s;
      if (i % 2) p = p + rg_make_float3(unit(rng), unit(rng), unit(rng)) * 0.01f;
      const rg_float3 dir = rg_make_float3(unit(rng), unit(rng), unit(rng));
      const rg_float3 org = p - dir;
      const RgRayPre r = rg_ray_prepare(org, dir);
      float t = kNaN, u = kNaN, v = kNaN;
      if (!rg_intersect_triangle(&r, F3(d[0]), F3(d[1]), F3(d[2]), 0.0f, kInf, &t, &u, &v)) continue;
      if (hits++ == 0) {
        std::ostringstream m;
        m.precision(9);
        m << Str(org) << " + t " << Str(dir) << " at t " << t << " u " << u << " v " << v;
        first = m.str();
      }
    }
    EXPECT_EQ(hits, 0u) << "zero-area triangle " << Str(F3(d[0])) << " " << Str(F3(d[1])) << " " << Str(F3(d[2]))
                        << " hit by " << hits << " of 5000 rays, first " << first;
  }
}

TEST(IntersectTriangle, TrianglesWithRepeatedVerticesNeverHit) {
  // Two equal vertices make two edge functions exact negatives of each other
  // and the third exactly zero, so det is exactly 0 whatever the rounding.
  ExpectNoHits({{{{0, 0, 0}, {0, 0, 0}, {1, 1, 0}}},
                {{{0, 0, 0}, {1, 1, 0}, {1, 1, 0}}},
                {{{1, 1, 0}, {0, 0, 0}, {1, 1, 0}}},
                {{{0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}}},
                {{{1e5f, -3e4f, 7.25f}, {1e5f, -3e4f, 7.25f}, {1e5f + 8, -3e4f, 7.25f}}}},
               5);
}

TEST(IntersectTriangle, DegenerateTrianglesNeverReachTraversal) {
  // Zero area is the builder's contract, not the triangle test's: exactly
  // collinear vertices translated to a ray origin round off their line, so the
  // sheared edge functions can sum to a tiny non-zero determinant. The builder
  // finds them with a double cross product and leaves them out, so rg_trace
  // never reports them, in either mode.
  MeshData m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 2, 0}, {0.5f, 0.5f, 0}, {0.25f, 0.25f, 0}};
  m.Add(0, 4, 3);  // collinear along x = y, id 0
  m.Add(0, 1, 2);  // the only real triangle, id 1
  m.Add(5, 5, 4);  // repeated vertex, id 2
  std::vector<RgRay> rays;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  for (int i = 0; i <= 64; ++i) {
    const float s = static_cast<float>(i) / 32.0f;
    rays.push_back(RgRay{s, s, 1.0f, 0.0f, 0.0f, 0.0f, -1.0f, kInf});
    rays.push_back(RgRay{s - 0.25f, s + 0.125f, 1.0f, 0.0f, 0.25f, -0.125f, -1.0f, kInf});
    for (int j = 0; j < 20; ++j) {
      const rg_float3 dir = rg_make_float3(unit(rng), unit(rng), unit(rng));
      const rg_float3 org = rg_make_float3(s, s, 0.0f) - dir;
      rays.push_back(RgRay{org.x, org.y, org.z, 0.0f, dir.x, dir.y, dir.z, kInf});
    }
  }
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    const Built built = Build(m, mode);
    EXPECT_EQ(built.snapshot.stats.skippedDegenerate, 2u);
    for (const RgHit& h : CpuTrace(built.snapshot, rays))
      EXPECT_TRUE(h.triangle == RG_INVALID_ID || h.triangle == 1u) << "degenerate id " << h.triangle;
  }
}

TEST(IntersectTriangle, RangeIsOpenAtBothEnds) {
  // t must lie in (tmin, tmax): a hit at exactly t = 1 counts only when both bounds exclude 1.
  const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  const rg_float3 org = rg_make_float3(0.25f, 0.25f, 1.0f), dir = rg_make_float3(0.0f, 0.0f, -1.0f);
  const RgRayPre r = rg_ray_prepare(org, dir);
  float t, u, v;
  EXPECT_TRUE(rg_intersect_triangle(&r, F3(a), F3(b), F3(c), 0.0f, kInf, &t, &u, &v));
  EXPECT_EQ(t, 1.0f);
  EXPECT_EQ(u, 0.25f);
  EXPECT_EQ(v, 0.25f);
  EXPECT_FALSE(rg_intersect_triangle(&r, F3(a), F3(b), F3(c), 0.0f, 1.0f, &t, &u, &v));
  EXPECT_TRUE(rg_intersect_triangle(&r, F3(a), F3(b), F3(c), 0.0f, std::nextafter(1.0f, 2.0f), &t, &u, &v));
  EXPECT_FALSE(rg_intersect_triangle(&r, F3(a), F3(b), F3(c), 1.0f, kInf, &t, &u, &v));
  EXPECT_TRUE(rg_intersect_triangle(&r, F3(a), F3(b), F3(c), std::nextafter(1.0f, 0.0f), kInf, &t, &u, &v));
}

TEST(IntersectTriangle, BarycentricsLocateTheHitPoint) {
  // On random, reasonably shaped triangles (slivers make barycentrics
  // ill-conditioned): org + t dir matches (1 - u - v) a + u b + v c.
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  int hits = 0;
  for (int k = 0; k < 20000; ++k) {
    const rg_float3 a = rg_make_float3(unit(rng), unit(rng), unit(rng));
    const rg_float3 b = rg_make_float3(unit(rng), unit(rng), unit(rng));
    const rg_float3 c = rg_make_float3(unit(rng), unit(rng), unit(rng));
    const rg_float3 e1 = b - a, e2 = c - a;
    const float area = 0.5f * rg_length(rg_cross(e1, e2));
    if (area < 0.1f * std::fmax(rg_dot(e1, e1), rg_dot(e2, e2))) continue;
    const rg_float3 org = rg_make_float3(unit(rng), unit(rng), unit(rng)) * 3.0f;
    const float bu = 0.5f * (unit(rng) + 1.0f), bv = 0.5f * (unit(rng) + 1.0f) * (1.0f - bu);
    const rg_float3 dir = a + (b - a) * bu + (c - a) * bv - org;
    const RgRayPre r = rg_ray_prepare(org, dir);
    float t, u, v;
    if (!rg_intersect_triangle(&r, a, b, c, 0.0f, kInf, &t, &u, &v)) continue;
    ++hits;
    const rg_float3 p = org + dir * t;
    const rg_float3 q = a * (1.0f - u - v) + b * u + c * v;
    ASSERT_NEAR(p.x, q.x, 1e-4f);
    ASSERT_NEAR(p.y, q.y, 1e-4f);
    ASSERT_NEAR(p.z, q.z, 1e-4f);
    ASSERT_GE(u, 0.0f);
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(u + v, 1.0f + 1e-6f);
  }
  EXPECT_GT(hits, 5000);
}

TEST(Traverse, TiesAtASharedEdgeGoToTheLowestTriangleId) {
  // Vertical rays exactly on the diagonal of a flat quad: both triangles meet
  // the ray at exactly t = 1, and rg_trace must name the lower id in both modes.
  const MeshData quad = Quad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
  std::vector<RgRay> rays;
  for (int k = 1; k < 64; ++k) {
    const float s = static_cast<float>(k) / 64.0f;
    rays.push_back(RgRay{s, s, 1.0f, 0.0f, 0.0f, 0.0f, -1.0f, kInf});
  }
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    const Built built = Build(quad, mode);
    for (size_t i = 0; i < rays.size(); ++i) {
      const rg_float3 org = rg_make_float3(rays[i].ox, rays[i].oy, rays[i].oz);
      const rg_float3 dir = rg_make_float3(rays[i].dx, rays[i].dy, rays[i].dz);
      ASSERT_EQ(HitAll(quad, org, dir).size(), 2u);
      const RgHit h = CpuTrace(built.snapshot, std::span(&rays[i], 1))[0];
      EXPECT_EQ(h.triangle, 0u) << BvhModeName(mode) << " ray " << i;
      EXPECT_EQ(h.t, 1.0f);
    }
  }
}

TEST(Traverse, RaysAlongASeamBetweenObjectsDoNotEscape) {
  // A floor (y = 0) and a wall (x = 0) as two objects that share the edge
  // x = y = 0, like the walls of a room. Rays running down the wall's plane
  // (x = 0 exactly, x component +0 or -0) hit the floor exactly on its edge:
  // the triangle test accepts that, so the traversal must find it too; the
  // wall itself is in-plane and never hit.
  Scene scene;
  AddToScene(scene, Quad({0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}), Mat4::Identity(), "floor");
  AddToScene(scene, Quad({0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}), Mat4::Identity(), "wall");
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    SnapshotBuilder builder;
    const SceneSnapshot snap = builder.Build(scene, mode);
    for (float zero : {0.0f, -0.0f})
      for (int k = 1; k < 16; ++k) {
        const float z = static_cast<float>(k) / 16.0f;
        const RgRay ray{0.0f, 0.5f, z, 0.0f, zero, -1.0f, -0.0f, kInf};
        const rg_float3 org = rg_make_float3(ray.ox, ray.oy, ray.oz), dir = rg_make_float3(ray.dx, ray.dy, ray.dz);
        MeshData floor = Quad({0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0});
        ASSERT_TRUE(CrossesOnce(HitAll(floor, org, dir), org, dir, 0.5f));
        const RgHit h = CpuTrace(snap, std::span(&ray, 1))[0];
        EXPECT_EQ(h.instance, 0u) << BvhModeName(mode) << ": ray " << Str(org) << " + t " << Str(dir)
                                  << " escaped through the seam";
        EXPECT_EQ(h.t, 0.5f);
      }
  }
}

TEST(Traverse, CoincidentTrianglesResolveToTheLowestIdInBothModes) {
  // Every triangle of a tilted, bumpy grid twice (the second copy listed in
  // reverse): each hit is an exact tie between two triangles with the same
  // vertices, hence the same t. Both modes must report the lower id, whatever
  // order the walk finds them in, and agree with each other.
  const MeshData grid = BumpyGrid(24, 1.0f / 24.0f, {0, 0, 0}, 0.05f);
  MeshData doubled = grid;
  for (size_t i = grid.triangles.size(); i-- > 0;) doubled.triangles.push_back(grid.triangles[i]);
  const auto n = static_cast<uint32_t>(grid.triangles.size());
  const Mat4 tilt = [] {
    Mat4 m;  // a shear, so that no box is flat and no ray is axis-aligned in object space
    m(2, 0) = 0.3f;
    m(2, 1) = -0.2f;
    m(0, 2) = 0.1f;
    return m;
  }();
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> inside(0.02f, 0.98f), slope(-0.4f, 0.4f);
  std::vector<RgRay> rays;
  for (int k = 0; k < 20000; ++k) {
    const Vec3 target = tilt.TransformPoint({inside(rng), inside(rng), 0.0f});
    const Vec3 dir{slope(rng), slope(rng), -1.0f};
    const Vec3 org = target - dir * 2.0f;
    rays.push_back(RgRay{org.x, org.y, org.z, 0.0f, dir.x, dir.y, dir.z, kInf});
  }
  const Built sah = Build(doubled, BvhMode::Sah, tilt);
  const Built paper = Build(doubled, BvhMode::Paper, tilt);
  const auto hs = CpuTrace(sah.snapshot, rays);
  const auto hp = CpuTrace(paper.snapshot, rays);
  uint64_t notLowest[2] = {0, 0}, differ = 0, missed = 0;
  std::string first;
  for (size_t i = 0; i < rays.size(); ++i) {
    missed += hs[i].triangle == RG_INVALID_ID || hp[i].triangle == RG_INVALID_ID;
    notLowest[0] += hs[i].triangle != RG_INVALID_ID && hs[i].triangle >= n;
    notLowest[1] += hp[i].triangle != RG_INVALID_ID && hp[i].triangle >= n;
    if (hs[i].triangle != hp[i].triangle || !(hs[i].t == hp[i].t)) {
      if (differ++ == 0) {
        std::ostringstream m;
        m.precision(9);
        m << "ray " << i << ": sah tri " << hs[i].triangle << " t " << hs[i].t << ", paper tri " << hp[i].triangle
          << " t " << hp[i].t;
        first = m.str();
      }
    }
  }
  EXPECT_EQ(missed, 0u);
  EXPECT_EQ(notLowest[0], 0u) << "sah reported the higher id of a coincident pair";
  EXPECT_EQ(notLowest[1], 0u) << "paper reported the higher id of a coincident pair";
  EXPECT_EQ(differ, 0u) << "modes disagree on " << differ << " of " << rays.size() << " rays; first " << first;
}

TEST(Traverse, CoincidentTrianglesInTwoObjectsResolveToTheLowestId) {
  // One flat triangle loaded twice as two meshes (ids 0 and 1), placed by two
  // instances, the higher id first. Every ray hits both at exactly the same
  // t; the header promises ties go to the lower triangle id "so the answer
  // does not depend on the order in which a mode happens to visit them".
  // When the walk meets id 1 first, the box of id 0 is then tested against
  // tmax = that t, and the slab test's unenlarged near distance can exceed it
  // by a few ulp (see IntersectBox.AcceptsABoxWhoseTriangleIsHitJustBeforeTmax).
  Scene scene;
  const Vec3 v[3] = {{0.1f, 0.2f, 0.3f}, {1.3f, 0.1f, 0.3f}, {0.4f, 1.1f, 0.3f}};
  const uint32_t first = scene.AddVertices(v);
  Triangle t;
  t.v[0] = first, t.v[1] = first + 1, t.v[2] = first + 2;
  const uint32_t low = scene.AddMesh("low", std::span(&t, 1));
  const uint32_t high = scene.AddMesh("high", std::span(&t, 1));
  scene.AddInstance(high, Mat4::Identity(), "high");
  scene.AddInstance(low, Mat4::Identity(), "low");
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f), slope(-0.5f, 0.5f);
  std::vector<RgRay> rays;
  for (int k = 0; k < 4000; ++k) {
    const float a = unit(rng), b = unit(rng) * (1.0f - a);
    const Vec3 p = v[0] + (v[1] - v[0]) * a + (v[2] - v[0]) * b;
    const Vec3 d{slope(rng), slope(rng), -1.0f};
    const Vec3 o = p - d * 1.7f;
    rays.push_back(RgRay{o.x, o.y, o.z, 0.0f, d.x, d.y, d.z, kInf});
  }
  SnapshotBuilder builder;
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    const auto hits = CpuTrace(builder.Build(scene, mode), rays);
    uint64_t missed = 0, higher = 0;
    for (const RgHit& h : hits) {
      missed += h.triangle == RG_INVALID_ID;
      higher += h.triangle == 1u;
    }
    EXPECT_EQ(missed, 0u) << BvhModeName(mode);
    EXPECT_EQ(higher, 0u) << BvhModeName(mode) << ": " << higher << " of " << rays.size()
                          << " exact ties went to the higher triangle id";
  }
}

}  // namespace
}  // namespace rg::test
