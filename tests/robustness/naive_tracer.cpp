// SPDX-License-Identifier: LGPL-3.0-or-later
#include "naive_tracer.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace rg::test {

bool NaiveIntersectTriangle(Vec3 org, Vec3 dir, Vec3 a, Vec3 b, Vec3 c, float tmin, float tmax, float& t, float& u,
                            float& v) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 p = Cross(dir, e2);
  const float det = Dot(e1, p);
  if (std::fabs(det) < kNaiveDetEpsilon) return false;
  const float inv = 1.0f / det;
  const Vec3 s = org - a;
  const float uu = Dot(s, p) * inv;
  if (uu < 0.0f || uu > 1.0f) return false;
  const Vec3 q = Cross(s, e1);
  const float vv = Dot(dir, q) * inv;
  if (vv < 0.0f || uu + vv > 1.0f) return false;
  const float tt = Dot(e2, q) * inv;
  if (!(tt > tmin && tt < tmax)) return false;
  t = tt;
  u = uu;
  v = vv;
  return true;
}

bool NaiveIntersectBox(Vec3 org, Vec3 dir, const Bounds& box, float tmin, float tmax) {
  // Williams et al. 2005, as most tutorials copy it.
  auto slab = [](float o, float d, float lo, float hi, float& t0, float& t1) {
    const float inv = 1.0f / d;
    t0 = (lo - o) * inv;
    t1 = (hi - o) * inv;
    if (t0 > t1) std::swap(t0, t1);
  };
  float t0, t1, ty0, ty1, tz0, tz1;
  slab(org.x, dir.x, box.lo.x, box.hi.x, t0, t1);
  slab(org.y, dir.y, box.lo.y, box.hi.y, ty0, ty1);
  if (t0 > ty1 || ty0 > t1) return false;
  if (ty0 > t0) t0 = ty0;
  if (ty1 < t1) t1 = ty1;
  slab(org.z, dir.z, box.lo.z, box.hi.z, tz0, tz1);
  if (t0 > tz1 || tz0 > t1) return false;
  if (tz0 > t0) t0 = tz0;
  if (tz1 < t1) t1 = tz1;
  return t0 < tmax && t1 > tmin;
}

NaiveTracer::NaiveTracer(const Scene& scene) {
  const auto& v = scene.Vertices();
  for (const Instance& inst : scene.Instances()) {
    const Mesh& m = scene.Meshes()[inst.mesh];
    for (uint32_t i = 0; i < m.triangleCount; ++i) {
      const Triangle& t = scene.Triangles()[m.firstTriangle + i];
      Tri w{inst.transform.TransformPoint(v[t.v[0]]), inst.transform.TransformPoint(v[t.v[1]]),
            inst.transform.TransformPoint(v[t.v[2]]), m.firstTriangle + i};
      if (IsFinite(w.a) && IsFinite(w.b) && IsFinite(w.c)) m_tris.push_back(w);
    }
  }
}

NaiveHit NaiveTracer::Closest(Vec3 org, Vec3 dir, float tmin, float tmax) const {
  NaiveHit best;
  best.t = tmax;
  for (const Tri& tri : m_tris) {
    float t, u, v;
    if (NaiveIntersectTriangle(org, dir, tri.a, tri.b, tri.c, tmin, best.t, t, u, v)) {
      best = {t, u, v, tri.id};
    }
  }
  if (best.triangle == UINT32_MAX) best.t = std::numeric_limits<float>::infinity();
  return best;
}

}  // namespace rg::test
