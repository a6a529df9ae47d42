// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/render_types.h>
#include <rendergirl/scene.h>
#include <rendergirl/settings.h>

#include "../../../kernels/shared/rg_types.h"

#include <cstdint>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

namespace rg {

/// The scene flattened into the shared device layout: plain arrays the
/// renderer uploads as they are.
struct SceneSnapshot {
  BvhOptions bvh;  ///< the choices the arrays were made with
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
  /// Content ids of the large arrays the renderer uploads, each renewed when
  /// SnapshotBuilder::Update remakes them (0 for a snapshot made by hand,
  /// whose arrays the renderer hashes instead). The renderer uploads a group
  /// only when its key moved, so these arrays must not be edited in place
  /// after Update without renewing the id (NewContentId()). The small tables
  /// (meshes, instances, materials, lights) are compared by content on every
  /// render and may be edited freely.
  uint64_t geometryId = 0;  ///< bottomNodes, bottomPairs, bottomQuads, triangles, faces, normals
  uint64_t topId = 0;       ///< topNodes, topPairs

  /// What SnapshotBuilder::Update last made this snapshot from.
  struct Source {
    uint64_t builder = 0;  ///< the builder's state id (0: never updated)
    uint64_t sceneUid = 0;
    SceneVersions versions;
    BvhOptions bvh;
  } source;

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

  /// Brings `snapshot` up to date with `scene` for `mode`, remaking only the
  /// groups whose scene categories changed since the last Update of the same
  /// snapshot (see SceneVersions): new or edited meshes rebuild their bottom
  /// levels and the geometry arrays; moved instances rebuild the top level
  /// only; materials and lights are converted again only when they changed.
  /// `stats.meshesRebuilt`, `stats.topRebuilt` and `stats.buildMs` count
  /// this call's work. Lights are left to the caller when `takeLights` is
  /// false (the session adds its default light).
  void Update(const Scene& scene, const BvhOptions& bvh, SceneSnapshot& snapshot, bool takeLights = true);
  /// Builds (or reuses) the acceleration structures and gathers every buffer
  /// into a fresh snapshot (Update of an empty one).
  /// `spatialSplits` builds the bottom levels of the sah, ordered and wide
  /// modes with spatial splits (SBVH): triangles that straddle a split are
  /// referenced on both sides, for fewer steps per ray at the cost of a slower
  /// build and up to bvh::kSpatialReferenceBudget more triangle entries. The
  /// hits are the same either way. Paper mode has no bottom level to split.
  SceneSnapshot Build(const Scene& scene, const BvhOptions& bvh);
  /// Build() with a preset's choices (BvhPreset).
  SceneSnapshot Build(const Scene& scene, BvhMode mode, bool spatialSplits = false);
  /// Drops every cached bottom level.
  void ClearCache();

 private:
  struct CachedMesh;
  struct LevelState;
  std::map<std::tuple<uint64_t, uint32_t, int>, std::shared_ptr<CachedMesh>> m_cache;
  std::unique_ptr<LevelState> m_state;  ///< the levels of the last geometry pass, for top-only updates
};

/// A fresh process-unique content id for SceneSnapshot's group ids.
uint64_t NewContentId();

/// Converts a material to the device layout (illum decides reflection and refraction).
RgMaterial ToDeviceMaterial(const Material& m);
/// Converts a light to the device layout.
RgLight ToDeviceLight(const Light& l);
/// Precomputes the device camera for an image size; throws rg::Error when the
/// camera is degenerate (position == target, up parallel to the view, fov out of (0, 180)).
RgCamera MakeDeviceCamera(const Camera& camera, uint32_t width, uint32_t height);
/// The kernels' parameters for rendering `snapshot` through `camera` (from
/// MakeDeviceCamera) with `settings`, the whole frame from sample 0: the one
/// place the host fills them, for the renderer and for the CPU run of the
/// kernel headers in tests.
RgRenderParams MakeRenderParams(const SceneSnapshot& snapshot, const RgCamera& camera, const RenderSettings& settings);
/// The one-sample rays of an image, row-major from the top row, through the
/// pixel centres exactly as the kernels make them (tests, benchmarks, tools).
std::vector<RgRay> PixelCentreRays(const Camera& camera, uint32_t width, uint32_t height);

}  // namespace rg
