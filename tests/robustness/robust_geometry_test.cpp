// SPDX-License-Identifier: LGPL-3.0-or-later
// Counted failure rates on the rays that break textbook tracers: from inside
// closed meshes at vertices and edge midpoints, at every vertex and edge of a
// fine plane, grazing and in-plane secondary rays, axis-aligned rays on box
// planes. Ours must not fail once; the naive tracer's count (naive_tracer.h)
// is asserted above zero so each test is shown to aim where methods break.
#include <gtest/gtest.h>
#include <rendergirl/scene.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <random>
#include <vector>

#include "naive_tracer.h"
#include "robust_util.h"
#include "shared/rg_intersect.h"
#include "support/embree_reference.h"
#include "support/kernel_values.h"
#include "support/test_meshes.h"

namespace rg::test {
namespace {

MeshData Moved(MeshData m, Vec3 offset) {
  for (Vec3& v : m.vertices) v = v + offset;
  return m;
}

// From points inside an icosphere straight at each vertex and edge midpoint
// (the sphere's own vertex data moved, so both tracers see the same floats).
TEST(RobustWatertight, ClosedMeshFromInsideAtVerticesAndEdges) {
  for (const Vec3 offset : {Vec3{0, 0, 0}, Vec3{1e3f, -2e3f, 5e2f}, Vec3{-3e4f, 1e4f, 2e4f}}) {
    const MeshData sphere = Moved(Icosphere(3, 1.0f), offset);
    Scene scene;
    AddToScene(scene, sphere);
    const NaiveTracer naive(scene);
    std::vector<RgRay> rays;
    const auto edges = sphere.Edges();
    for (const Vec3 inner : {Vec3{0, 0, 0}, Vec3{0.31f, -0.22f, 0.1f}, Vec3{-0.5f, 0.6f, 0.3f}}) {
      const Vec3 p = inner + offset;
      for (const Vec3& v : sphere.vertices) rays.push_back(RayTo(p, v));
      for (const auto& [a, b] : edges) rays.push_back(RayTo(p, (sphere.vertices[a] + sphere.vertices[b]) * 0.5f));
    }
    const std::vector<RgHit> ours = OurHits(scene, rays);
    uint64_t oursLeaks = 0, naiveLeaks = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      oursLeaks += ours[i].triangle == RG_INVALID_ID;
      const RgRay& r = rays[i];
      naiveLeaks += naive.Closest({r.ox, r.oy, r.oz}, {r.dx, r.dy, r.dz}, 0.0f).triangle == UINT32_MAX;
    }
    PrintCounts("icosphere leaks at offset " + Str(F3(offset)), rays.size(), oursLeaks, naiveLeaks);
    EXPECT_EQ(oursLeaks, 0u);
    EXPECT_GT(naiveLeaks, 0u) << "these rays should break a Moeller-Trumbore test";
  }
}

// A 40 x 40 plane (3,200 triangles) hit at every vertex and edge midpoint
// from above, along oblique directions. Exactly one crossing: a hit, and
// nothing more past it once the ray continues from the hit point. Ours
// continues from the robustly offset point; the naive tracer from t + epsilon.
TEST(RobustWatertight, FinePlaneOneHitPerRayAtEveryVertexAndEdge) {
  uint64_t naiveTotal = 0;
  for (const Vec3 offset : {Vec3{0, 0, 0}, Vec3{1e4f, 1e4f, 1e3f}, Vec3{2e5f, -1e5f, 5e4f}}) {
    const MeshData plane = Moved(Grid(40, 1.0f / 40.0f, {0, 0, 0}, [](int i, int j) { return 0.01f * (i - j); }),
                                 offset);
    Scene scene;
    AddToScene(scene, plane);
    const NaiveTracer naive(scene);
    // Interior vertices and edges only: a ray exactly at the rim of an open
    // mesh may rightly pass either side of it.
    constexpr int kSide = 41;
    std::map<std::pair<uint32_t, uint32_t>, int> uses;
    for (const Triangle& t : plane.triangles)
      for (int k = 0; k < 3; ++k) uses[{std::min(t.v[k], t.v[(k + 1) % 3]), std::max(t.v[k], t.v[(k + 1) % 3])}]++;
    std::vector<Vec3> targets;
    for (uint32_t i = 0; i < plane.vertices.size(); ++i) {
      const int x = static_cast<int>(i) % kSide, y = static_cast<int>(i) / kSide;
      if (x > 0 && y > 0 && x < kSide - 1 && y < kSide - 1) targets.push_back(plane.vertices[i]);
    }
    for (const auto& [edge, count] : uses)
      if (count == 2) targets.push_back((plane.vertices[edge.first] + plane.vertices[edge.second]) * 0.5f);
    std::vector<RgRay> rays;
    const Vec3 eye = offset + Vec3{0.3f, -0.7f, 2.0f};
    for (const Vec3& t : targets) rays.push_back(RayTo(eye, t));
    const std::vector<RgHit> first = OurHits(scene, rays);

    uint64_t oursWrong = 0, naiveWrong = 0;
    std::vector<RgRay> onward;
    for (size_t i = 0; i < rays.size(); ++i) {
      const RgRay& r = rays[i];
      const Vec3 d{r.dx, r.dy, r.dz};
      if (first[i].triangle == RG_INVALID_ID) {
        onward.push_back(r);  // keeps indices aligned; not counted twice
      } else {
        const Vec3 p = HitPoint(scene, first[i]);
        Vec3 n = TriangleNormal(scene, first[i].triangle);
        if (Dot(n, d) > 0.0f) n = n * -1.0f;
        const rg_float3 o = rg_offset_ray(F3(p), F3(n * -1.0f));
        onward.push_back(RgRay{o.x, o.y, o.z, 0.0f, d.x, d.y, d.z, INFINITY});
      }
      const NaiveHit h = naive.Closest({r.ox, r.oy, r.oz}, d, 0.0f);
      if (h.triangle == UINT32_MAX) {
        ++naiveWrong;
        continue;
      }
      naiveWrong += naive.Closest({r.ox, r.oy, r.oz}, d, h.t + kNaiveTEpsilon).triangle != UINT32_MAX;
    }
    const std::vector<RgHit> second = OurHits(scene, onward);
    uint64_t oursMissed = 0, oursTwice = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      oursMissed += first[i].triangle == RG_INVALID_ID;
      oursWrong += first[i].triangle == RG_INVALID_ID;
      const bool twice = first[i].triangle != RG_INVALID_ID && second[i].triangle != RG_INVALID_ID;
      oursTwice += twice;
      oursWrong += twice;
    }
    std::cout << "[ counted  ] ours: " << oursMissed << " missed, " << oursTwice << " crossed twice\n";
    PrintCounts("plane rays without exactly one crossing at offset " + Str(F3(offset)), rays.size(), oursWrong,
                naiveWrong);
    EXPECT_EQ(oursWrong, 0u);
    naiveTotal += naiveWrong;
  }
  EXPECT_GT(naiveTotal, 0u) << "these rays should break a Moeller-Trumbore test";
}

// Secondary rays leaving a tilted plane from its hit points: grazing (0.001
// to 3 degrees above the surface) and in the plane itself. Nothing may be hit
// and nothing may be NaN. Ours starts at the offset point with tmin 0, the
// naive tracer at the hit point with tmin = epsilon.
TEST(RobustPrecision, GrazingAndInPlaneRaysNeverHitTheirOwnSurface) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (const float far : {0.0f, 1e3f, 1e5f}) {
    const Vec3 offset{far, -far, 0.5f * far};
    const MeshData plane = Moved(Grid(32, 1.0f / 32.0f, {0, 0, 0}, [](int i, int j) { return 0.3f * i / 32.0f + 0.1f * j / 32.0f; }),
                                 offset);
    Scene scene;
    AddToScene(scene, plane);
    const NaiveTracer naive(scene);
    std::vector<RgRay> primary;
    for (int k = 0; k < 2000; ++k)
      primary.push_back(RayTo(offset + Vec3{0.5f, 0.5f, 3.0f}, offset + Vec3{0.05f + 0.9f * unit(rng), 0.05f + 0.9f * unit(rng), 0.0f}));
    const std::vector<RgHit> hits = OurHits(scene, primary);
    std::vector<RgRay> oursRays;
    std::vector<std::pair<Vec3, Vec3>> naiveRays;
    for (size_t i = 0; i < hits.size(); ++i) {
      ASSERT_NE(hits[i].triangle, RG_INVALID_ID);
      const Vec3 p = HitPoint(scene, hits[i]);
      const Vec3 n = TriangleNormal(scene, hits[i].triangle) * (TriangleNormal(scene, hits[i].triangle).z < 0 ? -1.0f : 1.0f);
      const Vec3 tangent = Normalize(Cross(n, Vec3{1, 0, 0}));
      const float angle = i % 4 == 0 ? 0.0f : 1.7e-5f * std::pow(3000.0f, unit(rng));  // radians, 0.001 to 3 degrees
      const Vec3 d = tangent * std::cos(angle) + n * std::sin(angle);
      const rg_float3 o = rg_offset_ray(F3(p), F3(n));
      oursRays.push_back(RgRay{o.x, o.y, o.z, 0.0f, d.x, d.y, d.z, INFINITY});
      naiveRays.push_back({p, d});
    }
    const std::vector<RgHit> ours = OurHits(scene, oursRays);
    uint64_t oursBad = 0, naiveBad = 0;
    for (size_t i = 0; i < ours.size(); ++i) {
      oursBad += ours[i].triangle != RG_INVALID_ID || std::isnan(ours[i].t) || std::isnan(ours[i].u);
      const NaiveHit h = naive.Closest(naiveRays[i].first, naiveRays[i].second);
      naiveBad += h.triangle != UINT32_MAX || std::isnan(h.t);
    }
    PrintCounts("grazing/in-plane self hits at " + std::to_string(far), ours.size(), oursBad, naiveBad);
    EXPECT_EQ(oursBad, 0u);
    if (far >= 1e3f) {
      EXPECT_GT(naiveBad, 0u) << "a fixed epsilon fails far from the origin";
    }
  }
}

// Closest hit by testing every triangle with our triangle test (identity
// instances): what the BVH walk must return, whatever its boxes do.
RgHit BruteForce(const Scene& scene, const RgRay& r) {
  const RgRayPre pre = rg_ray_prepare(rg_make_float3(r.ox, r.oy, r.oz), rg_make_float3(r.dx, r.dy, r.dz));
  RgHit best{r.tmax, 0, 0, RG_INVALID_ID, RG_INVALID_ID, RG_INVALID_ID, 0, 0};
  const auto& v = scene.Vertices();
  for (uint32_t i = 0; i < scene.Triangles().size(); ++i) {
    const Triangle& t = scene.Triangles()[i];
    float tt, u, w;
    if (rg_intersect_triangle(&pre, F3(v[t.v[0]]), F3(v[t.v[1]]), F3(v[t.v[2]]), r.tmin, best.t, &tt, &u, &w)) {
      best.t = tt;
      best.triangle = i;
    }
  }
  if (best.triangle == RG_INVALID_ID) best.t = INFINITY;
  return best;
}

// Unit cubes on an integer lattice; rays along each axis whose origins lie on
// the cubes' face planes (the slab test computes 0 * inf there). The BVH walk
// must find what testing every triangle finds; the naive slab test is asked
// whether it keeps the box of that triangle's cube (a BVH walking with it
// would lose the hit). Embree's answers are printed: on these rays, which run
// inside a face and meet the next face at its edge, edge conventions differ.
TEST(RobustPrecision, AxisAlignedRaysWithOriginsOnBoxPlanes) {
  Scene scene;
  std::vector<Bounds> boxes;
  MeshData cube;
  for (int k = 0; k < 8; ++k) cube.vertices.push_back({float(k & 1), float((k >> 1) & 1), float((k >> 2) & 1)});
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& f : faces) {
    cube.Add(f[0], f[1], f[2]);
    cube.Add(f[0], f[2], f[3]);
  }
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y) {
      const Vec3 at{2.0f * x, 2.0f * y, 0.0f};
      AddToScene(scene, Moved(cube, at));
      boxes.push_back(Bounds{at, at + Vec3{1, 1, 1}});
    }
  std::vector<RgRay> rays;
  const float planes[] = {0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f};
  const float inner[] = {0.25f, 0.5f, 2.5f, 4.75f};
  for (float a : planes)
    for (float b : inner) {
      rays.push_back({a, b, -1.0f, 0.0f, 0.0f, 0.0f, 1.0f, INFINITY});    // along +z, x on a face plane
      rays.push_back({b, a, 3.0f, 0.0f, 0.0f, 0.0f, -1.0f, INFINITY});    // along -z, y on a face plane
      rays.push_back({-1.0f, a, 0.5f, 0.0f, 1.0f, 0.0f, 0.0f, INFINITY});  // along +x, y on a face plane
      rays.push_back({b, -1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, INFINITY});  // along +y, z on the bottom plane
      rays.push_back({a, 7.0f, 1.0f, 0.0f, 0.0f, -1.0f, 0.0f, INFINITY});  // along -y, x and z on planes
    }
  const std::vector<RgHit> ours = OurHits(scene, rays);
  uint64_t oursWrong = 0, naiveLost = 0, truthHits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RgHit truth = BruteForce(scene, rays[i]);
    oursWrong += (ours[i].triangle == RG_INVALID_ID) != (truth.triangle == RG_INVALID_ID) || ours[i].t != truth.t;
    if (truth.triangle == RG_INVALID_ID) continue;
    ++truthHits;
    const RgRay& r = rays[i];
    naiveLost += !NaiveIntersectBox({r.ox, r.oy, r.oz}, {r.dx, r.dy, r.dz}, boxes[truth.triangle / 12], r.tmin, r.tmax);
  }
  const EmbreeReference embree(scene);
  PrintCounts("axis-aligned rays on box planes, hits lost", rays.size(), oursWrong, naiveLost);
  std::cout << "[ counted  ] against Embree: " << CompareHits(ours, embree.Intersect(rays)).Summary() << "\n";
  EXPECT_GT(truthHits, rays.size() / 3);
  EXPECT_EQ(oursWrong, 0u);
  EXPECT_GT(naiveLost, 0u);
}

}  // namespace
}  // namespace rg::test
