// SPDX-License-Identifier: LGPL-3.0-or-later
// Builders of both BVH levels (pure C++, no OpenCL) and their flattening into
// the shared escape-index traversal array (RgBvhNode, see kernels/shared/rg_types.h).
#pragma once

#include <rendergirl/math.h>
#include <rendergirl/scene.h>

#include "../../../kernels/shared/rg_types.h"

#include <cstdint>
#include <span>
#include <vector>

namespace rg::bvh {

/// SAH cost model shared by every builder and by SahCost().
inline constexpr double kTraversalCost = 1.0;
inline constexpr double kIntersectionCost = 1.0;
/// Bins per axis of the binned SAH builder.
inline constexpr int kSahBins = 16;
/// Largest leaf of the SAH bottom level (also bounded by RG_LEAF_MAX_TRIS).
inline constexpr uint32_t kMaxLeafTriangles = 4;

/// SAH splits stop at this depth; deeper nodes halve their range, which bounds
/// every tree's depth by kMaxSahDepth + 27 < RG_STACK_SIZE (2^27 triangles a mesh).
inline constexpr uint32_t kMaxSahDepth = 32;
static_assert(kMaxSahDepth + 28 <= RG_STACK_SIZE, "ordered traversal stack too small");
/// A wide node is no deeper than the binary node it starts at, and the wide
/// walk keeps at most RG_WIDE - 1 entries stacked per level of its path.
static_assert((RG_WIDE - 1) * (kMaxSahDepth + 28) <= RG_WIDE_STACK_SIZE, "wide traversal stack too small");

/// How a bottom level chooses its splits.
enum class BlasSplit {
  Sah,         ///< binned SAH over triangle centroids (the `sah` mode)
  Median,      ///< median of centroids on the widest axis (a baseline for tests)
  SahSpatial,  ///< binned SAH with spatial splits (SBVH): cut triangles referenced on both sides
};

/// Spatial splits may add up to this fraction of a mesh's triangles as extra
/// references (each a copy of the triangle in the level's triangle array).
inline constexpr double kSpatialReferenceBudget = 0.5;

/// A bottom level: nodes with escape indices and leaf ranges local to the
/// mesh (0-based), and the mesh's usable triangles in leaf order.
struct BottomLevel {
  std::vector<RgBvhNode> nodes;
  std::vector<RgTriangle> triangles;  ///< RgTriangle.id = firstTriangleId + index within the mesh; with
                                      ///< spatial splits a triangle may appear in several leaves
  uint64_t keptTriangles = 0;         ///< distinct triangles kept (triangles.size() without spatial splits)
  uint64_t skippedDegenerate = 0;     ///< zero-area triangles left out
  uint64_t skippedNonFinite = 0;      ///< triangles with a NaN/inf vertex left out
  uint64_t skippedOutOfRange = 0;     ///< triangles with a coordinate beyond ±kMaxCoordinate left out
  uint64_t leaves = 0;
  uint32_t maxDepth = 0;
  double sahCost = 0.0;               ///< SahCost(nodes)
  Bounds bounds;                      ///< bounds of the triangles kept
};

/// Largest object-space coordinate a triangle may have. The intersection tests
/// multiply coordinate differences (the triangle test's edge functions are
/// products of two sheared coordinates): beyond about 1e19 those products
/// overflow float and the tests' answers are no longer defined, so every mode
/// leaves such triangles out, counted, as it does non-finite ones.
inline constexpr float kMaxCoordinate = 1e18f;

/// Builds a bottom level over `triangles`, whose vertex indices point into
/// `vertices` (object space). Degenerate, non-finite and out-of-range triangles are left out
/// and counted; they never enter a bounding box. With SahSpatial, a node tries
/// spatial splits where its object split's children overlap by more than
/// 1e-3 of the larger of the level's root half area and `spatialArea` (the
/// scene's, for a mesh that is one part of it: as SBVH measures overlap
/// against the scene root, a small mesh does not spend its build cutting
/// triangles that are small at the scene's scale).
BottomLevel BuildBottomLevel(std::span<const Vec3> vertices, std::span<const Triangle> triangles,
                             uint32_t firstTriangleId, BlasSplit split = BlasSplit::Sah, float spatialArea = 0.0f);

/// Paper mode has no bottom level: the usable triangles in load order, no nodes.
BottomLevel GatherTriangles(std::span<const Vec3> vertices, std::span<const Triangle> triangles,
                            uint32_t firstTriangleId);

/// A top level over instances; leaf payload = instance index.
struct TopLevel {
  std::vector<RgBvhNode> nodes;
  uint64_t leaves = 0;
  uint32_t maxDepth = 0;
  double sahCost = 0.0;
};

/// Binned SAH top level, one instance per leaf. Instances whose bounds are not
/// Valid() (empty meshes) are left out.
TopLevel BuildTopLevelSah(std::span<const Bounds> instanceBounds);

/// The 2016 method: one object per leaf, split at the median of object centres,
/// on X at even depths and Y at odd depths, flattened pre-order with escape indices.
TopLevel BuildTopLevelPaper(std::span<const Bounds> instanceBounds);

/// SAH cost of a flattened tree: sum over inner nodes of A(n)/A(root) * kTraversalCost
/// plus over leaves of A(n)/A(root) * kIntersectionCost * count, where count is
/// the triangle count of a bottom-level leaf, or 1 for a top-level leaf (topLevel).
double SahCost(std::span<const RgBvhNode> nodes, bool topLevel);

/// The ordered layout of a flattened tree: one RgBvhPair per inner node, in
/// the same pre-order (so node 0 is the root), holding both children's boxes.
/// A tree that is a single leaf becomes one pair with an absent right child.
/// Bottom-level leaves keep their triangle ranges; top-level leaves (topLevel)
/// become single-instance leaves.
std::vector<RgBvhPair> ToPairs(std::span<const RgBvhNode> nodes, bool topLevel);

/// The wide layout of a flattened bottom level: each RgBvhQuad takes a binary
/// node's two children and opens the inner child of largest surface area until
/// it has RG_WIDE children or only leaves, so the wide tree's leaves are exactly
/// the binary tree's (same triangle ranges, same boxes). Pre-order: quad 0 is
/// the root. A tree that is a single leaf becomes one quad with one child.
std::vector<RgBvhQuad> ToQuads(std::span<const RgBvhNode> nodes);

/// Leaf payload helpers for bottom levels.
inline int32_t EncodeLeaf(uint32_t first, uint32_t count) {
  return static_cast<int32_t>((first << RG_LEAF_COUNT_BITS) | count);
}
/// First triangle of a bottom-level leaf payload.
inline uint32_t LeafFirst(int32_t payload) { return static_cast<uint32_t>(payload) >> RG_LEAF_COUNT_BITS; }
/// Triangle count of a bottom-level leaf payload.
inline uint32_t LeafCount(int32_t payload) { return static_cast<uint32_t>(payload) & RG_LEAF_MAX_TRIS; }

}  // namespace rg::bvh
