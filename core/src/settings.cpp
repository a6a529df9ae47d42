// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/settings.h>

#include "../../kernels/shared/rg_types.h"

namespace rg {

static_assert(kMaxDepth == RG_MAX_DEPTH_LIMIT, "limits.h and the kernels' path stack must agree on the depth limit");

const char* BvhModeName(BvhMode mode) {
  switch (mode) {
    case BvhMode::Paper:
      return "paper";
    case BvhMode::Sah:
      return "sah";
    case BvhMode::Ordered:
      return "ordered";
    case BvhMode::Wide:
      return "wide";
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

const char* IntegratorName(Integrator integrator) {
  return integrator == Integrator::Path ? "path" : "whitted";
}

Integrator ParseIntegrator(const std::string& name) {
  if (name == "whitted") return Integrator::Whitted;
  if (name == "path") return Integrator::Path;
  throw Error(fmt::format("unknown integrator '{}' (expected path or whitted)", name));
}

BvhOptions BvhPreset(BvhMode mode, bool spatialSplits) {
  BvhOptions o;
  o.spatialSplits = spatialSplits;
  switch (mode) {
    case BvhMode::Paper:
      o.build = BvhBuild::Paper;
      o.spatialSplits = false;
      break;
    case BvhMode::Sah:
      break;
    case BvhMode::Ordered:
      o.layout = BvhLayout::Ordered;
      o.mergeSingleUse = true;
      break;
    case BvhMode::Wide:
      o.layout = BvhLayout::Wide;
      o.mergeSingleUse = true;
      break;
  }
  return o;
}

const char* BvhLayoutName(BvhLayout layout) {
  switch (layout) {
    case BvhLayout::Stackless:
      return "stackless";
    case BvhLayout::Ordered:
      return "ordered";
    case BvhLayout::Wide:
      return "wide";
  }
  return "stackless";
}

BvhLayout ParseBvhLayout(const std::string& name) {
  for (BvhLayout l : {BvhLayout::Stackless, BvhLayout::Ordered, BvhLayout::Wide})
    if (name == BvhLayoutName(l)) return l;
  throw Error(fmt::format("unknown BVH layout '{}' (expected stackless, ordered or wide)", name));
}

std::string DescribeBvh(const BvhOptions& o) {
  return fmt::format("{} build, {} layout{}{}", o.build == BvhBuild::Paper ? "paper" : "sah", BvhLayoutName(o.layout),
                     o.mergeSingleUse ? ", merged" : "", o.spatialSplits ? ", spatial splits" : "");
}

void ValidateBvhOptions(const BvhOptions& o) {
  if (o.build != BvhBuild::Paper) return;
  if (o.layout != BvhLayout::Stackless)
    throw Error(fmt::format("the paper build has no tree inside an object to lay out as '{}' (it walks stackless only)",
                            BvhLayoutName(o.layout)));
  if (o.mergeSingleUse) throw Error("the paper build keeps objects apart: it cannot merge meshes");
}

BvhOptions RenderSettings::Bvh() const {
  BvhOptions o = BvhPreset(bvh, spatialSplits);
  if (bvhLayout) o.layout = *bvhLayout;
  if (mergeSingleUse) o.mergeSingleUse = *mergeSingleUse;
  return o;
}

void RenderSettings::SetBvh(const BvhOptions& o) {
  if (o.build == BvhBuild::Paper)
    bvh = BvhMode::Paper;
  else if (o.layout == BvhLayout::Ordered)
    bvh = BvhMode::Ordered;
  else if (o.layout == BvhLayout::Wide)
    bvh = BvhMode::Wide;
  else
    bvh = BvhMode::Sah;
  spatialSplits = o.spatialSplits;
  const BvhOptions preset = BvhPreset(bvh, spatialSplits);
  bvhLayout = o.layout == preset.layout ? std::nullopt : std::optional(o.layout);
  mergeSingleUse = o.mergeSingleUse == preset.mergeSingleUse ? std::nullopt : std::optional(o.mergeSingleUse);
}

void ValidateSettings(const RenderSettings& s) {
  if (s.width == 0 || s.height == 0)
    throw Error(fmt::format("image size {}x{} is empty: width and height must be at least 1", s.width, s.height));
  if (s.width > kMaxImageSide || s.height > kMaxImageSide ||
      static_cast<uint64_t>(s.width) * s.height > kMaxImagePixels)
    throw Error(fmt::format("image size {}x{} is too large (at most {} per side and {} pixels)", s.width, s.height,
                            kMaxImageSide, kMaxImagePixels));
  if (s.spp == 0 || s.spp > kMaxSamplesPerPixel)
    throw Error(fmt::format("samples per pixel {} out of range (1..{})", s.spp, kMaxSamplesPerPixel));
  if (s.maxDepth > kMaxDepth) throw Error(fmt::format("max depth {} out of range (0..{})", s.maxDepth, kMaxDepth));
  ValidateBvhOptions(s.Bvh());
}

}  // namespace rg
