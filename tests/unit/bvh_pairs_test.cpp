// SPDX-License-Identifier: LGPL-3.0-or-later
// The ordered layout (RgBvhPair) derived from the escape-index arrays.
#include "bvh/bvh_builder.h"
#include "support/bvh_checks.h"
#include "support/test_meshes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rg::bvh {
namespace {

using test::Box;
using test::Contains;
using test::ContainsPoint;

Box LeftBox(const RgBvhPair& p) { return {{p.l_lo_x, p.l_lo_y, p.l_lo_z}, {p.l_hi_x, p.l_hi_y, p.l_hi_z}}; }
Box RightBox(const RgBvhPair& p) { return {{p.r_lo_x, p.r_lo_y, p.r_lo_z}, {p.r_hi_x, p.r_hi_y, p.r_hi_z}}; }

// Walks the pairs from the root; counts how often each triangle is reached and
// checks every child box contains what lies below it.
void Walk(const std::vector<RgBvhPair>& pairs, const std::vector<RgTriangle>& tris, int32_t node, const Box* parent,
          std::vector<int>& seen, int depth, int& maxDepth) {
  ASSERT_GE(node, 0);
  ASSERT_LT(static_cast<size_t>(node), pairs.size());
  maxDepth = std::max(maxDepth, depth);
  const RgBvhPair& p = pairs[static_cast<size_t>(node)];
  for (int side = 0; side < 2; ++side) {
    const int32_t link = side ? p.right : p.left;
    const uint32_t count = side ? p.right_count : p.left_count;
    const Box box = side ? RightBox(p) : LeftBox(p);
    if (parent && count + (link >= 0 ? 1 : 0) > 0) {
      EXPECT_TRUE(Contains(*parent, box));
    }
    if (link >= 0) {
      EXPECT_GT(link, node) << "children follow their parent (pre-order)";
      Walk(pairs, tris, link, &box, seen, depth + 1, maxDepth);
      continue;
    }
    const uint32_t first = static_cast<uint32_t>(~link);
    EXPECT_LE(count, RG_LEAF_MAX_TRIS);
    for (uint32_t i = first; i < first + count; ++i) {
      ASSERT_LT(i, tris.size());
      ++seen[i];
      const RgTriangle& t = tris[i];
      EXPECT_TRUE(ContainsPoint(box, t.ax, t.ay, t.az) && ContainsPoint(box, t.bx, t.by, t.bz) &&
                  ContainsPoint(box, t.cx, t.cy, t.cz));
    }
  }
}

TEST(BvhPairs, EveryTriangleReachedOnceThroughContainingBoxes) {
  test::MeshData mesh = test::Icosphere(4, 2.0f);
  BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  std::vector<RgBvhPair> pairs = ToPairs(level.nodes, false);
  const size_t inner = test::InnerNodeCount(level.nodes);
  EXPECT_EQ(pairs.size(), inner) << "one pair per inner node";
  std::vector<int> seen(level.triangles.size(), 0);
  int maxDepth = 0;
  Walk(pairs, level.triangles, 0, nullptr, seen, 0, maxDepth);
  for (size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], 1) << "triangle slot " << i;
  EXPECT_LT(maxDepth, RG_STACK_SIZE);
}

TEST(BvhPairs, SingleLeafTreeHasAnEmptyRightChild) {
  test::MeshData mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.Add(0, 1, 2);
  BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  ASSERT_EQ(level.nodes.size(), 1u);
  std::vector<RgBvhPair> pairs = ToPairs(level.nodes, false);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left, ~0);
  EXPECT_EQ(pairs[0].left_count, 1u);
  EXPECT_EQ(pairs[0].right_count, 0u);
  EXPECT_GT(pairs[0].r_lo_x, pairs[0].r_hi_x) << "the absent child's box is empty";
}

TEST(BvhPairs, TopLevelLeavesAreSingleInstances) {
  std::vector<Bounds> boxes;
  for (int i = 0; i < 9; ++i) {
    Bounds b;
    b.Extend(Vec3{static_cast<float>(i), 0, 0});
    b.Extend(Vec3{static_cast<float>(i) + 0.5f, 1, 1});
    boxes.push_back(b);
  }
  TopLevel top = BuildTopLevelSah(boxes);
  std::vector<RgBvhPair> pairs = ToPairs(top.nodes, true);
  std::vector<int> seen(boxes.size(), 0);
  for (const RgBvhPair& p : pairs)
    for (auto [link, count] : {std::pair{p.left, p.left_count}, std::pair{p.right, p.right_count}}) {
      if (link < 0 && count > 0) {
        EXPECT_EQ(count, 1u);
        ++seen[static_cast<size_t>(~link)];
      }
    }
  for (int s : seen) EXPECT_EQ(s, 1);
}

TEST(BvhPairs, DepthStaysWithinTheTraversalStack) {
  // Triangles at exponentially growing distances defeat SAH balance; the depth
  // guard must still bound the tree for the ordered walk's stack.
  test::MeshData mesh = test::ExponentialSpread(3000);
  BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  EXPECT_LT(level.maxDepth, static_cast<uint32_t>(RG_STACK_SIZE));
  std::vector<RgBvhPair> pairs = ToPairs(level.nodes, false);
  std::vector<int> seen(level.triangles.size(), 0);
  int maxDepth = 0;
  Walk(pairs, level.triangles, 0, nullptr, seen, 0, maxDepth);
  EXPECT_LT(maxDepth, RG_STACK_SIZE);
  for (int s : seen) EXPECT_EQ(s, 1);
}

}  // namespace
}  // namespace rg::bvh
