// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/limits.h>
#include <rendergirl/math.h>

#include <cstdint>
#include <string>

namespace rg {

/// How the acceleration structure is built and walked.
enum class BvhMode {
  Paper,  ///< the 2016 method: object leaves, median split on X/Y alternately, stackless
  Sah,    ///< binned-SAH bottom level per mesh, SAH top level over instances, stackless
  Ordered,  ///< the same SAH trees as two-child nodes, walked nearest child first with a short stack;
            ///< singly used, untransformed meshes share one bottom level
  Wide,     ///< the ordered mode's trees with four-child bottom-level nodes, four boxes tested in one step
};

/// Every mode, in the order front ends list them.
inline constexpr BvhMode kBvhModes[] = {BvhMode::Paper, BvhMode::Sah, BvhMode::Ordered, BvhMode::Wide};

/// "paper", "sah", "ordered" or "wide".
const char* BvhModeName(BvhMode mode);
/// Parses a mode name; throws rg::Error naming the value (and the modes) otherwise.
BvhMode ParseBvhMode(const std::string& name);
/// The mode names joined by `separator` ("paper, sah, ordered, wide").
std::string BvhModeList(const char* separator = ", ");

/// AOV bits for RenderSettings::aovs.
enum AovFlags : uint32_t {
  kAovNone = 0,
  kAovDepth = 1,
  kAovNormal = 2,
  kAovObject = 4,
  kAovTriangle = 8,
};

/// Per-render options.
struct RenderSettings {
  uint32_t width = 800;
  uint32_t height = 600;
  uint32_t spp = 1;       ///< stratified samples per pixel
  uint32_t maxDepth = 4;  ///< reflection/refraction bounces (0..kMaxDepth)
  BvhMode bvh = BvhMode::Sah;
  /// Bottom levels with spatial splits (SBVH): fewer steps per ray, a slower
  /// build, more triangle entries; the same hits (SnapshotBuilder::Build).
  bool spatialSplits = false;
  uint32_t aovs = kAovNone;
  /// Count rays by kind (RenderStats); costs atomics, so benchmarks count in a
  /// separate run from the timed ones.
  bool countRays = false;
  /// The limits of rendergirl/limits.h, under the names older callers use.
  static constexpr uint64_t kMaxPixels = kMaxImagePixels;
  static constexpr uint32_t kMaxDimension = kMaxImageSide;
  static constexpr uint32_t kMaxSpp = kMaxSamplesPerPixel;
};

/// Throws rg::Error naming the offending value when settings are out of range.
void ValidateSettings(const RenderSettings& settings);

}  // namespace rg
