// SPDX-License-Identifier: LGPL-3.0-or-later
// Embree 3 as the reference and the speed yardstick of rg_bench. A bench-local
// copy of the ideas in tests/support/embree_reference.cpp (same baking of
// instances, same id mapping, same comparison rules), with the device
// configuration and build quality open, the commit timed, and tracing over
// ranges so several threads can share one scene.
#pragma once

#include <rendergirl/scene.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "shared/rg_types.h"

namespace rg::bench {

/// How the Embree scene is made.
struct EmbreeOptions {
  std::string deviceConfig;  ///< rtcNewDevice string, e.g. "threads=1"; empty for Embree's default
  /// "low", "medium" or "high" (RTC_BUILD_QUALITY_*).
  std::string quality = "high";
  /// RTC_SCENE_FLAG_ROBUST: watertight traversal, the fair match for ours.
  bool robust = true;
};

/// An Embree scene equivalent to an rg::Scene: every instance's triangles
/// baked to world space, non-finite triangles left out as the builders do.
class EmbreeScene {
 public:
  /// Builds the scene; CommitMs() is the time rtcCommitScene took.
  EmbreeScene(const Scene& scene, const EmbreeOptions& options);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  /// Closest hits of rays[i] into hits[i] (load-order triangle id and
  /// instance; misses t = +inf, ids RG_INVALID_ID). Safe to call from several
  /// threads on disjoint ranges.
  void Intersect(std::span<const RgRay> rays, std::span<RgHit> hits) const;
  /// occluded[i] = 1 when something lies on rays[i]'s segment. Thread-safe like Intersect.
  void Occluded(std::span<const RgRay> rays, std::span<uint8_t> occluded) const;
  /// Throws rg::Error when Embree reported an error since construction.
  void CheckErrors(const char* stage) const;
  /// Milliseconds of rtcCommitScene (the BVH build) on the steady clock.
  double CommitMs() const { return m_commitMs; }
  /// Triangles handed to Embree.
  uint64_t TriangleCount() const { return m_triangleCount; }

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  double m_commitMs = 0.0;
  uint64_t m_triangleCount = 0;
};

/// Runs fn(begin, end) over [0, count) in chunks on `threads` std::threads
/// (the calling thread alone when threads is 1); chunks are taken from a
/// shared counter so a slow region of the image does not idle a thread.
void ParallelChunks(uint32_t threads, size_t count, size_t chunk, const std::function<void(size_t, size_t)>& fn);

/// How one set of hits differs from a reference, ray by ray (the rules of
/// tests/support/embree_reference.cpp CompareHits).
struct HitComparison {
  uint64_t rays = 0;
  uint64_t bothHit = 0;
  uint64_t bothMiss = 0;
  uint64_t falseMisses = 0;      ///< we miss, the reference hits
  uint64_t falseHits = 0;        ///< we hit, the reference misses
  uint64_t idDisagreements = 0;  ///< other triangle or instance and |dt| > kTolerance * max(1, t)
  uint64_t ties = 0;             ///< other triangle at the same t (shared edges, coplanar duplicates)
  uint64_t tMismatch = 0;        ///< same triangle, |dt| > kTolerance * t
  /// Relative t tolerance.
  static constexpr double kTolerance = 1e-4;
  /// count per million rays.
  double PerMillion(uint64_t count) const { return rays ? 1e6 * static_cast<double>(count) / rays : 0.0; }
};

/// Compares `ours` with `reference` (same rays, same order).
HitComparison CompareHits(std::span<const RgHit> ours, std::span<const RgHit> reference);

}  // namespace rg::bench
