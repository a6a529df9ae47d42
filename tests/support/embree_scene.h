// SPDX-License-Identifier: LGPL-3.0-or-later
// Embree 3 as the independent reference of the tests (EmbreeReference in
// embree_reference.h) and the speed yardstick of rg_bench: every instance
// baked to world space, load-order triangle ids, the device configuration and
// build quality open, the commit timed, and tracing over ranges so several
// threads can share one scene.
#pragma once

#include <rendergirl/scene.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "shared/rg_types.h"

namespace rg::test {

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

}  // namespace rg::test
