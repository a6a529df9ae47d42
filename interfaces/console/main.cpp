// SPDX-License-Identifier: LGPL-3.0-or-later
// The rendergirl console front end: glue between CLI11 and the core facades.
#include "cli_common.h"
#include "options.h"

#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/facades.h>
#include <rendergirl/image_io.h>
#include <rendergirl/log.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <unistd.h>

namespace {

using namespace rg;

struct RenderOptions {
  std::string scene;
  std::string output;
  uint32_t width = 800, height = 600, spp = 1, maxDepth = 4;
  std::string cameraPos, cameraTarget, cameraUp;
  float fov = 45.0f;
  std::vector<std::string> lights;
  std::string world;
  std::string device;
  std::string bvh = "sah";
  bool spatialSplits = false;
  std::string aov;
  bool verbose = false;
  // bench
  uint32_t repeat = 5;
  bool traceOnly = false;
  std::string json;
};

void AddSceneOptions(CLI::App* cmd, RenderOptions& o) {
  cmd->add_option("--width", o.width, "image width in pixels")->capture_default_str();
  cmd->add_option("--height", o.height, "image height in pixels")->capture_default_str();
  cmd->add_option("--spp", o.spp, "samples per pixel (stratified)")->capture_default_str();
  cmd->add_option("--camera-pos", o.cameraPos, "camera position X,Y,Z (default: frame the scene from +Z)");
  cmd->add_option("--camera-target", o.cameraTarget, "point the camera looks at X,Y,Z");
  cmd->add_option("--camera-up", o.cameraUp, "camera up vector X,Y,Z (default 0,1,0)");
  cmd->add_option("--fov", o.fov, "vertical field of view in degrees")->capture_default_str();
  cmd->add_option("--light", o.lights,
                  "point:X,Y,Z[:R,G,B[:I]] | sun:DX,DY,DZ[:R,G,B[:I]] | spot:X,Y,Z:TX,TY,TZ[:R,G,B[:I[:CONE]]]; "
                  "repeatable (default: one point light near the camera)");
  cmd->add_option("--world", o.world, "background and ambient colour R,G,B (linear)");
  cmd->add_option("--device", o.device,
                  "INDEX | NAME substring | gpu | cpu (default: first GPU, else CPU); several: all, or a comma "
                  "list (0,2 | gpu,cpu); DEVICE/N splits a CPU device into N sub-devices");
  cmd->add_option("--bvh", o.bvh, BvhModeList(" | "))->capture_default_str();
  cmd->add_flag("--spatial-splits", o.spatialSplits,
                "build the bottom levels with spatial splits (SBVH): faster rays, slower build, same hits");
  cmd->add_option("--max-depth", o.maxDepth, "reflection/refraction depth (0..8)")->capture_default_str();
  cmd->add_flag("-v,--verbose", o.verbose, "log progress details to stderr");
}

struct Prepared {
  SceneSnapshot snapshot;
  Camera camera;
  RenderSettings settings;
  ObjLoadReport report;
};

Prepared Prepare(const RenderOptions& o) {
  Prepared p;
  p.settings.width = o.width;
  p.settings.height = o.height;
  p.settings.spp = o.spp;
  p.settings.maxDepth = o.maxDepth;
  p.settings.bvh = ParseBvhMode(o.bvh);
  p.settings.spatialSplits = o.spatialSplits;
  if (!o.aov.empty()) p.settings.aovs = console::ParseAovs(o.aov);
  // Refuse bad sizes before loading or allocating anything.
  ValidateSettings(p.settings);

  std::vector<console::LightSpec> lights;
  for (const auto& l : o.lights) lights.push_back(console::ParseLight(l));
  std::optional<Vec3> world;
  if (!o.world.empty()) world = console::ParseVec3("--world", o.world);

  SceneManager& sm = SceneManager::Get();
  sm.Initialize();
  p.report = sm.LoadObj(o.scene);
  Scene& scene = sm.GetScene();
  if (world) scene.SetWorldColor(*world);

  const Bounds bounds = scene.WorldBounds();
  const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
  p.camera = FrameBounds(bounds, o.fov, aspect);
  p.camera.fovYDeg = o.fov;
  if (!o.cameraPos.empty()) p.camera.position = console::ParseVec3("--camera-pos", o.cameraPos);
  if (!o.cameraTarget.empty()) p.camera.target = console::ParseVec3("--camera-target", o.cameraTarget);
  if (!o.cameraUp.empty()) p.camera.up = console::ParseVec3("--camera-up", o.cameraUp);
  (void)MakeDeviceCamera(p.camera, o.width, o.height);  // reject a degenerate camera now, with its reason
  scene.SetCamera(p.camera);

  for (auto& spec : lights) {
    if (!spec.hasIntensity) spec.light.intensity = AutoPointIntensity(spec.light.position, bounds);
    scene.AddLight(spec.light);
  }
  if (scene.Lights().empty()) scene.AddLight(DefaultLight(p.camera, bounds));
  p.snapshot = sm.Snapshot(p.settings.bvh, p.settings.spatialSplits);
  return p;
}

class ProgressBar {
 public:
  ProgressBar() : m_enabled(isatty(fileno(stderr)) != 0) {}
  void Update(float f) {
    if (!m_enabled) return;
    int percent = static_cast<int>(f * 100.0f);
    if (percent == m_last) return;
    m_last = percent;
    int filled = percent * 40 / 100;
    std::fprintf(stderr, "\r[%s%s] %3d%%", std::string(static_cast<size_t>(filled), '#').c_str(),
                 std::string(static_cast<size_t>(40 - filled), ' ').c_str(), percent);
    std::fflush(stderr);
  }
  void Finish() {
    if (m_enabled && m_last >= 0) std::fprintf(stderr, "\r%60s\r", "");
  }

 private:
  bool m_enabled;
  int m_last = -1;
};

Renderer& OpenDevice(const std::string& spec) {
  RenderGirlShared& shared = RenderGirlShared::Get();
  shared.Initialize(spec);
  return shared.GetRenderer();
}

// "NAME" on one device, "N devices (A + B)" on several.
std::string DeviceLabel(const Renderer& renderer) {
  const auto devices = renderer.Devices();
  if (devices.size() == 1) return devices[0].name;
  std::string names;
  for (const auto& d : devices) names += (names.empty() ? "" : " + ") + d.name;
  return fmt::format("{} devices ({})", devices.size(), names);
}

int RunRender(const RenderOptions& o) {
  std::string ext = o.output.size() >= 4 ? o.output.substr(o.output.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".png" && ext != ".exr")
    throw Error(fmt::format("output '{}' must end in .png or .exr", o.output));
  if (!o.aov.empty() && ext != ".exr") throw Error("--aov needs an .exr output (PNG holds colour only)");
  Prepared p = Prepare(o);
  Renderer& renderer = OpenDevice(o.device);
  ProgressBar bar;
  Frame frame = renderer.Render(p.snapshot, p.camera, p.settings, [&](float f) { bar.Update(f); });
  bar.Finish();
  WriteImage(o.output, frame);
  const RenderStats& st = renderer.LastStats();
  double raysPerSecond = st.totalMs > 0 ? st.primaryRays / (st.totalMs * 1e-3) : 0.0;
  fmt::print("{}: {}x{} {} spp on {} | bvh {} built in {:.1f} ms | render {:.1f} ms | {:.2f} M primary rays/s\n",
             o.output, o.width, o.height, o.spp, DeviceLabel(renderer), o.bvh, p.snapshot.stats.buildMs, st.totalMs,
             raysPerSecond * 1e-6);
  return 0;
}

int RunDevices() {
  auto devices = ListDevices();
  if (devices.empty())
    throw Error("no OpenCL platform or device found (install an OpenCL driver, e.g. Debian's pocl-opencl-icd)");
  for (const auto& d : devices)
    fmt::print("{}: {} | {} | {} | {} compute units | {} MiB | {}\n", d.index, d.platform, d.name, d.type,
               d.computeUnits, d.globalMemoryBytes / (1024 * 1024), d.openclVersion);
  return 0;
}

int RunInfo(const std::string& path, const std::string& bvh, bool spatialSplits) {
  SceneManager& sm = SceneManager::Get();
  sm.Initialize();
  ObjLoadReport report = sm.LoadObj(path);
  Scene& scene = sm.GetScene();
  SceneStats s = scene.Stats();
  Bounds b = scene.WorldBounds();
  fmt::print("scene: {}\n", path);
  fmt::print("triangles: {}\nobjects: {}\nmeshes: {}\nvertices: {}\nnormals: {}\nmaterials: {}\n", s.triangles,
             s.instances, s.meshes, s.vertices, s.normals, s.materials);
  if (b.Valid())
    fmt::print("bounds: ({:g}, {:g}, {:g}) - ({:g}, {:g}, {:g})\n", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
  else
    fmt::print("bounds: empty\n");
  std::vector<BvhMode> modes;
  if (bvh.empty()) modes.assign(std::begin(kBvhModes), std::end(kBvhModes));
  else modes = {ParseBvhMode(bvh)};
  for (BvhMode m : modes) {
    SceneSnapshot snap = sm.Snapshot(m, spatialSplits);
    const BvhStats& st = snap.stats;
    fmt::print(
        "bvh {}{}: build {:.2f} ms | top nodes {} | bottom nodes {} | leaves {} | max depth {} | triangles {}{} | "
        "skipped {} degenerate, {} non-finite | SAH cost top {:.2f} bottom {:.2f} | {} bytes BVH, {} bytes scene\n",
        BvhModeName(m), st.spatialSplits ? " (spatial splits)" : "", st.buildMs, st.topNodes, st.bottomNodes,
        st.leaves, st.maxDepth, st.triangles,
        st.references != st.triangles ? fmt::format(" ({} references)", st.references) : std::string(),
        st.skippedDegenerate, st.skippedNonFinite, st.topSahCost, st.bottomSahCost, snap.BvhBytes(),
        snap.SceneBytes());
  }
  return 0;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int RunBench(const RenderOptions& o) {
  if (o.repeat == 0) throw Error("--repeat must be at least 1");
  Prepared p = Prepare(o);
  Renderer& renderer = OpenDevice(o.device);
  std::vector<double> kernelMs, totalMs, uploadMs, launchMs, readbackMs;
  // Per device over the timed renders: rows, samples, busy and kernel milliseconds.
  const size_t deviceCount = renderer.Devices().size();
  std::vector<std::vector<double>> devRows(deviceCount), devSamples(deviceCount), devBusy(deviceCount),
      devKernel(deviceCount), devBands(deviceCount);
  uint64_t primary = static_cast<uint64_t>(o.width) * o.height, shadow = 0, secondary = 0;
  if (o.traceOnly) {
    kernelMs = renderer.TimeTraceOnly(p.snapshot, p.camera, p.settings, o.repeat);
    totalMs = kernelMs;
  } else {
    // The warm-up counts rays by kind; counts do not depend on timing, so the
    // timed renders run without the counters' atomics.
    RenderSettings counting = p.settings;
    counting.countRays = true;
    renderer.Render(p.snapshot, p.camera, counting);
    primary = renderer.LastStats().primaryRays;
    shadow = renderer.LastStats().shadowRays;
    secondary = renderer.LastStats().secondaryRays;
    // Frame after frame into one Frame, as an animation would: the figure is
    // the steady per-frame cost, not the page faults of a fresh image.
    Frame frame;
    for (uint32_t i = 0; i < o.repeat; ++i) {
      renderer.Render(p.snapshot, p.camera, p.settings, frame);
      kernelMs.push_back(renderer.LastStats().kernelMs);
      totalMs.push_back(renderer.LastStats().totalMs);
      uploadMs.push_back(renderer.LastStats().uploadMs);
      launchMs.push_back(renderer.LastStats().launchMs);
      readbackMs.push_back(renderer.LastStats().readbackMs);
      const auto& per = renderer.LastStats().devices;
      for (size_t d = 0; d < std::min(per.size(), deviceCount); ++d) {
        devRows[d].push_back(per[d].rows);
        devSamples[d].push_back(static_cast<double>(per[d].samples));
        devBusy[d].push_back(per[d].busyMs);
        devKernel[d].push_back(per[d].kernelMs);
        devBands[d].push_back(per[d].bands);
      }
    }
  }
  const double kMed = Median(kernelMs), tMed = Median(totalMs);
  // Trace-only figures are kernel time; rendered figures include the host side of the render.
  const double seconds = (o.traceOnly ? kMed : tMed) * 1e-3;
  auto perSecond = [&](uint64_t n) { return seconds > 0 ? static_cast<double>(n) / seconds : 0.0; };
  const SceneSnapshot& snap = p.snapshot;
  const double triangles = std::max<double>(1.0, static_cast<double>(snap.stats.triangles));
  std::string json = fmt::format(
      "{{\"device\": \"{}\", \"platform\": \"{}\", \"scene\": \"{}\", \"bvh\": \"{}\", \"width\": {}, "
      "\"height\": {}, \"spp\": {}, \"max_depth\": {}, \"trace_only\": {}, \"repeat\": {}, \"triangles\": {}, "
      "\"references\": {}, \"spatial_splits\": {}, "
      "\"build_ms\": {:.3f}, \"top_nodes\": {}, \"bottom_nodes\": {}, \"top_sah_cost\": {:.4f}, "
      "\"bottom_sah_cost\": {:.4f}, \"bvh_bytes\": {}, \"scene_bytes\": {}, \"bytes_per_triangle\": {:.2f}, "
      "\"kernel_ms_median\": {:.3f}, \"total_ms_median\": {:.3f}, \"primary_rays\": {}, \"shadow_rays\": {}, "
      "\"secondary_rays\": {}, \"primary_rays_per_s\": {:.1f}, \"shadow_rays_per_s\": {:.1f}, "
      "\"secondary_rays_per_s\": {:.1f}, \"rays_per_s\": {:.1f}{}}}",
      renderer.Device().name, renderer.Device().platform, o.scene, o.bvh, o.width, o.height,
      o.traceOnly ? 1 : o.spp, o.maxDepth, o.traceOnly ? "true" : "false", o.repeat, snap.stats.triangles,
      snap.stats.references, snap.stats.spatialSplits ? "true" : "false",
      snap.stats.buildMs, snap.stats.topNodes, snap.stats.bottomNodes, snap.stats.topSahCost,
      snap.stats.bottomSahCost, snap.BvhBytes(), snap.SceneBytes(),
      static_cast<double>(snap.BvhBytes() + snap.SceneBytes()) / triangles, kMed, tMed, primary, shadow, secondary,
      perSecond(primary), perSecond(shadow), perSecond(secondary), perSecond(primary + shadow + secondary),
      // Where a shaded render's host time goes: upload (0 once cached), launches, read-back.
      o.traceOnly ? std::string()
                  : fmt::format(", \"upload_ms_median\": {:.3f}, \"launch_ms_median\": {:.3f}, "
                                "\"readback_ms_median\": {:.3f}",
                                Median(uploadMs), Median(launchMs), Median(readbackMs)));
  if (!o.traceOnly && deviceCount > 1) {
    // How the frame was shared: per device medians; balance is the least busy
    // device's time over the busiest's (1: every device worked to the end).
    std::string list;
    double minBusy = 0.0, maxBusy = 0.0, samplesAll = 0.0;
    for (size_t d = 0; d < deviceCount; ++d) samplesAll += Median(devSamples[d]);
    const auto devices = renderer.Devices();
    for (size_t d = 0; d < deviceCount; ++d) {
      const double busy = Median(devBusy[d]);
      minBusy = d == 0 ? busy : std::min(minBusy, busy);
      maxBusy = std::max(maxBusy, busy);
      list += fmt::format(
          "{}{{\"name\": \"{}\", \"type\": \"{}\", \"rows_median\": {:.1f}, \"bands_median\": {:.1f}, "
          "\"sample_share\": {:.4f}, \"busy_ms_median\": {:.3f}, \"kernel_ms_median\": {:.3f}}}",
          d ? ", " : "", devices[d].name, devices[d].type, Median(devRows[d]), Median(devBands[d]),
          samplesAll > 0 ? Median(devSamples[d]) / samplesAll : 0.0, busy, Median(devKernel[d]));
    }
    json.pop_back();
    json += fmt::format(", \"device_spec\": \"{}\", \"device_count\": {}, \"balance\": {:.4f}, \"devices\": [{}]}}",
                        o.device, deviceCount, maxBusy > 0 ? minBusy / maxBusy : 0.0, list);
  }
  fmt::print("{}\n", json);
  if (!o.json.empty()) {
    std::ofstream out(o.json);
    if (!out) throw Error(fmt::format("cannot write '{}'", o.json));
    out << json << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"RenderGirl: an OpenCL raytracer for final-frame rendering"};
  app.require_subcommand(1);
  app.set_version_flag("--version", RG_CONSOLE_VERSION);
  RenderOptions o;

  CLI::App* render = app.add_subcommand("render", "render an OBJ scene to PNG or EXR");
  render->add_option("scene", o.scene, "OBJ file")->required();
  render->add_option("-o,--output", o.output, "output image (.png or .exr)")->required();
  AddSceneOptions(render, o);
  render->add_option("--aov", o.aov, "extra EXR channels: depth,normal,object,triangle");

  CLI::App* devices = app.add_subcommand("devices", "list OpenCL devices");

  std::string infoBvh;
  CLI::App* info = app.add_subcommand("info", "scene statistics and BVH figures");
  info->add_option("scene", o.scene, "OBJ file")->required();
  info->add_option("--bvh", infoBvh, BvhModeList(" | ") + " (default: all)");
  bool infoSpatial = false;
  info->add_flag("--spatial-splits", infoSpatial, "build the bottom levels with spatial splits (SBVH)");

  CLI::App* bench = app.add_subcommand("bench", "time renders and print one JSON object");
  bench->add_option("scene", o.scene, "OBJ file")->required();
  AddSceneOptions(bench, o);
  bench->add_option("--repeat", o.repeat, "timed renders after one warm-up")->capture_default_str();
  bench->add_flag("--trace-only", o.traceOnly, "time closest-hit primary rays alone, no shading");
  bench->add_option("--json", o.json, "also write the JSON object to this file");

  if (const int code = rg::cli::Parse(app, argc, argv); code >= 0) return code;
  rg::cli::LogToStderr();
  SetLogLevel(o.verbose ? LogLevel::Info : LogLevel::Warning);
  int code = 1;
  try {
    if (*render) code = RunRender(o);
    else if (*devices) code = RunDevices();
    else if (*info) code = RunInfo(o.scene, infoBvh, infoSpatial);
    else if (*bench) code = RunBench(o);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    // One line on stderr; compiler logs and multi-line messages stay readable after it.
    auto nl = msg.find('\n');
    std::fprintf(stderr, "error: %s\n", msg.substr(0, nl).c_str());
    if (nl != std::string::npos) std::fprintf(stderr, "%s\n", msg.substr(nl + 1).c_str());
    code = 1;
  }
  RenderGirlShared::Get().Shutdown();
  SceneManager::Get().Shutdown();
  return code;
}
