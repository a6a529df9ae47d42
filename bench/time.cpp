// SPDX-License-Identifier: LGPL-3.0-or-later
// `rg_bench time`: the timing of `rendergirl bench` (trace-only or shaded) in
// the harness, so that it runs under rg_bench's kernel overrides
// (--kernel-per-mode, --nv-maxrregcount, ...), which the library's front ends
// never see.
#include <rendergirl/defaults.h>
#include <rendergirl/settings.h>

#include "experiments.h"
#include "options.h"

namespace rg::bench {

void RunTime(const CommonOptions& common, const TimeOptions& o) {
  RowSink sink(common.out);
  RenderSettings settings;
  settings.width = o.scene.width;
  settings.height = o.scene.height;
  settings.spp = o.traceOnly ? 1 : o.spp;
  settings.maxDepth = o.maxDepth;
  settings.bvh = ParseBvhMode(o.scene.bvh);
  settings.spatialSplits = o.scene.spatialSplits;
  ValidateSettings(settings);

  Scene scene = LoadScene(o.scene.scene);
  const Camera camera = MakeCamera(scene, o.scene.camera, o.scene.width, o.scene.height);
  // Lights as the console adds them (interfaces/console/main.cpp Prepare).
  const Bounds bounds = scene.WorldBounds();
  for (const std::string& text : o.lights) {
    console::LightSpec spec = console::ParseLight(text);
    if (!spec.hasIntensity) spec.light.intensity = AutoPointIntensity(spec.light.position, bounds);
    scene.AddLight(spec.light);
  }
  if (scene.Lights().empty()) scene.AddLight(DefaultLight(camera, bounds));
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = builder.Build(scene, settings.bvh, settings.spatialSplits);
  OpenRenderer open(common.device);
  Renderer& renderer = open.Get();

  const uint64_t pixels = static_cast<uint64_t>(settings.width) * settings.height;
  uint64_t primary = pixels, shadow = 0, secondary = 0;
  std::vector<double> kernelMs, totalMs;
  if (o.traceOnly) {
    kernelMs = renderer.TimeTraceOnly(snapshot, camera, settings, common.repeat);
    totalMs = kernelMs;
  } else {
    // The warm-up counts rays by kind (deterministic), the timed renders run
    // without the counters' atomics, into one reused Frame as the console does.
    RenderSettings counting = settings;
    counting.countRays = true;
    renderer.Render(snapshot, camera, counting);
    primary = renderer.LastStats().primaryRays;
    shadow = renderer.LastStats().shadowRays;
    secondary = renderer.LastStats().secondaryRays;
    Frame frame;
    for (uint32_t i = 0; i < common.repeat; ++i) {
      renderer.Render(snapshot, camera, settings, frame);
      kernelMs.push_back(renderer.LastStats().kernelMs);
      totalMs.push_back(renderer.LastStats().totalMs);
    }
  }
  const Timing kernel = Summarize(kernelMs), total = Summarize(totalMs);
  // Trace-only figures are kernel time; shaded ones include the host side.
  const double ms = o.traceOnly ? kernel.median : total.median;
  auto perSecond = [ms](uint64_t n) { return ms > 0.0 ? static_cast<double>(n) * 1e3 / ms : 0.0; };

  Row row = BaseRow("time", open.DeviceName(), o.scene.scene);
  row.Set("platform", renderer.Device().platform);
  row.Set("bvh", o.scene.bvh);
  row.Set("spatial_splits", snapshot.stats.spatialSplits);
  row.Set("width", settings.width);
  row.Set("height", settings.height);
  row.Set("spp", settings.spp);
  row.Set("max_depth", settings.maxDepth);
  row.Set("trace_only", o.traceOnly);
  row.Set("repeat", common.repeat);
  SetCamera(row, camera);
  row.Set("triangles", snapshot.stats.triangles);
  row.SetTiming("kernel_ms", kernel);
  row.SetTiming("total_ms", total);
  row.Set("primary_rays", primary);
  row.Set("shadow_rays", shadow);
  row.Set("secondary_rays", secondary);
  row.Set("primary_rays_per_s", perSecond(primary));
  row.Set("rays_per_s", perSecond(primary + shadow + secondary));
  sink.Emit(row);
}

}  // namespace rg::bench
