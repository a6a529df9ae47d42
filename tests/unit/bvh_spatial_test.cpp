// SPDX-License-Identifier: LGPL-3.0-or-later
// Bottom levels built with spatial splits (BlasSplit::SahSpatial): a valid
// escape-index tree whose every triangle point lies in the box of a leaf that
// references the triangle, within the reference budget, cheaper by SAH where
// big triangles overlap, and deterministic.
#include "bvh/bvh_builder.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

#include <rendergirl/obj_loader.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace rg::bvh {
namespace {

using test::MeshData;

struct Box {
  float lo[3], hi[3];
  bool Contains(const Box& b) const {
    for (int a = 0; a < 3; ++a)
      if (b.lo[a] < lo[a] || b.hi[a] > hi[a]) return false;
    return true;
  }
  // Closed box: a point on a face is inside.
  bool Contains(const double* p) const {
    for (int a = 0; a < 3; ++a)
      if (p[a] < lo[a] || p[a] > hi[a]) return false;
    return true;
  }
};

Box NodeBox(const RgBvhNode& n) {
  return Box{{n.lo_x, n.lo_y, n.lo_z}, {n.hi_x, n.hi_y, n.hi_z}};
}

Box TriangleBox(const RgTriangle& t) {
  return Box{{std::min({t.ax, t.bx, t.cx}), std::min({t.ay, t.by, t.cy}), std::min({t.az, t.bz, t.cz})},
             {std::max({t.ax, t.bx, t.cx}), std::max({t.ay, t.by, t.cy}), std::max({t.az, t.bz, t.cz})}};
}

// Checks the pre-order layout and that each inner box is exactly the union of
// its children's; returns the node's escape.
int CheckSubtree(std::span<const RgBvhNode> nodes, int i, uint32_t depth, uint32_t& maxDepth) {
  const RgBvhNode& n = nodes[static_cast<size_t>(i)];
  EXPECT_GT(n.escape, i);
  if (n.payload != RG_INNER_NODE) {
    EXPECT_EQ(n.escape, i + 1);
    maxDepth = std::max(maxDepth, depth);
    return n.escape;
  }
  const int left = i + 1;
  if (left >= static_cast<int>(nodes.size())) {
    ADD_FAILURE() << "inner node " << i << " at the end";
    return static_cast<int>(nodes.size());
  }
  const int right = CheckSubtree(nodes, left, depth + 1, maxDepth);
  if (right >= static_cast<int>(nodes.size())) {
    ADD_FAILURE() << "inner node " << i << " has no right child";
    return static_cast<int>(nodes.size());
  }
  const int end = CheckSubtree(nodes, right, depth + 1, maxDepth);
  EXPECT_EQ(n.escape, end);
  const Box l = NodeBox(nodes[static_cast<size_t>(left)]), r = NodeBox(nodes[static_cast<size_t>(right)]);
  const Box box = NodeBox(n);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(box.lo[a], std::min(l.lo[a], r.lo[a])) << "inner node " << i;
    EXPECT_EQ(box.hi[a], std::max(l.hi[a], r.hi[a])) << "inner node " << i;
  }
  return end;
}

// Points of a triangle: vertices, edge midpoints, the centroid and random
// barycentric points, in double.
std::vector<std::array<double, 3>> SamplePoints(const RgTriangle& t, std::mt19937& rng, int random) {
  const double a[3] = {t.ax, t.ay, t.az}, b[3] = {t.bx, t.by, t.bz}, c[3] = {t.cx, t.cy, t.cz};
  std::vector<std::array<double, 3>> out;
  auto at = [&](double u, double v) {
    std::array<double, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]);
    out.push_back(p);
  };
  at(0, 0), at(1, 0), at(0, 1), at(0.5, 0), at(0, 0.5), at(0.5, 0.5), at(1.0 / 3, 1.0 / 3);
  std::uniform_real_distribution<double> d(0.0, 1.0);
  for (int k = 0; k < random; ++k) {
    double u = d(rng), v = d(rng);
    if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
    at(u, v);
  }
  return out;
}

// The invariants of a spatial-split level over `mesh` (ids from 0).
void CheckSpatialLevel(const BottomLevel& level, const MeshData& mesh, int randomPoints) {
  const size_t kept = mesh.triangles.size() - level.skippedDegenerate - level.skippedNonFinite - level.skippedOutOfRange;
  EXPECT_EQ(level.keptTriangles, kept);
  EXPECT_GE(level.triangles.size(), kept);
  EXPECT_LE(static_cast<double>(level.triangles.size()), static_cast<double>(kept) * (1.0 + kSpatialReferenceBudget));
  ASSERT_FALSE(level.nodes.empty());
  uint32_t maxDepth = 0;
  EXPECT_EQ(CheckSubtree(level.nodes, 0, 0, maxDepth), static_cast<int>(level.nodes.size()));
  EXPECT_EQ(maxDepth, level.maxDepth);
  EXPECT_LE(level.maxDepth, kMaxSahDepth + 27);
  EXPECT_DOUBLE_EQ(level.sahCost, SahCost(level.nodes, false));

  // Leaves: every slot in exactly one leaf, a triangle at most once per leaf,
  // the leaf's box within its triangles' boxes (a cut part's box is smaller).
  std::vector<int> slotUses(level.triangles.size(), 0);
  std::map<uint32_t, std::vector<Box>> leafBoxesOf;  // triangle id -> boxes of the leaves holding it
  uint64_t leaves = 0;
  for (const RgBvhNode& n : level.nodes) {
    if (n.payload == RG_INNER_NODE) continue;
    ++leaves;
    const uint32_t first = LeafFirst(n.payload), count = LeafCount(n.payload);
    EXPECT_GE(count, 1u);
    EXPECT_LE(count, static_cast<uint32_t>(RG_LEAF_MAX_TRIS));
    ASSERT_LE(first + count, level.triangles.size());
    const Box box = NodeBox(n);
    Box hull = TriangleBox(level.triangles[first]);
    std::vector<uint32_t> ids;
    for (uint32_t k = first; k < first + count; ++k) {
      ++slotUses[k];
      const Box t = TriangleBox(level.triangles[k]);
      for (int a = 0; a < 3; ++a) {
        hull.lo[a] = std::min(hull.lo[a], t.lo[a]);
        hull.hi[a] = std::max(hull.hi[a], t.hi[a]);
      }
      ids.push_back(level.triangles[k].id);
      leafBoxesOf[level.triangles[k].id].push_back(box);
    }
    std::sort(ids.begin(), ids.end());
    EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "a triangle twice in one leaf";
    EXPECT_TRUE(hull.Contains(box)) << "a leaf's box reaches beyond its triangles";
  }
  EXPECT_EQ(leaves, level.leaves);
  for (size_t k = 0; k < slotUses.size(); ++k) EXPECT_EQ(slotUses[k], 1) << "slot " << k;
  EXPECT_EQ(leafBoxesOf.size(), kept) << "a kept triangle is in no leaf";

  // Every point of every triangle lies in the box of some leaf that holds it:
  // what the walks need to find the same hits as without spatial splits.
  std::mt19937 rng(7);
  uint64_t uncovered = 0;
  std::map<uint32_t, bool> checked;
  for (const RgTriangle& t : level.triangles) {
    if (checked[t.id]) continue;
    checked[t.id] = true;
    const auto& boxes = leafBoxesOf[t.id];
    for (const auto& p : SamplePoints(t, rng, randomPoints)) {
      const bool inside =
          std::any_of(boxes.begin(), boxes.end(), [&](const Box& b) { return b.Contains(p.data()); });
      if (!inside && uncovered++ < 5)
        ADD_FAILURE() << "point (" << p[0] << ", " << p[1] << ", " << p[2] << ") of triangle " << t.id
                      << " is in none of its " << boxes.size() << " leaves' boxes";
    }
  }
  EXPECT_EQ(uncovered, 0u);
}

// Long thin triangles criss-crossing a square, over a small grid: object
// splits cannot separate them, spatial splits can.
MeshData Slivers(int count) {
  MeshData m = test::Grid(8, 1.0f, {0, 0, 0});
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(0.0f, 8.0f), h(-0.5f, 0.5f);
  for (int k = 0; k < count; ++k) {
    const auto first = static_cast<uint32_t>(m.vertices.size());
    const float y = d(rng), x = d(rng), z = h(rng);
    if (k % 2 == 0) {
      m.vertices.insert(m.vertices.end(), {Vec3{0, y, z}, Vec3{8, y + 0.05f, z}, Vec3{8, y, z + 0.05f}});
    } else {
      m.vertices.insert(m.vertices.end(), {Vec3{x, 0, z}, Vec3{x + 0.05f, 8, z}, Vec3{x, 8, z + 0.05f}});
    }
    m.Add(first, first + 1, first + 2);
  }
  return m;
}

// A room: a floor and four walls of two triangles each around a grid of small
// spheres. The big triangles' boxes overlap every sphere; only cutting them
// separates the two, as in an architectural scene.
MeshData SpheresInARoom() {
  MeshData m;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      const MeshData s = test::Icosphere(1, 0.4f, {-7.0f + 2.0f * i, 0.5f, -7.0f + 2.0f * j});
      const auto base = static_cast<uint32_t>(m.vertices.size());
      m.vertices.insert(m.vertices.end(), s.vertices.begin(), s.vertices.end());
      for (const Triangle& t : s.triangles) m.Add(base + t.v[0], base + t.v[1], base + t.v[2]);
    }
  auto quad = [&](Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
    const auto base = static_cast<uint32_t>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c, d});
    m.Add(base, base + 1, base + 2);
    m.Add(base, base + 2, base + 3);
  };
  quad({-8, 0, -8}, {8, 0, -8}, {8, 0, 8}, {-8, 0, 8});
  quad({-8, 0, -8}, {-8, 4, -8}, {8, 4, -8}, {8, 0, -8});
  quad({-8, 0, 8}, {8, 0, 8}, {8, 4, 8}, {-8, 4, 8});
  quad({-8, 0, -8}, {-8, 0, 8}, {-8, 4, 8}, {-8, 4, -8});
  quad({8, 0, -8}, {8, 4, -8}, {8, 4, 8}, {8, 0, 8});
  return m;
}

MeshData SphereOnFloor() {
  MeshData m = test::Icosphere(4, 1.0f, {0, 1, 0});
  const auto first = static_cast<uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), {Vec3{-50, 0, -50}, Vec3{50, 0, -50}, Vec3{50, 0, 50}, Vec3{-50, 0, 50}});
  m.Add(first, first + 1, first + 2);
  m.Add(first, first + 2, first + 3);
  return m;
}

// (A greedy split is cheaper than the object split were its children leaves;
// below them it need not be: the slivers and the room come out with a higher
// SAH cost than without spatial splits, 41.8 against 39.0 and 16.6 against
// 14.6, as the cut floor's parts follow the spheres down. Sponza's merged
// level, below, is 15% cheaper, and its rays 1.2 to 1.3 times as fast.)
TEST(BvhSpatial, CrossingSliversAreCovered) {
  const MeshData mesh = Slivers(400);
  const BottomLevel plain = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  const BottomLevel spatial = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  CheckSpatialLevel(spatial, mesh, 40);
  EXPECT_GT(spatial.triangles.size(), plain.triangles.size()) << "no triangle was cut";
}

TEST(BvhSpatial, RoomIsCovered) {
  const MeshData mesh = SpheresInARoom();
  const BottomLevel plain = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  const BottomLevel spatial = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  CheckSpatialLevel(spatial, mesh, 200);
  EXPECT_GT(spatial.triangles.size(), plain.triangles.size()) << "no wall was cut";
}

TEST(BvhSpatial, FloorUnderASphereIsCovered) {
  const MeshData mesh = SphereOnFloor();
  const BottomLevel spatial = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  CheckSpatialLevel(spatial, mesh, 200);
}

TEST(BvhSpatial, FarFromTheOriginIsCovered) {
  // Cuts computed at 1e6 from the origin, where a float step is 0.0625.
  MeshData mesh = Slivers(200);
  for (Vec3& v : mesh.vertices) v = v * 3.0f + Vec3{1e6f, -1e6f, 5e5f};
  const BottomLevel spatial = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  CheckSpatialLevel(spatial, mesh, 40);
}

TEST(BvhSpatial, DegenerateAndIdenticalTrianglesTerminate) {
  MeshData mesh = Slivers(50);
  // The same long triangle 40 times, and one with a repeated vertex.
  for (int k = 0; k < 40; ++k) {
    const auto first = static_cast<uint32_t>(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), {Vec3{0, 4, 0}, Vec3{8, 4.1f, 0}, Vec3{8, 4, 0.1f}});
    mesh.Add(first, first + 1, first + 2);
  }
  const auto first = static_cast<uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), {Vec3{1, 1, 1}, Vec3{1, 1, 1}, Vec3{2, 2, 2}});
  mesh.Add(first, first + 1, first + 2);
  const BottomLevel spatial = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  EXPECT_EQ(spatial.skippedDegenerate, 1u);
  CheckSpatialLevel(spatial, mesh, 20);
}

TEST(BvhSpatial, SmallMeshesAndEmptyInput) {
  const BottomLevel empty = BuildBottomLevel({}, {}, 0, BlasSplit::SahSpatial);
  EXPECT_TRUE(empty.nodes.empty());
  EXPECT_TRUE(empty.triangles.empty());
  MeshData one;
  one.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  one.Add(0, 1, 2);
  const BottomLevel single = BuildBottomLevel(one.vertices, one.triangles, 0, BlasSplit::SahSpatial);
  ASSERT_EQ(single.nodes.size(), 1u);
  CheckSpatialLevel(single, one, 10);
}

TEST(BvhSpatial, BuildsAreDeterministic) {
  const MeshData mesh = Slivers(300);
  const BottomLevel a = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  const BottomLevel b = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  EXPECT_EQ(std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(RgBvhNode)), 0);
  EXPECT_EQ(std::memcmp(a.triangles.data(), b.triangles.data(), a.triangles.size() * sizeof(RgTriangle)), 0);
}

TEST(BvhSpatial, SponzaAsOneLevelWithinBudgetAndCovered) {
  const std::string path = test::SharedScene("crytek_sponza/sponza.obj");
  if (path.empty() || !std::filesystem::exists(path)) GTEST_SKIP() << "sponza.obj not found";
  Scene scene;
  LoadObj(path, scene);
  MeshData mesh;
  mesh.vertices = scene.Vertices();
  mesh.triangles = scene.Triangles();
  const BottomLevel plain = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  const BottomLevel spatial = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::SahSpatial);
  CheckSpatialLevel(spatial, mesh, 2);
  EXPECT_LT(spatial.sahCost, 0.9 * plain.sahCost);
}

}  // namespace
}  // namespace rg::bvh
