// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include "bvh/bvh_builder.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <vector>

namespace rg {
namespace {

// A grid of `n` x `n` quads in the z = 0 plane of object space, two triangles each.
uint32_t AddGridMesh(Scene& scene, const std::string& name, int n, uint32_t material = 0, bool withNormals = false) {
  std::vector<Vec3> vertices;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) vertices.push_back({float(x), float(y), 0.0f});
  const uint32_t base = scene.AddVertices(vertices);
  int32_t normal = -1;
  if (withNormals) {
    const std::vector<Vec3> up = {{0, 0, 1}};
    normal = static_cast<int32_t>(scene.AddNormals(up));
  }
  std::vector<Triangle> triangles;
  auto at = [&](int x, int y) { return base + static_cast<uint32_t>(y * (n + 1) + x); };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      Triangle a, b;
      a.v[0] = at(x, y), a.v[1] = at(x + 1, y), a.v[2] = at(x + 1, y + 1);
      b.v[0] = at(x, y), b.v[1] = at(x + 1, y + 1), b.v[2] = at(x, y + 1);
      for (Triangle* t : {&a, &b}) {
        t->material = material;
        for (int32_t& k : t->n) k = normal;
      }
      triangles.push_back(a);
      triangles.push_back(b);
    }
  return scene.AddMesh(name, triangles);
}

bool BoxContains(const RgBvhNode& n, const Bounds& b) {
  return n.lo_x <= b.lo.x && n.lo_y <= b.lo.y && n.lo_z <= b.lo.z && n.hi_x >= b.hi.x && n.hi_y >= b.hi.y &&
         n.hi_z >= b.hi.z;
}

TEST(BvhSnapshot, InstancesShareOneBottomLevel) {
  Scene scene;
  const uint32_t mesh = AddGridMesh(scene, "grid", 8);
  scene.AddInstance(mesh, Mat4::Identity(), "a");
  scene.AddInstance(mesh, Mat4::Translate({20, 0, 0}), "b");
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);

  ASSERT_EQ(snap.meshes.size(), 1u);
  EXPECT_EQ(snap.triangles.size(), 128u);
  EXPECT_EQ(snap.meshes[0].tri_offset, 0u);
  EXPECT_EQ(snap.meshes[0].tri_count, 128u);
  EXPECT_EQ(snap.meshes[0].node_offset, 0u);
  EXPECT_EQ(snap.meshes[0].node_count, snap.bottomNodes.size());
  EXPECT_EQ(snap.stats.meshesRebuilt, 1u);
  EXPECT_EQ(snap.stats.triangles, 128u);

  ASSERT_EQ(snap.instances.size(), 2u);
  EXPECT_EQ(snap.instances[0].mesh, 0u);
  EXPECT_EQ(snap.instances[1].mesh, 0u);
  EXPECT_EQ(snap.instances[0].flags, RG_INSTANCE_IDENTITY);
  EXPECT_EQ(snap.instances[1].flags, 0u);
  const float expectedW2o[12] = {1, 0, 0, -20, 0, 1, 0, 0, 0, 0, 1, 0};
  const float expectedO2w[12] = {1, 0, 0, 20, 0, 1, 0, 0, 0, 0, 1, 0};
  for (int k = 0; k < 12; ++k) {
    EXPECT_FLOAT_EQ(snap.instances[1].w2o[k], expectedW2o[k]) << k;
    EXPECT_FLOAT_EQ(snap.instances[1].o2w[k], expectedO2w[k]) << k;
  }

  // Top level: two leaves over the instances' world boxes.
  ASSERT_EQ(snap.topNodes.size(), 3u);
  EXPECT_EQ(snap.stats.topNodes, 3u);
  EXPECT_EQ(snap.topNodes[0].payload, RG_INNER_NODE);
  EXPECT_EQ(snap.topNodes[0].escape, 3);
  Bounds a, b;
  a.lo = {0, 0, 0}, a.hi = {8, 8, 0};
  b.lo = {20, 0, 0}, b.hi = {28, 8, 0};
  EXPECT_TRUE(BoxContains(snap.topNodes[0], a));
  EXPECT_TRUE(BoxContains(snap.topNodes[0], b));
  for (int i = 1; i < 3; ++i) {
    const RgBvhNode& leaf = snap.topNodes[static_cast<size_t>(i)];
    ASSERT_TRUE(leaf.payload == 0 || leaf.payload == 1);
    const Bounds& expected = leaf.payload == 0 ? a : b;
    EXPECT_TRUE(BoxContains(leaf, expected));
    EXPECT_NEAR(leaf.lo_x, expected.lo.x, 1e-4f);
    EXPECT_NEAR(leaf.hi_x, expected.hi.x, 1e-4f);
    EXPECT_NEAR(leaf.hi_y, expected.hi.y, 1e-4f);
  }
  EXPECT_GT(snap.stats.topSahCost, 0.0);
  EXPECT_GT(snap.stats.bottomSahCost, 0.0);
  EXPECT_GE(snap.stats.buildMs, 0.0);
}

TEST(BvhSnapshot, CacheIsReusedUntilTheMeshChanges) {
  Scene scene;
  const uint32_t first = AddGridMesh(scene, "first", 4);
  const uint32_t second = AddGridMesh(scene, "second", 4);
  scene.AddInstance(first, Mat4::Identity());
  scene.AddInstance(second, Mat4::Translate({0, 10, 0}));
  SnapshotBuilder builder;
  EXPECT_EQ(builder.Build(scene, BvhMode::Sah).stats.meshesRebuilt, 2u);
  const SceneSnapshot again = builder.Build(scene, BvhMode::Sah);
  EXPECT_EQ(again.stats.meshesRebuilt, 0u);
  EXPECT_EQ(again.triangles.size(), 64u);
  // Another mode has its own levels.
  EXPECT_EQ(builder.Build(scene, BvhMode::Paper).stats.meshesRebuilt, 2u);
  EXPECT_EQ(builder.Build(scene, BvhMode::Paper).stats.meshesRebuilt, 0u);

  // Lift one vertex of the second mesh (its vertices follow the first's 25).
  const std::vector<Vec3> lifted = {{4, 4, 3}};
  scene.SetVertices(25 + 24, lifted);
  const SceneSnapshot changed = builder.Build(scene, BvhMode::Sah);
  EXPECT_EQ(changed.stats.meshesRebuilt, 1u);
  EXPECT_NEAR(changed.topNodes[0].hi_z, 3.0f, 1e-4f);
  EXPECT_GE(changed.topNodes[0].hi_z, 3.0f);
  EXPECT_EQ(builder.Build(scene, BvhMode::Sah).stats.meshesRebuilt, 0u);

  builder.ClearCache();
  EXPECT_EQ(builder.Build(scene, BvhMode::Sah).stats.meshesRebuilt, 2u);

  // A cleared scene is new content even where mesh indices repeat.
  scene.Clear();
  const uint32_t again0 = AddGridMesh(scene, "new", 2);
  scene.AddInstance(again0, Mat4::Identity());
  const SceneSnapshot fresh = builder.Build(scene, BvhMode::Sah);
  EXPECT_EQ(fresh.stats.meshesRebuilt, 1u);
  EXPECT_EQ(fresh.triangles.size(), 8u);
}

TEST(BvhSnapshot, TriangleIdsAreGlobalLoadOrder) {
  Scene scene;
  const uint32_t red = scene.AddMaterial(Material{});
  const uint32_t first = AddGridMesh(scene, "first", 3, 0);
  const uint32_t second = AddGridMesh(scene, "second", 5, red, true);
  scene.AddInstance(second, Mat4::Identity());
  scene.AddInstance(first, Mat4::Translate({0, 0, 5}));
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    SnapshotBuilder builder;
    const SceneSnapshot snap = builder.Build(scene, mode);
    ASSERT_EQ(snap.meshes.size(), 2u);
    ASSERT_EQ(snap.faces.size(), scene.Triangles().size());
    std::vector<int> seen(scene.Triangles().size(), 0);
    for (uint32_t m = 0; m < 2; ++m) {
      const Mesh& mesh = scene.Meshes()[m];
      const RgMesh& rgMesh = snap.meshes[m];
      EXPECT_EQ(rgMesh.tri_count, mesh.triangleCount);
      for (uint32_t k = rgMesh.tri_offset; k < rgMesh.tri_offset + rgMesh.tri_count; ++k) {
        const RgTriangle& t = snap.triangles[k];
        ASSERT_GE(t.id, mesh.firstTriangle);
        ASSERT_LT(t.id, mesh.firstTriangle + mesh.triangleCount);
        ++seen[t.id];
        const Triangle& src = scene.Triangles()[t.id];
        EXPECT_TRUE((Vec3{t.ax, t.ay, t.az} == scene.Vertices()[src.v[0]]));
        EXPECT_TRUE((Vec3{t.cx, t.cy, t.cz} == scene.Vertices()[src.v[2]]));
        EXPECT_EQ(snap.faces[t.id].material, src.material);
        EXPECT_EQ(snap.faces[t.id].n0, src.n[0]);
      }
      if (mode == BvhMode::Paper) {
        EXPECT_EQ(rgMesh.node_count, 0u);
        // Paper mode keeps load order inside a mesh.
        for (uint32_t k = 0; k < rgMesh.tri_count; ++k)
          EXPECT_EQ(snap.triangles[rgMesh.tri_offset + k].id, mesh.firstTriangle + k);
      }
    }
    for (int s : seen) EXPECT_EQ(s, 1);
    EXPECT_EQ(snap.faces[0].material, 0u);
    EXPECT_EQ(snap.faces[0].n0, -1);
    EXPECT_EQ(snap.faces.back().material, red);
    EXPECT_EQ(snap.faces.back().n0, 0);
    ASSERT_EQ(snap.normals.size(), 4u);
    EXPECT_EQ(snap.normals[2], 1.0f);
    EXPECT_EQ(snap.normals[3], 0.0f);
    EXPECT_EQ(snap.materials.size(), scene.Materials().size());
    if (mode == BvhMode::Paper) {
      EXPECT_TRUE(snap.bottomNodes.empty());
      EXPECT_EQ(snap.stats.leaves, 2u);
    }
  }
}

TEST(BvhSnapshot, SkippedTrianglesAreCountedOncePerMeshAndStayOutOfBoxes) {
  Scene scene;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Vec3> vertices = {{0, 0, 0},          {1, 0, 0},          {0, 1, 0},  {1000, 1000, 1000},
                                      {2000, 2000, 2000}, {3000, 3000, 3000}, {nan, 0, 0}};
  const uint32_t base = scene.AddVertices(vertices);
  std::vector<Triangle> triangles(3);
  triangles[0].v[0] = base, triangles[0].v[1] = base + 1, triangles[0].v[2] = base + 2;
  triangles[1].v[0] = base + 3, triangles[1].v[1] = base + 4, triangles[1].v[2] = base + 5;  // collinear, far away
  triangles[2].v[0] = base, triangles[2].v[1] = base + 6, triangles[2].v[2] = base + 2;      // NaN vertex
  const uint32_t mesh = scene.AddMesh("bad", triangles);
  scene.AddInstance(mesh, Mat4::Identity());
  scene.AddInstance(mesh, Mat4::Translate({5, 0, 0}));
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    SnapshotBuilder builder;
    const SceneSnapshot snap = builder.Build(scene, mode);
    EXPECT_EQ(snap.stats.skippedDegenerate, 1u);
    EXPECT_EQ(snap.stats.skippedNonFinite, 1u);
    EXPECT_EQ(snap.stats.triangles, 1u);
    ASSERT_FALSE(snap.topNodes.empty());
    // The identity instance's box is exact; the translated one's is padded by rounding bounds only.
    EXPECT_EQ(snap.topNodes[0].lo_x, 0.0f);
    EXPECT_NEAR(snap.topNodes[0].hi_x, 6.0f, 1e-4f);
    EXPECT_NEAR(snap.topNodes[0].hi_y, 1.0f, 1e-4f);
    EXPECT_NEAR(snap.topNodes[0].hi_z, 0.0f, 1e-4f);
  }
}

TEST(BvhSnapshot, TransformedInstanceBoxesContainTheirGeometry) {
  Scene scene;
  const uint32_t mesh = AddGridMesh(scene, "grid", 10);
  // Rotations about z by odd angles, scaled and moved far out, so that the
  // corners' rounding matters.
  std::vector<Mat4> transforms;
  for (int k = 0; k < 12; ++k) {
    const float angle = 0.37f + 0.51f * static_cast<float>(k);
    Mat4 r;
    r(0, 0) = std::cos(angle), r(0, 1) = -std::sin(angle);
    r(1, 0) = std::sin(angle), r(1, 1) = std::cos(angle);
    transforms.push_back(Mat4::Translate({1000.0f * k + 0.3f, -777.7f, 12345.6f}) * r *
                         Mat4::Scale({1.3f, 0.7f, 2.1f}));
    scene.AddInstance(mesh, transforms.back());
  }
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  int leaves = 0;
  for (const RgBvhNode& n : snap.topNodes) {
    if (n.payload == RG_INNER_NODE) continue;
    ++leaves;
    const Mat4& m = transforms[static_cast<size_t>(n.payload)];
    for (const Vec3& v : scene.Vertices()) {
      double w[3];
      for (int r = 0; r < 3; ++r)
        w[r] = double(m(r, 0)) * v.x + double(m(r, 1)) * v.y + double(m(r, 2)) * v.z + double(m(r, 3));
      EXPECT_LE(n.lo_x, w[0]);
      EXPECT_LE(n.lo_y, w[1]);
      EXPECT_LE(n.lo_z, w[2]);
      EXPECT_GE(n.hi_x, w[0]);
      EXPECT_GE(n.hi_y, w[1]);
      EXPECT_GE(n.hi_z, w[2]);
    }
  }
  EXPECT_EQ(leaves, 12);
}

TEST(BvhSnapshot, InstancesOfEmptyMeshesAreLeftOutOfTheTopLevel) {
  Scene scene;
  const std::vector<Vec3> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  const uint32_t base = scene.AddVertices(line);
  std::vector<Triangle> triangles(1);
  triangles[0].v[0] = base, triangles[0].v[1] = base + 1, triangles[0].v[2] = base + 2;
  const uint32_t empty = scene.AddMesh("line", triangles);
  const uint32_t grid = AddGridMesh(scene, "grid", 2);
  scene.AddInstance(empty, Mat4::Identity());
  scene.AddInstance(grid, Mat4::Identity());
  scene.AddInstance(empty, Mat4::Translate({9, 9, 9}));
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper}) {
    SnapshotBuilder builder;
    const SceneSnapshot snap = builder.Build(scene, mode);
    EXPECT_EQ(snap.instances.size(), 3u);
    ASSERT_EQ(snap.topNodes.size(), 1u);
    EXPECT_EQ(snap.topNodes[0].payload, 1);
    EXPECT_EQ(snap.meshes[0].tri_count, 0u);
    EXPECT_EQ(snap.meshes[0].node_count, 0u);
  }
}

TEST(BvhSnapshot, ByteCountsMatchTheArrays) {
  Scene scene;
  const uint32_t mesh = AddGridMesh(scene, "grid", 6, 0, true);
  scene.AddInstance(mesh, Mat4::Identity());
  scene.AddInstance(mesh, Mat4::Scale({2, 2, 2}));
  Light light;
  scene.AddLight(light);
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  EXPECT_EQ(snap.lights.size(), 1u);
  EXPECT_EQ(snap.SceneBytes(), snap.triangles.size() * sizeof(RgTriangle) + snap.faces.size() * sizeof(RgFace) +
                                   snap.normals.size() * sizeof(float) + snap.materials.size() * sizeof(RgMaterial) +
                                   snap.lights.size() * sizeof(RgLight) + snap.instances.size() * sizeof(RgInstance) +
                                   snap.meshes.size() * sizeof(RgMesh));
  EXPECT_EQ(snap.BvhBytes(), (snap.topNodes.size() + snap.bottomNodes.size()) * sizeof(RgBvhNode));
  EXPECT_EQ(snap.stats.bottomNodes, snap.bottomNodes.size());
  EXPECT_TRUE(snap.bounds.hi == (Vec3{12, 12, 0}));
  EXPECT_TRUE(snap.world == scene.WorldColor());
}

TEST(BvhSnapshot, EmptySceneGivesEmptyArrays) {
  Scene scene;
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  EXPECT_TRUE(snap.topNodes.empty());
  EXPECT_TRUE(snap.bottomNodes.empty());
  EXPECT_TRUE(snap.triangles.empty());
  EXPECT_TRUE(snap.normals.empty());
  EXPECT_EQ(snap.materials.size(), 1u);
  EXPECT_EQ(snap.stats.meshesRebuilt, 0u);
}

// Loads a scene file, or explains why the test cannot run.
bool LoadScene(const std::string& path, Scene& scene) {
  if (path.empty() || !std::filesystem::exists(path)) return false;
  const LogLevel level = GetLogLevel();
  SetLogLevel(LogLevel::Error);  // the scenes' missing textures are not this test's business
  LoadObj(path, scene);
  SetLogLevel(level);
  return true;
}

TEST(BvhSnapshot, BundledBunnyInBothModes) {
  Scene scene;
  if (!LoadScene(test::BundledScene("stanford_bunny/stanford-bunny.obj"), scene)) GTEST_SKIP() << "bunny not bundled";
  SnapshotBuilder builder;
  const SceneSnapshot sah = builder.Build(scene, BvhMode::Sah);
  const SceneSnapshot paper = builder.Build(scene, BvhMode::Paper);
  ASSERT_EQ(sah.triangles.size(), paper.triangles.size());
  EXPECT_EQ(sah.triangles.size() + sah.stats.skippedDegenerate + sah.stats.skippedNonFinite, scene.Triangles().size());
  EXPECT_EQ(sah.stats.skippedDegenerate, paper.stats.skippedDegenerate);
  // The same triangles, one per id, in both modes; the SAH mode reorders them.
  std::vector<int> seenSah(scene.Triangles().size(), 0), seenPaper(scene.Triangles().size(), 0);
  for (const RgTriangle& t : sah.triangles) ++seenSah[t.id];
  for (const RgTriangle& t : paper.triangles) ++seenPaper[t.id];
  EXPECT_EQ(seenSah, seenPaper);
  for (int s : seenSah) EXPECT_LE(s, 1);
  EXPECT_GT(sah.stats.bottomNodes, 0u);
  EXPECT_LT(sah.stats.bottomSahCost, 64.0);
  EXPECT_EQ(paper.stats.bottomNodes, 0u);
  // The top boxes enclose the scene's finite geometry.
  EXPECT_LE(sah.topNodes[0].lo_x, sah.bounds.lo.x);
  EXPECT_GE(sah.topNodes[0].hi_y, sah.bounds.hi.y);
}

TEST(BvhSnapshot, SponzaBuildTimeIsReported) {
  // Informational only: timings on a shared machine are never asserted.
  Scene scene;
  try {
    if (!LoadScene(test::SharedScene("crytek_sponza/sponza.obj"), scene)) GTEST_SKIP() << "sponza.obj not found";
  } catch (const Error& e) {
    GTEST_SKIP() << "sponza.obj did not load: " << e.what();
  }
  SnapshotBuilder builder;
  const SceneSnapshot sah = builder.Build(scene, BvhMode::Sah);
  const SceneSnapshot cached = builder.Build(scene, BvhMode::Sah);
  const SceneSnapshot paper = builder.Build(scene, BvhMode::Paper);
  std::printf(
      "[ info ] Sponza snapshot: %zu meshes, %llu triangles; sah %.1f ms (%llu bottom nodes, depth %u, "
      "bottom SAH %.2f), cached %.1f ms, paper %.1f ms\n",
      scene.Meshes().size(), static_cast<unsigned long long>(sah.stats.triangles), sah.stats.buildMs,
      static_cast<unsigned long long>(sah.stats.bottomNodes), sah.stats.maxDepth, sah.stats.bottomSahCost,
      cached.stats.buildMs, paper.stats.buildMs);
  EXPECT_EQ(cached.stats.meshesRebuilt, 0u);
  EXPECT_EQ(sah.stats.triangles, paper.stats.triangles);
}

}  // namespace
}  // namespace rg
