// SPDX-License-Identifier: LGPL-3.0-or-later
// The accuracy fields, shared by the `accuracy` and `embree` rows so a speed
// figure and its accuracy are always named alike.
#pragma once

#include <span>

#include "bench_common.h"
#include "support/embree_reference.h"
#include "support/embree_scene.h"

namespace rg::bench {

// The Embree scene and the hit comparison are the tests' (tests/support), so
// benchmarks and tests judge hits by one set of rules.
using test::CompareHits;
using test::EmbreeOptions;
using test::EmbreeScene;
using test::HitComparison;
using test::ParallelChunks;

/// rays, both_hit, both_miss, false_misses, false_hits, id_disagreements,
/// ties, t_mismatches and each of the last five per million rays.
void SetHitFields(Row& row, const HitComparison& comparison);

/// shadow_rays, shadow_occluded_ours/_embree, shadow_disagreements (and by
/// side) and shadow_disagreements_per_million, from any-hit results.
void SetShadowFields(Row& row, std::span<const RgHit> ours, std::span<const uint8_t> embree);

}  // namespace rg::bench
