/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Per-pixel entry points shared by the OpenCL kernels and the CPU reference. */
#ifndef RG_RENDER_H
#define RG_RENDER_H

#include "rg_shade.h"
#if defined(RG_WITH_PATH) || !defined(__OPENCL_VERSION__)
#include "rg_path.h"
#endif

/* One sample of pixel (x, y): the path integrator's, or the Whitted shader's
 * along its stratified camera ray. */
RG_INLINE rg_float3 rg_render_sample(const RgSceneView* s, const RgShadeView* v, const RgRenderParams* p, rg_uint x,
                                     rg_uint y, rg_uint sample, RgRayCounts* counts) {
#if defined(RG_WITH_PATH) || !defined(__OPENCL_VERSION__)
  if (p->integrator == RG_INTEGRATOR_PATH) return rg_path_sample(s, v, p, x, y, sample, counts);
#endif
  float sx, sy;
  rg_sample_position(x, y, sample, p->spp, p->seed, &sx, &sy);
  rg_float3 org = rg_make_float3(p->camera.px, p->camera.py, p->camera.pz);
  rg_float3 dir = rg_camera_direction(&p->camera, sx, sy);
  return rg_radiance(s, v, org, dir, p->max_depth, counts);
}

/* AOVs of pixel (x, y) from its centre ray: depth (t, +inf on a miss),
 * world shading normal facing the camera, instance and triangle ids. */
RG_INLINE RgHit rg_aov_pixel(const RgSceneView* s, const RgShadeView* v, const RgRenderParams* p, rg_uint x, rg_uint y,
                             rg_float3* normal) {
  rg_float3 org = rg_make_float3(p->camera.px, p->camera.py, p->camera.pz);
  rg_float3 dir = rg_camera_direction(&p->camera, (float)x + 0.5f, (float)y + 0.5f);
  RgHit hit = rg_trace(s, org, dir, 0.0f, RG_INFINITY, 0);
  *normal = rg_make_float3(0.0f, 0.0f, 0.0f);
  if (hit.triangle != RG_INVALID_ID) *normal = rg_surface(s, v, dir, hit).ns;
  return hit;
}

#endif /* RG_RENDER_H */
