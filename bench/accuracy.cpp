// SPDX-License-Identifier: LGPL-3.0-or-later
// `rg_bench accuracy`: every speed figure of ours is quoted next to how often
// our hits disagree with an independent tracer on the very same rays.
#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <rendergirl/defaults.h>

#include "accuracy_fields.h"
#include "support/embree_reference.h"
#include "support/embree_scene.h"
#include "experiments.h"

namespace rg::bench {

void SetHitFields(Row& row, const HitComparison& c) {
  row.Set("rays", c.rays);
  row.Set("both_hit", c.bothHit);
  row.Set("both_miss", c.bothMiss);
  row.Set("false_misses", c.falseMisses);
  row.Set("false_hits", c.falseHits);
  row.Set("id_disagreements", c.idDisagreements);
  row.Set("ties", c.ties);
  row.Set("t_mismatches", c.tMismatch);
  row.Set("false_misses_per_million", c.PerMillion(c.falseMisses));
  row.Set("false_hits_per_million", c.PerMillion(c.falseHits));
  row.Set("id_disagreements_per_million", c.PerMillion(c.idDisagreements));
  row.Set("ties_per_million", c.PerMillion(c.ties));
  row.Set("t_mismatches_per_million", c.PerMillion(c.tMismatch));
}

void SetShadowFields(Row& row, std::span<const RgHit> ours, std::span<const uint8_t> embree) {
  uint64_t oursOnly = 0, embreeOnly = 0, occludedOurs = 0, occludedEmbree = 0;
  for (size_t i = 0; i < ours.size(); ++i) {
    const bool a = ours[i].triangle != RG_INVALID_ID, b = embree[i] != 0;
    occludedOurs += a;
    occludedEmbree += b;
    oursOnly += a && !b;
    embreeOnly += b && !a;
  }
  const uint64_t n = ours.size();
  auto perMillion = [n](uint64_t k) { return n ? 1e6 * static_cast<double>(k) / static_cast<double>(n) : 0.0; };
  row.Set("shadow_rays", n);
  row.Set("shadow_occluded_ours", occludedOurs);
  row.Set("shadow_occluded_embree", occludedEmbree);
  row.Set("shadow_disagreements", oursOnly + embreeOnly);
  row.Set("shadow_occluded_only_ours", oursOnly);
  row.Set("shadow_occluded_only_embree", embreeOnly);
  row.Set("shadow_disagreements_per_million", perMillion(oursOnly + embreeOnly));
}

void RunAccuracy(const CommonOptions& common, const SceneOptions& o) {
  RowSink sink(common.out);
  Scene scene = LoadScene(o.scene);
  const Camera camera = MakeCamera(scene, o.camera, o.width, o.height);
  const Light light = DefaultLight(camera, scene.WorldBounds());
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = builder.Build(scene, ParseBvhMode(o.bvh), o.spatialSplits);
  OpenRenderer open(common.device);
  Renderer& renderer = open.Get();

  const std::vector<RgRay> primary = CameraRays(camera, o.width, o.height);
  const std::vector<RgHit> ours = renderer.Trace(snapshot, primary);
  // Embree in robust mode at high quality: the reference the device tests use.
  EmbreeOptions eo;
  EmbreeScene embree(scene, eo);
  std::vector<RgHit> reference(primary.size());
  ParallelChunks(2, primary.size(), 4096, [&](size_t b, size_t e) {
    embree.Intersect(std::span(primary).subspan(b, e - b), std::span(reference).subspan(b, e - b));
  });
  embree.CheckErrors("rtcIntersect1");
  const HitComparison cmp = CompareHits(ours, reference);

  // Shadow rays start from our hit points: the rays our renderer would trace.
  const std::vector<RgRay> shadow = ShadowRays(snapshot, primary, ours, light.position);
  const std::vector<RgHit> oursShadow = renderer.Trace(snapshot, shadow, true);
  std::vector<uint8_t> embreeShadow(shadow.size());
  ParallelChunks(2, shadow.size(), 4096, [&](size_t b, size_t e) {
    embree.Occluded(std::span(shadow).subspan(b, e - b), std::span(embreeShadow).subspan(b, e - b));
  });
  embree.CheckErrors("rtcOccluded1");

  Row row = BaseRow("accuracy", open.DeviceName(), o.scene);
  row.Set("platform", renderer.Device().platform);
  row.Set("bvh", o.bvh);
  row.Set("spatial_splits", snapshot.stats.spatialSplits);
  row.Set("width", o.width);
  row.Set("height", o.height);
  SetCamera(row, camera);
  row.Set("light_pos", light.position);
  row.Set("triangles", snapshot.stats.triangles);
  row.Set("embree_triangles", embree.TriangleCount());
  row.Set("reference", fmt::format("embree {} robust, build quality high", RTC_VERSION_STRING));
  SetHitFields(row, cmp);
  SetShadowFields(row, oursShadow, embreeShadow);
  sink.Emit(row);
}

}  // namespace rg::bench
