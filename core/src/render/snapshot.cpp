// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include "bvh/bvh_builder.h"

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
  return (topNodes.size() + bottomNodes.size()) * sizeof(RgBvhNode) +
         (topPairs.size() + bottomPairs.size()) * sizeof(RgBvhPair) + bottomQuads.size() * sizeof(RgBvhQuad);
}

uint32_t SceneSnapshot::TopCount() const {
  return static_cast<uint32_t>(topPairs.empty() ? topNodes.size() : topPairs.size());
}

uint32_t SceneSnapshot::KernelMode() const {
  if (bvh.build == BvhBuild::Paper) return RG_BVH_PAPER;
  switch (bvh.layout) {
    case BvhLayout::Stackless:
      return RG_BVH_SAH;
    case BvhLayout::Ordered:
      return RG_BVH_ORDERED;
    case BvhLayout::Wide:
      return RG_BVH_WIDE;
  }
  return RG_BVH_SAH;
}

uint64_t NewContentId() {
  static std::atomic<uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

// The bottom levels the last geometry pass gathered, kept so that a pass over
// the top level alone (moved instances) finds them again.
struct SnapshotBuilder::LevelState {
  uint64_t id = NewContentId();
  std::vector<std::shared_ptr<CachedMesh>> levels;  // per scene mesh; null for merged ones
  std::shared_ptr<CachedMesh> merged;               // the merged level, or null
  std::vector<uint32_t> mergedInstances;
};

SnapshotBuilder::SnapshotBuilder() = default;
SnapshotBuilder::~SnapshotBuilder() = default;

void SnapshotBuilder::ClearCache() {
  m_cache.clear();
  m_state.reset();
}

SceneSnapshot SnapshotBuilder::Build(const Scene& scene, const BvhOptions& bvh) {
  SceneSnapshot snap;
  Update(scene, bvh, snap);
  return snap;
}

SceneSnapshot SnapshotBuilder::Build(const Scene& scene, BvhMode mode, bool spatialSplits) {
  return Build(scene, BvhPreset(mode, spatialSplits));
}

void SnapshotBuilder::Update(const Scene& scene, const BvhOptions& asked, SceneSnapshot& snap, bool takeLights) {
  ValidateBvhOptions(asked);
  // Only building counts: gathering the arrays is the same work for cached levels.
  using Clock = std::chrono::steady_clock;
  Clock::duration building{};

  // Levels of scenes since cleared or replaced can never be asked for again
  // (Clear() renews the uid), so they would only hold memory.
  std::erase_if(m_cache, [&](const auto& entry) { return std::get<0>(entry.first) != scene.Uid(); });

  const std::vector<Mesh>& meshes = scene.Meshes();
  const std::vector<Instance>& instances = scene.Instances();
  const std::span<const Vec3> vertices = scene.Vertices();
  const std::span<const Triangle> allTriangles = scene.Triangles();
  // Every layout walks the same SAH trees, so they share cached levels.
  const bool sah = asked.build == BvhBuild::Sah;
  const bool ordered = asked.layout != BvhLayout::Stackless;  // a two-child top level
  const bool spatial = asked.spatialSplits && sah;
  BvhOptions choice = asked;
  choice.spatialSplits = spatial;
  for (size_t i = 0; i < instances.size(); ++i)
    if (instances[i].mesh >= meshes.size())
      throw Error(fmt::format("instance {} ('{}') refers to mesh {}, but the scene has {} meshes", i, instances[i].name,
                              instances[i].mesh, meshes.size()));

  // Merging: untransformed instances of meshes drawn once (the objects of an
  // OBJ file) share one bottom level, so rays are not sorted through a top
  // level of overlapping object boxes. Each triangle keeps its own instance.
  std::vector<uint32_t> merged;
  if (choice.mergeSingleUse) {
    std::vector<uint32_t> uses(meshes.size(), 0);
    for (const Instance& inst : instances) ++uses[inst.mesh];
    for (uint32_t i = 0; i < instances.size(); ++i)
      if (instances[i].transform.IsIdentity() && uses[instances[i].mesh] == 1) merged.push_back(i);
    if (merged.size() < 2) merged.clear();
  }

  // What changed since this snapshot was last brought up to date. Moving an
  // instance into or out of the merged level changes the geometry arrays.
  const SceneSnapshot::Source& was = snap.source;
  const SceneVersions& now = scene.Versions();
  const bool sameSource = m_state && was.builder == m_state->id && was.sceneUid == scene.Uid() && was.bvh == choice;
  const bool geometryChanged =
      !sameSource || was.versions.geometry != now.geometry || m_state->mergedInstances != merged;
  const bool topChanged = geometryChanged || was.versions.instances != now.instances;
  const bool materialsChanged = !sameSource || was.versions.materials != now.materials;
  const bool lightsChanged = takeLights && (!sameSource || was.versions.lights != now.lights);

  snap.bvh = choice;
  BvhStats& stats = snap.stats;
  stats.bvh = choice;
  stats.spatialSplits = spatial;
  stats.meshesRebuilt = 0;
  stats.topRebuilt = 0;
  stats.buildMs = 0.0;

  if (geometryChanged) {
    // The snapshot's bounds; spatial splits also weigh overlap against the
    // scene's size (bvh::BuildBottomLevel).
    snap.bounds = scene.WorldBounds();
    const float sceneArea = spatial ? 0.5f * snap.bounds.Area() : 0.0f;  // half area, as the builder weighs it
    const bvh::BlasSplit split = spatial ? bvh::BlasSplit::SahSpatial : bvh::BlasSplit::Sah;
    // Cache keys: the build (paper levels are bare triangle lists), the merged
    // level apart, and levels with spatial splits apart from those without.
    const auto levelKey = [&](int kind) { return kind + (spatial ? 16 : 0); };
    const int meshLevelKind = sah ? 1 : 0, mergedLevelKind = 2;
    auto state = std::make_unique<LevelState>();
    state->mergedInstances = merged;
    std::vector<char> meshMerged(meshes.size(), 0);
    for (uint32_t i : merged) meshMerged[instances[i].mesh] = 1;
    state->levels.reserve(meshes.size());
    for (uint32_t m = 0; m < meshes.size(); ++m) {
      const Mesh& mesh = meshes[m];
      if (meshMerged[m]) {  // reached only through the merged level
        state->levels.push_back(nullptr);
        continue;
      }
      std::shared_ptr<CachedMesh>& cached = m_cache[{scene.Uid(), m, levelKey(meshLevelKind)}];
      if (!cached || cached->version != mesh.version) {
        const auto start = Clock::now();
        const auto tris = allTriangles.subspan(mesh.firstTriangle, mesh.triangleCount);
        auto entry = std::make_shared<CachedMesh>();
        entry->version = mesh.version;
        entry->level = sah ? bvh::BuildBottomLevel(vertices, tris, mesh.firstTriangle, split, sceneArea)
                           : bvh::GatherTriangles(vertices, tris, mesh.firstTriangle);
        cached = std::move(entry);
        ++stats.meshesRebuilt;
        building += Clock::now() - start;
      }
      state->levels.push_back(cached);
    }

    if (!merged.empty()) {
      uint64_t key = 1469598103934665603ull;
      for (uint32_t i : merged) {
        for (uint64_t v :
             {static_cast<uint64_t>(i), static_cast<uint64_t>(instances[i].mesh), meshes[instances[i].mesh].version})
          key = (key ^ v) * 1099511628211ull;
      }
      std::shared_ptr<CachedMesh>& cached =
          m_cache[{scene.Uid(), std::numeric_limits<uint32_t>::max(), levelKey(mergedLevelKind)}];
      if (!cached || cached->version != key) {
        const auto start = Clock::now();
        std::vector<Triangle> tris;
        std::vector<uint32_t> globalId, owner;
        for (uint32_t i : merged) {
          const Mesh& mesh = meshes[instances[i].mesh];
          for (uint32_t k = 0; k < mesh.triangleCount; ++k) {
            tris.push_back(allTriangles[mesh.firstTriangle + k]);
            globalId.push_back(mesh.firstTriangle + k);
            owner.push_back(i);
          }
        }
        auto entry = std::make_shared<CachedMesh>();
        entry->version = key;
        entry->level = bvh::BuildBottomLevel(vertices, tris, 0, split);
        for (RgTriangle& t : entry->level.triangles) {
          const uint32_t local = t.id;
          t.id = globalId[local];
          t.instance = owner[local];
        }
        cached = std::move(entry);
        ++stats.meshesRebuilt;
        building += Clock::now() - start;
      }
      state->merged = cached;
    }

    // The levels the snapshot holds: every mesh's (an empty range for merged
    // ones, so mesh indices stay those of the scene), then the merged one.
    std::vector<const bvh::BottomLevel*> used;
    for (const auto& level : state->levels) used.push_back(level ? &level->level : nullptr);
    if (state->merged) used.push_back(&state->merged->level);
    uint64_t references = 0, distinctTriangles = 0;
    for (const bvh::BottomLevel* level : used)
      if (level) {
        references += level->triangles.size();
        distinctTriangles += level->keptTriangles;
      }
    snap.bottomNodes.clear();
    snap.bottomPairs.clear();
    snap.bottomQuads.clear();
    snap.triangles.clear();
    snap.meshes.clear();
    stats.leaves = 0;
    stats.maxDepth = 0;
    stats.skippedDegenerate = stats.skippedNonFinite = stats.skippedOutOfRange = 0;
    stats.bottomSahCost = 0.0;
    snap.meshes.reserve(used.size());
    snap.triangles.reserve(references);
    for (const bvh::BottomLevel* level : used) {
      if (!level) {
        snap.meshes.push_back(RgMesh{0, 0, 0, 0});
        continue;
      }
      RgMesh rgMesh{0, 0, static_cast<rg_uint>(snap.triangles.size()), static_cast<rg_uint>(level->triangles.size())};
      if (choice.layout == BvhLayout::Wide) {
        std::vector<RgBvhQuad> quads = bvh::ToQuads(level->nodes);
        rgMesh.node_offset = static_cast<rg_uint>(snap.bottomQuads.size());
        rgMesh.node_count = static_cast<rg_uint>(quads.size());
        snap.bottomQuads.insert(snap.bottomQuads.end(), quads.begin(), quads.end());
      } else if (ordered) {
        std::vector<RgBvhPair> pairs = bvh::ToPairs(level->nodes, false);
        rgMesh.node_offset = static_cast<rg_uint>(snap.bottomPairs.size());
        rgMesh.node_count = static_cast<rg_uint>(pairs.size());
        snap.bottomPairs.insert(snap.bottomPairs.end(), pairs.begin(), pairs.end());
      } else {
        rgMesh.node_offset = static_cast<rg_uint>(snap.bottomNodes.size());
        rgMesh.node_count = static_cast<rg_uint>(level->nodes.size());
        snap.bottomNodes.insert(snap.bottomNodes.end(), level->nodes.begin(), level->nodes.end());
      }
      snap.meshes.push_back(rgMesh);
      snap.triangles.insert(snap.triangles.end(), level->triangles.begin(), level->triangles.end());
      stats.leaves += level->leaves;
      stats.maxDepth = std::max(stats.maxDepth, level->maxDepth);
      stats.skippedDegenerate += level->skippedDegenerate;
      stats.skippedNonFinite += level->skippedNonFinite;
      stats.skippedOutOfRange += level->skippedOutOfRange;
      if (references > 0)
        stats.bottomSahCost +=
            level->sahCost * static_cast<double>(level->triangles.size()) / static_cast<double>(references);
    }
    stats.bottomNodes = choice.layout == BvhLayout::Wide
                            ? snap.bottomQuads.size()
                            : (ordered ? snap.bottomPairs.size() : snap.bottomNodes.size());
    stats.triangles = distinctTriangles;
    stats.references = snap.triangles.size();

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
    snap.geometryId = NewContentId();
    m_state = std::move(state);
  }

  if (topChanged) {
    const LevelState& state = *m_state;
    if (!geometryChanged) snap.bounds = scene.WorldBounds();
    std::vector<Bounds> instanceBounds(instances.size() + (state.merged ? 1 : 0));
    bool transformed = false;
    snap.instances.clear();
    snap.topCond = 0.0f;
    snap.topExtent = 0.0f;
    snap.instances.reserve(instanceBounds.size());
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
      if (!inst.transform.IsIdentity()) {  // the top level's margin for object-space rounding (rg_top_slack)
        auto rowNorm = [](const Mat4& m) {
          double worst = 0.0;
          for (int r = 0; r < 3; ++r)
            worst = std::max(worst, double(std::fabs(m(r, 0))) + std::fabs(m(r, 1)) + std::fabs(m(r, 2)));
          return worst;
        };
        const double cond = rowNorm(inst.transform) * rowNorm(inverse);
        snap.topCond = static_cast<float>(std::min<double>(std::max<double>(snap.topCond, cond), 1e30));
        for (int r = 0; r < 3; ++r) snap.topExtent = std::max(snap.topExtent, std::fabs(inst.transform(r, 3)));
        transformed = true;
      }
      snap.instances.push_back(rgInst);
      // Merged instances are reached through the merged one; they stay for shading.
      const CachedMesh* level = state.levels[inst.mesh].get();
      if (level && !level->level.triangles.empty())
        instanceBounds[i] = TransformBounds(level->level.bounds, inst.transform);
    }
    if (state.merged) {
      RgInstance group{};
      const Mat4 identity;
      std::copy(identity.m.begin(), identity.m.begin() + 12, group.w2o);
      std::copy(identity.m.begin(), identity.m.begin() + 12, group.o2w);
      group.mesh = static_cast<rg_uint>(meshes.size());
      group.flags = RG_INSTANCE_IDENTITY | RG_INSTANCE_MERGED;
      snap.instances.push_back(group);
      if (!state.merged->level.triangles.empty()) instanceBounds.back() = state.merged->level.bounds;
    }
    if (transformed)  // the top level's boxes: rg_top_pad bounds |t dir| by them
      for (const Bounds& b : instanceBounds)
        if (b.Valid())
          for (float c : {b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z})
            snap.topExtent = std::max(snap.topExtent, std::fabs(c));
    const auto topStart = Clock::now();
    bvh::TopLevel top = sah ? bvh::BuildTopLevelSah(instanceBounds) : bvh::BuildTopLevelPaper(instanceBounds);
    snap.topPairs.clear();
    snap.topNodes.clear();
    if (ordered) snap.topPairs = bvh::ToPairs(top.nodes, true);
    building += Clock::now() - topStart;
    if (!ordered) snap.topNodes = std::move(top.nodes);
    stats.topRebuilt = 1;
    stats.topNodes = ordered ? snap.topPairs.size() : snap.topNodes.size();
    stats.topSahCost = top.sahCost;
    if (!sah) {
      stats.leaves = top.leaves;
      stats.maxDepth = top.maxDepth;
    }
    snap.topId = NewContentId();
  }
  stats.buildMs = std::chrono::duration<double, std::milli>(building).count();

  if (materialsChanged) {
    snap.materials.clear();
    snap.materials.reserve(scene.Materials().size());
    for (const Material& material : scene.Materials()) snap.materials.push_back(ToDeviceMaterial(material));
  }
  if (lightsChanged) {
    snap.lights.clear();
    snap.lights.reserve(scene.Lights().size());
    for (const Light& light : scene.Lights()) snap.lights.push_back(ToDeviceLight(light));
  }
  snap.world = scene.WorldColor();
  stats.bvhBytes = snap.BvhBytes();
  stats.sceneBytes = snap.SceneBytes();
  snap.source = SceneSnapshot::Source{m_state->id, scene.Uid(), now, choice};

  if (!geometryChanged && !topChanged) return;
  LogInfo("BVH ({}): {} meshes ({} rebuilt), {} instances, {} triangles, {} top and {} bottom nodes, {:.2f} ms",
          DescribeBvh(choice), meshes.size(), stats.meshesRebuilt, instances.size(), stats.triangles, stats.topNodes,
          stats.bottomNodes, stats.buildMs);
  // Cached levels were reported when they were built; a re-render stays quiet.
  if (stats.meshesRebuilt > 0 && (stats.skippedDegenerate > 0 || stats.skippedNonFinite > 0))
    LogWarning("skipped {} degenerate and {} non-finite triangles", stats.skippedDegenerate, stats.skippedNonFinite);
  if (stats.meshesRebuilt > 0 && stats.skippedOutOfRange > 0)
    LogWarning("skipped {} triangles with a coordinate beyond ±{:g} (the intersection tests would overflow)",
               stats.skippedOutOfRange, static_cast<double>(bvh::kMaxCoordinate));
}

}  // namespace rg
