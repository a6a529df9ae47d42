/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Qualifiers, scalar and vector types that let one header be compiled both as
 * OpenCL C (by the device compiler) and as C++ (by the host compiler, so that
 * unit tests run the very same kernel math on the CPU). */
#ifndef RG_COMPAT_H
#define RG_COMPAT_H

#ifdef __OPENCL_VERSION__
/* ----------------------------------------------------------------- device */
#pragma OPENCL FP_CONTRACT OFF
#ifdef cl_khr_fp64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define RG_HAS_DOUBLE 1
#endif

#define RG_GLOBAL __global
#define RG_CONSTANT __constant
#define RG_INLINE inline
/* The traversal's inner helpers (the triangle test, the wide node test and
 * walk). PoCL leaves them as calls, passing the ray and the results through
 * the stack at every node and triangle, so CPU devices get them inlined
 * (RG_FORCE_INLINE, set with RG_FAST_MINMAX; the gain is in docs/KERNELS.md).
 * GPU compilers inline them anyway. */
#ifdef RG_FORCE_INLINE
#define RG_HOT inline __attribute__((always_inline))
#else
#define RG_HOT inline
#endif
#define RG_KERNEL __kernel

typedef uint rg_uint;
typedef int rg_int;
typedef ulong rg_ulong;
typedef float3 rg_float3;

#define rg_make_float3(x, y, z) ((float3)((x), (y), (z)))
/* Written out rather than the dot/cross/length built-ins: those may fuse
 * multiply-adds or rescale (NVIDIA's do), and the host must round the same. */
inline float rg_dot(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline float3 rg_cross(float3 a, float3 b) {
  return (float3)(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
inline float rg_length(float3 a) { return sqrt(rg_dot(a, a)); }
#define rg_min3(a, b) fmin((a), (b))
#define rg_max3(a, b) fmax((a), (b))
#define rg_abs3(a) fabs(a)
#define rg_float_as_int(f) as_int(f)
#define rg_int_as_float(i) as_float(i)
#define rg_sqrt(x) sqrt(x)
#define rg_pow(x, y) pow((x), (y))
#define rg_fabs(x) fabs(x)
#define rg_fmin(a, b) fmin((a), (b))
#define rg_fmax(a, b) fmax((a), (b))
/* Minimum and maximum for the slab tests, scalar or vector, whose operands are
 * never NaN (rg_intersect_box_enter). fmin's NaN rule costs CPUs a compare and
 * a blend per call; with RG_FAST_MINMAX (set for CPU devices) they compile to
 * one min/max instruction, which is the same answer without NaNs. */
#ifdef RG_FAST_MINMAX
#define rg_slab_min(a, b) select((b), (a), isless((a), (b)))
#define rg_slab_max(a, b) select((b), (a), isgreater((a), (b)))
#else
#define rg_slab_min(a, b) fmin((a), (b))
#define rg_slab_max(a, b) fmax((a), (b))
#endif
#define rg_copysign(a, b) copysign((a), (b))
#define rg_isfinite(x) isfinite(x)
#define RG_INFINITY INFINITY
#define RG_FLT_MAX FLT_MAX

#else
/* ------------------------------------------------------------------- host */
#include <cmath>
#include <cstdint>
#include <cstring>
#include <cfloat>

#define RG_HAS_DOUBLE 1
#define RG_GLOBAL
#define RG_CONSTANT
#define RG_INLINE inline
#define RG_HOT inline
#define RG_KERNEL

typedef uint32_t rg_uint;
typedef int32_t rg_int;
typedef uint64_t rg_ulong;

/* Registers only: never stored in a buffer (OpenCL's float3 is 16 bytes). */
struct rg_float3 {
  float x, y, z;
};

inline rg_float3 rg_make_float3(float x, float y, float z) { return rg_float3{x, y, z}; }
inline rg_float3 operator+(rg_float3 a, rg_float3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline rg_float3 operator-(rg_float3 a, rg_float3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline rg_float3 operator-(rg_float3 a) { return {-a.x, -a.y, -a.z}; }
inline rg_float3 operator*(rg_float3 a, rg_float3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline rg_float3 operator*(rg_float3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline rg_float3 operator*(float s, rg_float3 a) { return {a.x * s, a.y * s, a.z * s}; }
inline rg_float3 operator/(rg_float3 a, float s) { return {a.x / s, a.y / s, a.z / s}; }
inline rg_float3& operator+=(rg_float3& a, rg_float3 b) { a = a + b; return a; }
inline rg_float3& operator*=(rg_float3& a, rg_float3 b) { a = a * b; return a; }
inline float rg_dot(rg_float3 a, rg_float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline rg_float3 rg_cross(rg_float3 a, rg_float3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float rg_length(rg_float3 a) { return std::sqrt(rg_dot(a, a)); }
inline rg_float3 rg_min3(rg_float3 a, rg_float3 b) {
  return {std::fmin(a.x, b.x), std::fmin(a.y, b.y), std::fmin(a.z, b.z)};
}
inline rg_float3 rg_max3(rg_float3 a, rg_float3 b) {
  return {std::fmax(a.x, b.x), std::fmax(a.y, b.y), std::fmax(a.z, b.z)};
}
inline rg_float3 rg_abs3(rg_float3 a) { return {std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}; }
inline int rg_float_as_int(float f) { int i; std::memcpy(&i, &f, sizeof i); return i; }
inline float rg_int_as_float(int i) { float f; std::memcpy(&f, &i, sizeof f); return f; }
inline float rg_sqrt(float x) { return std::sqrt(x); }
inline float rg_pow(float x, float y) { return std::pow(x, y); }
inline float rg_fabs(float x) { return std::fabs(x); }
inline float rg_fmin(float a, float b) { return std::fmin(a, b); }
inline float rg_fmax(float a, float b) { return std::fmax(a, b); }
inline float rg_slab_min(float a, float b) { return std::fmin(a, b); }
inline float rg_slab_max(float a, float b) { return std::fmax(a, b); }
inline rg_float3 rg_slab_min(rg_float3 a, rg_float3 b) { return rg_min3(a, b); }
inline rg_float3 rg_slab_max(rg_float3 a, rg_float3 b) { return rg_max3(a, b); }
inline float rg_copysign(float a, float b) { return std::copysign(a, b); }
inline int rg_isfinite(float x) { return std::isfinite(x) ? 1 : 0; }
#define RG_INFINITY INFINITY
#define RG_FLT_MAX FLT_MAX

#endif

/* Shared by both sides. */
RG_INLINE rg_float3 rg_normalize3(rg_float3 a) {
  float len = rg_length(a);
  return len > 0.0f ? a * (1.0f / len) : a;
}
RG_INLINE float rg_component(rg_float3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }
RG_INLINE float rg_clampf(float x, float lo, float hi) { return rg_fmin(rg_fmax(x, lo), hi); }

#endif /* RG_COMPAT_H */
