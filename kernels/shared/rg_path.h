/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* The path integrator: unidirectional path tracing over the Principled
 * subset of rg_bsdf.h, with Owen-scrambled Sobol samples (rg_sampler.h).
 *
 * Light reaches a path in two disjoint ways, so nothing is counted twice and
 * no MIS weight is needed yet: point, spot and sun lights, which a BSDF
 * sample can never hit, by next-event estimation (one light picked uniformly,
 * a shadow ray); emissive surfaces and the world colour (a constant
 * environment) when a BSDF-sampled ray hits or leaves the scene. Russian
 * roulette ends paths whose throughput has fallen, unbiased. */
#ifndef RG_PATH_H
#define RG_PATH_H

#include "rg_bsdf.h"
#include "rg_sampler.h"
#include "rg_shade.h"

/* Bounces after which Russian roulette may end a path. */
#define RG_PATH_RR_START 3u

/* An MTL material as the path tracer reads it (docs/BSDF.md): Kd the base
 * colour, Pr the roughness (without it Ns, by Blender's OBJ importer's
 * formula; glass, illum 7, is smooth), Pm the metallic weight, Ks's mean the
 * specular level, Ni the IOR, the refracted weight the transmission, Ke the
 * emission. `front`: the ray arrives on the side the winding faces; the frame
 * faces the ray, so from behind the IOR is inverted. */
RG_INLINE RgPrincipled rg_material_principled(RG_GLOBAL const RgMaterial* m, int front) {
  RgPrincipled p = rg_principled_default();
  p.base_color = rg_make_float3(m->kd_r, m->kd_g, m->kd_b);
  p.emission = rg_make_float3(m->ke_r, m->ke_g, m->ke_b);
  p.metallic = rg_clampf(m->metallic, 0.0f, 1.0f);
  if (m->roughness >= 0.0f)
    p.roughness = rg_clampf(m->roughness, 0.0f, 1.0f);
  else if (m->illum == 7u)
    p.roughness = 0.0f;
  else
    p.roughness = 1.0f - rg_sqrt(rg_clampf(m->ns, 0.0f, 1000.0f) * 1e-3f);
  p.specular_ior_level = rg_clampf((m->ks_r + m->ks_g + m->ks_b) * (1.0f / 3.0f), 0.0f, 1.0f);
  const float ior = m->ni > 0.0f ? m->ni : 1.5f;
  p.ior = front ? ior : 1.0f / ior;
  p.transmission = rg_clampf(m->transmission, 0.0f, 1.0f);
  /* The Principled glass is tinted by the base colour; MTL tints glass with
   * Tf, not Kd (often 0 on glass), so refracting materials pass white light. */
  if (p.transmission > 0.0f) p.base_color = rg_make_float3(1.0f, 1.0f, 1.0f);
  return p;
}

/* Radiance along one camera ray of sample `sample` of the pixel whose sample
 * seed is `pixel_seed`. */
RG_INLINE rg_float3 rg_path_radiance(const RgSceneView* s, const RgShadeView* v, rg_float3 org, rg_float3 dir,
                                     rg_uint max_depth, rg_uint pixel_seed, rg_uint sample, RgRayCounts* counts) {
  rg_float3 radiance = rg_make_float3(0.0f, 0.0f, 0.0f);
  rg_float3 beta = rg_make_float3(1.0f, 1.0f, 1.0f);
  for (rg_uint bounce = 0u;; ++bounce) {
    if (bounce > 0u) counts->secondary++;
    RgHit hit = rg_trace(s, org, dir, 0.0f, RG_INFINITY, 0);
    if (hit.triangle == RG_INVALID_ID) {
      radiance += beta * v->world;
      break;
    }
    RgSurface surf = rg_surface(s, v, dir, hit);
    RgPrincipled mat = rg_material_principled(v->materials + surf.material, surf.front);
    RgFrame frame = rg_make_frame(surf.ns);
    rg_float3 wo = rg_to_local(&frame, -dir);
    /* Emitters emit on the side their winding faces, as area lights do. */
    if (surf.front) radiance += beta * rg_principled_emission(&mat, wo);
    if (bounce >= max_depth) break;

    /* Next-event estimation of one light, picked uniformly. */
    if (v->light_count > 0u) {
      const float pick =
          rg_sample_1d(pixel_seed, sample, rg_sample_bounce_dimension(bounce, RG_SAMPLE_SLOT_LIGHT_SELECT));
      rg_uint index = (rg_uint)(pick * (float)v->light_count);
      if (index >= v->light_count) index = v->light_count - 1u;
      rg_float3 wi, e;
      float dist;
      if (rg_light_sample(v->lights + index, surf.p, &wi, &dist, &e)) {
        rg_float3 f = rg_principled_eval(&mat, wo, rg_to_local(&frame, wi));
        const float cos_s = rg_fabs(rg_dot(surf.ns, wi));
        const rg_float3 contribution = f * e * (cos_s * (float)v->light_count);
        if (rg_max_component(contribution) > 0.0f) {
          /* Leave the surface on the light's side of the geometric normal. */
          const rg_float3 side = rg_dot(surf.ng, wi) > 0.0f ? surf.ng : -surf.ng;
          RgHit occluder = rg_trace(s, rg_offset_ray(surf.p, side), wi, 0.0f, dist, 1);
          counts->shadow++;
          if (occluder.triangle == RG_INVALID_ID) radiance += beta * contribution;
        }
      }
    }

    /* The next direction from the BSDF. The light slot's second number picks
     * the lobe: no light of today's kinds uses it. */
    float uc, unused, u1, u2;
    rg_sample_2d(pixel_seed, sample, rg_sample_bounce_dimension(bounce, RG_SAMPLE_SLOT_LIGHT), &unused, &uc);
    rg_sample_2d(pixel_seed, sample, rg_sample_bounce_dimension(bounce, RG_SAMPLE_SLOT_BSDF), &u1, &u2);
    RgBsdfSample bs = rg_principled_sample(&mat, wo, uc, u1, u2);
    if (bs.flags == 0u || !(bs.pdf > 0.0f)) break;
    const rg_float3 wi = rg_to_world(&frame, bs.wi);
    /* A direction the shading normal allows but the geometry does not
     * (reflection below the true surface, transmission above it) ends the
     * path rather than leaking light through the surface. */
    const int transmitted = (bs.flags & RG_BSDF_TRANSMISSION) != 0u;
    const float side = rg_dot(surf.ng, wi);
    if (transmitted ? !(side < 0.0f) : !(side > 0.0f)) break;
    beta = beta * bs.weight;
    if (!(rg_max_component(beta) > 0.0f)) break;
    if (bounce + 1u >= RG_PATH_RR_START) {
      const float survive = rg_fmin(rg_max_component(beta), 0.95f);
      const float u = rg_sample_1d(pixel_seed, sample, rg_sample_bounce_dimension(bounce, RG_SAMPLE_SLOT_RR));
      if (!(u < survive)) break;
      beta = beta * (1.0f / survive);
    }
    org = rg_offset_ray(surf.p, transmitted ? -surf.ng : surf.ng);
    dir = wi;
  }
  return radiance;
}

/* One sample of pixel (x, y) with the path integrator: a camera ray through
 * a Sobol point of the pixel. */
RG_INLINE rg_float3 rg_path_sample(const RgSceneView* s, const RgShadeView* v, const RgRenderParams* p, rg_uint x,
                                   rg_uint y, rg_uint sample, RgRayCounts* counts) {
  const rg_uint seed = rg_pixel_seed(x, y, p->seed);
  float jx, jy;
  rg_sample_2d(seed, sample, RG_SAMPLE_DIM_PIXEL, &jx, &jy);
  rg_float3 org = rg_make_float3(p->camera.px, p->camera.py, p->camera.pz);
  rg_float3 dir = rg_camera_direction(&p->camera, (float)x + jx, (float)y + jy);
  rg_float3 c = rg_path_radiance(s, v, org, dir, p->max_depth, seed, sample, counts);
  /* A sample that went wrong (a NaN from a degenerate frame) is dropped
   * rather than poisoning the pixel. */
  if (!(c.x == c.x && c.y == c.y && c.z == c.z) || !(rg_max_component(c) < RG_INFINITY))
    c = rg_make_float3(0.0f, 0.0f, 0.0f);
  return c;
}

#endif /* RG_PATH_H */
