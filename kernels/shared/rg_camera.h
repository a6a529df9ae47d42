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
  rg_float3 f = rg_make_float3(c->fx, c->fy, c->fz);
  rg_float3 r = rg_make_float3(c->rx, c->ry, c->rz);
  rg_float3 u = rg_make_float3(c->ux, c->uy, c->uz);
  return rg_normalize3(f + r * ndc_x + u * ndc_y);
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

/* Stratified position of `sample` of `spp` inside pixel (x, y): a grid of
 * ceil(sqrt(spp)) columns, jittered per cell. One sample is the pixel centre. */
RG_INLINE void rg_sample_position(rg_uint x, rg_uint y, rg_uint sample, rg_uint spp, rg_uint seed, float* sx,
                                  float* sy) {
  if (spp <= 1u) {
    *sx = (float)x + 0.5f;
    *sy = (float)y + 0.5f;
    return;
  }
  rg_uint cols = (rg_uint)ceil(sqrt((float)spp));
  rg_uint rows = (spp + cols - 1u) / cols;
  rg_uint cx = sample % cols;
  rg_uint cy = sample / cols;
  rg_uint key = rg_hash(x * 73856093u ^ y * 19349663u ^ seed) ^ (sample * 83492791u);
  float jx = rg_hash_unit(key);
  float jy = rg_hash_unit(key ^ 0x9E3779B9u);
  *sx = (float)x + ((float)cx + jx) / (float)cols;
  *sy = (float)y + ((float)cy + jy) / (float)rows;
}

#endif /* RG_CAMERA_H */
