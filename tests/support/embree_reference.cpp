// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/embree_reference.h"

#include "support/embree_scene.h"

#include <fmt/format.h>
#include <rendergirl/error.h>

#include <algorithm>
#include <cmath>

namespace rg::test {

// The tests' reference is the benchmarks' Embree scene with its defaults:
// robust mode, high build quality, Embree's own threading.
struct EmbreeReference::Impl {
  explicit Impl(const Scene& scene) : embree(scene, EmbreeOptions{}) {}
  EmbreeScene embree;
};

namespace {

bool SameTriangle(const RgHit& a, const RgHit& b) {
  return a.triangle == b.triangle && a.instance == b.instance;
}

void Note(std::vector<uint64_t>& list, uint64_t ray) {
  if (list.size() < HitComparison::kExamples) list.push_back(ray);
}

}  // namespace

EmbreeReference::EmbreeReference(const Scene& scene) : m_impl(std::make_unique<Impl>(scene)) {
  m_triangleCount = m_impl->embree.TriangleCount();
}

EmbreeReference::~EmbreeReference() = default;

std::vector<RgHit> EmbreeReference::Intersect(std::span<const RgRay> rays) const {
  std::vector<RgHit> hits(rays.size());
  m_impl->embree.Intersect(rays, hits);
  m_impl->embree.CheckErrors("rtcIntersect1");
  return hits;
}

std::vector<uint8_t> EmbreeReference::Occluded(std::span<const RgRay> rays) const {
  std::vector<uint8_t> out(rays.size());
  m_impl->embree.Occluded(rays, out);
  m_impl->embree.CheckErrors("rtcOccluded1");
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
