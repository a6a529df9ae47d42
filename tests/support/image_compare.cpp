// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/image_compare.h"

#include "support/test_paths.h"

#include <rendergirl/image_io.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

namespace rg::test {

ImageDiff CompareImages(const Frame& a, const Frame& b, double tolerance) {
  ImageDiff d;
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size() || a.rgba.empty()) {
    d.sizeMismatch = true;
    d.rmse = d.maxAbs = d.fractionOver = 1.0;
    return d;
  }
  const size_t pixels = static_cast<size_t>(a.width) * a.height;
  double sum = 0.0;
  size_t over = 0;
  for (size_t i = 0; i < pixels; ++i) {
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) {
      auto enc = [](float v) { return static_cast<double>(LinearToSrgb(std::clamp(v, 0.0f, 1.0f))); };
      double diff = std::fabs(enc(a.rgba[i * 4 + c]) - enc(b.rgba[i * 4 + c]));
      sum += diff * diff;
      worst = std::max(worst, diff);
    }
    d.maxAbs = std::max(d.maxAbs, worst);
    if (worst > tolerance) ++over;
  }
  d.rmse = std::sqrt(sum / static_cast<double>(pixels * 3));
  d.fractionOver = static_cast<double>(over) / static_cast<double>(pixels);
  return d;
}

ImageDiff CompareWithReference(const Frame& frame, const std::string& name, double tolerance, bool* updated) {
  namespace fs = std::filesystem;
  fs::path path = fs::path(SourceDir()) / "tests" / "render" / "references" / (name + ".png");
  *updated = false;
  if (const char* update = std::getenv("RG_UPDATE_REFERENCES"); update && std::string(update) == "1") {
    fs::create_directories(path.parent_path());
    WritePng(path.string(), frame);
    *updated = true;
    return {};
  }
  Frame reference = ReadPng(path.string());
  return CompareImages(frame, reference, tolerance);
}

}  // namespace rg::test
