/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Camera rays and sample positions, per the camera contract. */
#ifndef RG_CAMERA_H
#define RG_CAMERA_H

#include "rg_types.h"

/* Direction (unnormalised is fine for tracing, but we normalise so that t is a
 * distance) through image-plane position (sx, sy) in pixels, y = 0 at the top. */
RG_INLINE rg_float3 rg_camera_direction(const RgCamera* c, float sx, float sy) {
  float ndc_x = 2.0f * sx / (float)c->width - 1.0f;
  float ndc_y = 1.0f - 2.0f * sy / (float)c->height;
#ifdef __OPENCL_VERSION__
  /* The same operations in the same order as below, in four lanes whose
   * fourth is 0. An OpenCL float3 is four lanes with the fourth undefined: in
   * the float3 form PoCL left whatever the register held there, often bits
   * that read as a denormal, and x86 takes a microcode assist for each
   * multiply by one, on every ray (the cost is in docs/PERFORMANCE_LOG.md). */
  float4 d = (float4)(c->fx, c->fy, c->fz, 0.0f) + (float4)(c->rx, c->ry, c->rz, 0.0f) * ndc_x +
             (float4)(c->ux, c->uy, c->uz, 0.0f) * ndc_y;
  float len = sqrt(d.x * d.x + d.y * d.y + d.z * d.z); /* rg_length's sum, in its order */
  if (len > 0.0f) d = d * (1.0f / len);                /* rg_normalize3 */
  return d.xyz;
#else
  rg_float3 f = rg_make_float3(c->fx, c->fy, c->fz);
  rg_float3 r = rg_make_float3(c->rx, c->ry, c->rz);
  rg_float3 u = rg_make_float3(c->ux, c->uy, c->uz);
  return rg_normalize3(f + r * ndc_x + u * ndc_y);
#endif
}

RG_INLINE RgRay rg_camera_ray(const RgCamera* c, float sx, float sy) {
  rg_float3 d = rg_camera_direction(c, sx, sy);
  RgRay ray;
  ray.ox = c->px; ray.oy = c->py; ray.oz = c->pz; ray.tmin = 0.0f;
  ray.dx = d.x; ray.dy = d.y; ray.dz = d.z; ray.tmax = RG_INFINITY;
  return ray;
}

/* PCG-style integer hash: decorrelated, stateless, identical on both sides. */
RG_INLINE rg_uint rg_hash(rg_uint v) {
  rg_uint state = v * 747796405u + 2891336453u;
  rg_uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

/* Uniform float in [0, 1) from the top 24 bits. */
RG_INLINE float rg_hash_unit(rg_uint v) { return (float)(rg_hash(v) >> 8) * (1.0f / 16777216.0f); }

/* Bits of v in reverse order: the base-2 radical inverse, as an integer. */
RG_INLINE rg_uint rg_reverse_bits(rg_uint v) {
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
  v = ((v >> 8) & 0x00FF00FFu) | ((v & 0x00FF00FFu) << 8);
  return (v >> 16) | (v << 16);
}

/* x + shift wrapped into [0, 1). */
RG_INLINE float rg_wrap_unit(float x) { return x >= 1.0f ? x - 1.0f : x; }

/* Position of `sample` of `spp` inside pixel (x, y): the Hammersley set of spp
 * points (stratified in both axes for any count, not only squares), shifted
 * per pixel by a random toroidal offset (Cranley-Patterson), so every sample is
 * uniform over the pixel and the estimate unbiased. One sample is the centre. */
RG_INLINE void rg_sample_position(rg_uint x, rg_uint y, rg_uint sample, rg_uint spp, rg_uint seed, float* sx,
                                  float* sy) {
  if (spp <= 1u) {
    *sx = (float)x + 0.5f;
    *sy = (float)y + 0.5f;
    return;
  }
  rg_uint key = rg_hash(x * 73856093u ^ y * 19349663u ^ seed);
  float u = ((float)sample + 0.5f) / (float)spp;
  float v = (float)(rg_reverse_bits(sample) >> 8) * (1.0f / 16777216.0f);
  *sx = (float)x + rg_wrap_unit(u + rg_hash_unit(key));
  *sy = (float)y + rg_wrap_unit(v + rg_hash_unit(key ^ 0x9E3779B9u));
}

#endif /* RG_CAMERA_H */
