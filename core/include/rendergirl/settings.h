// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/limits.h>
#include <rendergirl/math.h>

#include <cstdint>
#include <optional>
#include <string>

namespace rg {

/// Presets over the acceleration structure's choices (BvhOptions), as the
/// console's --bvh names them.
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

/// How bottom levels are built.
enum class BvhBuild {
  Paper,  ///< the 2016 method: no tree inside an object (every triangle of a hit object is tested),
          ///< objects split at the median of their centres on X and Y alternately
  Sah,    ///< binned SAH per mesh (with spatial splits when asked), SAH over instances
};

/// How the trees are stored and walked.
enum class BvhLayout {
  Stackless,  ///< the seed's escape-index arrays, walked without a stack
  Ordered,    ///< two-child nodes, nearest child first, with a short stack
  Wide,       ///< four-child bottom-level nodes (four boxes in one step) under a two-child top level
};

/// The acceleration structure's choices, each independent of the others but
/// for the paper build, which has no tree inside an object to lay out or
/// merge (only the stackless layout, no merging). Every choice gives the same hits.
struct BvhOptions {
  BvhBuild build = BvhBuild::Sah;
  BvhLayout layout = BvhLayout::Stackless;
  /// Untransformed instances of meshes drawn once (the objects of an OBJ
  /// file) share one bottom level, so rays are not sorted through a top level
  /// of overlapping object boxes.
  bool mergeSingleUse = false;
  /// Bottom levels with spatial splits (SBVH): fewer steps per ray, a slower
  /// build, more triangle entries (SAH build only).
  bool spatialSplits = false;
  friend bool operator==(const BvhOptions&, const BvhOptions&) = default;
};

/// The choices a preset stands for: paper (paper build), sah (SAH,
/// stackless), ordered (SAH, ordered, merged) and wide (SAH, wide, merged).
BvhOptions BvhPreset(BvhMode mode, bool spatialSplits = false);
/// "stackless", "ordered" or "wide".
const char* BvhLayoutName(BvhLayout layout);
/// Parses a layout name; throws rg::Error naming the value otherwise.
BvhLayout ParseBvhLayout(const std::string& name);
/// A short description ("sah build, wide layout, merged, spatial splits").
std::string DescribeBvh(const BvhOptions& options);
/// Throws rg::Error for choices the kernels cannot walk (the paper build
/// with another layout than stackless, or with merging).
void ValidateBvhOptions(const BvhOptions& options);

/// How light is carried from the lights to the camera.
enum class Integrator {
  Whitted,  ///< the fast preview: hard shadows from point, spot and sun lights, mirrors, refraction, ambient world
  Path,     ///< unidirectional path tracing over the Principled material model (docs/RENDERING.md)
};
/// "whitted" or "path".
const char* IntegratorName(Integrator integrator);
/// Parses an integrator name; throws rg::Error naming the value otherwise.
Integrator ParseIntegrator(const std::string& name);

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
  uint32_t maxDepth = 4;  ///< reflection/refraction bounces, or the path's bounces (0..kMaxDepth)
  Integrator integrator = Integrator::Whitted;
  BvhMode bvh = BvhMode::Sah;  ///< the preset (BvhPreset), refined by the fields below
  /// Bottom levels with spatial splits (SBVH): fewer steps per ray, a slower
  /// build, more triangle entries; the same hits (SnapshotBuilder::Build).
  bool spatialSplits = false;
  std::optional<BvhLayout> bvhLayout;   ///< the preset's layout when unset
  std::optional<bool> mergeSingleUse;   ///< the preset's choice when unset
  /// The acceleration structure's choices: the preset with the fields above.
  BvhOptions Bvh() const;
  /// Sets bvh and the fields above so that Bvh() gives `options`.
  void SetBvh(const BvhOptions& options);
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
