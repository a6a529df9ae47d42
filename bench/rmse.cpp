// SPDX-License-Identifier: LGPL-3.0-or-later
// `rg_bench rmse`: how far an image is from a reference, in linear and in
// sRGB-encoded units (the latter is what the render tests budget).
#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>

#include <cmath>

#include "experiments.h"

namespace rg::bench {

void RunRmse(const CommonOptions& common, const std::string& a, const std::string& b) {
  RowSink sink(common.out);
  const Frame fa = ReadExr(a), fb = ReadExr(b);
  if (fa.width != fb.width || fa.height != fb.height)
    throw Error(fmt::format("'{}' is {}x{} but '{}' is {}x{}", a, fa.width, fa.height, b, fb.width, fb.height));
  const size_t pixels = static_cast<size_t>(fa.width) * fa.height;
  if (pixels == 0) throw Error(fmt::format("'{}' has no pixels", a));
  double sumLinear = 0.0, sumSrgb = 0.0, maxLinear = 0.0;
  uint64_t nonFinite = 0;
  for (size_t p = 0; p < pixels; ++p)
    for (int c = 0; c < 3; ++c) {
      const float va = fa.rgba[p * 4 + c], vb = fb.rgba[p * 4 + c];
      if (!std::isfinite(va) || !std::isfinite(vb)) {
        ++nonFinite;
        continue;
      }
      const double d = static_cast<double>(va) - vb;
      sumLinear += d * d;
      maxLinear = std::max(maxLinear, std::fabs(d));
      // Display units: clamp to [0, 1] as the PNG writer does, then encode.
      const double s =
          static_cast<double>(LinearToSrgb(std::clamp(va, 0.0f, 1.0f))) - LinearToSrgb(std::clamp(vb, 0.0f, 1.0f));
      sumSrgb += s * s;
    }
  if (nonFinite) throw Error(fmt::format("{} colour values of '{}' or '{}' are not finite", nonFinite, a, b));
  const double n = static_cast<double>(pixels) * 3.0;
  Row row;
  row.Set("experiment", "rmse");
  row.SetNull("device");  // no device: two files compared on the host
  row.SetNull("scene");
  row.Set("a", a);
  row.Set("b", b);
  row.Set("width", fa.width);
  row.Set("height", fa.height);
  row.Set("channels", "R,G,B");
  row.Set("rmse_linear", std::sqrt(sumLinear / n));
  row.Set("rmse_srgb", std::sqrt(sumSrgb / n));
  row.Set("max_abs_diff_linear", maxLinear);
  sink.Emit(row);
}

}  // namespace rg::bench
