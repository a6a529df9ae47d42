// SPDX-License-Identifier: LGPL-3.0-or-later
#include "bvh/bvh_builder.h"
#include "support/test_paths.h"

#include <rendergirl/error.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace rg::bvh {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

struct MeshData {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;

  void Add(Vec3 a, Vec3 b, Vec3 c) {
    const auto first = static_cast<uint32_t>(vertices.size());
    vertices.insert(vertices.end(), {a, b, c});
    Triangle t;
    t.v[0] = first;
    t.v[1] = first + 1;
    t.v[2] = first + 2;
    triangles.push_back(t);
  }
};

// A finely tessellated sphere standing on a floor made of two huge triangles:
// the case where median splits cut the floor's box into many overlapping ones.
MeshData SphereOnFloor(int stacks, int slices) {
  MeshData m;
  for (int i = 0; i <= stacks; ++i) {
    const double theta = std::numbers::pi * i / stacks;
    // Exact poles, so that their rows really collapse to one point.
    const double ring = (i == 0 || i == stacks) ? 0.0 : std::sin(theta);
    for (int j = 0; j < slices; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / slices;
      m.vertices.push_back({static_cast<float>(ring * std::cos(phi)), static_cast<float>(1.0 + std::cos(theta)),
                            static_cast<float>(ring * std::sin(phi))});
    }
  }
  auto at = [&](int i, int j) { return static_cast<uint32_t>(i * slices + (j % slices)); };
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      // The pole rows give one zero-area triangle per quad; those are real
      // degenerate input and the builder must drop them.
      Triangle a, b;
      a.v[0] = at(i, j), a.v[1] = at(i + 1, j), a.v[2] = at(i + 1, j + 1);
      b.v[0] = at(i, j), b.v[1] = at(i + 1, j + 1), b.v[2] = at(i, j + 1);
      m.triangles.push_back(a);
      m.triangles.push_back(b);
    }
  m.Add({-50, 0, -50}, {50, 0, -50}, {50, 0, 50});
  m.Add({-50, 0, -50}, {50, 0, 50}, {-50, 0, 50});
  return m;
}

// Reads the positions and faces of an OBJ (fan-triangulated), nothing else.
MeshData ReadObjGeometry(const std::string& path) {
  MeshData m;
  std::ifstream in(path);
  std::string line;
  std::vector<uint32_t> face;
  while (std::getline(in, line)) {
    if (line.size() < 2) continue;
    if (line[0] == 'v' && line[1] == ' ') {
      Vec3 p;
      std::sscanf(line.c_str() + 2, "%f %f %f", &p.x, &p.y, &p.z);
      m.vertices.push_back(p);
    } else if (line[0] == 'f' && line[1] == ' ') {
      face.clear();
      std::istringstream tokens(line.substr(2));
      std::string token;
      while (tokens >> token) {
        const long index = std::stol(token.substr(0, token.find('/')));
        face.push_back(static_cast<uint32_t>(index < 0 ? static_cast<long>(m.vertices.size()) + index : index - 1));
      }
      for (size_t k = 1; k + 1 < face.size(); ++k) {
        Triangle t;
        t.v[0] = face[0], t.v[1] = face[k], t.v[2] = face[k + 1];
        m.triangles.push_back(t);
      }
    }
  }
  return m;
}

std::string SceneFile(const std::string& relative) {
  const std::filesystem::path bundled = std::filesystem::path(test::BundledScene(relative));
  if (std::filesystem::exists(bundled)) return bundled.string();
  return test::SharedScene(relative);
}

struct Box {
  float lo[3] = {kInf, kInf, kInf};
  float hi[3] = {-kInf, -kInf, -kInf};
  void Extend(Vec3 p) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  void Extend(const Box& b) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], b.lo[a]);
      hi[a] = std::max(hi[a], b.hi[a]);
    }
  }
  bool operator==(const Box& b) const {
    for (int a = 0; a < 3; ++a)
      if (lo[a] != b.lo[a] || hi[a] != b.hi[a]) return false;
    return true;
  }
};

Box NodeBox(const RgBvhNode& n) {
  Box b;
  b.Extend(Vec3{n.lo_x, n.lo_y, n.lo_z});
  b.Extend(Vec3{n.hi_x, n.hi_y, n.hi_z});
  return b;
}

Box TriangleBox(const RgTriangle& t) {
  Box b;
  b.Extend(Vec3{t.ax, t.ay, t.az});
  b.Extend(Vec3{t.bx, t.by, t.bz});
  b.Extend(Vec3{t.cx, t.cy, t.cz});
  return b;
}

Box ToBox(const Bounds& bounds) {
  Box b;
  b.Extend(bounds.lo);
  b.Extend(bounds.hi);
  return b;
}

// Checks the pre-order layout recursively: an inner node is followed by its
// left child, whose escape is the right child, whose escape is the parent's
// escape; a leaf escapes to the next entry. Returns the node's escape.
// leafBox(node) gives the exact box of what a leaf holds.
template <typename LeafBox>
int CheckSubtree(std::span<const RgBvhNode> nodes, int i, uint32_t depth, uint32_t& maxDepth, LeafBox leafBox) {
  const RgBvhNode& n = nodes[static_cast<size_t>(i)];
  EXPECT_GT(n.escape, i);
  EXPECT_LE(n.escape, static_cast<int>(nodes.size()));
  if (n.payload != RG_INNER_NODE) {
    EXPECT_EQ(n.escape, i + 1) << "leaf " << i;
    EXPECT_TRUE(NodeBox(n) == leafBox(n)) << "leaf " << i << " box is not the tight box of its contents";
    maxDepth = std::max(maxDepth, depth);
    return n.escape;
  }
  const int left = i + 1;
  EXPECT_LT(left, static_cast<int>(nodes.size()));
  if (left >= static_cast<int>(nodes.size())) return static_cast<int>(nodes.size());
  const int right = CheckSubtree(nodes, left, depth + 1, maxDepth, leafBox);
  EXPECT_LT(right, static_cast<int>(nodes.size())) << "inner node " << i << " has no right child";
  if (right >= static_cast<int>(nodes.size())) return static_cast<int>(nodes.size());
  const int end = CheckSubtree(nodes, right, depth + 1, maxDepth, leafBox);
  EXPECT_EQ(n.escape, end) << "inner node " << i;
  Box children = NodeBox(nodes[static_cast<size_t>(left)]);
  children.Extend(NodeBox(nodes[static_cast<size_t>(right)]));
  EXPECT_TRUE(NodeBox(n) == children) << "inner node " << i << " box is not the union of its children";
  return end;
}

template <typename LeafBox>
void CheckTree(std::span<const RgBvhNode> nodes, uint32_t expectedMaxDepth, LeafBox leafBox) {
  ASSERT_FALSE(nodes.empty());
  uint32_t maxDepth = 0;
  EXPECT_EQ(CheckSubtree(nodes, 0, 0, maxDepth, leafBox), static_cast<int>(nodes.size()));
  EXPECT_EQ(maxDepth, expectedMaxDepth);

  // The stackless walk with every box hit visits each node once, in array order.
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(nodes.size()) && order.size() <= nodes.size();) {
    order.push_back(i);
    i = nodes[static_cast<size_t>(i)].payload == RG_INNER_NODE ? i + 1 : nodes[static_cast<size_t>(i)].escape;
  }
  ASSERT_EQ(order.size(), nodes.size());
  for (size_t k = 0; k < order.size(); ++k) EXPECT_EQ(order[k], static_cast<int>(k));
  // Missing the root ends the walk at once.
  EXPECT_EQ(nodes[0].escape, static_cast<int>(nodes.size()));
}

// Every usable triangle in exactly one leaf, exact vertices and ids, tight nested boxes.
void CheckBottomLevel(const BottomLevel& level, const MeshData& mesh, uint32_t firstId, uint32_t maxLeaf) {
  uint64_t leaves = 0;
  std::vector<int> seenSlot(level.triangles.size(), 0);
  for (const RgBvhNode& n : level.nodes) {
    if (n.payload == RG_INNER_NODE) continue;
    ++leaves;
    const uint32_t first = LeafFirst(n.payload), count = LeafCount(n.payload);
    EXPECT_GE(count, 1u);
    EXPECT_LE(count, maxLeaf);
    ASSERT_LE(first + count, level.triangles.size());
    for (uint32_t k = first; k < first + count; ++k) ++seenSlot[k];
  }
  EXPECT_EQ(leaves, level.leaves);
  for (size_t k = 0; k < seenSlot.size(); ++k) EXPECT_EQ(seenSlot[k], 1) << "triangle slot " << k;

  std::vector<int> seenId(mesh.triangles.size(), 0);
  for (const RgTriangle& t : level.triangles) {
    ASSERT_GE(t.id, firstId);
    const uint32_t local = t.id - firstId;
    ASSERT_LT(local, mesh.triangles.size());
    ++seenId[local];
    const Triangle& src = mesh.triangles[local];
    EXPECT_TRUE((Vec3{t.ax, t.ay, t.az} == mesh.vertices[src.v[0]]));
    EXPECT_TRUE((Vec3{t.bx, t.by, t.bz} == mesh.vertices[src.v[1]]));
    EXPECT_TRUE((Vec3{t.cx, t.cy, t.cz} == mesh.vertices[src.v[2]]));
    EXPECT_EQ(t.instance, 0u);
    EXPECT_EQ(t.pad0, 0u);
  }
  for (int s : seenId) EXPECT_LE(s, 1);
  EXPECT_EQ(level.triangles.size() + level.skippedDegenerate + level.skippedNonFinite, mesh.triangles.size());

  if (level.triangles.empty()) {
    EXPECT_TRUE(level.nodes.empty());
    return;
  }
  CheckTree(level.nodes, level.maxDepth, [&](const RgBvhNode& n) {
    Box b;
    for (uint32_t k = LeafFirst(n.payload); k < LeafFirst(n.payload) + LeafCount(n.payload); ++k)
      b.Extend(TriangleBox(level.triangles[k]));
    return b;
  });
  Box all;
  for (const RgTriangle& t : level.triangles) all.Extend(TriangleBox(t));
  EXPECT_TRUE(NodeBox(level.nodes[0]) == all);
  EXPECT_TRUE(ToBox(level.bounds) == all);
  EXPECT_DOUBLE_EQ(level.sahCost, SahCost(level.nodes, false));
}

// Every valid box in exactly one leaf (payload = its index), tight nested boxes.
void CheckTopLevel(const TopLevel& top, std::span<const Bounds> boxes) {
  std::vector<int> seen(boxes.size(), 0);
  uint64_t leaves = 0;
  for (const RgBvhNode& n : top.nodes) {
    if (n.payload == RG_INNER_NODE) continue;
    ++leaves;
    ASSERT_GE(n.payload, 0);
    ASSERT_LT(static_cast<size_t>(n.payload), boxes.size());
    ++seen[static_cast<size_t>(n.payload)];
  }
  EXPECT_EQ(leaves, top.leaves);
  for (size_t i = 0; i < boxes.size(); ++i) EXPECT_EQ(seen[i], boxes[i].Valid() ? 1 : 0) << "instance " << i;
  if (leaves == 0) {
    EXPECT_TRUE(top.nodes.empty());
    return;
  }
  CheckTree(top.nodes, top.maxDepth, [&](const RgBvhNode& n) { return ToBox(boxes[static_cast<size_t>(n.payload)]); });
  EXPECT_DOUBLE_EQ(top.sahCost, SahCost(top.nodes, true));
}

std::vector<Bounds> RandomBoxes(size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-100.0f, 100.0f), size(0.1f, 10.0f);
  std::vector<Bounds> boxes(count);
  for (Bounds& b : boxes) {
    b.lo = {pos(rng), pos(rng), pos(rng)};
    b.hi = b.lo + Vec3{size(rng), size(rng), size(rng)};
  }
  return boxes;
}

TEST(BvhBuilder, EveryTriangleInOneLeaf) {
  const MeshData mesh = SphereOnFloor(24, 32);
  const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0);
  EXPECT_EQ(level.skippedDegenerate, 32u * 2u);  // one per quad of each pole row
  EXPECT_EQ(level.skippedNonFinite, 0u);
  CheckBottomLevel(level, mesh, 0, kMaxLeafTriangles);
}

TEST(BvhBuilder, EveryTriangleInOneLeafOfTheBunny) {
  const std::string path = SceneFile("stanford_bunny/stanford-bunny.obj");
  if (path.empty()) GTEST_SKIP() << "stanford-bunny.obj not found";
  const MeshData mesh = ReadObjGeometry(path);
  ASSERT_EQ(mesh.triangles.size(), 69451u);
  const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 7);
  CheckBottomLevel(level, mesh, 7, kMaxLeafTriangles);
  EXPECT_GT(level.maxDepth, 15u);
}

TEST(BvhBuilder, MedianSplitTreeIsValid) {
  const MeshData mesh = SphereOnFloor(16, 24);
  const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 3, BlasSplit::Median);
  CheckBottomLevel(level, mesh, 3, kMaxLeafTriangles);
}

TEST(BvhBuilder, TriangleIdsStartAtFirstTriangleId) {
  MeshData mesh;
  for (int i = 0; i < 40; ++i) mesh.Add({float(i), 0, 0}, {float(i) + 1, 0, 0}, {float(i), 1, float(i % 3)});
  const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 1000);
  CheckBottomLevel(level, mesh, 1000, kMaxLeafTriangles);
  std::vector<uint32_t> ids;
  for (const RgTriangle& t : level.triangles) ids.push_back(t.id);
  std::sort(ids.begin(), ids.end());
  for (uint32_t i = 0; i < 40; ++i) EXPECT_EQ(ids[i], 1000 + i);
}

TEST(BvhBuilder, SahCostBelowMedianOnProceduralMesh) {
  const MeshData mesh = SphereOnFloor(48, 64);
  const BottomLevel sah = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  const BottomLevel median = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Median);
  EXPECT_LT(sah.sahCost, median.sahCost);
  std::printf("[ info ] sphere on floor (%zu triangles): SAH cost %.2f, median %.2f\n", sah.triangles.size(),
              sah.sahCost, median.sahCost);
}

TEST(BvhBuilder, SahCostBelowMedianOnTheBunny) {
  const std::string path = SceneFile("stanford_bunny/stanford-bunny.obj");
  if (path.empty()) GTEST_SKIP() << "stanford-bunny.obj not found";
  const MeshData mesh = ReadObjGeometry(path);
  const BottomLevel sah = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  const BottomLevel median = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Median);
  EXPECT_LT(sah.sahCost, median.sahCost);
  std::printf("[ info ] bunny: SAH cost %.2f, median %.2f\n", sah.sahCost, median.sahCost);
}

TEST(BvhBuilder, SkipsTrianglesBeyondTheCoordinateRangeInEveryMode) {
  // Past about 1e19 the triangle test's products overflow float and its answer
  // is undefined (a fuzzed triangle at z = 1.3e32 was hit in paper mode and
  // missed in sah): every mode leaves such triangles out, counted.
  MeshData mesh;
  mesh.Add({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  mesh.Add({0, 0, 1.3e32f}, {1, 0, 0}, {0, 1, 0});
  mesh.Add({-2e18f, 0, 0}, {1, 0, 0}, {0, 1, 0});
  mesh.Add({kMaxCoordinate, 0, 0}, {1, 0, 0}, {0, 1, 0});  // at the limit: kept
  for (BlasSplit split : {BlasSplit::Sah, BlasSplit::Median}) {
    const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, split);
    EXPECT_EQ(level.skippedOutOfRange, 2u);
    EXPECT_EQ(level.skippedNonFinite, 0u);
    EXPECT_EQ(level.triangles.size(), 2u);
    EXPECT_EQ(level.bounds.hi.x, kMaxCoordinate);
  }
  const BottomLevel gathered = GatherTriangles(mesh.vertices, mesh.triangles, 0);
  EXPECT_EQ(gathered.skippedOutOfRange, 2u);
  EXPECT_EQ(gathered.triangles.size(), 2u);
}

TEST(BvhBuilder, SkipsDegenerateAndNonFiniteTriangles) {
  MeshData mesh;
  mesh.Add({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  mesh.Add({kNaN, 0, 0}, {1, 1, 1}, {0, 1, 1});                          // NaN vertex
  mesh.Add({1, 1, 0}, {2, 1, 0}, {1, 2, kInf});                          // infinite vertex
  mesh.Add({1e6f, 1e6f, 1e6f}, {2e6f, 2e6f, 2e6f}, {3e6f, 3e6f, 3e6f});  // far away and collinear
  mesh.Add({-1e6f, 5, 5}, {-1e6f, 5, 5}, {-2e6f, 7, 7});                 // two identical vertices
  mesh.Add({0, 0, 1}, {1, 0, 1}, {0, 1, 2});
  mesh.Add({-1e-4f, 0, 0}, {1e-4f, 0, 0}, {0, 1e-30f, 0});  // tiny but not zero area: kept

  for (BlasSplit split : {BlasSplit::Sah, BlasSplit::Median}) {
    const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 10, split);
    EXPECT_EQ(level.skippedNonFinite, 2u);
    EXPECT_EQ(level.skippedDegenerate, 2u);
    ASSERT_EQ(level.triangles.size(), 3u);
    CheckBottomLevel(level, mesh, 10, kMaxLeafTriangles);
    const RgBvhNode& root = level.nodes[0];
    EXPECT_EQ(root.lo_x, -1e-4f);
    EXPECT_EQ(root.lo_y, 0.0f);
    EXPECT_EQ(root.lo_z, 0.0f);
    EXPECT_EQ(root.hi_x, 1.0f);
    EXPECT_EQ(root.hi_y, 1.0f);
    EXPECT_EQ(root.hi_z, 2.0f);
    EXPECT_TRUE(level.bounds.lo == (Vec3{-1e-4f, 0, 0}));
    EXPECT_TRUE(level.bounds.hi == (Vec3{1, 1, 2}));
  }

  const BottomLevel gathered = GatherTriangles(mesh.vertices, mesh.triangles, 10);
  EXPECT_EQ(gathered.skippedNonFinite, 2u);
  EXPECT_EQ(gathered.skippedDegenerate, 2u);
  ASSERT_EQ(gathered.triangles.size(), 3u);
  EXPECT_TRUE(gathered.bounds.lo == (Vec3{-1e-4f, 0, 0}));
  EXPECT_TRUE(gathered.bounds.hi == (Vec3{1, 1, 2}));
}

TEST(BvhBuilder, GatherKeepsLoadOrderWithoutNodes) {
  MeshData mesh = SphereOnFloor(8, 8);
  const BottomLevel level = GatherTriangles(mesh.vertices, mesh.triangles, 5);
  EXPECT_TRUE(level.nodes.empty());
  EXPECT_EQ(level.leaves, 0u);
  EXPECT_EQ(level.sahCost, 0.0);
  EXPECT_EQ(level.triangles.size() + level.skippedDegenerate, mesh.triangles.size());
  for (size_t k = 1; k < level.triangles.size(); ++k) EXPECT_LT(level.triangles[k - 1].id, level.triangles[k].id);
  EXPECT_GE(level.triangles.front().id, 5u);
}

TEST(BvhBuilder, EmptyInputGivesNoNodes) {
  const BottomLevel empty = BuildBottomLevel({}, {}, 0);
  EXPECT_TRUE(empty.nodes.empty());
  EXPECT_TRUE(empty.triangles.empty());
  EXPECT_EQ(empty.leaves, 0u);
  EXPECT_FALSE(empty.bounds.Valid());
  EXPECT_EQ(SahCost(empty.nodes, false), 0.0);

  MeshData degenerate;
  degenerate.Add({0, 0, 0}, {1, 1, 1}, {2, 2, 2});
  const BottomLevel none = BuildBottomLevel(degenerate.vertices, degenerate.triangles, 0);
  EXPECT_TRUE(none.nodes.empty());
  EXPECT_EQ(none.skippedDegenerate, 1u);
  EXPECT_FALSE(none.bounds.Valid());
}

TEST(BvhBuilder, SingleTriangleIsOneLeaf) {
  MeshData mesh;
  mesh.Add({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0);
  ASSERT_EQ(level.nodes.size(), 1u);
  EXPECT_EQ(level.nodes[0].escape, 1);
  EXPECT_EQ(level.nodes[0].payload, EncodeLeaf(0, 1));
  EXPECT_EQ(level.maxDepth, 0u);
  EXPECT_DOUBLE_EQ(level.sahCost, 1.0);
}

TEST(BvhBuilder, IdenticalTrianglesTerminate) {
  MeshData same;
  for (int i = 0; i < 5000; ++i) same.Add({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const BottomLevel level = BuildBottomLevel(same.vertices, same.triangles, 0);
  CheckBottomLevel(level, same, 0, RG_LEAF_MAX_TRIS);

  // Different triangles around one centroid: no axis can be binned either.
  MeshData star;
  for (int i = 0; i < 3000; ++i) {
    const float s = 1.0f + static_cast<float>(i % 7);
    star.Add({-s, -1, 0}, {s, -1, 0}, {0, 1, 0});
  }
  const BottomLevel starLevel = BuildBottomLevel(star.vertices, star.triangles, 0);
  CheckBottomLevel(starLevel, star, 0, RG_LEAF_MAX_TRIS);

  // A few coincident triangles in a larger mesh still get ordinary leaves elsewhere.
  MeshData mixed = SphereOnFloor(8, 8);
  for (int i = 0; i < 100; ++i) mixed.Add({5, 5, 5}, {6, 5, 5}, {5, 6, 5});
  const BottomLevel mixedLevel = BuildBottomLevel(mixed.vertices, mixed.triangles, 0);
  CheckBottomLevel(mixedLevel, mixed, 0, RG_LEAF_MAX_TRIS);
}

TEST(BvhBuilder, OutOfRangeVertexThrows) {
  MeshData mesh;
  mesh.Add({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  mesh.triangles[0].v[2] = 99;
  EXPECT_THROW(BuildBottomLevel(mesh.vertices, mesh.triangles, 0), Error);
  EXPECT_THROW(GatherTriangles(mesh.vertices, mesh.triangles, 0), Error);
}

TEST(BvhBuilder, SahCostOfHandMadeTree) {
  std::vector<Bounds> boxes(2);
  boxes[0].lo = {0, 0, 0}, boxes[0].hi = {1, 1, 1};
  boxes[1].lo = {2, 0, 0}, boxes[1].hi = {3, 1, 1};
  const TopLevel top = BuildTopLevelSah(boxes);
  ASSERT_EQ(top.nodes.size(), 3u);
  // Root half-area 3 + 1 + 3 = 7, each leaf 3: one traversal plus two leaves weighted 3/7.
  EXPECT_DOUBLE_EQ(top.sahCost, kTraversalCost + 2.0 * kIntersectionCost * 3.0 / 7.0);
  // A bottom-level leaf counts its triangles.
  std::vector<RgBvhNode> leaf(1);
  leaf[0] = RgBvhNode{0, 0, 0, 1, 1, 1, 1, EncodeLeaf(0, 3)};
  EXPECT_DOUBLE_EQ(SahCost(leaf, false), 3.0 * kIntersectionCost);
  EXPECT_DOUBLE_EQ(SahCost(leaf, true), 1.0 * kIntersectionCost);
}

TEST(BvhBuilder, SponzaBuildTimeIsReported) {
  // Informational only: timings on a shared machine are never asserted.
  const std::string path = SceneFile("crytek_sponza/sponza.obj");
  if (path.empty()) GTEST_SKIP() << "sponza.obj not found";
  const MeshData mesh = ReadObjGeometry(path);
  double best = 1e30;
  BottomLevel level;
  for (int run = 0; run < 3; ++run) {
    const auto start = std::chrono::steady_clock::now();
    level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0);
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  std::printf(
      "[ info ] Sponza as one mesh: %zu triangles (%llu degenerate skipped), %zu nodes, depth %u, SAH cost "
      "%.2f, build %.1f ms (best of 3)\n",
      level.triangles.size(), static_cast<unsigned long long>(level.skippedDegenerate), level.nodes.size(),
      level.maxDepth, level.sahCost, best);
  CheckBottomLevel(level, mesh, 0, kMaxLeafTriangles);
}

TEST(BvhTopLevel, SahEveryInstanceInOneLeaf) {
  std::vector<Bounds> boxes = RandomBoxes(500, 1);
  boxes[17] = Bounds();  // an empty mesh's instance
  boxes[200] = Bounds();
  const TopLevel top = BuildTopLevelSah(boxes);
  EXPECT_EQ(top.leaves, 498u);
  EXPECT_EQ(top.nodes.size(), 2 * 498u - 1);
  CheckTopLevel(top, boxes);
}

TEST(BvhTopLevel, SahHandlesCoincidentInstances) {
  std::vector<Bounds> boxes(40);
  for (Bounds& b : boxes) b.lo = {1, 2, 3}, b.hi = {4, 5, 6};
  const TopLevel top = BuildTopLevelSah(boxes);
  EXPECT_EQ(top.leaves, 40u);
  CheckTopLevel(top, boxes);
}

TEST(BvhTopLevel, SahCostBelowPaper) {
  // Clustered objects of very different sizes: where object medians do badly.
  std::vector<Bounds> boxes = RandomBoxes(300, 2);
  for (size_t i = 0; i < boxes.size(); i += 10) boxes[i].hi = boxes[i].lo + Vec3{150, 1, 150};
  const TopLevel sah = BuildTopLevelSah(boxes);
  const TopLevel paper = BuildTopLevelPaper(boxes);
  CheckTopLevel(sah, boxes);
  CheckTopLevel(paper, boxes);
  EXPECT_LT(sah.sahCost, paper.sahCost);
}

TEST(BvhTopLevel, PaperEveryObjectInOneLeaf) {
  std::vector<Bounds> boxes = RandomBoxes(333, 3);
  boxes[0] = Bounds();
  const TopLevel top = BuildTopLevelPaper(boxes);
  EXPECT_EQ(top.leaves, 332u);
  CheckTopLevel(top, boxes);
}

TEST(BvhTopLevel, EmptyGivesNoNodes) {
  EXPECT_TRUE(BuildTopLevelSah({}).nodes.empty());
  EXPECT_TRUE(BuildTopLevelPaper({}).nodes.empty());
  std::vector<Bounds> invalid(3);
  EXPECT_TRUE(BuildTopLevelSah(invalid).nodes.empty());
  EXPECT_TRUE(BuildTopLevelPaper(invalid).nodes.empty());
  const std::vector<Bounds> one = RandomBoxes(1, 4);
  const TopLevel single = BuildTopLevelPaper(one);
  ASSERT_EQ(single.nodes.size(), 1u);
  EXPECT_EQ(single.nodes[0].payload, 0);
  EXPECT_EQ(single.nodes[0].escape, 1);
}

Bounds UnitBoxAt(float x, float y, float z) {
  Bounds b;
  b.lo = {x, y, z};
  b.hi = {x + 1, y + 1, z + 1};
  return b;
}

TEST(BvhTopLevel, PaperSplitsOnXThenY) {
  // Centres: 0 (0,0)  1 (10,10)  2 (10,0)  3 (0,10). Splitting X first puts
  // {0,3} left and {2,1} right, then Y orders each pair; Y first would give 0,2,3,1.
  // Z is the widest axis and must never be used.
  std::vector<Bounds> boxes = {UnitBoxAt(0, 0, 100), UnitBoxAt(10, 10, 0), UnitBoxAt(10, 0, 50),
                               UnitBoxAt(0, 10, -100)};
  const TopLevel top = BuildTopLevelPaper(boxes);
  CheckTopLevel(top, boxes);
  ASSERT_EQ(top.nodes.size(), 7u);
  const std::vector<int32_t> expected = {RG_INNER_NODE, RG_INNER_NODE, 0, 3, RG_INNER_NODE, 2, 1};
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(top.nodes[i].payload, expected[i]) << "node " << i;
  EXPECT_EQ(top.maxDepth, 2u);
}

// The left subtree's centres never exceed the right subtree's on the node's axis.
void CheckPaperAxes(std::span<const RgBvhNode> nodes, std::span<const Bounds> boxes, int i, uint32_t depth,
                    std::vector<int>& objects) {
  const RgBvhNode& n = nodes[static_cast<size_t>(i)];
  if (n.payload != RG_INNER_NODE) {
    objects.push_back(n.payload);
    return;
  }
  std::vector<int> left, right;
  CheckPaperAxes(nodes, boxes, i + 1, depth + 1, left);
  CheckPaperAxes(nodes, boxes, nodes[static_cast<size_t>(i + 1)].escape, depth + 1, right);
  const int axis = depth % 2 == 0 ? 0 : 1;
  float leftMax = -kInf, rightMin = kInf;
  for (int o : left) leftMax = std::max(leftMax, boxes[static_cast<size_t>(o)].Centre()[axis]);
  for (int o : right) rightMin = std::min(rightMin, boxes[static_cast<size_t>(o)].Centre()[axis]);
  EXPECT_LE(leftMax, rightMin) << "node " << i << " at depth " << depth;
  // The median: the halves differ by at most one object.
  EXPECT_LE(left.size(), right.size());
  EXPECT_LE(right.size(), left.size() + 1);
  objects.insert(objects.end(), left.begin(), left.end());
  objects.insert(objects.end(), right.begin(), right.end());
}

TEST(BvhTopLevel, PaperAlternatesXAndYAtEveryDepth) {
  const std::vector<Bounds> boxes = RandomBoxes(257, 5);
  const TopLevel top = BuildTopLevelPaper(boxes);
  CheckTopLevel(top, boxes);
  std::vector<int> objects;
  CheckPaperAxes(top.nodes, boxes, 0, 0, objects);
  EXPECT_EQ(objects.size(), boxes.size());
  EXPECT_EQ(top.maxDepth, 9u);  // a median tree over 257 objects
}

}  // namespace
}  // namespace rg::bvh
