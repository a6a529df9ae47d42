/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Ray/box and ray/triangle tests.
 * Triangle: watertight test of Woop, Benthin and Wald (JCGT 2013): the ray is
 * sheared so it runs along +Z through the origin, edge functions decide the hit,
 * and a zero edge function is recomputed in double so rays through shared
 * edges and vertices never fall through.
 * Box: slab test with the far distance enlarged by 1 + 2 * gamma(3) (Ize 2013),
 * so the box test never rejects what the triangle test would accept.
 * What each guarantee costs in speed is in docs/KERNELS.md. */
#ifndef RG_INTERSECT_H
#define RG_INTERSECT_H

#include "rg_types.h"

/* Per-ray constants of both tests. */
typedef struct RgRayPre {
  rg_float3 org;
  rg_float3 dir;
  rg_float3 inv_dir; /* 0 on axes the ray does not move along */
  int kx, ky, kz;
  float sx, sy, sz;
  int zero_mask; /* bit k: |dir[k]| < RG_TINY_DIRECTION */
} RgRayPre;

/* Direction components below this are "does not move along this axis": their
 * inverse would overflow, and 0 * inf would make a slab test NaN. */
#define RG_TINY_DIRECTION 1e-30f
/* 1 + 2 * gamma(3), gamma(n) = n * eps / (1 - n * eps), eps = 2^-24. */
#define RG_SLAB_SCALE 1.0000003576278687f

RG_INLINE float rg_safe_inverse(float d) { return rg_fabs(d) < RG_TINY_DIRECTION ? 0.0f : 1.0f / d; }

RG_INLINE RgRayPre rg_ray_prepare(rg_float3 org, rg_float3 dir) {
  RgRayPre r;
  r.org = org;
  r.dir = dir;
  r.inv_dir = rg_make_float3(rg_safe_inverse(dir.x), rg_safe_inverse(dir.y), rg_safe_inverse(dir.z));
  r.zero_mask = (rg_fabs(dir.x) < RG_TINY_DIRECTION ? 1 : 0) | (rg_fabs(dir.y) < RG_TINY_DIRECTION ? 2 : 0) |
                (rg_fabs(dir.z) < RG_TINY_DIRECTION ? 4 : 0);
  rg_float3 ad = rg_abs3(dir);
  int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
  int kx = kz + 1 == 3 ? 0 : kz + 1;
  int ky = kx + 1 == 3 ? 0 : kx + 1;
  float dz = rg_component(dir, kz);
  if (dz < 0.0f) { /* keep the winding, so the sign of the edge functions means the same */
    int tmp = kx;
    kx = ky;
    ky = tmp;
  }
  r.kx = kx;
  r.ky = ky;
  r.kz = kz;
  r.sx = rg_component(dir, kx) / dz;
  r.sy = rg_component(dir, ky) / dz;
  r.sz = 1.0f / dz;
  return r;
}

/* One slab for an axis the ray does not move along: all of t when the origin
 * lies in the closed slab (on a face plane included), none of it otherwise. */
RG_INLINE void rg_static_slab(float lo, float hi, float o, float* tn, float* tf) {
  int inside = lo <= o && o <= hi;
  *tn = inside ? -RG_INFINITY : RG_INFINITY;
  *tf = inside ? RG_INFINITY : -RG_INFINITY;
}

/* Slab test against [lo, hi]: 1 when the ray segment [tmin, tmax] meets the
 * box, with the entry distance in *t_enter (for ordering children). */
RG_INLINE int rg_intersect_box_enter(const RgRayPre* r, rg_float3 lo, rg_float3 hi, float tmin, float tmax,
                                     float* t_enter) {
  rg_float3 t0 = (lo - r->org) * r->inv_dir;
  rg_float3 t1 = (hi - r->org) * r->inv_dir;
  rg_float3 tn = rg_slab_min(t0, t1);
  rg_float3 tf = rg_slab_max(t0, t1);
  if (r->zero_mask) { /* rare: rays exactly along an axis or a coordinate plane */
    float n, f;
    if (r->zero_mask & 1) { rg_static_slab(lo.x, hi.x, r->org.x, &n, &f); tn.x = n; tf.x = f; }
    if (r->zero_mask & 2) { rg_static_slab(lo.y, hi.y, r->org.y, &n, &f); tn.y = n; tf.y = f; }
    if (r->zero_mask & 4) { rg_static_slab(lo.z, hi.z, r->org.z, &n, &f); tn.z = n; tf.z = f; }
  }
  float t_near = rg_slab_max(rg_slab_max(tn.x, tn.y), rg_slab_max(tn.z, tmin));
  /* tmax is enlarged too: the triangle test may round a hit just below tmax
   * whose box entry rounds just above it. */
  float t_far = rg_slab_min(rg_slab_min(rg_slab_min(tf.x, tf.y), tf.z), tmax) * RG_SLAB_SCALE;
  *t_enter = t_near;
  return t_near <= t_far ? 1 : 0;
}

/* Slab test against [lo, hi]; returns 1 when the ray segment [tmin, tmax] meets the box. */
RG_INLINE int rg_intersect_box(const RgRayPre* r, rg_float3 lo, rg_float3 hi, float tmin, float tmax) {
  float t_enter;
  return rg_intersect_box_enter(r, lo, hi, tmin, tmax, &t_enter);
}

/* Watertight triangle test. On a hit with t in (tmin, tmax) writes t and the
 * barycentrics of b (u) and c (v), and returns 1. Both sides of a triangle hit. */
RG_HOT int rg_intersect_triangle(const RgRayPre* r, rg_float3 a, rg_float3 b, rg_float3 c, float tmin,
                                 float tmax, float* t_out, float* u_out, float* v_out) {
  rg_float3 A = a - r->org;
  rg_float3 B = b - r->org;
  rg_float3 C = c - r->org;
  float az = rg_component(A, r->kz), bz = rg_component(B, r->kz), cz = rg_component(C, r->kz);
  float ax = rg_component(A, r->kx) - r->sx * az;
  float ay = rg_component(A, r->ky) - r->sy * az;
  float bx = rg_component(B, r->kx) - r->sx * bz;
  float by = rg_component(B, r->ky) - r->sy * bz;
  float cx = rg_component(C, r->kx) - r->sx * cz;
  float cy = rg_component(C, r->ky) - r->sy * cz;
  float U = cx * by - cy * bx;
  float V = ax * cy - ay * cx;
  float W = bx * ay - by * ax;
#if RG_HAS_DOUBLE
  if (U == 0.0f || V == 0.0f || W == 0.0f) {
    U = (float)((double)cx * (double)by - (double)cy * (double)bx);
    V = (float)((double)ax * (double)cy - (double)ay * (double)cx);
    W = (float)((double)bx * (double)ay - (double)by * (double)ax);
  }
#endif
  if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return 0;
  float det = U + V + W;
  if (det == 0.0f) return 0;
  float T = U * (r->sz * az) + V * (r->sz * bz) + W * (r->sz * cz);
  if (det < 0.0f) {
    T = -T;
    det = -det;
    U = -U;
    V = -V;
    W = -W;
  }
  /* Range check before the division, in the sheared frame (det > 0 now). */
  if (!(T > tmin * det) || !(T < tmax * det)) return 0;
  float inv = 1.0f / det;
  float t = T * inv;
  if (!(t > tmin) || !(t < tmax)) return 0;
  *t_out = t;
  *u_out = V * inv;
  *v_out = W * inv;
  return 1;
}

/* Robust origin for a secondary ray leaving p along the side of normal n
 * (Waechter and Binder, Ray Tracing Gems ch. 6): an integer ULP offset far
 * from the origin, a small float offset near it. */
#define RG_OFFSET_ORIGIN (1.0f / 32.0f)
#define RG_OFFSET_FLOAT_SCALE (1.0f / 65536.0f)
#define RG_OFFSET_INT_SCALE 256.0f

RG_INLINE float rg_offset_component(float p, float n) {
  int of_i = (int)(RG_OFFSET_INT_SCALE * n);
  float p_i = rg_int_as_float(rg_float_as_int(p) + ((p < 0.0f) ? -of_i : of_i));
  return rg_fabs(p) < RG_OFFSET_ORIGIN ? p + RG_OFFSET_FLOAT_SCALE * n : p_i;
}

RG_INLINE rg_float3 rg_offset_ray(rg_float3 p, rg_float3 n) {
  return rg_make_float3(rg_offset_component(p.x, n.x), rg_offset_component(p.y, n.y),
                        rg_offset_component(p.z, n.z));
}

#endif /* RG_INTERSECT_H */
