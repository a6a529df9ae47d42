// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/snapshot.h>

#include "bvh/bvh_builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace rg {

struct SnapshotBuilder::CachedMesh {
  uint64_t version = 0;
  bvh::BottomLevel level;
};

namespace {

// World bounds of an object-space box. A transformed corner is rounded up to
// a few ulps of its terms' magnitudes, so a box made of rounded corners could
// miss geometry that the traversal, moving rays instead, still reaches: pad
// by that bound. The identity is exact and stays tight.
Bounds TransformBounds(const Bounds& b, const Mat4& m) {
  if (m.IsIdentity()) return b;
  constexpr float kRelativeError = 8.0f * std::numeric_limits<float>::epsilon();
  Bounds out;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p{(corner & 1) ? b.hi.x : b.lo.x, (corner & 2) ? b.hi.y : b.lo.y, (corner & 4) ? b.hi.z : b.lo.z};
    const Vec3 w = m.TransformPoint(p);
    Vec3 pad;
    for (int r = 0; r < 3; ++r)
      pad[r] = kRelativeError *
               (std::fabs(m(r, 0) * p.x) + std::fabs(m(r, 1) * p.y) + std::fabs(m(r, 2) * p.z) + std::fabs(m(r, 3)));
    out.Extend(w - pad);
    out.Extend(w + pad);
  }
  return out;
}

}  // namespace

uint64_t SceneSnapshot::SceneBytes() const {
  return triangles.size() * sizeof(RgTriangle) + faces.size() * sizeof(RgFace) + normals.size() * sizeof(float) +
         materials.size() * sizeof(RgMaterial) + lights.size() * sizeof(RgLight) +
         instances.size() * sizeof(RgInstance) + meshes.size() * sizeof(RgMesh);
}

uint64_t SceneSnapshot::BvhBytes() const {
  return (topNodes.size() + bottomNodes.size()) * sizeof(RgBvhNode);
}

SnapshotBuilder::SnapshotBuilder() = default;
SnapshotBuilder::~SnapshotBuilder() = default;

void SnapshotBuilder::ClearCache() {
  m_cache.clear();
}

SceneSnapshot SnapshotBuilder::Build(const Scene& scene, BvhMode mode) {
  // Only building counts: gathering the arrays is the same work for cached levels.
  using Clock = std::chrono::steady_clock;
  Clock::duration building{};

  // Levels of scenes since cleared or replaced can never be asked for again
  // (Clear() renews the uid), so they would only hold memory.
  std::erase_if(m_cache, [&](const auto& entry) { return std::get<0>(entry.first) != scene.Uid(); });

  SceneSnapshot snap;
  snap.mode = mode;
  BvhStats& stats = snap.stats;
  stats.mode = mode;

  const std::vector<Mesh>& meshes = scene.Meshes();
  const std::span<const Vec3> vertices = scene.Vertices();
  const std::span<const Triangle> allTriangles = scene.Triangles();
  std::vector<const bvh::BottomLevel*> levels;
  levels.reserve(meshes.size());
  for (uint32_t m = 0; m < meshes.size(); ++m) {
    const Mesh& mesh = meshes[m];
    std::shared_ptr<CachedMesh>& cached = m_cache[{scene.Uid(), m, static_cast<int>(mode)}];
    if (!cached || cached->version != mesh.version) {
      const auto start = Clock::now();
      const auto tris = allTriangles.subspan(mesh.firstTriangle, mesh.triangleCount);
      auto entry = std::make_shared<CachedMesh>();
      entry->version = mesh.version;
      entry->level = mode == BvhMode::Sah
                         ? bvh::BuildBottomLevel(vertices, tris, mesh.firstTriangle, bvh::BlasSplit::Sah)
                         : bvh::GatherTriangles(vertices, tris, mesh.firstTriangle);
      cached = std::move(entry);
      ++stats.meshesRebuilt;
      building += Clock::now() - start;
    }
    levels.push_back(&cached->level);
  }

  uint64_t keptTriangles = 0, bottomNodes = 0;
  for (const bvh::BottomLevel* level : levels) {
    keptTriangles += level->triangles.size();
    bottomNodes += level->nodes.size();
  }
  snap.meshes.reserve(levels.size());
  snap.triangles.reserve(keptTriangles);
  snap.bottomNodes.reserve(bottomNodes);
  for (const bvh::BottomLevel* level : levels) {
    const RgMesh rgMesh{static_cast<rg_uint>(snap.bottomNodes.size()), static_cast<rg_uint>(level->nodes.size()),
                        static_cast<rg_uint>(snap.triangles.size()), static_cast<rg_uint>(level->triangles.size())};
    snap.meshes.push_back(rgMesh);
    snap.bottomNodes.insert(snap.bottomNodes.end(), level->nodes.begin(), level->nodes.end());
    snap.triangles.insert(snap.triangles.end(), level->triangles.begin(), level->triangles.end());
    stats.leaves += level->leaves;
    stats.maxDepth = std::max(stats.maxDepth, level->maxDepth);
    stats.skippedDegenerate += level->skippedDegenerate;
    stats.skippedNonFinite += level->skippedNonFinite;
    if (keptTriangles > 0)
      stats.bottomSahCost +=
          level->sahCost * static_cast<double>(level->triangles.size()) / static_cast<double>(keptTriangles);
  }

  const std::vector<Instance>& instances = scene.Instances();
  std::vector<Bounds> instanceBounds(instances.size());
  snap.instances.reserve(instances.size());
  for (size_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    Mat4 inverse;
    if (!inst.transform.InverseAffine(inverse))
      throw Error(fmt::format("instance {} ('{}') has a singular transform", i, inst.name));
    RgInstance rgInst{};
    std::copy(inverse.m.begin(), inverse.m.begin() + 12, rgInst.w2o);
    std::copy(inst.transform.m.begin(), inst.transform.m.begin() + 12, rgInst.o2w);
    rgInst.mesh = inst.mesh;
    rgInst.flags = inst.transform.IsIdentity() ? RG_INSTANCE_IDENTITY : 0u;
    snap.instances.push_back(rgInst);
    if (inst.mesh >= levels.size())
      throw Error(fmt::format("instance {} ('{}') refers to mesh {}, but the scene has {} meshes", i, inst.name,
                              inst.mesh, levels.size()));
    const bvh::BottomLevel& level = *levels[inst.mesh];
    if (!level.triangles.empty()) instanceBounds[i] = TransformBounds(level.bounds, inst.transform);
  }
  const auto topStart = Clock::now();
  bvh::TopLevel top =
      mode == BvhMode::Sah ? bvh::BuildTopLevelSah(instanceBounds) : bvh::BuildTopLevelPaper(instanceBounds);
  building += Clock::now() - topStart;
  stats.buildMs = std::chrono::duration<double, std::milli>(building).count();
  snap.topNodes = std::move(top.nodes);

  stats.topNodes = snap.topNodes.size();
  stats.bottomNodes = snap.bottomNodes.size();
  stats.triangles = snap.triangles.size();
  stats.topSahCost = top.sahCost;
  if (mode == BvhMode::Paper) {
    stats.leaves = top.leaves;
    stats.maxDepth = top.maxDepth;
  }

  const std::vector<Triangle>& sceneTriangles = scene.Triangles();
  snap.faces.resize(sceneTriangles.size());
  for (size_t i = 0; i < sceneTriangles.size(); ++i) {
    const Triangle& t = sceneTriangles[i];
    snap.faces[i] = RgFace{t.n[0], t.n[1], t.n[2], t.material};
  }
  const std::vector<Vec3>& normals = scene.Normals();
  snap.normals.resize(normals.size() * 4);
  for (size_t i = 0; i < normals.size(); ++i) {
    snap.normals[4 * i + 0] = normals[i].x;
    snap.normals[4 * i + 1] = normals[i].y;
    snap.normals[4 * i + 2] = normals[i].z;
    snap.normals[4 * i + 3] = 0.0f;
  }
  snap.materials.reserve(scene.Materials().size());
  for (const Material& material : scene.Materials()) snap.materials.push_back(ToDeviceMaterial(material));
  snap.lights.reserve(scene.Lights().size());
  for (const Light& light : scene.Lights()) snap.lights.push_back(ToDeviceLight(light));
  snap.bounds = scene.WorldBounds();
  snap.world = scene.WorldColor();

  LogInfo("{} BVH: {} meshes ({} rebuilt), {} instances, {} triangles, {} top and {} bottom nodes, {:.2f} ms",
          BvhModeName(mode), meshes.size(), stats.meshesRebuilt, instances.size(), stats.triangles, stats.topNodes,
          stats.bottomNodes, stats.buildMs);
  // Cached levels were reported when they were built; a re-render stays quiet.
  if (stats.meshesRebuilt > 0 && (stats.skippedDegenerate > 0 || stats.skippedNonFinite > 0))
    LogWarning("skipped {} degenerate and {} non-finite triangles", stats.skippedDegenerate, stats.skippedNonFinite);
  return snap;
}

}  // namespace rg
