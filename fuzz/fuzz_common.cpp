// SPDX-License-Identifier: LGPL-3.0-or-later
#include "fuzz_common.h"

#include <rendergirl/error.h>
#include <rendergirl/snapshot.h>

#include "support/cpu_reference.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace rg::fuzz {
namespace {

// Rays from outside the bounds at a few vertices and at the centre: the ones
// that meet shared edges and vertices exactly, where modes could disagree.
std::vector<RgRay> AimedRays(const Scene& scene) {
  std::vector<RgRay> rays;
  const Bounds b = scene.WorldBounds();
  if (!b.Valid()) return rays;
  const Vec3 c = b.Centre();
  const float r = Length(b.Extent()) + 1.0f;
  if (!std::isfinite(r)) return rays;
  const Vec3 origins[2] = {c + Vec3{0.3f * r, 0.7f * r, 1.1f * r}, c + Vec3{-1.2f * r, 0.1f * r, -0.4f * r}};
  auto aim = [&](Vec3 o, Vec3 target) {
    const Vec3 d = target - o;
    if (!(Length(d) > 0.0f)) return;
    rays.push_back({o.x, o.y, o.z, 0.0f, d.x, d.y, d.z, INFINITY});
  };
  for (const Vec3& o : origins) aim(o, c);
  const auto& v = scene.Vertices();
  for (const Instance& inst : scene.Instances()) {
    const Mesh& m = scene.Meshes()[inst.mesh];
    for (uint32_t i = 0; i < m.triangleCount && rays.size() < 96; i += 1 + m.triangleCount / 16) {
      const Triangle& t = scene.Triangles()[m.firstTriangle + i];
      const Vec3 p = inst.transform.TransformPoint(v[t.v[0]]);
      const Vec3 q = inst.transform.TransformPoint(v[t.v[1]]);
      if (!std::isfinite(p.x + p.y + p.z + q.x + q.y + q.z)) continue;
      for (const Vec3& o : origins) {
        aim(o, p);
        aim(o, (p + q) * 0.5f);
      }
    }
  }
  return rays;
}

// Beyond this magnitude (world space, after instance transforms) products in
// the slab and triangle tests come close to overflowing float. The builders
// leave out triangles beyond bvh::kMaxCoordinate in object space (the 1e32 case
// in fuzz/regressions/scene/ found that), but a huge or tiny instance scale can
// still push a ray's object-space origin that far; hits are still checked for
// well-formedness there, not for agreement.
constexpr float kAgreementRange = 1e15f;

bool ModesMustAgree(const Scene& scene) {
  const auto& v = scene.Vertices();
  for (const Instance& inst : scene.Instances()) {
    for (float m : inst.transform.m)
      if (std::fabs(m) > kAgreementRange || (m != 0.0f && std::fabs(m) < 1.0f / kAgreementRange)) return false;
    const Mesh& mesh = scene.Meshes()[inst.mesh];
    for (uint32_t i = 0; i < mesh.triangleCount; ++i)
      for (uint32_t k : scene.Triangles()[mesh.firstTriangle + i].v) {
        const Vec3 p = inst.transform.TransformPoint(v[k]);
        // Non-finite vertices are skipped by the builders alike; only huge finite ones matter.
        if (IsFinite(p) &&
            (std::fabs(p.x) > kAgreementRange || std::fabs(p.y) > kAgreementRange || std::fabs(p.z) > kAgreementRange))
          return false;
      }
  }
  return true;
}

// What a failure needs to be reproduced by hand: the scene and the ray.
void DumpScene(const Scene& scene, const RgRay& r, const RgHit& a, const RgHit& b) {
  std::fprintf(stderr, "ray (%.9g %.9g %.9g) dir (%.9g %.9g %.9g) t (%.9g, %.9g)\n", r.ox, r.oy, r.oz, r.dx, r.dy,
               r.dz, r.tmin, r.tmax);
  std::fprintf(stderr, "sah: tri %u inst %u t %.9g; other: tri %u inst %u t %.9g\n", a.triangle, a.instance, a.t, b.triangle,
               b.instance, b.t);
  for (size_t i = 0; i < scene.Vertices().size() && i < 64; ++i) {
    const Vec3 v = scene.Vertices()[i];
    std::fprintf(stderr, "v%zu %.9g %.9g %.9g\n", i, v.x, v.y, v.z);
  }
  for (size_t i = 0; i < scene.Triangles().size() && i < 64; ++i) {
    const Triangle& t = scene.Triangles()[i];
    std::fprintf(stderr, "f%zu %u %u %u\n", i, t.v[0], t.v[1], t.v[2]);
  }
  for (const Instance& inst : scene.Instances()) {
    std::fprintf(stderr, "instance mesh %u:", inst.mesh);
    for (float m : inst.transform.m) std::fprintf(stderr, " %.9g", m);
    std::fprintf(stderr, "\n");
  }
  for (const Mesh& m : scene.Meshes()) std::fprintf(stderr, "mesh first %u count %u\n", m.firstTriangle, m.triangleCount);
}

}  // namespace

void Require(bool ok, const std::string& what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz check failed: %s\n", what.c_str());
  std::abort();
}

void CheckSceneInvariants(const Scene& scene) {
  const size_t nv = scene.Vertices().size(), nn = scene.Normals().size(), nm = scene.Materials().size();
  Require(nm >= 1, "the default material is present");
  for (const Triangle& t : scene.Triangles()) {
    for (int k = 0; k < 3; ++k) {
      Require(t.v[k] < nv, "triangle vertex index in range");
      Require(t.n[k] >= -1 && (t.n[k] < 0 || static_cast<size_t>(t.n[k]) < nn), "triangle normal index in range");
    }
    Require(t.material < nm, "triangle material index in range");
  }
  for (const Mesh& m : scene.Meshes())
    Require(static_cast<uint64_t>(m.firstTriangle) + m.triangleCount <= scene.Triangles().size(),
            "mesh range inside the triangle buffer");
  for (const Instance& i : scene.Instances()) {
    Require(i.mesh < scene.Meshes().size(), "instance mesh in range");
    Require(i.transform.IsFinite(), "instance transform finite");
  }
}

void CheckTracing(const Scene& scene, std::span<const RgRay> extraRays) {
  std::vector<RgRay> rays = AimedRays(scene);
  rays.insert(rays.end(), extraRays.begin(), extraRays.end());
  const uint64_t triangleCount = scene.Triangles().size();
  std::vector<RgHit> first;
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Paper, BvhMode::Ordered, BvhMode::Wide}) {
    SnapshotBuilder builder;
    SceneSnapshot snapshot;
    try {
      snapshot = builder.Build(scene, mode);
    } catch (const Error&) {
      // A refusal with a message is a valid answer to any input; nothing to trace then.
      return;
    }
    std::vector<RgHit> hits = test::CpuTrace(snapshot, rays);
    for (size_t i = 0; i < hits.size(); ++i) {
      const RgHit& h = hits[i];
      const RgRay& r = rays[i];
      if (h.triangle != RG_INVALID_ID) {
        Require(h.triangle < triangleCount, "hit triangle id in range");
        Require(h.instance < scene.Instances().size(), "hit instance in range");
        Require(!std::isnan(h.t) && h.t >= r.tmin && h.t <= r.tmax, "hit t inside [tmin, tmax]");
        Require(!std::isnan(h.u) && !std::isnan(h.v), "hit barycentrics are numbers");
      } else {
        Require(h.instance == RG_INVALID_ID, "a miss names no instance");
      }
    }
    if (first.empty()) {
      first = std::move(hits);
      continue;
    }
    if (!ModesMustAgree(scene)) continue;
    for (size_t i = 0; i < hits.size(); ++i) {
      const bool hitA = first[i].triangle != RG_INVALID_ID, hitB = hits[i].triangle != RG_INVALID_ID;
      if (hitA != hitB) DumpScene(scene, rays[i], first[i], hits[i]);
      Require(hitA == hitB, std::string("sah and ") + BvhModeName(mode) + " agree on hit or miss, ray " +
                                std::to_string(i));
      if (hitA && first[i].t != hits[i].t) DumpScene(scene, rays[i], first[i], hits[i]);
      if (hitA) Require(first[i].t == hits[i].t, std::string("sah and ") + BvhModeName(mode) + " agree on t");
    }
  }
}

}  // namespace rg::fuzz
