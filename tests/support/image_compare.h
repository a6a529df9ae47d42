// SPDX-License-Identifier: LGPL-3.0-or-later
// Image comparison for render tests, in sRGB-encoded [0, 1] space (what a
// viewer sees), so thresholds read as fractions of the 8-bit range.
#pragma once

#include <rendergirl/frame.h>

#include <string>

namespace rg::test {

/// Differences between two frames of equal size (colour channels only).
struct ImageDiff {
  double rmse = 0.0;               ///< root mean square over R, G, B, encoded
  double maxAbs = 0.0;             ///< largest channel difference, encoded
  double fractionOver = 0.0;       ///< fraction of pixels whose largest channel difference exceeds `tolerance`
  bool sizeMismatch = false;
};

/// Compares `a` and `b` (linear RGBA); `tolerance` is in encoded units.
ImageDiff CompareImages(const Frame& a, const Frame& b, double tolerance);

/// Compares `frame` with the reviewed reference PNG `references/<name>.png`
/// under tests/render. With RG_UPDATE_REFERENCES=1 in the environment the
/// reference is (re)written instead and `*updated` is set.
ImageDiff CompareWithReference(const Frame& frame, const std::string& name, double tolerance, bool* updated);

}  // namespace rg::test
