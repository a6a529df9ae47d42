// SPDX-License-Identifier: LGPL-3.0-or-later
// The wide layout (RgBvhQuad) collapsed from the escape-index arrays: the same
// leaves, boxes that contain what lies below them, a bounded walk.
#include "bvh/bvh_builder.h"
#include "support/bvh_checks.h"
#include "support/test_meshes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

namespace rg::bvh {
namespace {

using test::Box;
using test::Contains;
using test::ContainsPoint;

Box ChildBox(const RgBvhQuad& q, int k) {
  return {{q.lo_x[k], q.lo_y[k], q.lo_z[k]}, {q.hi_x[k], q.hi_y[k], q.hi_z[k]}};
}

struct WalkResult {
  std::vector<int> seen;                                 // per triangle slot
  std::map<std::pair<uint32_t, uint32_t>, int> leaves;   // (first, count) -> times reached
  int maxDepth = 0;
  int maxStack = 0;  // the wide walk's stack bound along the deepest path: (RG_WIDE - 1) per level
  size_t children = 0;
};

void Walk(const std::vector<RgBvhQuad>& quads, const std::vector<RgTriangle>& tris, int32_t node, const Box* parent,
          int depth, WalkResult& out) {
  ASSERT_GE(node, 0);
  ASSERT_LT(static_cast<size_t>(node), quads.size());
  out.maxDepth = std::max(out.maxDepth, depth);
  out.maxStack = std::max(out.maxStack, (RG_WIDE - 1) * (depth + 1));
  const RgBvhQuad& q = quads[static_cast<size_t>(node)];
  int present = 0;
  for (int k = 0; k < RG_WIDE; ++k) {
    const int32_t link = q.child[k];
    const uint32_t count = q.count[k];
    const Box box = ChildBox(q, k);
    if (link < 0 && count == 0) {  // absent: empty box, never entered
      EXPECT_EQ(link, ~0);
      EXPECT_GT(box.lo[0], box.hi[0]);
      continue;
    }
    ++present;
    ++out.children;
    if (parent) {
      EXPECT_TRUE(Contains(*parent, box));
    }
    if (link >= 0) {
      EXPECT_GT(link, node) << "children follow their parent (pre-order)";
      Walk(quads, tris, link, &box, depth + 1, out);
      continue;
    }
    const uint32_t first = static_cast<uint32_t>(~link);
    EXPECT_LE(count, RG_LEAF_MAX_TRIS);
    ++out.leaves[{first, count}];
    for (uint32_t i = first; i < first + count; ++i) {
      ASSERT_LT(i, tris.size());
      ++out.seen[i];
      const RgTriangle& t = tris[i];
      EXPECT_TRUE(ContainsPoint(box, t.ax, t.ay, t.az) && ContainsPoint(box, t.bx, t.by, t.bz) &&
                  ContainsPoint(box, t.cx, t.cy, t.cz));
    }
  }
  EXPECT_GE(present, 1);
}

// The binary tree's leaves, as (first, count).
std::map<std::pair<uint32_t, uint32_t>, int> BinaryLeaves(const std::vector<RgBvhNode>& nodes) {
  std::map<std::pair<uint32_t, uint32_t>, int> leaves;
  for (const RgBvhNode& n : nodes)
    if (n.payload != RG_INNER_NODE) ++leaves[{LeafFirst(n.payload), LeafCount(n.payload)}];
  return leaves;
}

void CheckCollapse(const BottomLevel& level) {
  const std::vector<RgBvhQuad> quads = ToQuads(level.nodes);
  ASSERT_FALSE(quads.empty());
  WalkResult r;
  r.seen.assign(level.triangles.size(), 0);
  Walk(quads, level.triangles, 0, nullptr, 0, r);
  for (size_t i = 0; i < r.seen.size(); ++i) EXPECT_EQ(r.seen[i], 1) << "triangle slot " << i;
  EXPECT_EQ(r.leaves, BinaryLeaves(level.nodes)) << "the wide tree's leaves are the binary tree's";
  EXPECT_LE(r.maxStack, RG_WIDE_STACK_SIZE);
  EXPECT_LE(static_cast<uint32_t>(r.maxDepth), level.maxDepth);
  // Every quad but those whose children are all leaves is full: at most one
  // quad per binary inner node, and in practice about a third.
  const size_t inner = test::InnerNodeCount(level.nodes);
  EXPECT_LE(quads.size(), std::max<size_t>(inner, 1));
  EXPECT_EQ(r.children, quads.size() - 1 + BinaryLeaves(level.nodes).size());
}

TEST(BvhQuads, SameLeavesAndContainingBoxesAsTheBinaryTree) {
  test::MeshData mesh = test::Icosphere(4, 2.0f);
  BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  CheckCollapse(level);
  const size_t inner = test::InnerNodeCount(level.nodes);
  const std::vector<RgBvhQuad> quads = ToQuads(level.nodes);
  EXPECT_LT(quads.size(), inner * 2 / 3) << quads.size() << " quads for " << inner << " binary inner nodes";
}

TEST(BvhQuads, SingleLeafTreeIsOneQuadWithOneChild) {
  test::MeshData mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.Add(0, 1, 2);
  BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  ASSERT_EQ(level.nodes.size(), 1u);
  const std::vector<RgBvhQuad> quads = ToQuads(level.nodes);
  ASSERT_EQ(quads.size(), 1u);
  EXPECT_EQ(quads[0].child[0], ~0);
  EXPECT_EQ(quads[0].count[0], 1u);
  for (int k = 1; k < RG_WIDE; ++k) EXPECT_EQ(quads[0].count[k], 0u);
  CheckCollapse(level);
}

TEST(BvhQuads, EmptyLevelHasNoQuads) {
  EXPECT_TRUE(ToQuads({}).empty());
}

TEST(BvhQuads, DeepTreeStaysWithinTheWideStack) {
  // Triangles at exponentially growing distances defeat SAH balance: the
  // deepest trees the depth guard allows.
  test::MeshData mesh = test::ExponentialSpread(3000);
  BottomLevel level = BuildBottomLevel(mesh.vertices, mesh.triangles, 0, BlasSplit::Sah);
  CheckCollapse(level);
}

}  // namespace
}  // namespace rg::bvh
