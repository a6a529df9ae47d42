/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* Whitted-style shading: Blinn-Phong from the material, hard shadows from every
 * light, mirror reflection and Fresnel refraction up to a maximum depth,
 * emission, and the world colour as background and ambient term. */
#ifndef RG_SHADE_H
#define RG_SHADE_H

#include "rg_camera.h"
#include "rg_traverse.h"

#define RG_PI 3.14159265358979323846f
#define RG_MIN_WEIGHT 1e-3f

typedef struct RgShadeView {
  RG_GLOBAL const RgFace* faces;
  RG_GLOBAL const float* normals; /* 4 floats per normal */
  RG_GLOBAL const RgMaterial* materials;
  RG_GLOBAL const RgLight* lights;
  rg_uint light_count;
  rg_uint has_normals;
  rg_float3 world;
} RgShadeView;

/* What shading needs of a hit. ng and ns face the incoming ray. */
typedef struct RgSurface {
  rg_float3 p;
  rg_float3 ng;
  rg_float3 ns;
  int front; /* the ray hit the side the triangle's winding faces */
  rg_uint material;
} RgSurface;

RG_INLINE rg_float3 rg_load_normal(RG_GLOBAL const float* normals, rg_int index) {
  RG_GLOBAL const float* n = normals + 4 * index;
  return rg_make_float3(n[0], n[1], n[2]);
}

RG_INLINE RgSurface rg_surface(const RgSceneView* s, const RgShadeView* v, rg_float3 dir, RgHit hit) {
  RgSurface surf;
  RG_GLOBAL const RgTriangle* tri = s->tris + hit.slot;
  RG_GLOBAL const RgInstance* inst = s->instances + hit.instance;
  rg_float3 a = rg_make_float3(tri->ax, tri->ay, tri->az);
  rg_float3 b = rg_make_float3(tri->bx, tri->by, tri->bz);
  rg_float3 c = rg_make_float3(tri->cx, tri->cy, tri->cz);
  rg_float3 ng = rg_cross(b - a, c - a);
  RgFace face = v->faces[hit.triangle];
  rg_float3 ns = ng;
  if (v->has_normals && face.n0 >= 0 && face.n1 >= 0 && face.n2 >= 0) {
    float w = 1.0f - hit.u - hit.v;
    ns = rg_load_normal(v->normals, face.n0) * w + rg_load_normal(v->normals, face.n1) * hit.u +
         rg_load_normal(v->normals, face.n2) * hit.v;
  }
  /* The hit point from barycentrics, not org + t * dir: its error then scales
   * with the vertices' magnitude, which the robust offset of secondary rays assumes. */
  rg_float3 p = a * (1.0f - hit.u - hit.v) + b * hit.u + c * hit.v;
  if ((inst->flags & RG_INSTANCE_IDENTITY) == 0u) {
    ng = rg_xform_normal(inst->w2o, ng);
    ns = rg_xform_normal(inst->w2o, ns);
    p = rg_xform_point(inst->o2w, p);
  }
  ng = rg_normalize3(ng);
  ns = rg_normalize3(ns);
  surf.front = rg_dot(ng, dir) < 0.0f ? 1 : 0;
  if (!surf.front) {
    ng = -ng;
    ns = -ns;
  }
  if (!(rg_dot(ns, ng) > 0.0f)) ns = ng; /* interpolated normal turned away: fall back to flat */
  surf.ng = ng;
  surf.ns = ns;
  surf.p = p;
  surf.material = face.material;
  return surf;
}

/* Irradiance arriving at p from light l along wi (unit), and the distance to
 * test for shadows; returns 0 when the light cannot reach p. */
RG_INLINE int rg_light_sample(RG_GLOBAL const RgLight* l, rg_float3 p, rg_float3* wi, float* dist, rg_float3* e) {
  rg_float3 color = rg_make_float3(l->r, l->g, l->b) * l->intensity;
  if (l->type == RG_LIGHT_SUN) {
    *wi = -rg_make_float3(l->dx, l->dy, l->dz);
    *dist = RG_INFINITY;
    *e = color;
    return 1;
  }
  rg_float3 to_light = rg_make_float3(l->px, l->py, l->pz) - p;
  float d2 = rg_dot(to_light, to_light);
  if (!(d2 > 0.0f)) return 0;
  float d = rg_sqrt(d2);
  *wi = to_light * (1.0f / d);
  *dist = d;
  float falloff = 1.0f / d2;
  if (l->type == RG_LIGHT_SPOT) {
    float cos_axis = -rg_dot(*wi, rg_make_float3(l->dx, l->dy, l->dz));
    if (cos_axis <= l->cos_outer) return 0;
    if (cos_axis < l->cos_inner) {
      float x = (cos_axis - l->cos_outer) / (l->cos_inner - l->cos_outer);
      falloff *= x * x * (3.0f - 2.0f * x);
    }
  }
  *e = color * falloff;
  return 1;
}

/* Emission, ambient and direct light (with shadow rays) at a surface. */
RG_INLINE rg_float3 rg_shade_local(const RgSceneView* s, const RgShadeView* v, RG_GLOBAL const RgMaterial* m,
                                   const RgSurface* surf, rg_float3 dir, RgRayCounts* counts) {
  rg_float3 kd = rg_make_float3(m->kd_r, m->kd_g, m->kd_b);
  rg_float3 ks = rg_make_float3(m->ks_r, m->ks_g, m->ks_b);
  rg_float3 result = kd * v->world;
  rg_float3 shadow_org = rg_offset_ray(surf->p, surf->ng);
  float spec_norm = (m->ns + 8.0f) / (8.0f * RG_PI);
  for (rg_uint i = 0u; i < v->light_count; ++i) {
    rg_float3 wi, e;
    float dist;
    if (!rg_light_sample(v->lights + i, surf->p, &wi, &dist, &e)) continue;
    float cos_n = rg_dot(surf->ns, wi);
    if (!(cos_n > 0.0f) || !(rg_dot(surf->ng, wi) > 0.0f)) continue;
    RgHit occluder = rg_trace(s, shadow_org, wi, 0.0f, dist, 1);
    counts->shadow++;
    if (occluder.triangle != RG_INVALID_ID) continue;
    rg_float3 h = rg_normalize3(wi - dir);
    float spec = rg_pow(rg_fmax(rg_dot(surf->ns, h), 0.0f), m->ns) * spec_norm;
    result += (kd * (1.0f / RG_PI) + ks * spec) * e * cos_n;
  }
  return rg_make_float3(m->ke_r, m->ke_g, m->ke_b) + result * m->dissolve;
}

RG_INLINE float rg_schlick(float cos_i, float eta_i, float eta_t) {
  float r0 = (eta_i - eta_t) / (eta_i + eta_t);
  r0 = r0 * r0;
  float k = 1.0f - cos_i;
  return r0 + (1.0f - r0) * k * k * k * k * k;
}

typedef struct RgPathEntry {
  rg_float3 org;
  rg_float3 dir;
  rg_float3 weight;
  rg_uint depth;
} RgPathEntry;

RG_INLINE float rg_max_component(rg_float3 c) { return rg_fmax(c.x, rg_fmax(c.y, c.z)); }

/* Radiance along a camera ray: the Whitted ray tree walked depth first with a
 * small explicit stack (reflection and refraction both branch). */
RG_INLINE rg_float3 rg_radiance(const RgSceneView* s, const RgShadeView* v, rg_float3 org, rg_float3 dir,
                                rg_uint max_depth, RgRayCounts* counts) {
  RgPathEntry stack[RG_MAX_DEPTH_LIMIT + 2];
  int top = 1;
  stack[0].org = org;
  stack[0].dir = dir;
  stack[0].weight = rg_make_float3(1.0f, 1.0f, 1.0f);
  stack[0].depth = 0u;
  rg_float3 color = rg_make_float3(0.0f, 0.0f, 0.0f);
  while (top > 0) {
    RgPathEntry e = stack[--top];
    if (e.depth > 0u) counts->secondary++;
    RgHit hit = rg_trace(s, e.org, e.dir, 0.0f, RG_INFINITY, 0);
    if (hit.triangle == RG_INVALID_ID) {
      color += e.weight * v->world;
      continue;
    }
    RgSurface surf = rg_surface(s, v, e.dir, hit);
    RG_GLOBAL const RgMaterial* m = v->materials + surf.material;
    color += e.weight * rg_shade_local(s, v, m, &surf, e.dir, counts);
    if (e.depth >= max_depth) continue;

    float cos_i = rg_clampf(-rg_dot(e.dir, surf.ns), 0.0f, 1.0f);
    float eta_i = surf.front ? 1.0f : m->ni;
    float eta_t = surf.front ? m->ni : 1.0f;
    float fresnel = rg_schlick(cos_i, eta_i, eta_t);
    rg_float3 refl_w, refr_w;
    if (m->fresnel) {
      refl_w = rg_make_float3(fresnel, fresnel, fresnel);
      float t = (1.0f - fresnel) * m->transmission;
      refr_w = rg_make_float3(t, t, t);
    } else {
      refl_w = m->reflectivity > 0.0f ? rg_make_float3(m->ks_r, m->ks_g, m->ks_b) : rg_make_float3(0.0f, 0.0f, 0.0f);
      refr_w = rg_make_float3(m->transmission, m->transmission, m->transmission);
    }
    if (m->transmission > 0.0f) {
      float eta = eta_i / eta_t;
      float k = 1.0f - eta * eta * (1.0f - cos_i * cos_i);
      if (k < 0.0f) { /* total internal reflection */
        refl_w += refr_w;
      } else if (rg_max_component(refr_w * e.weight) > RG_MIN_WEIGHT && top < RG_MAX_DEPTH_LIMIT + 2) {
        rg_float3 t_dir = rg_normalize3(e.dir * eta + surf.ns * (eta * cos_i - rg_sqrt(k)));
        if (rg_dot(t_dir, surf.ng) < 0.0f) {
          stack[top].org = rg_offset_ray(surf.p, -surf.ng);
          stack[top].dir = t_dir;
          stack[top].weight = e.weight * refr_w;
          stack[top].depth = e.depth + 1u;
          ++top;
        }
      }
    }
    if (rg_max_component(refl_w * e.weight) > RG_MIN_WEIGHT && top < RG_MAX_DEPTH_LIMIT + 2) {
      rg_float3 r_dir = e.dir - surf.ns * (2.0f * rg_dot(e.dir, surf.ns));
      if (!(rg_dot(r_dir, surf.ng) > 0.0f)) r_dir = e.dir - surf.ng * (2.0f * rg_dot(e.dir, surf.ng));
      stack[top].org = rg_offset_ray(surf.p, surf.ng);
      stack[top].dir = rg_normalize3(r_dir);
      stack[top].weight = e.weight * refl_w;
      stack[top].depth = e.depth + 1u;
      ++top;
    }
  }
  return color;
}

#endif /* RG_SHADE_H */
