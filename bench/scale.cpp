// SPDX-License-Identifier: LGPL-3.0-or-later
// `rg_bench scale`: how build time, memory and trace time grow with the
// triangle count, on procedural meshes whose counts are exact.
#include <fmt/format.h>
#include <rendergirl/error.h>

#include "experiments.h"
#include "procedural.h"

namespace rg::bench {

void RunScale(const CommonOptions& common, const ScaleOptions& o) {
  RowSink sink(common.out);
  // Every value is checked before the first (possibly long) run.
  std::vector<uint64_t> targets;
  for (const auto& item : SplitList(o.triangles)) targets.push_back(ParseCount("--triangles", item));
  std::vector<BvhMode> modes;
  for (const auto& m : SplitList(o.bvh)) modes.push_back(ParseBvhMode(m));
  if (targets.empty() || modes.empty()) throw Error("--triangles and --bvh need at least one value each");
  OpenRenderer open(common.device);
  Renderer& renderer = open.Get();
  for (uint64_t target : targets) {
    Scene scene;
    AddDisplacedSphere(scene, target, {0.0f, 0.0f, 0.0f}, 1.0f);
    const Camera camera = FrameBounds(scene.WorldBounds(), 45.0f, 1.0f);
    scene.SetCamera(camera);
    for (BvhMode mode : modes) {
      Row row = BaseRow("scale", open.DeviceName(), "procedural displaced sphere");
      row.Set("platform", renderer.Device().platform);
      row.Set("bvh", BvhModeName(mode));
      row.Set("width", o.size);
      row.Set("height", o.size);
      row.Set("repeat", common.repeat);
      row.Set("target_triangles", target);
      row.Set("triangles", scene.Stats().triangles);
      SetCamera(row, camera);

      std::vector<double> wallMs, bvhMs;
      SceneSnapshot snapshot;
      auto build = [&] {
        SnapshotBuilder builder;  // fresh: a cached bottom level would cost nothing
        auto start = std::chrono::steady_clock::now();
        snapshot = builder.Build(scene, mode);
        return MsSince(start);
      };
      build();
      for (uint32_t i = 0; i < common.repeat; ++i) {
        wallMs.push_back(build());
        bvhMs.push_back(snapshot.stats.buildMs);
      }
      const double triangles = static_cast<double>(snapshot.stats.triangles);
      row.Set("bvh_triangles", snapshot.stats.triangles);
      row.SetTiming("build_ms", Summarize(bvhMs));
      row.SetTiming("snapshot_ms", Summarize(wallMs));
      row.Set("nodes", snapshot.stats.topNodes + snapshot.stats.bottomNodes);
      row.Set("leaves", snapshot.stats.leaves);
      row.Set("max_depth", snapshot.stats.maxDepth);
      row.Set("bottom_sah_cost", snapshot.stats.bottomSahCost);
      row.Set("scene_bytes", snapshot.SceneBytes());
      row.Set("bvh_bytes", snapshot.BvhBytes());
      row.Set("bytes_per_triangle", static_cast<double>(snapshot.SceneBytes() + snapshot.BvhBytes()) / triangles);

      RenderSettings settings;
      settings.width = o.size;
      settings.height = o.size;
      settings.bvh = mode;
      try {
        const Timing trace = Summarize(renderer.TimeTraceOnly(snapshot, camera, settings, common.repeat));
        row.SetTiming("trace_ms", trace);
        row.Set("trace_mrays_s", MraysPerSecond(static_cast<uint64_t>(o.size) * o.size, trace.median));
      } catch (const Error& e) {
        // Too big for the device is a result of this experiment, not a failure of it.
        row.Set("skipped", e.what());
      }
      sink.Emit(row);
    }
  }
}

}  // namespace rg::bench
