// SPDX-License-Identifier: LGPL-3.0-or-later
// `rg_bench embree`: Embree on the CPU and our kernels on an OpenCL device,
// same rays, same scene; and our SAH build against Embree's builders.
#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <rendergirl/defaults.h>

#include <thread>

#include "accuracy_fields.h"
#include "support/embree_reference.h"
#include "support/embree_scene.h"
#include "experiments.h"

namespace rg::bench {

namespace {

// ours / embree, both in rays per second: > 1 means we are faster.
double Ratio(double ours, double embree) {
  return embree > 0.0 ? ours / embree : std::numeric_limits<double>::quiet_NaN();
}

void EmitTraceRow(RowSink& sink, const CommonOptions& common, const EmbreeCompareOptions& opt, const Scene& scene,
                  const SceneSnapshot& snapshot, OpenRenderer& open) {
  const SceneOptions& o = opt.scene;
  Renderer& renderer = open.Get();
  const Camera camera = MakeCamera(scene, o.camera, o.width, o.height);
  const Light light = DefaultLight(camera, scene.WorldBounds());
  const std::vector<RgRay> primary = CameraRays(camera, o.width, o.height);

  EmbreeOptions eo;
  eo.quality = opt.embreeQuality;
  EmbreeScene embree(scene, eo);
  std::vector<RgHit> embreeHits(primary.size());
  auto embreePrimary = [&](uint32_t threads) {
    ParallelChunks(threads, primary.size(), opt.chunk, [&](size_t b, size_t e) {
      embree.Intersect(std::span(primary).subspan(b, e - b), std::span(embreeHits).subspan(b, e - b));
    });
  };
  // The first Trace uploads the scene; the renderer keeps it while the
  // snapshot's content hash matches, so the timed calls upload only rays. Ours
  // trace into one reused vector, as Embree writes into embreeHits.
  std::vector<RgHit> ours;
  auto [e1pMs, e2pMs, opMs] = TimeInTurns(
      common.repeat, [&] { embreePrimary(1); }, [&] { embreePrimary(2); },
      [&] { renderer.Trace(snapshot, primary, ours); });
  embree.CheckErrors("rtcIntersect1");
  const Timing e1p = Summarize(e1pMs), e2p = Summarize(e2pMs), op = Summarize(opMs);
  RenderSettings traceSettings;
  traceSettings.width = o.width;
  traceSettings.height = o.height;
  traceSettings.SetBvh(snapshot.bvh);
  const Timing ok = Summarize(renderer.TimeTraceOnly(snapshot, camera, traceSettings, common.repeat));

  // Shadow rays from our hit points toward the default light, as shading makes them.
  const std::vector<RgRay> shadow = ShadowRays(snapshot, primary, ours, light.position);
  std::vector<uint8_t> embreeOccluded(shadow.size());
  auto embreeShadow = [&](uint32_t threads) {
    ParallelChunks(threads, shadow.size(), opt.chunk, [&](size_t b, size_t e) {
      embree.Occluded(std::span(shadow).subspan(b, e - b), std::span(embreeOccluded).subspan(b, e - b));
    });
  };
  std::vector<RgHit> oursShadow;
  auto [e1sMs, e2sMs, osMs] = TimeInTurns(
      common.repeat, [&] { embreeShadow(1); }, [&] { embreeShadow(2); },
      [&] { renderer.Trace(snapshot, shadow, oursShadow, true); });
  embree.CheckErrors("rtcOccluded1");
  const Timing e1s = Summarize(e1sMs), e2s = Summarize(e2sMs), os = Summarize(osMs);

  Row row = BaseRow("embree", open.DeviceName(), o.scene);
  row.Set("platform", renderer.Device().platform);
  row.Set("bvh", o.bvh);
  row.Set("spatial_splits", snapshot.stats.spatialSplits);
  row.Set("references", snapshot.stats.references);
  row.Set("width", o.width);
  row.Set("height", o.height);
  row.Set("repeat", common.repeat);
  SetCamera(row, camera);
  row.Set("light_pos", light.position);
  row.Set("triangles", snapshot.stats.triangles);
  row.Set("embree_version", RTC_VERSION_STRING);
  row.Set("embree_robust", true);
  row.Set("embree_build_quality", opt.embreeQuality);
  row.Set("embree_api", "rtcIntersect1 / rtcOccluded1, one ray per call");
  row.Set("embree_chunk_rays", opt.chunk);
  row.Set("host_threads", std::thread::hardware_concurrency());
  row.Set("primary_rays", static_cast<uint64_t>(primary.size()));
  row.Set("shadow_rays_traced", static_cast<uint64_t>(shadow.size()));
  row.SetTiming("embree_1t_primary_ms", e1p);
  row.SetTiming("embree_2t_primary_ms", e2p);
  row.SetTiming("embree_1t_shadow_ms", e1s);
  row.SetTiming("embree_2t_shadow_ms", e2s);
  row.SetTiming("ours_primary_ms", op);
  row.SetTiming("ours_shadow_ms", os);
  row.SetTiming("ours_primary_kernel_ms", ok);
  row.Set("ours_timing",
          "ours_primary/shadow: host clock around Renderer::Trace, so ray upload, hit readback and the snapshot "
          "hash are included; ours_primary_kernel: profiled kernel time of Renderer::TimeTraceOnly (rays made on "
          "the device)");
  const double e1pM = MraysPerSecond(primary.size(), e1p.median), e2pM = MraysPerSecond(primary.size(), e2p.median);
  const double e1sM = MraysPerSecond(shadow.size(), e1s.median), e2sM = MraysPerSecond(shadow.size(), e2s.median);
  const double opM = MraysPerSecond(primary.size(), op.median), osM = MraysPerSecond(shadow.size(), os.median);
  const double okM = MraysPerSecond(primary.size(), ok.median);
  row.Set("embree_1t_primary_mrays_s", e1pM);
  row.Set("embree_2t_primary_mrays_s", e2pM);
  row.Set("embree_1t_shadow_mrays_s", e1sM);
  row.Set("embree_2t_shadow_mrays_s", e2sM);
  row.Set("ours_primary_mrays_s", opM);
  row.Set("ours_shadow_mrays_s", osM);
  row.Set("ours_primary_kernel_mrays_s", okM);
  row.Set("ratio_ours_to_embree_1t_primary", Ratio(opM, e1pM));
  row.Set("ratio_ours_to_embree_2t_primary", Ratio(opM, e2pM));
  row.Set("ratio_ours_to_embree_1t_shadow", Ratio(osM, e1sM));
  row.Set("ratio_ours_to_embree_2t_shadow", Ratio(osM, e2sM));
  row.Set("ratio_ours_kernel_to_embree_2t_primary", Ratio(okM, e2pM));
  // The accuracy of the rays just timed, beside the speed.
  SetHitFields(row, CompareHits(ours, embreeHits));
  SetShadowFields(row, oursShadow, embreeOccluded);
  sink.Emit(row);
}

void EmitBuildRow(RowSink& sink, const CommonOptions& common, const EmbreeCompareOptions& opt, const Scene& scene,
                  const std::string& deviceName) {
  std::vector<double> wallMs, bvhMs;
  SceneSnapshot snapshot;
  auto ourBuild = [&] {
    // A fresh builder each time: its cache would otherwise make rebuilds free.
    SnapshotBuilder builder;
    auto start = std::chrono::steady_clock::now();
    snapshot = builder.Build(scene, BvhMode::Sah);
    return MsSince(start);
  };
  ourBuild();
  for (uint32_t i = 0; i < common.repeat; ++i) {
    wallMs.push_back(ourBuild());
    bvhMs.push_back(snapshot.stats.buildMs);
  }
  auto embreeBuild = [&](const char* quality, bool robust) {
    EmbreeOptions eo;
    eo.deviceConfig = "threads=1";
    eo.quality = quality;
    eo.robust = robust;
    std::vector<double> ms;
    EmbreeScene warmUp(scene, eo);
    for (uint32_t i = 0; i < common.repeat; ++i) ms.push_back(EmbreeScene(scene, eo).CommitMs());
    return Summarize(ms);
  };
  // Without the robust flag: with it, Embree's high-quality build measured no
  // slower than medium (spatial splits evidently off), so the traced scene's
  // build is reported separately.
  const Timing medium = embreeBuild("medium", false);
  const Timing high = embreeBuild("high", false);
  const Timing highRobust = embreeBuild("high", true);
  const Timing ours = Summarize(wallMs);
  const Timing oursBvh = Summarize(bvhMs);
  // With --spatial-splits, also the build of the traced mode's levels with them.
  std::vector<double> spatialMs;
  SceneSnapshot spatial;
  if (opt.scene.spatialSplits)
    for (uint32_t i = 0; i < common.repeat; ++i) {
      SnapshotBuilder builder;
      spatial = builder.Build(scene, ParseBvhMode(opt.scene.bvh), true);
      spatialMs.push_back(spatial.stats.buildMs);
    }

  Row row = BaseRow("embree_build", deviceName, opt.scene.scene);
  row.Set("repeat", common.repeat);
  row.Set("triangles", snapshot.stats.triangles);
  row.Set("instances", static_cast<uint64_t>(scene.Instances().size()));
  row.Set("ours_bvh", "sah");
  row.Set("ours_threads", 1);
  row.SetTiming("ours_build_ms", ours);
  row.SetTiming("ours_bvh_build_ms", oursBvh);
  row.Set("ours_build_note",
          "ours_build_ms: SnapshotBuilder::Build of a fresh builder (BVH build, flattening and gathering every "
          "buffer); ours_bvh_build_ms: BvhStats::buildMs of the same builds");
  row.Set("ours_top_sah_cost", snapshot.stats.topSahCost);
  row.Set("ours_bottom_sah_cost", snapshot.stats.bottomSahCost);
  row.Set("ours_nodes", snapshot.stats.topNodes + snapshot.stats.bottomNodes);
  if (!spatialMs.empty()) {
    row.Set("ours_spatial_bvh", opt.scene.bvh);
    row.SetTiming("ours_spatial_bvh_build_ms", Summarize(spatialMs));
    row.Set("ours_spatial_bottom_sah_cost", spatial.stats.bottomSahCost);
    row.Set("ours_spatial_references", spatial.stats.references);
  }
  row.Set("embree_version", RTC_VERSION_STRING);
  row.Set("embree_threads", 1);
  row.SetTiming("embree_medium_build_ms", medium);
  row.SetTiming("embree_high_build_ms", high);
  row.SetTiming("embree_high_robust_build_ms", highRobust);
  row.Set("embree_build_note",
          "rtcCommitScene alone on rtcNewDevice(\"threads=1\"), instances baked to world space; medium and high "
          "without scene flags, high_robust with RTC_SCENE_FLAG_ROBUST as the traced scene is built");
  row.SetNull("embree_sah_cost");
  row.Set("embree_sah_cost_note", "Embree does not expose the SAH cost of its BVH");
  row.Set("ratio_ours_to_embree_medium_build_time", ours.median / medium.median);
  row.Set("ratio_ours_to_embree_high_build_time", ours.median / high.median);
  sink.Emit(row);
}

}  // namespace

void RunEmbreeCompare(const CommonOptions& common, const EmbreeCompareOptions& opt) {
  RowSink sink(common.out);
  Scene scene = LoadScene(opt.scene.scene);
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = builder.Build(scene, ParseBvhMode(opt.scene.bvh), opt.scene.spatialSplits);
  OpenRenderer open(common.device);
  EmitTraceRow(sink, common, opt, scene, snapshot, open);
  EmitBuildRow(sink, common, opt, scene, open.DeviceName());
}

}  // namespace rg::bench
