// SPDX-License-Identifier: LGPL-3.0-or-later
#include "bench_common.h"

#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "render/program_options.h"
#include "shared/rg_render.h"

namespace rg::bench {

Timing Summarize(std::vector<double> ms) {
  if (ms.empty()) throw Error("no timed runs to summarise (--repeat must be at least 1)");
  std::sort(ms.begin(), ms.end());
  const size_t n = ms.size();
  Timing t;
  t.median = n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
  t.min = ms.front();
  t.max = ms.back();
  t.samples = static_cast<uint32_t>(n);
  return t;
}

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double MraysPerSecond(uint64_t rays, double ms) {
  // A zero time would be a clock that did not move: report null, not infinity.
  if (!(ms > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(rays) / (ms * 1e3);
}

namespace {

std::string Quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
        else
          out += c;
    }
  }
  return out + "\"";
}

// fmt's "{}" is the shortest representation that reads back exactly; its
// forms ("3", "1e-05", "0.25") are all valid JSON numbers.
template <typename T>
std::string Number(T v) {
  if (!std::isfinite(v)) return "null";
  return fmt::format("{}", v);
}

}  // namespace

Row& Row::SetRaw(std::string_view key, std::string json) {
  for (auto& [k, v] : m_fields)
    if (k == key) {
      v = std::move(json);
      return *this;
    }
  m_fields.emplace_back(std::string(key), std::move(json));
  return *this;
}

Row& Row::Set(std::string_view key, std::string_view value) {
  return SetRaw(key, Quote(value));
}
Row& Row::Set(std::string_view key, bool value) {
  return SetRaw(key, value ? "true" : "false");
}
Row& Row::Set(std::string_view key, double value) {
  return SetRaw(key, Number(value));
}
Row& Row::Set(std::string_view key, float value) {
  return SetRaw(key, Number(value));
}
Row& Row::Set(std::string_view key, Vec3 v) {
  return SetRaw(key, fmt::format("[{}, {}, {}]", Number(v.x), Number(v.y), Number(v.z)));
}
Row& Row::SetNull(std::string_view key) {
  return SetRaw(key, "null");
}

Row& Row::SetTiming(std::string_view key, const Timing& t) {
  std::string k(key);
  Set(k + "_median", t.median);
  Set(k + "_min", t.min);
  Set(k + "_max", t.max);
  return Set(k + "_samples", t.samples);
}

std::string Row::Json() const {
  std::string out = "{";
  for (size_t i = 0; i < m_fields.size(); ++i) {
    if (i) out += ", ";
    out += Quote(m_fields[i].first);
    out += ": ";
    out += m_fields[i].second;
  }
  return out + "}";
}

RowSink::RowSink(const std::string& path) {
  if (path.empty()) return;
  m_file.open(path, std::ios::app);
  if (!m_file) throw Error(fmt::format("cannot open '{}' for appending", path));
}

void RowSink::Emit(const Row& row) {
  const std::string line = row.Json();
  std::cout << line << std::endl;
  if (m_file.is_open()) {
    m_file << line << '\n';
    m_file.flush();
  }
}

Vec3 ParseVec3(std::string_view what, const std::string& text) {
  Vec3 v;
  std::vector<std::string> parts = SplitList(text);
  bool ok = parts.size() == 3;
  for (size_t i = 0; ok && i < 3; ++i) {
    const char* b = parts[i].data();
    const char* e = b + parts[i].size();
    float f = 0.0f;
    auto [p, ec] = std::from_chars(b, e, f);
    ok = ec == std::errc() && p == e && std::isfinite(f);
    v[static_cast<int>(i)] = f;
  }
  if (!ok) throw Error(fmt::format("{} '{}' is not three finite numbers X,Y,Z", what, text));
  return v;
}

Camera MakeCamera(const Scene& scene, const CameraOptions& o, uint32_t width, uint32_t height) {
  // The same steps as the console's Prepare(), so `rendergirl bench` and
  // rg_bench trace the same rays for the same options.
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  Camera camera = FrameBounds(scene.WorldBounds(), o.fovYDeg, aspect);
  camera.fovYDeg = o.fovYDeg;
  if (!o.position.empty()) camera.position = ParseVec3("--camera-pos", o.position);
  if (!o.target.empty()) camera.target = ParseVec3("--camera-target", o.target);
  if (!o.up.empty()) camera.up = ParseVec3("--camera-up", o.up);
  (void)MakeDeviceCamera(camera, width, height);
  return camera;
}

void SetCamera(Row& row, const Camera& camera) {
  row.Set("camera_pos", camera.position);
  row.Set("camera_target", camera.target);
  row.Set("camera_up", camera.up);
  row.Set("fov", camera.fovYDeg);
}

Scene LoadScene(const std::string& path) {
  Scene scene;
  LoadObj(path, scene);
  return scene;
}

std::vector<RgRay> CameraRays(const Camera& camera, uint32_t width, uint32_t height) {
  return PixelCentreRays(camera, width, height);
}

std::vector<RgRay> SampleCameraRays(const Camera& camera, uint32_t width, uint32_t height, uint32_t count) {
  RgCamera cam = MakeDeviceCamera(camera, width, height);
  // A grid with the image's aspect, its points at pixel centres, so every
  // sampled ray is one the full-image trace also shoots.
  const double aspect = static_cast<double>(width) / height;
  uint32_t nx = std::clamp<uint32_t>(static_cast<uint32_t>(std::lround(std::sqrt(count * aspect))), 1, width);
  uint32_t ny = std::clamp<uint32_t>((count + nx - 1) / nx, 1, height);
  std::vector<RgRay> rays;
  rays.reserve(static_cast<size_t>(nx) * ny);
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) {
      uint32_t x = static_cast<uint32_t>((static_cast<uint64_t>(2 * i + 1) * width) / (2 * nx));
      uint32_t y = static_cast<uint32_t>((static_cast<uint64_t>(2 * j + 1) * height) / (2 * ny));
      rays.push_back(rg_camera_ray(&cam, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f));
    }
  return rays;
}

std::vector<RgRay> ShadowRays(const SceneSnapshot& s, std::span<const RgRay> primary, std::span<const RgHit> hits,
                              Vec3 lightPosition) {
  if (primary.size() != hits.size())
    throw Error(fmt::format("ShadowRays: {} rays against {} hits", primary.size(), hits.size()));
  // rg_surface reads the triangles and instances only; nothing here walks a
  // tree, so the views of the BVH levels stay empty whatever the mode.
  RgSceneView scene{};
  scene.tris = s.triangles.data();
  scene.meshes = s.meshes.data();
  scene.instances = s.instances.data();
  RgShadeView shade{};
  shade.faces = s.faces.data();
  shade.normals = s.normals.data();
  shade.has_normals = s.normals.empty() ? 0u : 1u;

  const rg_float3 light = rg_make_float3(lightPosition.x, lightPosition.y, lightPosition.z);
  std::vector<RgRay> rays;
  rays.reserve(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits[i].triangle == RG_INVALID_ID) continue;
    const RgRay& r = primary[i];
    RgSurface surf = rg_surface(&scene, &shade, rg_make_float3(r.dx, r.dy, r.dz), hits[i]);
    rg_float3 toLight = light - surf.p;
    float d2 = rg_dot(toLight, toLight);
    if (!(d2 > 0.0f)) continue;
    float d = rg_sqrt(d2);
    rg_float3 wi = toLight * (1.0f / d);
    if (!(rg_dot(surf.ng, wi) > 0.0f)) continue;
    rg_float3 o = rg_offset_ray(surf.p, surf.ng);
    RgRay sr;
    sr.ox = o.x;
    sr.oy = o.y;
    sr.oz = o.z;
    sr.tmin = 0.0f;
    sr.dx = wi.x;
    sr.dy = wi.y;
    sr.dz = wi.z;
    sr.tmax = d;
    rays.push_back(sr);
  }
  return rays;
}

OpenRenderer::OpenRenderer(const std::string& spec) {
  m_renderer.Open(spec);
}
OpenRenderer::~OpenRenderer() {
  m_renderer.Shutdown();
}

Row BaseRow(std::string_view experiment, const std::string& device, const std::string& scene) {
  Row row;
  row.Set("experiment", experiment);
  row.Set("device", device);
  row.Set("scene", scene);
  if (const std::string o = DescribeKernelOverrides(); !o.empty()) row.Set("kernel_overrides", o);
  return row;
}

std::string DescribeKernelOverrides() {
  const KernelOverrides o = GetKernelOverrides();
  std::string text;
  auto add = [&text](const std::string& part) { text += (text.empty() ? "" : " ") + part; };
  if (o.perMode) add(fmt::format("--kernel-per-mode={}", *o.perMode ? 1 : 0));
  if (o.nvRegisterCap) add(fmt::format("--nv-maxrregcount={}", *o.nvRegisterCap));
  if (o.vectorLoads) add(fmt::format("--vector-loads={}", *o.vectorLoads ? 1 : 0));
  if (o.cpuTuning) add(fmt::format("--cpu-tuning={}", *o.cpuTuning ? 1 : 0));
  if (!o.extraOptions.empty()) add(fmt::format("--kernel-options='{}'", o.extraOptions));
  return text;
}

uint64_t ParseCount(std::string_view what, const std::string& text) {
  double v = 0.0;
  const char* b = text.data();
  const char* e = b + text.size();
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e || !(v >= 1.0) || v > 1e15 || v != std::floor(v))
    throw Error(fmt::format("{} '{}' is not a positive whole number", what, text));
  return static_cast<uint64_t>(v);
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace rg::bench
