// SPDX-License-Identifier: LGPL-3.0-or-later
// Pieces every rg_bench experiment shares: JSON rows, timing, cameras, rays.
#pragma once

#include <rendergirl/renderer.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <array>
#include <chrono>
#include <concepts>
#include <cstdint>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "shared/rg_types.h"

namespace rg::bench {

/// Median, minimum and maximum of a set of timed runs, in milliseconds.
struct Timing {
  double median = 0.0;
  double min = 0.0;
  double max = 0.0;
  uint32_t samples = 0;
};

/// Summarises timed runs; throws rg::Error when there are none, because a
/// row without measurements must not carry numbers.
Timing Summarize(std::vector<double> ms);

/// Milliseconds elapsed on the steady clock since `start`.
double MsSince(std::chrono::steady_clock::time_point start);

/// One warm-up call of `fn`, then `repeat` timed calls; returns their milliseconds.
template <typename Fn>
std::vector<double> TimeRuns(uint32_t repeat, Fn&& fn) {
  fn();
  std::vector<double> ms;
  ms.reserve(repeat);
  for (uint32_t i = 0; i < repeat; ++i) {
    auto start = std::chrono::steady_clock::now();
    fn();
    ms.push_back(MsSince(start));
  }
  return ms;
}

/// One warm-up call of each function, then `repeat` rounds that call each once
/// in turn; returns every function's milliseconds. Taking turns keeps the
/// machine's slow spells (on a shared machine they last seconds) from falling
/// on one side of a comparison.
template <typename... Fn>
std::array<std::vector<double>, sizeof...(Fn)> TimeInTurns(uint32_t repeat, Fn&&... fn) {
  (fn(), ...);
  std::array<std::vector<double>, sizeof...(Fn)> ms;
  for (uint32_t i = 0; i < repeat; ++i) {
    size_t k = 0;
    ((void)[&] {
      auto start = std::chrono::steady_clock::now();
      fn();
      ms[k++].push_back(MsSince(start));
    }(), ...);
  }
  return ms;
}

/// Millions of rays per second for `rays` traced in `ms` milliseconds.
double MraysPerSecond(uint64_t rays, double ms);

/// A JSON object whose keys keep the order they were set in, so rows read
/// alike from run to run. Non-finite numbers become null: JSON has no
/// infinity, and a null is caught by check_rows.py where a number is required.
class Row {
 public:
  /// A string value.
  Row& Set(std::string_view key, std::string_view value);
  /// A string value (keeps string literals from choosing the bool overload).
  Row& Set(std::string_view key, const char* value) { return Set(key, std::string_view(value)); }
  /// A string value.
  Row& Set(std::string_view key, const std::string& value) { return Set(key, std::string_view(value)); }
  /// A boolean value.
  Row& Set(std::string_view key, bool value);
  /// A floating-point value, printed with the shortest exact representation.
  Row& Set(std::string_view key, double value);
  /// A single-precision value, printed with the shortest representation of
  /// the float (274.4, not the 274.3999938964844 of its double).
  Row& Set(std::string_view key, float value);
  /// An integer value.
  template <std::integral T>
  requires(!std::same_as<T, bool>) Row& Set(std::string_view key, T value) {
    return SetRaw(key, std::to_string(value));
  }
  /// A 3-vector as a JSON array.
  Row& Set(std::string_view key, Vec3 value);
  /// null (for fields that exist but were not measured, e.g. Embree's SAH cost).
  Row& SetNull(std::string_view key);
  /// key_median, key_min, key_max and key_samples of a timing.
  Row& SetTiming(std::string_view key, const Timing& t);
  /// The object on one line.
  std::string Json() const;

 private:
  Row& SetRaw(std::string_view key, std::string json);
  std::vector<std::pair<std::string, std::string>> m_fields;
};

/// Prints each row to stdout as one line and appends it to a JSONL file when one was given.
class RowSink {
 public:
  /// `path` empty: stdout only.
  explicit RowSink(const std::string& path);
  /// Writes one row (flushed, so a later failure keeps the rows before it).
  void Emit(const Row& row);

 private:
  std::ofstream m_file;
};

/// Camera options shared by the experiments that take a scene file.
struct CameraOptions {
  std::string position;  ///< "X,Y,Z" or empty for the default framing
  std::string target;    ///< "X,Y,Z" or empty
  std::string up;        ///< "X,Y,Z" or empty (0,1,0)
  float fovYDeg = 45.0f;
};

/// Parses "X,Y,Z"; throws rg::Error naming `what` and the value otherwise.
Vec3 ParseVec3(std::string_view what, const std::string& text);

/// The camera `rendergirl` would use for these options: rg::FrameBounds of
/// the scene, then the options on top. Throws for a degenerate camera.
Camera MakeCamera(const Scene& scene, const CameraOptions& options, uint32_t width, uint32_t height);

/// Records the camera in a row as camera_pos, camera_target, camera_up, fov.
void SetCamera(Row& row, const Camera& camera);

/// Loads an OBJ into a fresh scene (warnings go to the log on stderr).
Scene LoadScene(const std::string& path);

/// Pixel-centre rays of every pixel, row-major from the top row, made exactly
/// as the device and tests/support/cpu_reference.cpp CameraRays make them.
std::vector<RgRay> CameraRays(const Camera& camera, uint32_t width, uint32_t height);

/// Pixel-centre rays of a regular grid of about `count` pixels spread over the image.
std::vector<RgRay> SampleCameraRays(const Camera& camera, uint32_t width, uint32_t height, uint32_t count);

/// Shadow rays as the renderer's shading makes them: from the hit point
/// (interpolated from the triangle's vertices, offset by rg_offset_ray along
/// the geometric normal facing the ray) toward the light's position, tmax the
/// distance. Only hits whose geometric normal faces the light get one, as in
/// rg_shade_local.
std::vector<RgRay> ShadowRays(const SceneSnapshot& snapshot, std::span<const RgRay> primary,
                              std::span<const RgHit> hits, Vec3 lightPosition);

/// A renderer opened on a device and shut down when it goes out of scope
/// (before main returns, so the ICD loader is still there).
class OpenRenderer {
 public:
  /// Opens the device chosen by `spec` (see rg::SelectDevice).
  explicit OpenRenderer(const std::string& spec);
  ~OpenRenderer();
  OpenRenderer(const OpenRenderer&) = delete;
  OpenRenderer& operator=(const OpenRenderer&) = delete;
  /// The renderer.
  Renderer& Get() { return m_renderer; }
  /// The device's name, as every row records it.
  const std::string& DeviceName() const { return m_renderer.Device().name; }

 private:
  Renderer m_renderer;
};

/// A row with the fields every row starts with: experiment, device, scene,
/// and kernel_overrides when rg_bench was given any (DescribeKernelOverrides).
Row BaseRow(std::string_view experiment, const std::string& device, const std::string& scene);

/// This process's kernel overrides (render/program_options.h) as the rg_bench
/// options that set them, e.g. "--kernel-per-mode=0 --nv-maxrregcount=64";
/// "" when none is set.
std::string DescribeKernelOverrides();

/// Parses a positive whole count, written plainly or as 1e6; throws rg::Error
/// naming `what` and the value otherwise.
uint64_t ParseCount(std::string_view what, const std::string& text);

/// Splits a comma-separated list; empty items are dropped.
std::vector<std::string> SplitList(const std::string& text);

}  // namespace rg::bench
