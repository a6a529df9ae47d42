// SPDX-License-Identifier: LGPL-3.0-or-later
// A deliberately naive tracer, the textbook way: Moeller-Trumbore with an
// epsilon on the determinant and on t, a slab test that divides by the
// direction, a fixed epsilon for secondary rays, every triangle tested
// (no BVH, so only the per-primitive methods are judged). The robustness
// tests count where it fails beside ours on the same rays.
#pragma once

#include <rendergirl/scene.h>

#include <cstdint>
#include <limits>
#include <vector>

namespace rg::test {

/// Textbook constants: what a first ray tracer picks.
inline constexpr float kNaiveDetEpsilon = 1e-8f;
inline constexpr float kNaiveTEpsilon = 1e-4f;

/// One naive hit; triangle is UINT32_MAX on a miss.
struct NaiveHit {
  float t = std::numeric_limits<float>::infinity();
  float u = 0.0f, v = 0.0f;
  uint32_t triangle = UINT32_MAX;
};

/// Moeller-Trumbore: rejects |det| < kNaiveDetEpsilon, u < 0, v < 0, u + v > 1
/// and t <= tmin. Writes t, u, v on a hit.
bool NaiveIntersectTriangle(Vec3 org, Vec3 dir, Vec3 a, Vec3 b, Vec3 c, float tmin, float tmax, float& t, float& u,
                            float& v);

/// The textbook slab test (Williams et al. 2005): (lo - o) / d per axis, no
/// care for the NaN of 0 * inf when the origin lies on a slab's plane.
bool NaiveIntersectBox(Vec3 org, Vec3 dir, const Bounds& box, float tmin, float tmax);

/// World-space triangles of a scene (every instance baked, non-finite left out)
/// traced by brute force with NaiveIntersectTriangle; ids are load order.
class NaiveTracer {
 public:
  explicit NaiveTracer(const Scene& scene);
  /// Closest hit in (tmin, tmax).
  NaiveHit Closest(Vec3 org, Vec3 dir, float tmin = kNaiveTEpsilon,
                   float tmax = std::numeric_limits<float>::infinity()) const;

 private:
  struct Tri {
    Vec3 a, b, c;
    uint32_t id;
  };
  std::vector<Tri> m_tris;
};

}  // namespace rg::test
