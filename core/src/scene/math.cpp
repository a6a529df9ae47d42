// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/math.h>

namespace rg {

bool Mat4::InverseAffine(Mat4& out) const {
  // Double precision keeps the round trip M * inverse(M) close to the identity
  // for the badly scaled transforms exporters like to write (mm to m, etc.).
  double a[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a[r][c] = (*this)(r, c);

  const double c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
  const double c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
  const double c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
  const double det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;

  // |det| never exceeds the product of the row lengths (Hadamard), so their
  // ratio is scale-free: a tiny uniform scale stays invertible while rows that
  // are parallel to within float precision count as singular.
  double rowProduct = 1.0;
  for (const auto& row : a) rowProduct *= std::sqrt(row[0] * row[0] + row[1] * row[1] + row[2] * row[2]);
  if (!std::isfinite(det) || !(rowProduct > 0.0) || std::abs(det) <= 1e-7 * rowProduct) return false;

  const double invDet = 1.0 / det;
  double inv[3][3];
  inv[0][0] = c00 * invDet;
  inv[1][0] = c01 * invDet;
  inv[2][0] = c02 * invDet;
  inv[0][1] = (a[0][2] * a[2][1] - a[0][1] * a[2][2]) * invDet;
  inv[1][1] = (a[0][0] * a[2][2] - a[0][2] * a[2][0]) * invDet;
  inv[2][1] = (a[0][1] * a[2][0] - a[0][0] * a[2][1]) * invDet;
  inv[0][2] = (a[0][1] * a[1][2] - a[0][2] * a[1][1]) * invDet;
  inv[1][2] = (a[0][2] * a[1][0] - a[0][0] * a[1][2]) * invDet;
  inv[2][2] = (a[0][0] * a[1][1] - a[0][1] * a[1][0]) * invDet;

  const double t[3] = {(*this)(0, 3), (*this)(1, 3), (*this)(2, 3)};
  Mat4 result;
  for (int r = 0; r < 3; ++r) {
    double translation = 0.0;
    for (int c = 0; c < 3; ++c) {
      result(r, c) = static_cast<float>(inv[r][c]);
      translation -= inv[r][c] * t[c];
    }
    result(r, 3) = static_cast<float>(translation);
  }
  if (!result.IsFinite()) return false;
  out = result;
  return true;
}

}  // namespace rg
