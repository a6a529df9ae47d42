// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/settings.h>

#include "../../kernels/shared/rg_types.h"

#include <fmt/format.h>

namespace rg {

const char* BvhModeName(BvhMode mode) {
  switch (mode) {
    case BvhMode::Paper: return "paper";
    case BvhMode::Sah: return "sah";
    case BvhMode::Ordered: return "ordered";
    case BvhMode::Wide: return "wide";
  }
  return "sah";
}

BvhMode ParseBvhMode(const std::string& name) {
  for (BvhMode mode : kBvhModes)
    if (name == BvhModeName(mode)) return mode;
  throw Error(fmt::format("unknown BVH mode '{}' (expected {})", name, BvhModeList()));
}

std::string BvhModeList(const char* separator) {
  std::string out;
  for (BvhMode mode : kBvhModes) {
    if (!out.empty()) out += separator;
    out += BvhModeName(mode);
  }
  return out;
}

void ValidateSettings(const RenderSettings& s) {
  if (s.width == 0 || s.height == 0)
    throw Error(fmt::format("image size {}x{} is empty: width and height must be at least 1", s.width, s.height));
  if (s.width > RenderSettings::kMaxDimension || s.height > RenderSettings::kMaxDimension ||
      static_cast<uint64_t>(s.width) * s.height > RenderSettings::kMaxPixels)
    throw Error(fmt::format("image size {}x{} is too large (at most {} per side and {} pixels)", s.width, s.height,
                            RenderSettings::kMaxDimension, RenderSettings::kMaxPixels));
  if (s.spp == 0 || s.spp > RenderSettings::kMaxSpp)
    throw Error(fmt::format("samples per pixel {} out of range (1..{})", s.spp, RenderSettings::kMaxSpp));
  if (s.maxDepth > RG_MAX_DEPTH_LIMIT)
    throw Error(fmt::format("max depth {} out of range (0..{})", s.maxDepth, RG_MAX_DEPTH_LIMIT));
}

}  // namespace rg
