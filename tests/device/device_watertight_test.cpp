// SPDX-License-Identifier: LGPL-3.0-or-later
// Closed meshes traced from points inside them: every ray must hit. Rays go in
// random directions and straight at every vertex and edge midpoint, where a
// leaky triangle test would let them out. Checked on the device, in both BVH
// modes, and on the CPU run of the same headers.
#include <gtest/gtest.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/cpu_reference.h"
#include "support/embree_reference.h"
#include "support/shared_renderer.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

Vec3 RandomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  for (;;) {
    const Vec3 v{g(rng), g(rng), g(rng)};
    if (Length(v) > 1e-3f) return Normalize(v);
  }
}

// Surface crossings along a ray, counted with Embree by stepping past each hit.
int Crossings(const EmbreeReference& embree, Vec3 org, Vec3 dir) {
  int count = 0;
  float tmin = 0.0f;
  for (int guard = 0; guard < 10000; ++guard) {
    const RgRay ray{org.x, org.y, org.z, tmin, dir.x, dir.y, dir.z, kInf};
    const RgHit h = embree.Intersect(std::span(&ray, 1))[0];
    if (h.triangle == RG_INVALID_ID) return count;
    ++count;
    tmin = h.t * (1.0f + 1e-5f) + 1e-7f;
  }
  return -1;
}

// Points strictly inside: odd crossing counts along five random directions.
// Candidates are the bounds centre and points just below random triangles
// (on either side; parity keeps the inner one), which makes rays leave at
// grazing angles close to the surface.
std::vector<Vec3> InsidePoints(const Scene& scene, const EmbreeReference& embree, size_t wanted, uint32_t seed) {
  std::mt19937 rng(seed);
  const Bounds b = scene.WorldBounds();
  const float diag = Length(b.Extent());
  const auto& v = scene.Vertices();
  const auto& tris = scene.Triangles();
  std::uniform_int_distribution<size_t> pick(0, tris.size() - 1);
  auto inside = [&](Vec3 p) {
    for (int k = 0; k < 5; ++k) {
      const int n = Crossings(embree, p, RandomUnit(rng));
      if (n < 0 || n % 2 == 0) return false;
    }
    return true;
  };
  std::vector<Vec3> points;
  if (inside(b.Centre())) points.push_back(b.Centre());
  for (int attempt = 0; attempt < 400 && points.size() < wanted; ++attempt) {
    const Triangle& t = tris[pick(rng)];
    const Vec3 a = v[t.v[0]], bb = v[t.v[1]], c = v[t.v[2]];
    const Vec3 centroid = (a + bb + c) * (1.0f / 3.0f);
    const Vec3 n = Normalize(Cross(bb - a, c - a));
    const float depth = (attempt % 2 ? 0.002f : 0.02f) * diag;
    for (float side : {-1.0f, 1.0f}) {
      const Vec3 p = centroid + n * (side * depth);
      if (inside(p)) {
        points.push_back(p);
        break;
      }
    }
  }
  return points;
}

// Rays from each point: random directions, and straight at every vertex and
// every edge midpoint of the mesh (directions unnormalised: t = 1 at the target).
std::vector<RgRay> RaysFrom(const std::vector<Vec3>& points, const MeshData& mesh, int randomPerPoint, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<RgRay> rays;
  const auto edges = mesh.Edges();
  for (const Vec3& p : points) {
    auto add = [&](Vec3 d) { rays.push_back(RgRay{p.x, p.y, p.z, 0.0f, d.x, d.y, d.z, kInf}); };
    for (int k = 0; k < randomPerPoint; ++k) add(RandomUnit(rng));
    for (const Vec3& v : mesh.vertices) add(v - p);
    for (const auto& [a, b] : edges) add((mesh.vertices[a] + mesh.vertices[b]) * 0.5f - p);
  }
  return rays;
}

MeshData FromScene(const Scene& scene) {
  MeshData m;
  m.vertices = scene.Vertices();
  m.triangles = scene.Triangles();
  return m;
}

struct Escapes {
  uint64_t count = 0;
  std::string first;
};

Escapes CountEscapes(const std::vector<RgRay>& rays, const std::vector<RgHit>& hits, size_t stride = 1) {
  Escapes e;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits[i].triangle != RG_INVALID_ID) continue;
    if (e.count++ == 0) {
      const RgRay& r = rays[i * stride];
      std::ostringstream s;
      s.precision(9);
      s << "ray " << i * stride << " from (" << r.ox << ", " << r.oy << ", " << r.oz << ") along (" << r.dx << ", "
        << r.dy << ", " << r.dz << ")";
      e.first = s.str();
    }
  }
  return e;
}

// Traces `rays` from inside `scene` on the device (SAH, and paper on every
// paperStride-th ray), on the CPU (SAH) and with Embree; nothing may escape.
void ExpectNoEscapes(const char* name, const Scene& scene, const std::vector<RgRay>& rays, size_t paperStride) {
  Renderer* renderer = SharedRenderer();
  ASSERT_NE(renderer, nullptr);
  SnapshotBuilder builder;
  const SceneSnapshot sah = builder.Build(scene, BvhMode::Sah);
  const SceneSnapshot paper = builder.Build(scene, BvhMode::Paper);
  const SceneSnapshot ordered = builder.Build(scene, BvhMode::Ordered);
  const SceneSnapshot wide = builder.Build(scene, BvhMode::Wide);
  const SceneSnapshot spatialSah = builder.Build(scene, BvhMode::Sah, true);
  const SceneSnapshot spatialWide = builder.Build(scene, BvhMode::Wide, true);
  std::vector<RgRay> paperRays;
  for (size_t i = 0; i < rays.size(); i += paperStride) paperRays.push_back(rays[i]);
  const EmbreeReference embree(scene);

  const Escapes device = CountEscapes(rays, renderer->Trace(sah, rays));
  const Escapes devicePaper = CountEscapes(rays, renderer->Trace(paper, paperRays), paperStride);
  const Escapes deviceAny = CountEscapes(rays, renderer->Trace(sah, rays, true));
  const Escapes cpu = CountEscapes(rays, CpuTrace(sah, rays));
  const Escapes deviceOrdered = CountEscapes(rays, renderer->Trace(ordered, rays));
  const Escapes deviceWide = CountEscapes(rays, renderer->Trace(wide, rays));
  const Escapes deviceSpatialSah = CountEscapes(rays, renderer->Trace(spatialSah, rays));
  const Escapes deviceSpatialWide = CountEscapes(rays, renderer->Trace(spatialWide, rays));
  const Escapes cpuSpatialWide = CountEscapes(rays, CpuTrace(spatialWide, rays));
  const Escapes reference = CountEscapes(rays, embree.Intersect(rays));
  // Embree's count is only printed: its robust Pluecker test is known to leak
  // rays aimed exactly at vertices (RenderKit/embree issues 174, 181 and 381),
  // which is exactly what these rays do.
  std::cout << "[ escapes  ] " << name << ": " << rays.size() << " rays; device sah " << device.count
            << ", device paper " << devicePaper.count << " (of " << paperRays.size() << "), device any-hit "
            << deviceAny.count << ", device ordered " << deviceOrdered.count
            << ", device wide " << deviceWide.count << ", cpu sah " << cpu.count << "; with spatial splits ("
            << spatialWide.stats.references << " references to " << spatialWide.stats.triangles
            << " triangles): device sah " << deviceSpatialSah.count << ", device wide " << deviceSpatialWide.count
            << ", cpu wide " << cpuSpatialWide.count << "; embree " << reference.count << "\n";
  EXPECT_EQ(device.count, 0u) << "device, sah: first " << device.first;
  EXPECT_EQ(devicePaper.count, 0u) << "device, paper: first " << devicePaper.first;
  EXPECT_EQ(deviceAny.count, 0u) << "device, any hit: first " << deviceAny.first;
  EXPECT_EQ(cpu.count, 0u) << "cpu, sah: first " << cpu.first;
  EXPECT_EQ(deviceOrdered.count, 0u) << "device, ordered: first " << deviceOrdered.first;
  EXPECT_EQ(deviceWide.count, 0u) << "device, wide: first " << deviceWide.first;
  EXPECT_EQ(deviceSpatialSah.count, 0u) << "device, sah, spatial splits: first " << deviceSpatialSah.first;
  EXPECT_EQ(deviceSpatialWide.count, 0u) << "device, wide, spatial splits: first " << deviceSpatialWide.first;
  EXPECT_EQ(cpuSpatialWide.count, 0u) << "cpu, wide, spatial splits: first " << cpuSpatialWide.first;
}

TEST(DeviceWatertight, NoRayEscapesTheIcosphere) {
  RG_REQUIRE_RENDERER(renderer);
  (void)renderer;
  // Subdivision 4: 5120 triangles, 2562 shared vertices; its faces come no
  // closer than 0.99935 to the centre. Points: the centre, off-centre, and
  // just inside the surface; then the same sphere far from the origin, placed
  // there by its instance transform.
  const MeshData sphere = Icosphere(4, 1.0f);
  const std::vector<Vec3> points = {
      {0, 0, 0}, {0.3f, -0.2f, 0.1f}, {0.0f, 0.0f, 0.97f}, {-0.6f, 0.7f, 0.3f}, {0.999f, 0.0f, 0.0f}};
  const std::vector<RgRay> rays = RaysFrom(points, sphere, 4000, 1);
  {
    Scene scene;
    AddToScene(scene, sphere);
    ExpectNoEscapes("icosphere", scene, rays, 4);
  }
  {
    const Vec3 far{1e4f, -2e4f, 5e3f};
    Scene scene;
    AddToScene(scene, sphere, Mat4::Translate(far));
    std::vector<RgRay> moved = rays;
    for (RgRay& r : moved) {
      r.ox += far.x;
      r.oy += far.y;
      r.oz += far.z;
    }
    ExpectNoEscapes("icosphere at (1e4, -2e4, 5e3)", scene, moved, 4);
  }
}

TEST(DeviceWatertight, NoRayEscapesARoomThatSpatialSplitsCut) {
  RG_REQUIRE_RENDERER(renderer);
  (void)renderer;
  // A closed sphere of 320 big triangles around 64 small spheres, one mesh:
  // the big triangles' boxes overlap the small spheres, so spatial splits cut
  // them, and the rays aim at their shared vertices and edge midpoints from
  // points between the small spheres.
  const MeshData room = Icosphere(2, 8.0f);
  MeshData all = room;
  for (float x : {-3.0f, -1.0f, 1.0f, 3.0f})
    for (float y : {-3.0f, -1.0f, 1.0f, 3.0f})
      for (float z : {-3.0f, -1.0f, 1.0f, 3.0f}) {
        const MeshData small = Icosphere(1, 0.3f, {x, y, z});
        const auto base = static_cast<uint32_t>(all.vertices.size());
        all.vertices.insert(all.vertices.end(), small.vertices.begin(), small.vertices.end());
        for (const Triangle& t : small.triangles) all.Add(base + t.v[0], base + t.v[1], base + t.v[2]);
      }
  Scene scene;
  AddToScene(scene, all);
  SnapshotBuilder builder;
  const SceneSnapshot spatial = builder.Build(scene, BvhMode::Wide, true);
  ASSERT_GT(spatial.stats.references, spatial.stats.triangles) << "no triangle was cut";
  const std::vector<Vec3> points = {{0, 0, 0}, {2, 2, 2}, {-2, 0, 2}, {0.5f, -2, 0}, {-6.5f, 1, 2}, {0, 7.2f, 0}};
  ExpectNoEscapes("room", scene, RaysFrom(points, room, 2000, 5), 8);
}

TEST(DeviceWatertight, NoRayEscapesTheFish) {
  RG_REQUIRE_RENDERER(renderer);
  (void)renderer;
  std::string path = BundledScene("fish_blub/fish.obj");
  if (!std::filesystem::exists(path)) path = SharedScene("fish_blub/fish.obj");
  ASSERT_FALSE(path.empty()) << "fish_blub/fish.obj is missing";
  Scene scene;
  LoadObj(path, scene);
  const EmbreeReference embree(scene);
  const std::vector<Vec3> points = InsidePoints(scene, embree, 5, 3);
  ASSERT_GE(points.size(), 3u) << "could not find points inside the fish";
  // Paper mode tests every triangle per ray: one ray in 64 keeps it to seconds.
  ExpectNoEscapes("fish", scene, RaysFrom(points, FromScene(scene), 5000, 2), 64);
}

}  // namespace
}  // namespace rg::test
