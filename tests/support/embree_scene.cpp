// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/embree_scene.h"

#include "bvh/bvh_builder.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <rendergirl/error.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>


namespace rg::test {

namespace {

// Filled by the error callback, which must not throw through Embree.
struct ErrorLog {
  std::mutex mutex;
  std::string first;
};

}  // namespace

struct EmbreeScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::vector<uint32_t>> primToTriangle;  // per geometry: primID -> load-order id
  std::vector<uint32_t> geomToInstance;
  mutable ErrorLog errors;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

// A reference that silently dropped geometry would make every comparison
// and every timing meaningless, so errors are kept and thrown after each stage.
void RecordError(void* user, RTCError code, const char* message) {
  auto* log = static_cast<ErrorLog*>(user);
  std::lock_guard lock(log->mutex);
  if (log->first.empty()) log->first = fmt::format("error {}: {}", static_cast<int>(code), message ? message : "");
}

RTCBuildQuality ParseQuality(const std::string& q) {
  if (q == "low") return RTC_BUILD_QUALITY_LOW;
  if (q == "medium") return RTC_BUILD_QUALITY_MEDIUM;
  if (q == "high") return RTC_BUILD_QUALITY_HIGH;
  throw Error(fmt::format("Embree build quality '{}' is not low, medium or high", q));
}

RTCRayHit ToEmbree(const RgRay& r) {
  RTCRayHit rh{};
  rh.ray.org_x = r.ox;
  rh.ray.org_y = r.oy;
  rh.ray.org_z = r.oz;
  rh.ray.tnear = r.tmin;
  rh.ray.dir_x = r.dx;
  rh.ray.dir_y = r.dy;
  rh.ray.dir_z = r.dz;
  rh.ray.tfar = r.tmax;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace

EmbreeScene::EmbreeScene(const Scene& scene, const EmbreeOptions& options) : m_impl(std::make_unique<Impl>()) {
  Impl& d = *m_impl;
  const RTCBuildQuality quality = ParseQuality(options.quality);
  d.device = rtcNewDevice(options.deviceConfig.empty() ? nullptr : options.deviceConfig.c_str());
  if (!d.device)
    throw Error(fmt::format("rtcNewDevice(\"{}\") failed ({})", options.deviceConfig,
                            static_cast<int>(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(d.device, RecordError, &d.errors);
  d.scene = rtcNewScene(d.device);
  if (options.robust) rtcSetSceneFlags(d.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(d.scene, quality);

  const auto& vertices = scene.Vertices();
  const auto& triangles = scene.Triangles();
  const auto& instances = scene.Instances();
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    const Mesh& mesh = scene.Meshes().at(inst.mesh);
    const bool identity = inst.transform.IsIdentity();
    std::vector<Vec3> world;
    std::vector<uint32_t> ids;
    world.reserve(static_cast<size_t>(mesh.triangleCount) * 3);
    ids.reserve(mesh.triangleCount);
    for (uint32_t k = 0; k < mesh.triangleCount; ++k) {
      const Triangle& tri = triangles[mesh.firstTriangle + k];
      Vec3 p[3];
      bool finite = true;
      for (int c = 0; c < 3; ++c) {
        p[c] = identity ? vertices[tri.v[c]] : inst.transform.TransformPoint(vertices[tri.v[c]]);
        const Vec3& v = vertices[tri.v[c]];
        finite = finite && IsFinite(v) && IsFinite(p[c]) && std::fabs(v.x) <= bvh::kMaxCoordinate &&
                 std::fabs(v.y) <= bvh::kMaxCoordinate && std::fabs(v.z) <= bvh::kMaxCoordinate;
      }
      if (!finite) continue;
      world.insert(world.end(), {p[0], p[1], p[2]});
      ids.push_back(mesh.firstTriangle + k);
    }
    if (ids.empty()) continue;
    RTCGeometry geom = rtcNewGeometry(d.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Unshared vertices: each triangle keeps its exact world coordinates,
    // which is all Embree's watertight test needs for shared edges to close.
    auto* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), world.size()));
    auto* ib = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), ids.size()));
    for (size_t v = 0; v < world.size(); ++v) {
      vb[3 * v + 0] = world[v].x;
      vb[3 * v + 1] = world[v].y;
      vb[3 * v + 2] = world[v].z;
    }
    for (size_t t = 0; t < ids.size() * 3; ++t) ib[t] = static_cast<uint32_t>(t);
    rtcSetGeometryBuildQuality(geom, quality);
    rtcCommitGeometry(geom);
    const uint32_t geomId = rtcAttachGeometry(d.scene, geom);
    rtcReleaseGeometry(geom);
    if (d.primToTriangle.size() <= geomId) {
      d.primToTriangle.resize(geomId + 1);
      d.geomToInstance.resize(geomId + 1, RG_INVALID_ID);
    }
    m_triangleCount += ids.size();
    d.primToTriangle[geomId] = std::move(ids);
    d.geomToInstance[geomId] = i;
  }
  CheckErrors("adding geometry");
  // Only the commit is timed: it is Embree's BVH build, the counterpart of
  // our SnapshotBuilder; copying vertices into its buffers is setup.
  const auto start = std::chrono::steady_clock::now();
  rtcCommitScene(d.scene);
  m_commitMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  CheckErrors("rtcCommitScene");
}

EmbreeScene::~EmbreeScene() = default;

void EmbreeScene::CheckErrors(const char* stage) const {
  std::lock_guard lock(m_impl->errors.mutex);
  if (!m_impl->errors.first.empty()) throw Error(fmt::format("Embree failed in {}: {}", stage, m_impl->errors.first));
}

void EmbreeScene::Intersect(std::span<const RgRay> rays, std::span<RgHit> hits) const {
  const Impl& d = *m_impl;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (size_t i = 0; i < rays.size(); ++i) {
    RTCRayHit rh = ToEmbree(rays[i]);
    rtcIntersect1(d.scene, &context, &rh);
    RgHit h{};
    h.t = std::numeric_limits<float>::infinity();
    h.triangle = h.instance = h.slot = RG_INVALID_ID;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      h.t = rh.ray.tfar;
      h.u = rh.hit.u;
      h.v = rh.hit.v;
      h.triangle = d.primToTriangle[rh.hit.geomID][rh.hit.primID];
      h.instance = d.geomToInstance[rh.hit.geomID];
    }
    hits[i] = h;
  }
}

void EmbreeScene::Occluded(std::span<const RgRay> rays, std::span<uint8_t> occluded) const {
  const Impl& d = *m_impl;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (size_t i = 0; i < rays.size(); ++i) {
    RTCRay ray = ToEmbree(rays[i]).ray;
    rtcOccluded1(d.scene, &context, &ray);
    // Embree marks an occluded ray by setting tfar to -inf.
    occluded[i] = ray.tfar == -std::numeric_limits<float>::infinity() ? 1 : 0;
  }
}

void ParallelChunks(uint32_t threads, size_t count, size_t chunk, const std::function<void(size_t, size_t)>& fn) {
  chunk = std::max<size_t>(chunk, 1);
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (;;) {
      size_t begin = next.fetch_add(chunk);
      if (begin >= count) return;
      fn(begin, std::min(count, begin + chunk));
    }
  };
  if (threads <= 1) {
    worker();
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (uint32_t t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

}  // namespace rg::test
