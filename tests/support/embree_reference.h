// SPDX-License-Identifier: LGPL-3.0-or-later
// Embree 3 as the independent reference for closest and any hits: robust
// (watertight) mode, high build quality, every instance baked to world space.
#pragma once

#include <rendergirl/scene.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "shared/rg_types.h"

namespace rg::test {

/// Embree scene equivalent to an rg::Scene, answering in RgHit terms.
class EmbreeReference {
 public:
  /// Bakes every instance's triangles to world space (Instance::transform);
  /// triangles with a non-finite vertex are left out, as the BVH builders do.
  explicit EmbreeReference(const Scene& scene);
  ~EmbreeReference();
  EmbreeReference(const EmbreeReference&) = delete;
  EmbreeReference& operator=(const EmbreeReference&) = delete;

  /// Closest hits in (tmin, tmax): t, u, v, load-order triangle id and
  /// instance; misses are t = +inf and ids RG_INVALID_ID. slot is RG_INVALID_ID.
  std::vector<RgHit> Intersect(std::span<const RgRay> rays) const;
  /// 1 where something lies on the ray segment, else 0.
  std::vector<uint8_t> Occluded(std::span<const RgRay> rays) const;
  /// Triangles handed to Embree.
  uint64_t TriangleCount() const { return m_triangleCount; }

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  uint64_t m_triangleCount = 0;
};

/// Counts of how one set of hits differs from a reference, ray by ray.
struct HitComparison {
  uint64_t rays = 0;
  uint64_t bothHit = 0;
  uint64_t bothMiss = 0;
  uint64_t falseMisses = 0;      ///< we miss, the reference hits
  uint64_t falseHits = 0;        ///< we hit, the reference misses
  uint64_t idDisagreements = 0;  ///< both hit other triangles (or instances) at clearly different t
  uint64_t ties = 0;             ///< both hit other triangles at the same t (shared edges and vertices)
  uint64_t tMismatch = 0;        ///< same triangle, t differs by more than kTolerance relative
  /// Up to kExamples ray indices of each kind of disagreement, for messages.
  std::vector<uint64_t> falseMissRays, falseHitRays, idDisagreementRays, tMismatchRays;

  /// Relative t tolerance (of max(1, t) for ties, of t for tMismatch).
  static constexpr double kTolerance = 1e-4;
  static constexpr size_t kExamples = 8;

  /// count per million rays.
  double PerMillion(uint64_t count) const { return rays ? 1e6 * static_cast<double>(count) / rays : 0.0; }
  /// One line with every count, for logs.
  std::string Summary() const;
};

/// Compares `ours` with `reference` (same length, same rays).
HitComparison CompareHits(std::span<const RgHit> ours, std::span<const RgHit> reference);

}  // namespace rg::test
