// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace rg {

/// Host-side 3-vector (12 bytes; never a device buffer element).
struct Vec3 {
  float x = 0.0f, y = 0.0f, z = 0.0f;

  /// Component by index 0..2.
  float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  /// Mutable component by index 0..2.
  float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  friend Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
  friend Vec3 operator*(float s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
  friend bool operator==(Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
};

/// Dot product.
inline float Dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
/// Cross product.
inline Vec3 Cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
/// Euclidean length.
inline float Length(Vec3 a) { return std::sqrt(Dot(a, a)); }
/// Unit vector (a zero vector stays zero).
inline Vec3 Normalize(Vec3 a) {
  float l = Length(a);
  return l > 0.0f ? a * (1.0f / l) : a;
}
/// Componentwise minimum.
inline Vec3 Min(Vec3 a, Vec3 b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
/// Componentwise maximum.
inline Vec3 Max(Vec3 a, Vec3 b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
/// True when all components are finite.
inline bool IsFinite(Vec3 a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

/// Axis-aligned bounding box; empty when lo > hi.
struct Bounds {
  Vec3 lo{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
          std::numeric_limits<float>::infinity()};
  Vec3 hi{-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
          -std::numeric_limits<float>::infinity()};

  /// Grows to contain p.
  void Extend(Vec3 p) { lo = Min(lo, p); hi = Max(hi, p); }
  /// Grows to contain b.
  void Extend(const Bounds& b) { lo = Min(lo, b.lo); hi = Max(hi, b.hi); }
  /// True when the box contains at least one point.
  bool Valid() const { return lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z; }
  /// Centre point.
  Vec3 Centre() const { return (lo + hi) * 0.5f; }
  /// Edge lengths.
  Vec3 Extent() const { return hi - lo; }
  /// Surface area (0 for an empty box).
  float Area() const {
    if (!Valid()) return 0.0f;
    Vec3 e = Extent();
    return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
  }
};

/// Row-major 4x4 affine transform (the last row is 0 0 0 1 for affine use).
struct Mat4 {
  std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

  /// The identity.
  static Mat4 Identity() { return Mat4{}; }
  /// A translation by t.
  static Mat4 Translate(Vec3 t) {
    Mat4 r;
    r.m[3] = t.x; r.m[7] = t.y; r.m[11] = t.z;
    return r;
  }
  /// A non-uniform scale.
  static Mat4 Scale(Vec3 s) {
    Mat4 r;
    r.m[0] = s.x; r.m[5] = s.y; r.m[10] = s.z;
    return r;
  }
  /// Element at row r, column c.
  float operator()(int r, int c) const { return m[static_cast<size_t>(r * 4 + c)]; }
  /// Mutable element at row r, column c.
  float& operator()(int r, int c) { return m[static_cast<size_t>(r * 4 + c)]; }
  /// Matrix product.
  friend Mat4 operator*(const Mat4& a, const Mat4& b) {
    Mat4 r;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        float s = 0.0f;
        for (int k = 0; k < 4; ++k) s += a(i, k) * b(k, j);
        r(i, j) = s;
      }
    return r;
  }
  /// Transforms a point (w = 1).
  Vec3 TransformPoint(Vec3 p) const {
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
  }
  /// Transforms a direction (w = 0).
  Vec3 TransformVector(Vec3 v) const {
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
            m[8] * v.x + m[9] * v.y + m[10] * v.z};
  }
  /// True when exactly the identity.
  bool IsIdentity() const { return m == Mat4{}.m; }
  /// True when every element is finite.
  bool IsFinite() const {
    return std::all_of(m.begin(), m.end(), [](float v) { return std::isfinite(v); });
  }
  /// Inverse of an affine matrix; returns false (and leaves out untouched) when singular.
  bool InverseAffine(Mat4& out) const;
};

}  // namespace rg
