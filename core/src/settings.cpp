// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/settings.h>

#include "../../kernels/shared/rg_types.h"

#include <fmt/format.h>

namespace rg {

static_assert(kMaxDepth == RG_MAX_DEPTH_LIMIT, "limits.h and the kernels' path stack must agree on the depth limit");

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
  if (s.width > kMaxImageSide || s.height > kMaxImageSide || static_cast<uint64_t>(s.width) * s.height > kMaxImagePixels)
    throw Error(fmt::format("image size {}x{} is too large (at most {} per side and {} pixels)", s.width, s.height,
                            kMaxImageSide, kMaxImagePixels));
  if (s.spp == 0 || s.spp > kMaxSamplesPerPixel)
    throw Error(fmt::format("samples per pixel {} out of range (1..{})", s.spp, kMaxSamplesPerPixel));
  if (s.maxDepth > kMaxDepth) throw Error(fmt::format("max depth {} out of range (0..{})", s.maxDepth, kMaxDepth));
}

}  // namespace rg
