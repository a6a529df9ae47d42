// SPDX-License-Identifier: LGPL-3.0-or-later
// Chi-square goodness-of-fit of a direction sampler against its pdf, as
// Mitsuba's and pbrt's BSDF tests do it: the sphere is binned in (cos theta,
// phi) cells (equal solid angle), the pdf is integrated numerically over each
// cell (nested adaptive Simpson) to get the expected counts, cells of low
// expectation are pooled, and the statistic's p-value is compared with a
// significance level (Sidak-corrected for the number of tests run).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rg::test {

/// PCG32 (O'Neill), for fixed-seed Monte Carlo in tests.
struct Pcg32 {
  uint64_t state = 0x853c49e6748fea9bULL, inc = 0xda3e39cb94b95bdbULL;
  explicit Pcg32(uint64_t seed = 1, uint64_t seq = 1) {
    state = 0u;
    inc = (seq << 1u) | 1u;
    NextU32();
    state += seed;
    NextU32();
  }
  uint32_t NextU32() {
    uint64_t old = state;
    state = old * 6364136223846793005ULL + inc;
    uint32_t x = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (x >> rot) | (x << ((0u - rot) & 31u));
  }
  /// Uniform in [0, 1) (24 bits: never rounds up to 1).
  float Next() { return static_cast<float>(NextU32() >> 8) * (1.0f / 16777216.0f); }
};

/// P(X >= x) for X chi-square distributed with dof degrees of freedom.
double ChiSquareSurvival(double x, int dof);

/// Per-test significance so that `tests` independent tests together reject a
/// correct sampler with probability alpha: 1 - (1 - alpha)^(1 / tests).
double SidakSignificance(double alpha, int tests);

struct ChiSquareResult {
  double statistic = 0.0;
  int dof = 0;
  double p_value = 1.0;
  int pooled_cells = 0;  ///< cells merged because their expectation was low
  bool passed = false;
  std::string message;  ///< why it failed, or a summary
};

/// Pearson's test of observed against expected counts (same length; their
/// totals should agree). Cells with expected < min_expected are pooled (lowest
/// first) until the pool reaches min_expected. A cell with (near) zero
/// expectation but observations fails the test outright.
ChiSquareResult ChiSquareTest(const std::vector<double>& observed, const std::vector<double>& expected,
                              double significance, double min_expected = 5.0);

/// The sphere binned in cos theta (from -1 to 1) and phi (0 to 2 pi).
struct SphereGrid {
  int cos_bins = 20;
  int phi_bins = 40;
  int Cells() const { return cos_bins * phi_bins; }
  /// Cell index of a (not necessarily unit) direction.
  int Cell(double x, double y, double z) const;
};

/// A density over directions: pdf(x, y, z) for a unit vector.
using DirectionPdf = std::function<double(double, double, double)>;

/// The integral of pdf over each cell of grid (per solid angle: dω = dcos dφ).
/// min_depth / max_depth bound the bisections of each 1D adaptive Simpson.
std::vector<double> IntegratePdfOverCells(const SphereGrid& grid, const DirectionPdf& pdf, double eps = 1e-6,
                                          int min_depth = 3, int max_depth = 10);

}  // namespace rg::test
