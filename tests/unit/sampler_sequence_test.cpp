// SPDX-License-Identifier: LGPL-3.0-or-later
// Host runs of the Owen-scrambled Sobol sampler (kernels/shared/rg_sampler.h):
// the direction numbers are Joe and Kuo's, dimension 0 is van der Corput,
// dimensions (0,1) are (0,k,2)-nets before and after scrambling and index
// shuffling, samples are uniform and in [0,1), the integration error of
// smooth functions falls faster than with independent random samples, and
// padded dimensions are uncorrelated with each other and across pixels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "shared/rg_sampler.h"

namespace rg::test {
namespace {

// The top `b` bits of a 32-bit fixed-point coordinate: its elementary interval
// of length 2^-b.
rg_uint Top(rg_uint x, unsigned b) { return b == 0 ? 0u : x >> (32u - b); }

// True when the 2^k points (us[i], vs[i]) put exactly one point in every
// elementary interval of area 2^-k (all shapes 2^-a x 2^-(k-a)).
bool IsNet(const std::vector<rg_uint>& us, const std::vector<rg_uint>& vs, unsigned k,
           std::string* why) {
  const size_t n = size_t{1} << k;
  if (us.size() != n || vs.size() != n) {
    *why = "wrong point count";
    return false;
  }
  std::vector<uint8_t> count(n);
  for (unsigned a = 0; a <= k; ++a) {
    std::fill(count.begin(), count.end(), 0);
    for (size_t i = 0; i < n; ++i) {
      const size_t cell = (size_t{Top(us[i], a)} << (k - a)) | Top(vs[i], k - a);
      if (++count[cell] > 1) {
        *why = "k=" + std::to_string(k) + " shape 2^-" + std::to_string(a) + " x 2^-" +
               std::to_string(k - a) + ": two points in cell " + std::to_string(cell);
        return false;
      }
    }
  }
  return true;
}

// One point per interval of length 2^-k.
bool IsStratified1d(const std::vector<rg_uint>& xs, unsigned k) {
  std::vector<uint8_t> count(size_t{1} << k);
  for (rg_uint x : xs)
    if (++count[Top(x, k)] > 1) return false;
  return xs.size() == count.size();
}

double RadicalInverse2(rg_uint i) {
  double r = 0.0, f = 0.5;
  for (; i != 0; i >>= 1, f *= 0.5)
    if (i & 1u) r += f;
  return r;
}

double Correlation(const std::vector<float>& a, const std::vector<float>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

double ChiSquare(const std::vector<float>& xs, int bins) {
  std::vector<double> count(bins);
  for (float x : xs) count[std::min(bins - 1, static_cast<int>(x * bins))] += 1;
  const double expected = static_cast<double>(xs.size()) / bins;
  double chi2 = 0;
  for (double c : count) chi2 += (c - expected) * (c - expected) / expected;
  return chi2;
}

// Least-squares slope of log(err) against log(n).
double LogLogSlope(const std::vector<double>& ns, const std::vector<double>& errs) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double m = static_cast<double>(ns.size());
  for (size_t i = 0; i < ns.size(); ++i) {
    const double x = std::log(ns[i]), y = std::log(errs[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

// ------------------------------------------------------------ the sequence

TEST(SamplerSequence, DirectionNumbersFollowJoeKuoRecurrence) {
  // new-joe-kuo-6.21201, d = 2..8: degree s, coefficients a, initial m_i.
  struct Row {
    unsigned s, a;
    unsigned m[5];
  };
  const Row rows[] = {{1, 0, {1}},          {2, 1, {1, 3}},        {3, 1, {1, 3, 1}},
                      {3, 2, {1, 1, 1}},    {4, 1, {1, 1, 3, 3}},  {4, 4, {1, 3, 5, 13}},
                      {5, 2, {1, 1, 5, 5, 17}}};
  ASSERT_EQ(RG_SOBOL_DIMS, 1u + sizeof rows / sizeof rows[0]);
  for (unsigned i = 0; i < 32; ++i)
    EXPECT_EQ(rg_sobol_directions[i], 1u << (31 - i)) << "dimension 0, bit " << i;
  for (unsigned d = 1; d < RG_SOBOL_DIMS; ++d) {
    const Row& r = rows[d - 1];
    rg_uint v[33] = {};
    for (unsigned i = 1; i <= r.s; ++i) v[i] = r.m[i - 1] << (32 - i);
    for (unsigned i = r.s + 1; i <= 32; ++i) {
      v[i] = v[i - r.s] ^ (v[i - r.s] >> r.s);
      for (unsigned k = 1; k < r.s; ++k) v[i] ^= ((r.a >> (r.s - 1 - k)) & 1u) * v[i - k];
    }
    for (unsigned i = 0; i < 32; ++i)
      EXPECT_EQ(rg_sobol_directions[d * 32 + i], v[i + 1]) << "dimension " << d << ", bit " << i;
  }
}

TEST(SamplerSequence, FirstDimensionIsVanDerCorput) {
  for (rg_uint i = 0; i < (1u << 16); ++i) {
    ASSERT_EQ(rg_sobol_bits(i, 0), rg_reverse_bits(i)) << i;
    ASSERT_EQ(static_cast<double>(rg_sobol_bits(i, 0)) * 0x1p-32, RadicalInverse2(i)) << i;
  }
  EXPECT_EQ(rg_sobol_bits(1, 0), 0x80000000u);
  EXPECT_EQ(rg_sobol_bits(0xffffffffu, 0), 0xffffffffu);
  EXPECT_EQ(rg_sobol_sample(0, 0, 0) >= 0.0f, true);
  // Point 2 of dimension 1 (m_2 = 3): 3/4; point 3: 1/2 xor 3/4 = 1/4.
  EXPECT_EQ(rg_sobol_bits(2, 1), 0xc0000000u);
  EXPECT_EQ(rg_sobol_bits(3, 1), 0x40000000u);
}

TEST(SamplerSequence, UnscrambledDims01AreNets) {
  std::string why;
  for (unsigned k = 1; k <= 16; ++k) {
    const rg_uint n = 1u << k;
    // The first 2^k points, and an aligned block further on (Sobol is a
    // (0,2)-sequence: every aligned block of 2^k points is a net).
    for (rg_uint block : {0u, 5u, 1000u}) {
      std::vector<rg_uint> us(n), vs(n);
      for (rg_uint i = 0; i < n; ++i) {
        us[i] = rg_sobol_bits(block * n + i, 0);
        vs[i] = rg_sobol_bits(block * n + i, 1);
      }
      EXPECT_TRUE(IsNet(us, vs, k, &why)) << "block " << block << ": " << why;
    }
  }
}

TEST(SamplerSequence, EveryDimensionIsStratified) {
  for (rg_uint d = 0; d < RG_SOBOL_DIMS; ++d)
    for (unsigned k : {1u, 4u, 10u, 16u}) {
      std::vector<rg_uint> xs(size_t{1} << k), ys(xs.size());
      for (rg_uint i = 0; i < xs.size(); ++i) {
        xs[i] = rg_sobol_bits(i, d);
        ys[i] = rg_sobol_scrambled_bits(i, d, 0xabcdu + d);
      }
      EXPECT_TRUE(IsStratified1d(xs, k)) << "dimension " << d << " k=" << k;
      EXPECT_TRUE(IsStratified1d(ys, k)) << "scrambled dimension " << d << " k=" << k;
    }
}

// ------------------------------------------------------------ scrambling

TEST(SamplerScramble, NestedUniformScrambleIsANestedBijection) {
  // Points sharing their top b bits still share them after the scramble.
  std::mt19937 rng(1);
  for (int t = 0; t < 20000; ++t) {
    const rg_uint x = rng(), seed = rng();
    const unsigned b = rng() % 32;
    const rg_uint y = (x & ~(0xffffffffu >> b)) | (rng() & (0xffffffffu >> b));
    ASSERT_EQ(Top(rg_nested_uniform_scramble(x, seed), b), Top(rg_nested_uniform_scramble(y, seed), b))
        << std::hex << x << " " << y << " b=" << std::dec << b;
  }
  // A bijection: all 2^16 values of the top bits come out distinct.
  std::vector<uint8_t> seen(1u << 16);
  for (rg_uint i = 0; i < (1u << 16); ++i) {
    const rg_uint s = Top(rg_nested_uniform_scramble(i << 16, 0x1234567u), 16);
    ASSERT_EQ(seen[s]++, 0) << i;
  }
}

TEST(SamplerScramble, ScrambledAndShuffledDims01StayNets) {
  std::string why;
  for (rg_uint seed : {0u, 1u, 7u, 0xdeadbeefu, 123456789u}) {
    for (unsigned k : {1u, 2u, 3u, 5u, 8u, 11u, 14u}) {
      const rg_uint n = 1u << k;
      std::vector<rg_uint> us(n), vs(n), su(n), sv(n);
      for (rg_uint i = 0; i < n; ++i) {
        us[i] = rg_sobol_scrambled_bits(i, 0, seed);
        vs[i] = rg_sobol_scrambled_bits(i, 1, seed);
        rg_sample_2d_bits(seed, i, seed % 13u, &su[i], &sv[i]);
      }
      EXPECT_TRUE(IsNet(us, vs, k, &why)) << "scrambled, seed " << seed << ": " << why;
      EXPECT_TRUE(IsNet(su, sv, k, &why)) << "shuffled, seed " << seed << ": " << why;
    }
  }
  // Every padded pair of a path (camera, then bounces) of several pixels.
  for (rg_uint px = 0; px < 4; ++px)
    for (rg_uint dim = 0; dim < 2 + 8 * RG_SAMPLE_DIMS_PER_BOUNCE; ++dim) {
      const unsigned k = 12;
      std::vector<rg_uint> su(1u << k), sv(1u << k), s1(1u << k);
      for (rg_uint i = 0; i < su.size(); ++i) {
        rg_sample_2d_bits(rg_pixel_seed(px, 3, 0), i, dim, &su[i], &sv[i]);
        s1[i] = rg_sample_1d_bits(rg_pixel_seed(px, 3, 0), i, dim);
      }
      EXPECT_TRUE(IsNet(su, sv, k, &why)) << "pixel " << px << " pair " << dim << ": " << why;
      EXPECT_TRUE(IsStratified1d(s1, k)) << "pixel " << px << " 1D dimension " << dim;
    }
}

TEST(SamplerScramble, FloatSamplesKeepTheNetUpToRounding) {
  // The float conversion rounds to nearest, so a coordinate at most 2^-25
  // below a cell boundary may round onto it; nothing else moves.
  int moved = 0, points = 0;
  for (rg_uint seed : {3u, 4u}) {
    const unsigned k = 16;
    for (rg_uint i = 0; i < (1u << k); ++i) {
      rg_uint bu, bv;
      float fu, fv;
      rg_sample_2d_bits(seed, i, 0, &bu, &bv);
      rg_sample_2d(seed, i, 0, &fu, &fv);
      ++points;
      for (unsigned a = 0; a <= k; ++a) {
        const double cu = std::floor(static_cast<double>(fu) * std::ldexp(1.0, a));
        if (cu != Top(bu, a)) {
          ++moved;
          ASSERT_EQ(cu, Top(bu, a) + 1.0);
          ASSERT_LE(static_cast<double>(fu) - static_cast<double>(bu) * 0x1p-32, 0x1p-25);
        }
      }
    }
  }
  std::printf("[ measured ] float cell moves (rounding onto a boundary): %d of %d points x 17 shapes\n",
              moved, points);
}

TEST(SamplerScramble, SeedsGiveDifferentEquallyStratifiedSets) {
  const unsigned k = 10;
  const rg_uint n = 1u << k;
  std::string why;
  std::vector<std::vector<rg_uint>> sets;
  for (rg_uint seed = 1; seed <= 6; ++seed) {
    std::vector<rg_uint> us(n), vs(n);
    for (rg_uint i = 0; i < n; ++i) rg_sample_2d_bits(seed, i, 0, &us[i], &vs[i]);
    EXPECT_TRUE(IsNet(us, vs, k, &why)) << "seed " << seed << ": " << why;
    std::vector<rg_uint> key(n);
    for (rg_uint i = 0; i < n; ++i) key[i] = us[i] ^ (vs[i] * 0x9e3779b9u);
    sets.push_back(key);
  }
  for (size_t a = 0; a < sets.size(); ++a)
    for (size_t b = a + 1; b < sets.size(); ++b) {
      int same_index = 0;
      for (rg_uint i = 0; i < n; ++i) same_index += sets[a][i] == sets[b][i];
      std::vector<rg_uint> sa = sets[a], sb = sets[b];
      std::sort(sa.begin(), sa.end());
      std::sort(sb.begin(), sb.end());
      std::vector<rg_uint> common;
      std::set_intersection(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(common));
      EXPECT_EQ(same_index, 0) << "seeds " << a + 1 << ", " << b + 1;
      EXPECT_EQ(common.size(), 0u) << "seeds " << a + 1 << ", " << b + 1;
    }
  // Neighbouring pixels get different first samples.
  std::vector<rg_uint> firsts;
  for (rg_uint y = 0; y < 32; ++y)
    for (rg_uint x = 0; x < 32; ++x) firsts.push_back(rg_sample_1d_bits(rg_pixel_seed(x, y, 0), 0, 0));
  std::sort(firsts.begin(), firsts.end());
  EXPECT_EQ(std::unique(firsts.begin(), firsts.end()) - firsts.begin(), 1024);
}

// ------------------------------------------------------------ distribution

TEST(SamplerDistribution, ChiSquarePerDimension) {
  // 2^16 points into 100 bins (not a power of two, so the net structure does
  // not make the count trivially exact). Critical value of chi^2 with 99
  // degrees of freedom at p = 0.001: 148.23. Also a prefix of 50000 samples,
  // not a power of two.
  const double kCritical = 148.23;
  double worst = 0;
  std::string worst_name;
  auto check = [&](const std::vector<float>& xs, const std::string& name) {
    const double chi2 = ChiSquare(xs, 100);
    EXPECT_LT(chi2, kCritical) << name;
    if (chi2 > worst) worst = chi2, worst_name = name;
  };
  for (rg_uint count : {1u << 16, 50000u}) {
    const std::string suffix = " n=" + std::to_string(count);
    for (rg_uint d = 0; d < RG_SOBOL_DIMS; ++d) {
      std::vector<float> xs(count);
      for (rg_uint i = 0; i < count; ++i) xs[i] = rg_sobol_sample(i, d, 99u);
      check(xs, "sobol dim " + std::to_string(d) + suffix);
    }
    for (rg_uint dim = 0; dim < 10; ++dim) {
      std::vector<float> us(count), vs(count), ws(count);
      for (rg_uint i = 0; i < count; ++i) {
        rg_sample_2d(rg_pixel_seed(17, 5, 2), i, dim, &us[i], &vs[i]);
        ws[i] = rg_sample_1d(rg_pixel_seed(17, 5, 2), i, dim);
      }
      check(us, "pair " + std::to_string(dim) + " u" + suffix);
      check(vs, "pair " + std::to_string(dim) + " v" + suffix);
      check(ws, "1d " + std::to_string(dim) + suffix);
    }
  }
  std::printf("[ measured ] largest chi^2 (99 dof, 100 bins): %.3f (%s), critical %.2f\n", worst,
              worst_name.c_str(), kCritical);
}

TEST(SamplerDistribution, ValuesInUnitIntervalNeverOne) {
  EXPECT_EQ(rg_bits_to_unit_float(0xffffffffu), RG_ONE_MINUS_EPSILON);
  EXPECT_EQ(rg_bits_to_unit_float(0u), 0.0f);
  EXPECT_LT(RG_ONE_MINUS_EPSILON, 1.0f);
  EXPECT_EQ(std::nextafter(RG_ONE_MINUS_EPSILON, 2.0f), 1.0f);
  // The whole top range, where rounding reaches 2^32, and a stride below it.
  for (rg_uint x = 0xff000000u;; ++x) {
    const float f = rg_bits_to_unit_float(x);
    ASSERT_TRUE(f >= 0.0f && f < 1.0f) << std::hex << x;
    if (x == 0xffffffffu) break;
  }
  float prev = -1.0f;
  for (uint64_t x = 0; x <= 0xffffffffu; x += 4099) {
    const float f = rg_bits_to_unit_float(static_cast<rg_uint>(x));
    ASSERT_TRUE(f >= prev && f < 1.0f) << x;  // monotone too
    prev = f;
  }
  // The samplers at the ends of the index range, many seeds and dimensions.
  for (rg_uint seed = 0; seed < 2000; ++seed)
    for (rg_uint index : {0u, 1u, 0x7fffffffu, 0x80000000u, 0xfffffffeu, 0xffffffffu}) {
      for (rg_uint d = 0; d < RG_SOBOL_DIMS; ++d) {
        const float x = rg_sobol_sample(index, d, seed);
        ASSERT_TRUE(x >= 0.0f && x < 1.0f) << index << " " << d << " " << seed;
      }
      float u, v;
      rg_sample_2d(seed, index, seed % 7u, &u, &v);
      const float w = rg_sample_1d(seed, index, seed % 5u);
      ASSERT_TRUE(u >= 0.0f && u < 1.0f && v >= 0.0f && v < 1.0f && w >= 0.0f && w < 1.0f);
    }
}

TEST(SamplerDistribution, PaddedDimensionsAreUncorrelated) {
  // 2^16 samples of every coordinate of a pixel's path (camera pairs, two
  // bounces of 1D and 2D dimensions) and of a neighbouring pixel.
  //
  // Correlation: for independent uniforms r has standard deviation
  // 1/sqrt(n) = 0.0039. The samples are not independent draws, though:
  // samples i and i^1 differ in the top bit of every padded coordinate at
  // once (the shuffle and the scramble are both nested), which about doubles
  // the variance of pair statistics. The bound 0.025 is about 4.5 of those
  // sigmas.
  //
  // Joint 16x16 histogram: for the same reason its chi^2 is not chi^2(255)
  // distributed (an ideal Owen scramble, a hash of each bit's prefix, gave
  // mean 237 and maximum 418 over 276 pairs in development, where the 255-dof
  // p = 0.001 critical value is 330.52). The check is therefore: every pair
  // below 2 x 330.52 (the critical value with every point counted twice) and
  // the mean over all pairs below 270 (255 + 6%). Reusing a seed for two
  // dimensions gives chi^2 in the hundred thousands.
  const rg_uint n = 1u << 16;
  const double kMaxR = 0.025, kMaxChi2 = 2 * 330.52, kMaxMeanChi2 = 270;
  const rg_uint pixel = rg_pixel_seed(40, 21, 0);
  std::vector<std::vector<float>> coords;
  std::vector<std::string> names;
  for (rg_uint dim = 0; dim < 2 + 2 * RG_SAMPLE_DIMS_PER_BOUNCE; ++dim) {
    std::vector<float> us(n), vs(n), ws(n);
    for (rg_uint i = 0; i < n; ++i) {
      rg_sample_2d(pixel, i, dim, &us[i], &vs[i]);
      ws[i] = rg_sample_1d(pixel, i, dim);
    }
    coords.push_back(us), names.push_back("pair " + std::to_string(dim) + " u");
    coords.push_back(vs), names.push_back("pair " + std::to_string(dim) + " v");
    coords.push_back(ws), names.push_back("1d " + std::to_string(dim));
  }
  // The same pairs in a neighbouring pixel.
  for (rg_uint dim : {0u, 3u}) {
    std::vector<float> us(n), vs(n);
    for (rg_uint i = 0; i < n; ++i) rg_sample_2d(rg_pixel_seed(41, 21, 0), i, dim, &us[i], &vs[i]);
    coords.push_back(us), names.push_back("next pixel pair " + std::to_string(dim) + " u");
  }
  double worst_r = 0, worst_chi2 = 0, sum_chi2 = 0;
  int pairs = 0;
  for (size_t a = 0; a < coords.size(); ++a)
    for (size_t b = a + 1; b < coords.size(); ++b) {
      if (names[a].substr(0, 5) == "pair " && names[b].substr(0, 5) == "pair " &&
          names[a].substr(0, names[a].size() - 2) == names[b].substr(0, names[b].size() - 2))
        continue;  // u and v of one pair: a net, checked elsewhere
      const double r = Correlation(coords[a], coords[b]);
      EXPECT_LT(std::fabs(r), kMaxR) << names[a] << " vs " << names[b];
      worst_r = std::max(worst_r, std::fabs(r));
      std::vector<double> cell(256);
      for (rg_uint i = 0; i < n; ++i)
        cell[static_cast<int>(coords[a][i] * 16) * 16 + static_cast<int>(coords[b][i] * 16)] += 1;
      double chi2 = 0;
      for (double c : cell) chi2 += (c - n / 256.0) * (c - n / 256.0) / (n / 256.0);
      EXPECT_LT(chi2, kMaxChi2) << names[a] << " vs " << names[b];
      worst_chi2 = std::max(worst_chi2, chi2);
      sum_chi2 += chi2, ++pairs;
    }
  EXPECT_LT(sum_chi2 / pairs, kMaxMeanChi2);
  std::printf("[ measured ] %d coordinate pairs: largest |r| %.4f (bound %.3f); joint chi^2 mean %.1f "
              "(bound %.0f), largest %.1f (bound %.1f)\n", pairs, worst_r, kMaxR, sum_chi2 / pairs,
              kMaxMeanChi2, worst_chi2, kMaxChi2);
}

// ------------------------------------------------------------ convergence

struct Convergence {
  double sobol_slope, random_slope, sobol_err_last, random_err_last;
};

// RMS error over `seeds` pixel seeds at n = 2^2 .. 2^14, and fitted slopes.
template <class F>
Convergence MeasureConvergence(F f, double exact, int seeds) {
  std::vector<double> ns, sobol_err, random_err;
  for (unsigned k = 2; k <= 14; ++k) {
    const rg_uint n = 1u << k;
    double se = 0, re = 0;
    for (int s = 0; s < seeds; ++s) {
      const rg_uint seed = rg_hash_lowbias(static_cast<rg_uint>(s) + 1000u * k);
      double sum = 0;
      for (rg_uint i = 0; i < n; ++i) {
        float u, v;
        rg_sample_2d(seed, i, 0, &u, &v);
        sum += f(u, v);
      }
      se += (sum / n - exact) * (sum / n - exact);
      std::mt19937 rng(seed);
      std::uniform_real_distribution<float> uni(0.0f, 1.0f);
      sum = 0;
      for (rg_uint i = 0; i < n; ++i) {
        const float u = uni(rng), v = uni(rng);
        sum += f(u, v);
      }
      re += (sum / n - exact) * (sum / n - exact);
    }
    ns.push_back(n);
    sobol_err.push_back(std::sqrt(se / seeds));
    random_err.push_back(std::sqrt(re / seeds));
  }
  return {LogLogSlope(ns, sobol_err), LogLogSlope(ns, random_err), sobol_err.back(),
          random_err.back()};
}

TEST(SamplerConvergence, SmoothIntegrandsConvergeFasterThanRandom) {
  const int kSeeds = 32;
  // Gaussian bump centred at (0.4, 0.6), sigma 0.15: separable, exact via erf.
  const double c0 = 0.4, c1 = 0.6, sg = 0.15;
  auto gauss1d = [&](double c) {
    const double k = sg * std::sqrt(2.0);
    return sg * std::sqrt(M_PI / 2.0) * (std::erf((1.0 - c) / k) - std::erf(-c / k));
  };
  const double gauss_exact = gauss1d(c0) * gauss1d(c1);
  auto gauss = [&](float u, float v) {
    return std::exp(-((u - c0) * (u - c0) + (v - c1) * (v - c1)) / (2 * sg * sg));
  };
  // Bilinear: integral 0.25 + 0.5*0.5 + 0.25*0.5 + 0.1 = 0.725.
  auto bilinear = [](float u, float v) { return double(u) * v + 0.5 * u + 0.25 * v + 0.1; };
  const Convergence g = MeasureConvergence(gauss, gauss_exact, kSeeds);
  const Convergence b = MeasureConvergence(bilinear, 0.725, kSeeds);
  std::printf("[ measured ] RMS error slope, n = 2^2..2^14, %d seeds: gaussian sobol %.3f random %.3f "
              "(err at 2^14: %.2e vs %.2e); bilinear sobol %.3f random %.3f (%.2e vs %.2e)\n",
              kSeeds, g.sobol_slope, g.random_slope, g.sobol_err_last, g.random_err_last,
              b.sobol_slope, b.random_slope, b.sobol_err_last, b.random_err_last);
  for (const Convergence& c : {g, b}) {
    EXPECT_LT(c.sobol_slope, -0.75);
    EXPECT_GT(c.random_slope, -0.65);
    EXPECT_LT(c.random_slope, -0.35);
    EXPECT_LT(c.sobol_err_last * 10, c.random_err_last);
  }
}

}  // namespace
}  // namespace rg::test
