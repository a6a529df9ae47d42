// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/scene.h>
#include <rendergirl/settings.h>

#include "../../../kernels/shared/rg_types.h"

#include <cstdint>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

namespace rg {

/// Figures of a built acceleration structure.
struct BvhStats {
  BvhMode mode = BvhMode::Sah;
  uint64_t topNodes = 0;
  uint64_t bottomNodes = 0;
  uint64_t leaves = 0;           ///< bottom-level leaves (paper mode: top-level leaves)
  uint32_t maxDepth = 0;         ///< deepest bottom-level leaf (paper: top level)
  uint64_t triangles = 0;        ///< distinct triangles placed in leaves
  uint64_t references = 0;       ///< entries of the triangle array (more than triangles with spatial splits)
  bool spatialSplits = false;    ///< bottom levels built with spatial splits (SBVH)
  uint64_t skippedDegenerate = 0;  ///< zero-area triangles left out
  uint64_t skippedNonFinite = 0;   ///< triangles with NaN/inf vertices left out
  uint64_t skippedOutOfRange = 0;  ///< triangles with a coordinate beyond ±1e18 left out (products would overflow)
  double topSahCost = 0.0;       ///< SAH cost of the top level
  double bottomSahCost = 0.0;    ///< triangle-count-weighted SAH cost of the bottom levels
  double buildMs = 0.0;          ///< time spent building in this call (cached levels cost nothing)
  uint32_t meshesRebuilt = 0;    ///< bottom levels built in this call (others came from the cache)
};

/// The scene flattened into the shared device layout: plain arrays the
/// renderer uploads as they are.
struct SceneSnapshot {
  BvhMode mode = BvhMode::Sah;
  std::vector<RgBvhNode> topNodes;
  std::vector<RgBvhNode> bottomNodes;  ///< sah mode only
  std::vector<RgBvhPair> topPairs;     ///< ordered and wide modes
  std::vector<RgBvhPair> bottomPairs;  ///< ordered mode only; RgMesh node ranges index these
  std::vector<RgBvhQuad> bottomQuads;  ///< wide mode only; RgMesh node ranges index these
  std::vector<RgTriangle> triangles;   ///< grouped per mesh, in leaf order
  std::vector<RgMesh> meshes;
  std::vector<RgInstance> instances;  ///< the scene's, then in ordered and wide modes the merged group's (if any)
  float topCond = 0.0f;    ///< largest condition number of a transformed instance (0: all identity)
  float topExtent = 0.0f;  ///< largest |coordinate| of a top-level box or transformed instance origin (0: all identity)
  std::vector<RgFace> faces;           ///< load order
  std::vector<float> normals;          ///< 4 floats per normal; empty when the scene has none
  std::vector<RgMaterial> materials;
  std::vector<RgLight> lights;
  Bounds bounds;
  Vec3 world;
  BvhStats stats;
  /// Unique per SnapshotBuilder::Build (0 for a snapshot made by hand). The
  /// renderer re-uploads nodes, triangles, faces and normals only when it
  /// changes, so those arrays must not be edited after Build; materials,
  /// lights, meshes and instances are compared by content on every render.
  uint64_t geometryId = 0;

  /// Bytes of geometry and shading data (without BVH nodes).
  uint64_t SceneBytes() const;
  /// Bytes of BVH nodes at both levels.
  uint64_t BvhBytes() const;
  /// Entries of the top level as the kernels count them (RgRenderParams.top_node_count).
  uint32_t TopCount() const;
  /// The kernels' mode constant (RG_BVH_*).
  uint32_t KernelMode() const;
};

/// Turns a Scene into a SceneSnapshot. Keeps the bottom levels it built and
/// reuses them for every instance and later call until the mesh changes
/// (keyed by scene uid, mesh index, mesh version and mode).
class SnapshotBuilder {
 public:
  SnapshotBuilder();
  ~SnapshotBuilder();
  SnapshotBuilder(const SnapshotBuilder&) = delete;
  SnapshotBuilder& operator=(const SnapshotBuilder&) = delete;

  /// Builds (or reuses) the acceleration structures and gathers every buffer.
  /// `spatialSplits` builds the bottom levels of the sah, ordered and wide
  /// modes with spatial splits (SBVH): triangles that straddle a split are
  /// referenced on both sides, for fewer steps per ray at the cost of a slower
  /// build and up to bvh::kSpatialReferenceBudget more triangle entries. The
  /// hits are the same either way. Paper mode has no bottom level to split.
  SceneSnapshot Build(const Scene& scene, BvhMode mode, bool spatialSplits = false);
  /// Drops every cached bottom level.
  void ClearCache();

 private:
  struct CachedMesh;
  std::map<std::tuple<uint64_t, uint32_t, int>, std::shared_ptr<CachedMesh>> m_cache;
};

/// Converts a material to the device layout (illum decides reflection and refraction).
RgMaterial ToDeviceMaterial(const Material& m);
/// Converts a light to the device layout.
RgLight ToDeviceLight(const Light& l);
/// Precomputes the device camera for an image size; throws rg::Error when the
/// camera is degenerate (position == target, up parallel to the view, fov out of (0, 180)).
RgCamera MakeDeviceCamera(const Camera& camera, uint32_t width, uint32_t height);
/// The one-sample rays of an image, row-major from the top row, through the
/// pixel centres exactly as the kernels make them (tests, benchmarks, tools).
std::vector<RgRay> PixelCentreRays(const Camera& camera, uint32_t width, uint32_t height);

}  // namespace rg
