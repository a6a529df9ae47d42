// SPDX-License-Identifier: LGPL-3.0-or-later
// `rg_bench paper`: the four scene types of the 2016 paper (an interior, a
// grid of instanced objects, a single object, a single object on a large
// floor), built through the rg::Scene API and timed in every mode asked for.
#include <fmt/format.h>
#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>
#include <rendergirl/obj_loader.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>

#include "experiments.h"
#include "procedural.h"

namespace rg::bench {

namespace {

struct PaperScene {
  Scene scene;
  Camera camera;
  std::string path;        // the OBJ it came from
  std::string cameraRule;  // how the camera was placed, for the row
  std::string lightRule;   // how the light was placed, for the row
};

std::string FindScene(const std::string& scenesDir, const std::string& relative) {
  std::vector<std::filesystem::path> dirs;
  if (!scenesDir.empty()) dirs.emplace_back(scenesDir);
  dirs.emplace_back(std::filesystem::path(RG_SOURCE_DIR) / ".." / "shared" / "scenes");
  dirs.emplace_back(std::filesystem::path(RG_SOURCE_DIR) / "scenes");
  for (const auto& d : dirs) {
    std::filesystem::path p = d / relative;
    if (std::filesystem::exists(p)) return std::filesystem::weakly_canonical(p).string();
  }
  std::string tried;
  for (const auto& d : dirs) tried += fmt::format(" {}", (d / relative).string());
  throw Error(fmt::format("scene '{}' not found (tried:{}); pass --scenes-dir", relative, tried));
}

// A camera looking at `target` from `elevationDeg` above the horizon on the
// +Z side, far enough that a sphere of `radius` fills the (square) frame.
Camera Orbit(Vec3 target, float radius, float elevationDeg, float fovYDeg) {
  const double e = elevationDeg * std::numbers::pi / 180.0;
  const double distance = radius / std::sin(0.5 * fovYDeg * std::numbers::pi / 180.0);
  Camera c;
  c.fovYDeg = fovYDeg;
  c.target = target;
  c.position = target + Vec3{0.0f, static_cast<float>(std::sin(e)), static_cast<float>(std::cos(e))} *
                            static_cast<float>(distance);
  return c;
}

PaperScene MakeScene(const PaperOptions& o) {
  PaperScene s;
  if (o.type == "interior" || o.type == "grid") {
    s.path = FindScene(o.scenesDir, "crytek_sponza/sponza.obj");
    LoadObj(s.path, s.scene);
    const Bounds b = s.scene.WorldBounds();
    const Vec3 e = b.Extent();
    if (o.type == "interior") {
      // In the open atrium (x about -90..90 in Sponza's units), near its
      // west end at about head height, looking down its long (X) axis and
      // slightly up, as the paper's interior views do.
      s.camera.fovYDeg = 60.0f;
      s.camera.position = b.lo + Vec3{0.3f * e.x, 0.15f * e.y, 0.5f * e.z};
      s.camera.target = b.lo + Vec3{0.8f * e.x, 0.3f * e.y, 0.5f * e.z};
      s.cameraRule = "in the atrium: from lo + (0.3, 0.15, 0.5) * extent toward lo + (0.8, 0.3, 0.5) * extent, fov 60";
    } else {
      if (o.grid == 0) throw Error("--grid must be at least 1");
      // Every mesh is stored once; the grid is instances only, so memory
      // stays one copy of Sponza however large the grid.
      const uint32_t meshes = static_cast<uint32_t>(s.scene.Meshes().size());
      const float dx = 1.1f * e.x, dz = 1.1f * e.z;
      for (uint32_t gz = 0; gz < o.grid; ++gz)
        for (uint32_t gx = 0; gx < o.grid; ++gx) {
          if (gx == 0 && gz == 0) continue;  // LoadObj placed the first copy
          const Mat4 t = Mat4::Translate({gx * dx, 0.0f, gz * dz});
          for (uint32_t m = 0; m < meshes; ++m) s.scene.AddInstance(m, t);
        }
      const Bounds g = s.scene.WorldBounds();
      s.camera = Orbit(g.Centre(), 0.5f * Length(g.Extent()), 35.0f, 45.0f);
      s.cameraRule =
          "outside the grid: 35 degrees above the horizon on the +Z side, the grid's bounding sphere "
          "filling the frame, fov 45";
    }
  } else if (o.type == "single" || o.type == "floor") {
    s.path = FindScene(o.scenesDir, "stanford_bunny/stanford-bunny.obj");
    LoadObj(s.path, s.scene);
    const Bounds b = s.scene.WorldBounds();
    const Vec3 e = b.Extent(), c = b.Centre();
    if (o.type == "single") {
      s.camera = FrameBounds(b, 45.0f, 1.0f);
      s.cameraRule = "rg::FrameBounds of the bunny from +Z, fov 45";
    } else {
      // The paper's weak case: one object (the floor) whose box every ray
      // enters. It reaches 15 bunny sizes out so it covers the whole frame.
      const float size = std::max(e.x, std::max(e.y, e.z));
      AddFloorGrid(s.scene, o.floorCells, c.x, c.z, b.lo.y, 15.0f * size);
      s.camera = Orbit(c, 0.5f * Length(e), 30.0f, 45.0f);
      s.cameraRule =
          "30 degrees above the horizon on the +Z side, the bunny's bounding sphere filling the frame "
          "(floor ahead to the horizon), fov 45";
    }
  } else {
    throw Error(fmt::format("--type '{}' is not interior, grid, single or floor", o.type));
  }
  s.scene.SetCamera(s.camera);
  const Bounds b = s.scene.WorldBounds();
  if (o.type == "interior") {
    // rg::DefaultLight would sit above the roof, which shadows the whole
    // atrium: the render would be ambient only and its shadow rays would
    // stop at the first roof tile, unlike any real interior shot.
    Light light;
    light.position = b.lo + Vec3{0.5f * b.Extent().x, 0.7f * b.Extent().y, 0.5f * b.Extent().z};
    // Scaled for the atrium floor below it, not the scene's centre a few
    // units away, which would leave the floor nearly black.
    Bounds floorPoint;
    floorPoint.Extend(b.lo + Vec3{0.5f * b.Extent().x, 0.1f * b.Extent().y, 0.5f * b.Extent().z});
    light.intensity = AutoPointIntensity(light.position, floorPoint);
    s.scene.AddLight(light);
    s.lightRule =
        "point light in the atrium at lo + (0.5, 0.7, 0.5) * extent, rg::AutoPointIntensity for the "
        "floor point lo + (0.5, 0.1, 0.5) * extent";
  } else {
    s.scene.AddLight(DefaultLight(s.camera, b));
    s.lightRule = "rg::DefaultLight";
  }
  return s;
}

bool RayHitsBox(const RgRay& r, const Bounds& b) {
  double t0 = r.tmin, t1 = r.tmax;
  const double o[3] = {r.ox, r.oy, r.oz}, d[3] = {r.dx, r.dy, r.dz};
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
      continue;
    }
    double n = (b.lo[a] - o[a]) / d[a], f = (b.hi[a] - o[a]) / d[a];
    if (n > f) std::swap(n, f);
    t0 = std::max(t0, n);
    t1 = std::min(t1, f);
    if (t0 > t1) return false;
  }
  return true;
}

// Paper mode tests every triangle of every object whose box a ray enters
// (fewer once a closer hit shortens the ray), so the sum of those objects'
// triangles over sampled rays bounds its work per ray from above.
double PaperTestsPerRay(const Scene& scene, std::span<const RgRay> rays) {
  std::vector<Bounds> boxes;
  std::vector<double> counts;
  for (const Instance& inst : scene.Instances()) {
    const Bounds mb = scene.MeshBounds(inst.mesh);
    if (!mb.Valid()) continue;
    Bounds wb;
    for (int k = 0; k < 8; ++k)
      wb.Extend(inst.transform.TransformPoint(
          {k & 1 ? mb.hi.x : mb.lo.x, k & 2 ? mb.hi.y : mb.lo.y, k & 4 ? mb.hi.z : mb.lo.z}));
    boxes.push_back(wb);
    counts.push_back(scene.Meshes()[inst.mesh].triangleCount);
  }
  double total = 0.0;
  for (const RgRay& r : rays)
    for (size_t i = 0; i < boxes.size(); ++i)
      if (RayHitsBox(r, boxes[i])) total += counts[i];
  return rays.empty() ? 0.0 : total / static_cast<double>(rays.size());
}

struct ModeBuild {
  BvhMode mode;
  SceneSnapshot snapshot;
};

}  // namespace

void RunPaper(const CommonOptions& common, const PaperOptions& o) {
  RowSink sink(common.out);
  std::vector<uint32_t> sizes;
  for (const auto& s : SplitList(o.sizes)) {
    const uint64_t size = ParseCount("--sizes", s);
    if (size > RenderSettings::kMaxDimension)
      throw Error(fmt::format("--sizes {} is over {}", s, RenderSettings::kMaxDimension));
    sizes.push_back(static_cast<uint32_t>(size));
  }
  if (sizes.empty()) throw Error("--sizes is empty");
  std::vector<ModeBuild> modes;
  PaperScene ps = MakeScene(o);
  for (const auto& m : SplitList(o.bvh)) {
    SnapshotBuilder builder;  // fresh, so buildMs is a full build
    BvhMode mode = ParseBvhMode(m);
    modes.push_back({mode, builder.Build(ps.scene, mode)});
  }
  if (modes.empty()) throw Error("--bvh is empty");
  const SceneStats stats = ps.scene.Stats();
  OpenRenderer open(common.device);
  Renderer& renderer = open.Get();
  const bool anyPaper =
      std::any_of(modes.begin(), modes.end(), [](const ModeBuild& m) { return m.mode == BvhMode::Paper; });

  for (uint32_t size : sizes) {
    const uint64_t rays = static_cast<uint64_t>(size) * size;
    const std::vector<RgRay> sample = SampleCameraRays(ps.camera, size, size, o.hitSample);
    const double testsPerRay = anyPaper ? PaperTestsPerRay(ps.scene, sample) : 0.0;
    const double paperWork = testsPerRay * static_cast<double>(rays);

    // Do both modes hit the same triangles? On the sample only, so the check
    // stays affordable where paper mode is slow.
    std::optional<uint64_t> mismatches;
    std::string checkNote;
    // Where paper mode's work on the sample is over the bound, the other modes
    // are still checked against each other, and the row says paper was left out.
    std::vector<const ModeBuild*> checked;
    const bool paperTooSlow = anyPaper && testsPerRay * sample.size() > o.maxPaperWork;
    for (const ModeBuild& mb : modes)
      if (!(paperTooSlow && mb.mode == BvhMode::Paper)) checked.push_back(&mb);
    if (checked.size() < 2) {
      checkNote = paperTooSlow ? "paper work of the sample is over --max-paper-work" : "needs two modes";
    } else {
      if (paperTooSlow) checkNote = "paper left out: its work on the sample is over --max-paper-work";
      const std::vector<RgHit> first = renderer.Trace(checked[0]->snapshot, sample);
      uint64_t n = 0;
      for (size_t k = 1; k < checked.size(); ++k) {
        const std::vector<RgHit> other = renderer.Trace(checked[k]->snapshot, sample);
        for (size_t i = 0; i < sample.size(); ++i)
          n += first[i].triangle != other[i].triangle || first[i].instance != other[i].instance ||
               !(first[i].t == other[i].t || (std::isinf(first[i].t) && std::isinf(other[i].t)));
      }
      mismatches = n;
    }

    for (const ModeBuild& mb : modes) {
      const SceneSnapshot& snap = mb.snapshot;
      Row row = BaseRow("paper", open.DeviceName(), ps.path);
      row.Set("platform", renderer.Device().platform);
      row.Set("scene_type", o.type);
      row.Set("bvh", BvhModeName(mb.mode));
      row.Set("width", size);
      row.Set("height", size);
      row.Set("spp", 1);
      row.Set("repeat", common.repeat);
      if (o.type == "grid") row.Set("grid", o.grid);
      if (o.type == "floor") row.Set("floor_cells", o.floorCells);
      row.Set("triangles", stats.triangles);
      row.Set("instanced_triangles", stats.instancedTriangles);
      row.Set("instances", stats.instances);
      row.Set("meshes", stats.meshes);
      SetCamera(row, ps.camera);
      row.Set("camera_rule", ps.cameraRule);
      row.Set("light_pos", ps.scene.Lights().front().position);
      row.Set("light_rule", ps.lightRule);
      row.Set("build_ms", snap.stats.buildMs);
      row.Set("top_nodes", snap.stats.topNodes);
      row.Set("bottom_nodes", snap.stats.bottomNodes);
      row.Set("bvh_bytes", snap.BvhBytes());
      row.Set("scene_bytes", snap.SceneBytes());
      row.Set("hit_sample_rays", static_cast<uint64_t>(sample.size()));
      if (mismatches) {
        row.Set("hits_identical", *mismatches == 0);
        row.Set("hit_mismatches", *mismatches);
        if (!checkNote.empty()) row.Set("hit_check_note", checkNote);
      } else {
        row.SetNull("hits_identical");
        row.SetNull("hit_mismatches");
        row.Set("hit_check_note", checkNote);
      }
      if (anyPaper) {
        row.Set("paper_tests_per_ray_bound", testsPerRay);
        row.Set("paper_work_bound", paperWork);
        row.Set("max_paper_work", o.maxPaperWork);
      }
      if (mb.mode == BvhMode::Paper && paperWork > o.maxPaperWork) {
        row.Set("skipped", fmt::format("paper mode would test up to {:.3g} triangles ({:.0f} per ray on the "
                                       "sample), over --max-paper-work {:.3g}; nothing was timed",
                                       paperWork, testsPerRay, o.maxPaperWork));
        sink.Emit(row);
        continue;
      }
      RenderSettings settings;
      settings.width = size;
      settings.height = size;
      settings.spp = 1;
      settings.bvh = mb.mode;
      const Timing trace = Summarize(renderer.TimeTraceOnly(snap, ps.camera, settings, common.repeat));
      row.SetTiming("trace_ms", trace);
      row.Set("trace_mrays_s", MraysPerSecond(rays, trace.median));
      // Shading adds about one shadow ray per hit: the same budget applies.
      if (mb.mode == BvhMode::Paper && 2.0 * paperWork > o.maxPaperWork) {
        row.Set("render_skipped", "a shaded render (primary and shadow rays) would be over --max-paper-work");
        sink.Emit(row);
        continue;
      }
      std::vector<double> total, kernel;
      const Frame frame = renderer.Render(snap, ps.camera, settings);  // warm-up
      if (!o.imagesDir.empty()) {
        const std::string image =
            (std::filesystem::path(o.imagesDir) / fmt::format("paper_{}_{}_{}.png", o.type, size, BvhModeName(mb.mode)))
                .string();
        WriteImage(image, frame);
        row.Set("image", image);
      }
      for (uint32_t i = 0; i < common.repeat; ++i) {
        renderer.Render(snap, ps.camera, settings);
        total.push_back(renderer.LastStats().totalMs);
        kernel.push_back(renderer.LastStats().kernelMs);
      }
      const Timing render = Summarize(total);
      row.SetTiming("render_ms", render);
      row.SetTiming("render_kernel_ms", Summarize(kernel));
      row.Set("render_primary_mrays_s", MraysPerSecond(rays, render.median));
      sink.Emit(row);
    }
  }
}

}  // namespace rg::bench
