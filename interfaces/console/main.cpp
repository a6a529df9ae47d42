// SPDX-License-Identifier: LGPL-3.0-or-later
// The rendergirl console front end: glue between CLI11 and the core facades.
#include "cli_common.h"
#include "options.h"

#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>
#include <rendergirl/limits.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/parse.h>
#include <rendergirl/session.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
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
  std::string integrator = "whitted";
  bool noDefaultLight = false;
  std::string bvhLayout;     // empty: the preset's
  std::string mergeMeshes;   // "on", "off" or empty: the preset's
  std::string aov;
  bool verbose = false;
  bool allowOutsidePaths = false;
  // bench
  uint32_t repeat = 5;
  bool traceOnly = false;
  std::string json;
};

void AddLoaderOptions(CLI::App* cmd, RenderOptions& o) {
  cmd->add_flag("--allow-outside-paths", o.allowOutsidePaths,
                "let mtllib read files outside the scene's directory (absolute paths, '..', links out)");
}

ObjLoadReport LoadScene(Session& session, const RenderOptions& o) {
  ObjLoadOptions options;
  options.allowOutsidePaths = o.allowOutsidePaths;
  return session.LoadObj(o.scene, options);
}

void AddSceneOptions(CLI::App* cmd, RenderOptions& o) {
  cmd->add_option("--width", o.width, fmt::format("image width in pixels (1..{})", kMaxImageSide))
      ->capture_default_str();
  cmd->add_option("--height", o.height, fmt::format("image height in pixels (1..{})", kMaxImageSide))
      ->capture_default_str();
  cmd->add_option("--spp", o.spp, fmt::format("samples per pixel, stratified (1..{})", kMaxSamplesPerPixel))
      ->capture_default_str();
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
  cmd->add_option("--bvh", o.bvh, BvhModeList(" | ") + ": a preset over build, layout and merging")
      ->capture_default_str();
  cmd->add_flag("--no-default-light", o.noDefaultLight,
                "a scene without --light and without lights of its own stays unlit but by its emitters and the "
                "world (default: a point light near the camera)");
  cmd->add_option("--integrator", o.integrator,
                  "whitted (hard shadows, mirrors, refraction: the fast preview) | path (path tracing: emissive "
                  "surfaces, the world as environment light, indirect light)")
      ->capture_default_str()
      ->check(CLI::IsMember({"whitted", "path"}));
  cmd->add_option("--bvh-layout", o.bvhLayout,
                  "stackless | ordered | wide: how the trees are stored and walked (default: the preset's)");
  cmd->add_option("--merge-meshes", o.mergeMeshes,
                  "on | off: untransformed objects share one bottom level (default: the preset's; on for ordered "
                  "and wide)")
      ->check(CLI::IsMember({"on", "off"}));
  cmd->add_flag("--spatial-splits", o.spatialSplits,
                "build the bottom levels with spatial splits (SBVH): faster rays, slower build, same hits");
  cmd->add_option("--max-depth", o.maxDepth, fmt::format("reflection/refraction depth (0..{})", kMaxDepth))
      ->capture_default_str();
  cmd->add_flag("-v,--verbose", o.verbose, "log progress details to stderr");
  AddLoaderOptions(cmd, o);
}

struct Prepared {
  RenderSettings settings;
  BvhStats bvh;
  ObjLoadReport report;
};

// Loads the scene into the session, sets its camera, world and lights from
// the options, and builds the BVH; the session adds the default light when
// no --light is given.
Prepared Prepare(Session& session, const RenderOptions& o) {
  Prepared p;
  p.settings.width = o.width;
  p.settings.height = o.height;
  p.settings.spp = o.spp;
  p.settings.maxDepth = o.maxDepth;
  p.settings.bvh = ParseBvhMode(o.bvh);
  p.settings.integrator = ParseIntegrator(o.integrator);
  p.settings.spatialSplits = o.spatialSplits;
  if (!o.bvhLayout.empty()) p.settings.bvhLayout = ParseBvhLayout(o.bvhLayout);
  if (!o.mergeMeshes.empty()) p.settings.mergeSingleUse = o.mergeMeshes == "on";
  if (!o.aov.empty()) p.settings.aovs = console::ParseAovs(o.aov);
  // Refuse bad sizes before loading or allocating anything.
  ValidateSettings(p.settings);

  std::vector<console::LightSpec> lights;
  for (const auto& l : o.lights) lights.push_back(console::ParseLight(l));
  std::optional<Vec3> world;
  if (!o.world.empty()) world = ParseVec3("--world", o.world);

  p.report = LoadScene(session, o);
  session.SetDefaultLight(!o.noDefaultLight);
  const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
  Camera camera = session.FrameScene(o.fov, aspect);
  if (!o.cameraPos.empty()) camera.position = ParseVec3("--camera-pos", o.cameraPos);
  if (!o.cameraTarget.empty()) camera.target = ParseVec3("--camera-target", o.cameraTarget);
  if (!o.cameraUp.empty()) camera.up = ParseVec3("--camera-up", o.cameraUp);
  ValidateCamera(camera, o.width, o.height);  // reject a degenerate camera now, with its reason

  Scene& scene = session.EditScene();
  if (world) scene.SetWorldColor(*world);
  scene.SetCamera(camera);
  const Bounds bounds = scene.WorldBounds();
  for (auto& spec : lights) {
    if (!spec.hasIntensity) spec.light.intensity = AutoPointIntensity(spec.light.position, bounds);
    scene.AddLight(spec.light);
  }
  p.bvh = session.Prepare(p.settings);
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

int RunRender(Session& session, const RenderOptions& o) {
  // The output is checked before the scene loads: a bad path fails now, not after the render.
  CheckImageOutput(o.output);
  std::string ext = std::filesystem::path(o.output).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!o.aov.empty() && ext != ".exr") throw Error("--aov needs an .exr output (PNG holds colour only)");
  Prepared p = Prepare(session, o);
  session.Open(o.device);
  ProgressBar bar;
  Frame frame = session.Render(p.settings, [&](float f) { bar.Update(f); });
  bar.Finish();
  WriteImage(o.output, frame);
  const RenderStats st = session.LastStats();
  double raysPerSecond = st.totalMs > 0 ? st.primaryRays / (st.totalMs * 1e-3) : 0.0;
  fmt::print("{}: {}x{} {} spp on {} | bvh {} built in {:.1f} ms | render {:.1f} ms | {:.2f} M primary rays/s\n",
             o.output, o.width, o.height, o.spp, session.DeviceLabel(), o.bvh, p.bvh.buildMs, st.totalMs,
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

int RunInfo(Session& session, const RenderOptions& o, const std::string& bvh, bool spatialSplits) {
  const std::string& path = o.scene;
  LoadScene(session, o);
  const Scene& scene = session.GetScene();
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
    RenderSettings settings;
    settings.bvh = m;
    settings.spatialSplits = spatialSplits;
    const BvhStats st = session.Prepare(settings);
    fmt::print(
        "bvh {}{}: build {:.2f} ms | top nodes {} | bottom nodes {} | leaves {} | max depth {} | triangles {}{} | "
        "skipped {} degenerate, {} non-finite | SAH cost top {:.2f} bottom {:.2f} | {} bytes BVH, {} bytes scene\n",
        BvhModeName(m), st.spatialSplits ? " (spatial splits)" : "", st.buildMs, st.topNodes, st.bottomNodes,
        st.leaves, st.maxDepth, st.triangles,
        st.references != st.triangles ? fmt::format(" ({} references)", st.references) : std::string(),
        st.skippedDegenerate, st.skippedNonFinite, st.topSahCost, st.bottomSahCost, st.bvhBytes, st.sceneBytes);
  }
  return 0;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// One line (scripts read rows as JSON Lines) laid out as `{"key": value, ...}`,
// the layout scripts and tests have always matched; nlohmann::json writes each
// key and value, so quotes, backslashes and control characters in a scene path
// are escaped, and bytes that are not UTF-8 become U+FFFD, not an exception.
std::string OneLineJson(const nlohmann::ordered_json& value) {
  auto scalar = [](const nlohmann::ordered_json& v) {
    return v.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  };
  std::string out;
  if (value.is_object()) {
    for (const auto& [key, item] : value.items())
      out += (out.empty() ? "" : ", ") + scalar(key) + ": " + OneLineJson(item);
    return "{" + out + "}";
  }
  if (value.is_array()) {
    for (const auto& item : value) out += (out.empty() ? "" : ", ") + OneLineJson(item);
    return "[" + out + "]";
  }
  return scalar(value);
}

int RunBench(Session& session, const RenderOptions& o) {
  if (o.repeat == 0) throw Error("--repeat must be at least 1");
  if (!o.json.empty()) CheckOutputFile(o.json);
  Prepared p = Prepare(session, o);
  session.Open(o.device);
  const std::vector<DeviceInfo> devices = session.Devices();
  std::vector<double> kernelMs, totalMs, uploadMs, launchMs, readbackMs;
  // Per device over the timed renders: rows, samples, busy and kernel milliseconds.
  const size_t deviceCount = devices.size();
  std::vector<std::vector<double>> devRows(deviceCount), devSamples(deviceCount), devBusy(deviceCount),
      devKernel(deviceCount), devBands(deviceCount);
  uint64_t primary = static_cast<uint64_t>(o.width) * o.height, shadow = 0, secondary = 0;
  SessionCounters warm;  // after the warm-up: what the timed renders added is the re-render cost
  if (o.traceOnly) {
    kernelMs = session.TimeTraceOnly(p.settings, o.repeat);
    totalMs = kernelMs;
  } else {
    // The warm-up counts rays by kind; counts do not depend on timing, so the
    // timed renders run without the counters' atomics.
    RenderSettings counting = p.settings;
    counting.countRays = true;
    session.Render(counting);
    primary = session.LastStats().primaryRays;
    shadow = session.LastStats().shadowRays;
    secondary = session.LastStats().secondaryRays;
    warm = session.Counters();
    // Frame after frame into one Frame, as an animation would: the figure is
    // the steady per-frame cost, not the page faults of a fresh image.
    Frame frame;
    for (uint32_t i = 0; i < o.repeat; ++i) {
      session.Render(p.settings, frame);
      const RenderStats st = session.LastStats();
      kernelMs.push_back(st.kernelMs);
      totalMs.push_back(st.totalMs);
      uploadMs.push_back(st.uploadMs);
      launchMs.push_back(st.launchMs);
      readbackMs.push_back(st.readbackMs);
      const auto& per = st.devices;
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
  const BvhStats& bvh = p.bvh;
  const double triangles = std::max<double>(1.0, static_cast<double>(bvh.triangles));
  // Rounded as the figures are meaningful (microseconds, 1e-4 of a cost): rows stay short and diffable.
  auto fixed = [](double v, int digits) {
    const double scale = std::pow(10.0, digits);
    return std::round(v * scale) / scale;
  };
  nlohmann::ordered_json row = {
      {"device", devices[0].name},
      {"platform", devices[0].platform},
      {"scene", o.scene},
      {"bvh", o.bvh},
      {"width", o.width},
      {"height", o.height},
      {"spp", o.traceOnly ? 1u : o.spp},
      {"max_depth", o.maxDepth},
      {"trace_only", o.traceOnly},
      {"repeat", o.repeat},
      {"triangles", bvh.triangles},
      {"references", bvh.references},
      {"spatial_splits", bvh.spatialSplits},
      {"build_ms", fixed(bvh.buildMs, 3)},
      {"top_nodes", bvh.topNodes},
      {"bottom_nodes", bvh.bottomNodes},
      {"top_sah_cost", fixed(bvh.topSahCost, 4)},
      {"bottom_sah_cost", fixed(bvh.bottomSahCost, 4)},
      {"bvh_bytes", bvh.bvhBytes},
      {"scene_bytes", bvh.sceneBytes},
      {"bytes_per_triangle", fixed(static_cast<double>(bvh.bvhBytes + bvh.sceneBytes) / triangles, 2)},
      {"kernel_ms_median", fixed(kMed, 3)},
      {"total_ms_median", fixed(tMed, 3)},
      {"primary_rays", primary},
      {"shadow_rays", shadow},
      {"secondary_rays", secondary},
      {"primary_rays_per_s", fixed(perSecond(primary), 1)},
      {"shadow_rays_per_s", fixed(perSecond(shadow), 1)},
      {"secondary_rays_per_s", fixed(perSecond(secondary), 1)},
      {"rays_per_s", fixed(perSecond(primary + shadow + secondary), 1)},
  };
  if (!o.traceOnly) {
    // Where a shaded render's host time goes: upload (0 once cached), launches, read-back.
    row["upload_ms_median"] = fixed(Median(uploadMs), 3);
    row["launch_ms_median"] = fixed(Median(launchMs), 3);
    row["readback_ms_median"] = fixed(Median(readbackMs), 3);
    // What the session's caches saved: the timed renders change nothing, so
    // they should build and upload nothing.
    const SessionCounters all = session.Counters();
    row["session"] = {{"renders", all.renders},
                      {"bottom_builds", all.bottomBuilds},
                      {"top_builds", all.topBuilds},
                      {"uploaded_bytes", all.uploaded.Total()},
                      {"meshes_exported", all.meshesExported},
                      {"repeat_builds", all.bottomBuilds + all.topBuilds - warm.bottomBuilds - warm.topBuilds},
                      {"repeat_uploaded_bytes", all.uploaded.Total() - warm.uploaded.Total()}};
  }
  if (!o.traceOnly && deviceCount > 1) {
    // How the frame was shared: per device medians; balance is the least busy
    // device's time over the busiest's (1: every device worked to the end).
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    double minBusy = 0.0, maxBusy = 0.0, samplesAll = 0.0;
    for (size_t d = 0; d < deviceCount; ++d) samplesAll += Median(devSamples[d]);
    for (size_t d = 0; d < deviceCount; ++d) {
      const double busy = Median(devBusy[d]);
      minBusy = d == 0 ? busy : std::min(minBusy, busy);
      maxBusy = std::max(maxBusy, busy);
      list.push_back({{"name", devices[d].name},
                      {"type", devices[d].type},
                      {"rows_median", fixed(Median(devRows[d]), 1)},
                      {"bands_median", fixed(Median(devBands[d]), 1)},
                      {"sample_share", fixed(samplesAll > 0 ? Median(devSamples[d]) / samplesAll : 0.0, 4)},
                      {"busy_ms_median", fixed(busy, 3)},
                      {"kernel_ms_median", fixed(Median(devKernel[d]), 3)}});
    }
    row["device_spec"] = o.device;
    row["device_count"] = deviceCount;
    row["balance"] = fixed(maxBusy > 0 ? minBusy / maxBusy : 0.0, 4);
    row["devices"] = std::move(list);
  }
  const std::string json = OneLineJson(row);
  fmt::print("{}\n", json);
  if (!o.json.empty()) {
    std::ofstream out(o.json);
    out << json << "\n";
    out.close();
    if (!out) throw Error(fmt::format("cannot write '{}'", o.json));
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
  AddLoaderOptions(info, o);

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
  Session session;
  try {
    if (*render) code = RunRender(session, o);
    else if (*devices) code = RunDevices();
    else if (*info) code = RunInfo(session, o, infoBvh, infoSpatial);
    else if (*bench) code = RunBench(session, o);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    // One line on stderr; compiler logs and multi-line messages stay readable after it.
    auto nl = msg.find('\n');
    std::fprintf(stderr, "error: %s\n", msg.substr(0, nl).c_str());
    if (nl != std::string::npos) std::fprintf(stderr, "%s\n", msg.substr(nl + 1).c_str());
    code = 1;
  }
  session.Shutdown();
  return code;
}
