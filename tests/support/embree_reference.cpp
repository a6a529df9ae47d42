// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/embree_reference.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <rendergirl/error.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rg::test {

struct EmbreeReference::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::vector<uint32_t>> primToTriangle;  // per geometry: primID -> load-order id
  std::vector<uint32_t> geomToInstance;
  std::string firstError;  // set by the error callback, which must not throw through Embree

  void ThrowOnError(const char* stage) const {
    if (!firstError.empty()) throw Error(fmt::format("Embree failed in {}: {}", stage, firstError));
  }

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

// A reference that silently dropped geometry would make every comparison
// meaningless, so errors are kept and turned into rg::Error after each stage.
void RecordError(void* user, RTCError code, const char* message) {
  auto* first = static_cast<std::string*>(user);
  if (first->empty()) *first = fmt::format("error {}: {}", static_cast<int>(code), message ? message : "");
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
  rh.ray.time = 0.0f;
  rh.ray.tfar = r.tmax;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

bool SameTriangle(const RgHit& a, const RgHit& b) {
  return a.triangle == b.triangle && a.instance == b.instance;
}

void Note(std::vector<uint64_t>& list, uint64_t ray) {
  if (list.size() < HitComparison::kExamples) list.push_back(ray);
}

}  // namespace

EmbreeReference::EmbreeReference(const Scene& scene) : m_impl(std::make_unique<Impl>()) {
  Impl& d = *m_impl;
  d.device = rtcNewDevice(nullptr);
  if (!d.device) throw Error(fmt::format("rtcNewDevice failed ({})", static_cast<int>(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(d.device, RecordError, &d.firstError);
  d.scene = rtcNewScene(d.device);
  rtcSetSceneFlags(d.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(d.scene, RTC_BUILD_QUALITY_HIGH);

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
        finite = finite && IsFinite(vertices[tri.v[c]]) && IsFinite(p[c]);
      }
      if (!finite) continue;
      world.insert(world.end(), {p[0], p[1], p[2]});
      ids.push_back(mesh.firstTriangle + k);
    }
    if (ids.empty()) continue;
    RTCGeometry geom = rtcNewGeometry(d.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Unshared vertices: each triangle keeps its exact coordinates, which is
    // all Embree's watertight test needs for shared edges to close.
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
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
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
  rtcCommitScene(d.scene);
  d.ThrowOnError("building the scene");
}

EmbreeReference::~EmbreeReference() = default;

std::vector<RgHit> EmbreeReference::Intersect(std::span<const RgRay> rays) const {
  const Impl& d = *m_impl;
  std::vector<RgHit> hits(rays.size());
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
  d.ThrowOnError("rtcIntersect1");
  return hits;
}

std::vector<uint8_t> EmbreeReference::Occluded(std::span<const RgRay> rays) const {
  const Impl& d = *m_impl;
  std::vector<uint8_t> out(rays.size());
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (size_t i = 0; i < rays.size(); ++i) {
    RTCRay ray = ToEmbree(rays[i]).ray;
    rtcOccluded1(d.scene, &context, &ray);
    // Embree marks an occluded ray by setting tfar to -inf.
    out[i] = ray.tfar == -std::numeric_limits<float>::infinity() ? 1 : 0;
  }
  d.ThrowOnError("rtcOccluded1");
  return out;
}

std::string HitComparison::Summary() const {
  return fmt::format(
      "rays {} both-hit {} both-miss {} false-misses {} ({:.1f}/M) false-hits {} ({:.1f}/M) id-disagreements {} "
      "({:.1f}/M) ties {} t-mismatches {}",
      rays, bothHit, bothMiss, falseMisses, PerMillion(falseMisses), falseHits, PerMillion(falseHits), idDisagreements,
      PerMillion(idDisagreements), ties, tMismatch);
}

HitComparison CompareHits(std::span<const RgHit> ours, std::span<const RgHit> reference) {
  if (ours.size() != reference.size())
    throw Error(fmt::format("CompareHits: {} hits against {} reference hits", ours.size(), reference.size()));
  HitComparison c;
  c.rays = ours.size();
  for (size_t i = 0; i < ours.size(); ++i) {
    const RgHit& a = ours[i];
    const RgHit& b = reference[i];
    const bool hitA = a.triangle != RG_INVALID_ID;
    const bool hitB = b.triangle != RG_INVALID_ID;
    if (!hitA && !hitB) {
      ++c.bothMiss;
    } else if (!hitA) {
      ++c.falseMisses;
      Note(c.falseMissRays, i);
    } else if (!hitB) {
      ++c.falseHits;
      Note(c.falseHitRays, i);
    } else {
      ++c.bothHit;
      const double dt = std::fabs(static_cast<double>(a.t) - static_cast<double>(b.t));
      if (SameTriangle(a, b)) {
        if (dt > HitComparison::kTolerance * std::fabs(static_cast<double>(b.t))) {
          ++c.tMismatch;
          Note(c.tMismatchRays, i);
        }
      } else if (dt > HitComparison::kTolerance * std::max(1.0, std::fabs(static_cast<double>(b.t)))) {
        ++c.idDisagreements;
        Note(c.idDisagreementRays, i);
      } else {
        ++c.ties;
      }
    }
  }
  return c;
}

}  // namespace rg::test
