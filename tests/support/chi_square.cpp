// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/chi_square.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace rg::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Regularised lower incomplete gamma P(a, x) by its series (x < a + 1).
double GammaPSeries(double a, double x) {
  double sum = 1.0 / a, term = sum, ap = a;
  for (int n = 0; n < 10000; ++n) {
    ap += 1.0;
    term *= x / ap;
    sum += term;
    if (std::fabs(term) < std::fabs(sum) * 1e-15) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Regularised upper incomplete gamma Q(a, x) by Lentz's continued fraction (x >= a + 1).
double GammaQFraction(double a, double x) {
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

struct Simpson {
  const std::function<double(double)>& f;
  double eps;
  int min_depth;

  double Recurse(double a, double b, double fa, double fm, double fb, double whole, double tol, int depth,
                 int level) const {
    double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    double flm = f(lm), frm = f(rm);
    double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    double delta = left + right - whole;
    if (depth <= 0 || (level >= min_depth && std::fabs(delta) <= 15.0 * tol)) return left + right + delta / 15.0;
    return Recurse(a, m, fa, flm, fm, left, 0.5 * tol, depth - 1, level + 1) +
           Recurse(m, b, fm, frm, fb, right, 0.5 * tol, depth - 1, level + 1);
  }
  double Integrate(double a, double b, int max_depth) const {
    double fa = f(a), fm = f(0.5 * (a + b)), fb = f(b);
    double whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    return Recurse(a, b, fa, fm, fb, whole, eps, max_depth, 0);
  }
};

}  // namespace

double ChiSquareSurvival(double x, int dof) {
  if (dof <= 0) return 1.0;
  if (x <= 0.0) return 1.0;
  double a = 0.5 * dof, h = 0.5 * x;
  if (h < a + 1.0) return 1.0 - GammaPSeries(a, h);
  return GammaQFraction(a, h);
}

double SidakSignificance(double alpha, int tests) { return 1.0 - std::pow(1.0 - alpha, 1.0 / std::max(tests, 1)); }

ChiSquareResult ChiSquareTest(const std::vector<double>& observed, const std::vector<double>& expected,
                              double significance, double min_expected) {
  ChiSquareResult r;
  const double total = std::accumulate(observed.begin(), observed.end(), 0.0);
  std::vector<size_t> order(expected.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
  double pooled_obs = 0.0, pooled_exp = 0.0, chsq = 0.0;
  int cells = 0;
  for (size_t i : order) {
    if (expected[i] <= 0.0) {
      if (observed[i] > total * 1e-5) {
        std::ostringstream s;
        s << "cell " << i << " has expectation 0 but " << observed[i] << " samples";
        r.message = s.str();
        return r;
      }
      continue;
    }
    if (expected[i] < min_expected) {
      pooled_obs += observed[i];
      pooled_exp += expected[i];
      ++r.pooled_cells;
    } else if (pooled_exp > 0.0 && pooled_exp < min_expected) {
      // the pool is still too small: this cell joins it
      pooled_obs += observed[i];
      pooled_exp += expected[i];
      ++r.pooled_cells;
    } else {
      double d = observed[i] - expected[i];
      chsq += d * d / expected[i];
      ++cells;
    }
  }
  if (pooled_exp > 0.0) {
    double d = pooled_obs - pooled_exp;
    chsq += d * d / pooled_exp;
    ++cells;
  }
  r.statistic = chsq;
  r.dof = cells - 1;
  r.p_value = ChiSquareSurvival(chsq, r.dof);
  r.passed = r.p_value >= significance;
  std::ostringstream s;
  s << "chi2 = " << chsq << ", dof = " << r.dof << ", p = " << r.p_value << " (significance " << significance
    << ", " << r.pooled_cells << " cells pooled)";
  r.message = s.str();
  return r;
}

int SphereGrid::Cell(double x, double y, double z) const {
  double len = std::sqrt(x * x + y * y + z * z);
  double c = len > 0.0 ? z / len : 0.0;
  int ci = static_cast<int>(std::floor((c + 1.0) * 0.5 * cos_bins));
  ci = std::clamp(ci, 0, cos_bins - 1);
  double phi = std::atan2(y, x);
  if (phi < 0.0) phi += 2.0 * kPi;
  int pi = static_cast<int>(std::floor(phi / (2.0 * kPi) * phi_bins));
  pi = std::clamp(pi, 0, phi_bins - 1);
  return ci * phi_bins + pi;
}

std::vector<double> IntegratePdfOverCells(const SphereGrid& grid, const DirectionPdf& pdf, double eps,
                                          int min_depth, int max_depth) {
  std::vector<double> out(grid.Cells(), 0.0);
  const double dc = 2.0 / grid.cos_bins, dp = 2.0 * kPi / grid.phi_bins;
  for (int ci = 0; ci < grid.cos_bins; ++ci) {
    const double c0 = -1.0 + ci * dc, c1 = c0 + dc;
    for (int pi = 0; pi < grid.phi_bins; ++pi) {
      const double p0 = pi * dp, p1 = p0 + dp;
      std::function<double(double)> inner_outer = [&](double c) {
        const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
        std::function<double(double)> in_phi = [&](double phi) {
          return pdf(s * std::cos(phi), s * std::sin(phi), c);
        };
        Simpson inner{in_phi, eps / dc, min_depth};
        return inner.Integrate(p0, p1, max_depth);
      };
      Simpson outer{inner_outer, eps, min_depth};
      out[ci * grid.phi_bins + pi] = outer.Integrate(c0, c1, max_depth);
    }
  }
  return out;
}

}  // namespace rg::test
