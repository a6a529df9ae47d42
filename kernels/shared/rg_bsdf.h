/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* BSDFs of the path tracer, in shading space (normal = +z; rg_make_frame,
 * rg_to_local, rg_to_world convert): Lambertian diffuse, GGX conductor
 * (Schlick Fresnel, base colour as F0), smooth and rough dielectric (exact
 * Fresnel, Walter et al. 2007) and a Principled subset combining them with
 * Blender's parameter meanings. docs/BSDF.md states the lobes, weights and
 * conventions; tests/unit/bsdf_*_test.cpp check them.
 *
 * Conventions: wo (towards the viewer) and wi (towards the light) both point
 * away from the surface and are unit vectors. eval returns f(wo, wi) without
 * the cosine; pdf is per solid angle of wi; sample returns wi, the pdf and the
 * weight f |cos wi| / pdf. Delta lobes (perfect mirror and refraction) are not
 * seen by eval/pdf (they return 0); their samples carry RG_BSDF_DELTA, a
 * weight that is the lobe's throughput divided by the discrete probability of
 * choosing it, and that probability as pdf. Transport mode is radiance: the
 * transmitted lobes carry the 1/eta^2 factor (eta = the path's relative IOR).
 * Compiled as OpenCL C 1.2 and as C++; float only, no recursion. */
#ifndef RG_BSDF_H
#define RG_BSDF_H

#include "rg_microfacet.h"

#define RG_BSDF_REFLECTION 1u
#define RG_BSDF_TRANSMISSION 2u
#define RG_BSDF_DELTA 4u

/* ------------------------------------------------------------- frames */

/* Orthonormal frame with n as z (Duff et al. 2017, "Building an Orthonormal
 * Basis, Revisited"); n must be unit length. */
typedef struct RgFrame {
  rg_float3 t;
  rg_float3 b;
  rg_float3 n;
} RgFrame;

RG_INLINE RgFrame rg_make_frame(rg_float3 n) {
  RgFrame f;
  float sign = rg_copysign(1.0f, n.z);
  float a = -1.0f / (sign + n.z);
  float b = n.x * n.y * a;
  f.t = rg_make_float3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
  f.b = rg_make_float3(b, sign + n.y * n.y * a, -n.y);
  f.n = n;
  return f;
}

RG_INLINE rg_float3 rg_to_local(const RgFrame* f, rg_float3 v) {
  return rg_make_float3(rg_dot(v, f->t), rg_dot(v, f->b), rg_dot(v, f->n));
}

RG_INLINE rg_float3 rg_to_world(const RgFrame* f, rg_float3 v) { return f->t * v.x + f->b * v.y + f->n * v.z; }

/* ------------------------------------------------------------- samples */

typedef struct RgBsdfSample {
  rg_float3 wi;     /* sampled direction, shading space */
  rg_float3 weight; /* f |wi.z| / pdf (delta lobes: throughput / probability) */
  float pdf;        /* solid-angle pdf (delta lobes: the discrete probability) */
  float eta;        /* relative IOR crossed (1 for reflection) */
  rg_uint flags;    /* RG_BSDF_REFLECTION / _TRANSMISSION, | RG_BSDF_DELTA; 0 = no sample */
  rg_uint pad;
} RgBsdfSample;

RG_INLINE RgBsdfSample rg_bsdf_sample_none(void) {
  RgBsdfSample s;
  s.wi = rg_make_float3(0.0f, 0.0f, 1.0f);
  s.weight = rg_make_float3(0.0f, 0.0f, 0.0f);
  s.pdf = 0.0f;
  s.eta = 1.0f;
  s.flags = 0u;
  s.pad = 0u;
  return s;
}

RG_INLINE float rg_avg3(rg_float3 c) { return (c.x + c.y + c.z) * (1.0f / 3.0f); }

/* ------------------------------------------------------------- Lambert */

RG_INLINE rg_float3 rg_lambert_eval(rg_float3 albedo, rg_float3 wo, rg_float3 wi) {
  if (!(wo.z > 0.0f) || !(wi.z > 0.0f)) return rg_make_float3(0.0f, 0.0f, 0.0f);
  return albedo * RG_INV_PI;
}

RG_INLINE float rg_lambert_pdf(rg_float3 wo, rg_float3 wi) {
  if (!(wo.z > 0.0f) || !(wi.z > 0.0f)) return 0.0f;
  return wi.z * RG_INV_PI;
}

/* Cosine-weighted hemisphere (Malley's method); u1, u2 in [0,1). */
RG_INLINE rg_float3 rg_sample_cosine_hemisphere(float u1, float u2) {
  float r = rg_sqrt(u1);
  float phi = 2.0f * RG_PI * u2;
  return rg_make_float3(r * rg_cosf(phi), r * rg_sinf(phi), rg_safe_sqrt(1.0f - u1));
}

RG_INLINE RgBsdfSample rg_lambert_sample(rg_float3 albedo, rg_float3 wo, float u1, float u2) {
  RgBsdfSample s = rg_bsdf_sample_none();
  if (!(wo.z > 0.0f)) return s;
  s.wi = rg_sample_cosine_hemisphere(u1, u2);
  s.pdf = s.wi.z * RG_INV_PI;
  if (!(s.pdf > 0.0f)) return rg_bsdf_sample_none();
  s.weight = albedo;
  s.flags = RG_BSDF_REFLECTION;
  return s;
}

/* ------------------------------------------------------------- conductor */

/* GGX reflection with Schlick Fresnel of colour f0 (f0 = (1,1,1): a perfect
 * mirror microsurface, whose albedo shows the single-scattering loss). */
RG_INLINE rg_float3 rg_conductor_eval(rg_float3 f0, float ax, float ay, rg_float3 wo, rg_float3 wi) {
  rg_float3 zero = rg_make_float3(0.0f, 0.0f, 0.0f);
  if (!(wo.z > 0.0f) || !(wi.z > 0.0f) || rg_ggx_is_smooth(ax, ay)) return zero;
  rg_float3 m = rg_normalize3(wo + wi);
  float om = rg_dot(wo, m);
  if (!(om > 0.0f)) return zero;
  float k = rg_ggx_d(m, ax, ay) * rg_ggx_g2(wo, wi, ax, ay) / (4.0f * wo.z * wi.z);
  return rg_fresnel_schlick(f0, om) * k;
}

RG_INLINE float rg_conductor_pdf(float ax, float ay, rg_float3 wo, rg_float3 wi) {
  if (!(wo.z > 0.0f) || !(wi.z > 0.0f) || rg_ggx_is_smooth(ax, ay)) return 0.0f;
  rg_float3 m = rg_normalize3(wo + wi);
  float om = rg_dot(wo, m);
  if (!(om > 0.0f)) return 0.0f;
  return rg_ggx_dv(wo, m, ax, ay) / (4.0f * om);
}

RG_INLINE RgBsdfSample rg_conductor_sample(rg_float3 f0, float ax, float ay, rg_float3 wo, float u1, float u2) {
  RgBsdfSample s = rg_bsdf_sample_none();
  if (!(wo.z > 0.0f)) return s;
  if (rg_ggx_is_smooth(ax, ay)) {
    s.wi = rg_make_float3(-wo.x, -wo.y, wo.z);
    s.weight = rg_fresnel_schlick(f0, wo.z);
    s.pdf = 1.0f;
    s.flags = RG_BSDF_REFLECTION | RG_BSDF_DELTA;
    return s;
  }
  rg_float3 m = rg_ggx_sample_vndf(wo, ax, ay, u1, u2);
  float om = rg_dot(wo, m);
  rg_float3 wi = rg_reflect(wo, m);
  if (!(om > 0.0f) || !(wi.z > 0.0f)) return s;
  float pdf = rg_ggx_dv(wo, m, ax, ay) / (4.0f * om);
  if (!(pdf > 0.0f) || !rg_isfinite(pdf)) return s;
  /* f cos / pdf = F D G2 / (4 wo.z) / (G1(wo) D / (4 wo.z)) = F G2 / G1(wo) */
  float lo = rg_ggx_lambda(wo, ax, ay), li = rg_ggx_lambda(wi, ax, ay);
  s.wi = wi;
  s.pdf = pdf;
  s.weight = rg_fresnel_schlick(f0, om) * ((1.0f + lo) / (1.0f + lo + li));
  s.flags = RG_BSDF_REFLECTION;
  return s;
}

/* ------------------------------------------------------------- dielectric */

/* Rough (Walter et al. 2007) or smooth dielectric interface, eta = n_inside /
 * n_outside, +z outside. Reflection and transmission in one lobe, as pbrt-v4's
 * DielectricBxDF; radiance mode (transmission divided by the path's eta^2).
 * eta == 1 is a pass-through (delta transmission). */
RG_INLINE int rg_dielectric_is_delta(float eta, float ax, float ay) {
  return (eta == 1.0f || rg_ggx_is_smooth(ax, ay)) ? 1 : 0;
}

/* The half vector of (wo, wi) for the dielectric, facing +z, and the path's
 * relative IOR etap; 0 when the configuration has none (or is back-facing). */
RG_INLINE int rg_dielectric_half(float eta, rg_float3 wo, rg_float3 wi, rg_float3* wm, float* etap) {
  float co = wo.z, ci = wi.z;
  if (co == 0.0f || ci == 0.0f) return 0;
  int reflect = co * ci > 0.0f;
  float e = 1.0f;
  if (!reflect) e = co > 0.0f ? eta : 1.0f / eta;
  rg_float3 m = wi * e + wo;
  float l2 = rg_dot(m, m);
  if (!(l2 > 0.0f)) return 0;
  m = m * (1.0f / rg_sqrt(l2));
  if (m.z < 0.0f) m = -m;
  /* back-facing microfacets are discarded */
  if (rg_dot(m, wi) * ci < 0.0f || rg_dot(m, wo) * co < 0.0f) return 0;
  *wm = m;
  *etap = e;
  return 1;
}

RG_INLINE float rg_dielectric_eval(float eta, float ax, float ay, rg_float3 wo, rg_float3 wi) {
  if (rg_dielectric_is_delta(eta, ax, ay)) return 0.0f;
  rg_float3 m;
  float etap;
  if (!rg_dielectric_half(eta, wo, wi, &m, &etap)) return 0.0f;
  float om = rg_dot(wo, m), im = rg_dot(wi, m);
  float fr = rg_fresnel_dielectric(om, eta);
  float d = rg_ggx_d(m, ax, ay), g = rg_ggx_g2(wo, wi, ax, ay);
  if (wo.z * wi.z > 0.0f) return d * g * fr / rg_fabs(4.0f * wi.z * wo.z);
  float denom = rg_sqr(im + om / etap) * wi.z * wo.z;
  float ft = d * (1.0f - fr) * g * rg_fabs(im * om / denom);
  return ft / (etap * etap);
}

RG_INLINE float rg_dielectric_pdf(float eta, float ax, float ay, rg_float3 wo, rg_float3 wi) {
  if (rg_dielectric_is_delta(eta, ax, ay)) return 0.0f;
  rg_float3 m;
  float etap;
  if (!rg_dielectric_half(eta, wo, wi, &m, &etap)) return 0.0f;
  float om = rg_dot(wo, m), im = rg_dot(wi, m);
  float r = rg_fresnel_dielectric(om, eta);
  float dv = rg_ggx_dv(wo, m, ax, ay);
  if (wo.z * wi.z > 0.0f) return dv / (4.0f * rg_fabs(om)) * r;
  float denom = rg_sqr(im + om / etap);
  return dv * rg_fabs(im) / denom * (1.0f - r);
}

/* uc picks reflection or refraction (by Fresnel), u1 and u2 the microfacet. */
RG_INLINE RgBsdfSample rg_dielectric_sample(float eta, float ax, float ay, rg_float3 wo, float uc, float u1,
                                            float u2) {
  RgBsdfSample s = rg_bsdf_sample_none();
  if (wo.z == 0.0f || !(wo.z == wo.z)) return s;
  if (rg_dielectric_is_delta(eta, ax, ay)) {
    float r = rg_fresnel_dielectric(wo.z, eta);
    if (uc < r) {
      s.wi = rg_make_float3(-wo.x, -wo.y, wo.z);
      s.pdf = r;
      s.weight = rg_make_float3(1.0f, 1.0f, 1.0f); /* R / r */
      s.flags = RG_BSDF_REFLECTION | RG_BSDF_DELTA;
      return s;
    }
    rg_float3 wt;
    float etap;
    if (!rg_refract(wo, rg_make_float3(0.0f, 0.0f, 1.0f), eta, &wt, &etap)) return s; /* r == 1 here */
    float w = 1.0f / (etap * etap);                                                   /* T / t / etap^2 */
    s.wi = wt;
    s.pdf = 1.0f - r;
    s.eta = etap;
    s.weight = rg_make_float3(w, w, w);
    s.flags = RG_BSDF_TRANSMISSION | RG_BSDF_DELTA;
    return s;
  }
  rg_float3 m = rg_ggx_sample_vndf(wo, ax, ay, u1, u2);
  float om = rg_dot(wo, m);
  float r = rg_fresnel_dielectric(om, eta);
  float dv = rg_ggx_dv(wo, m, ax, ay);
  if (uc < r) {
    rg_float3 wi = rg_reflect(wo, m);
    if (!(wi.z * wo.z > 0.0f)) return s;
    float pdf = dv / (4.0f * rg_fabs(om)) * r;
    if (!(pdf > 0.0f) || !rg_isfinite(pdf)) return s;
    float f = rg_ggx_d(m, ax, ay) * rg_ggx_g2(wo, wi, ax, ay) * r / rg_fabs(4.0f * wi.z * wo.z);
    float w = f * rg_fabs(wi.z) / pdf;
    s.wi = wi;
    s.pdf = pdf;
    s.weight = rg_make_float3(w, w, w);
    s.flags = RG_BSDF_REFLECTION;
    return s;
  }
  rg_float3 wi;
  float etap;
  if (!rg_refract(wo, m, eta, &wi, &etap)) return s;
  if (!(wi.z * wo.z < 0.0f)) return s;
  float im = rg_dot(wi, m);
  float denom = rg_sqr(im + om / etap);
  float pdf = dv * rg_fabs(im) / denom * (1.0f - r);
  if (!(pdf > 0.0f) || !rg_isfinite(pdf)) return s;
  float ft = rg_ggx_d(m, ax, ay) * (1.0f - r) * rg_ggx_g2(wo, wi, ax, ay) *
             rg_fabs(im * om / (denom * wi.z * wo.z)) / (etap * etap);
  float w = ft * rg_fabs(wi.z) / pdf;
  s.wi = wi;
  s.pdf = pdf;
  s.eta = etap;
  s.weight = rg_make_float3(w, w, w);
  s.flags = RG_BSDF_TRANSMISSION;
  return s;
}

/* ------------------------------------------------------------- Principled */

/* A subset of Blender's Principled BSDF (4.x parameter meanings; docs/BSDF.md
 * maps Blender 3.x and MTL onto it). Registers only, never a buffer layout. */
typedef struct RgPrincipled {
  rg_float3 base_color;
  rg_float3 emission; /* emission colour times strength, radiance */
  float metallic;
  float roughness;          /* Blender's: alpha = roughness^2 */
  float ior;                /* of the dielectric parts */
  float specular_ior_level; /* 0.5 neutral; scales the dielectric F0 by 2x */
  float transmission;
  float pad;
} RgPrincipled;

RG_INLINE RgPrincipled rg_principled_default(void) {
  RgPrincipled p;
  p.base_color = rg_make_float3(0.8f, 0.8f, 0.8f);
  p.emission = rg_make_float3(0.0f, 0.0f, 0.0f);
  p.metallic = 0.0f;
  p.roughness = 0.5f;
  p.ior = 1.5f;
  p.specular_ior_level = 0.5f;
  p.transmission = 0.0f;
  p.pad = 0.0f;
  return p;
}

/* Blender 3.x's "Specular" (F0 = 0.08 specular; 0.5 is IOR 1.5) to an IOR. */
RG_INLINE float rg_specular_to_ior(float specular) { return rg_f0_to_ior(0.08f * rg_clampf(specular, 0.0f, 1.0f)); }

/* The dielectric IOR after Blender 4.x's Specular IOR Level (F0 scaled by 2 level). */
RG_INLINE float rg_principled_eta(const RgPrincipled* p) {
  float ior = rg_fmax(p->ior, 1e-3f);
  float level = rg_clampf(p->specular_ior_level, 0.0f, 1.0f);
  if (level == 0.5f) return ior;
  float f0 = rg_clampf(rg_ior_to_f0(ior) * 2.0f * level, 0.0f, 0.9999f);
  float eta = rg_f0_to_ior(f0);
  return ior < 1.0f ? 1.0f / eta : eta;
}

/* Lobe weights (colour) and selection probabilities for wo. Index 0 diffuse,
 * 1 dielectric specular, 2 metal, 3 transmission (dielectric). */
typedef struct RgPrincipledLobes {
  rg_float3 w_diffuse; /* base_color (1-m)(1-t)(1-F(wo.z)) */
  float w_spec;        /* (1-m)(1-t) */
  float w_metal;       /* m */
  float w_trans;       /* (1-m) t; its transmission is tinted by base_color */
  float p[4];          /* selection probabilities, summing to 1 (or all 0) */
  float eta;
  float alpha;
} RgPrincipledLobes;

RG_INLINE RgPrincipledLobes rg_principled_lobes(const RgPrincipled* p, rg_float3 wo) {
  RgPrincipledLobes l;
  float m = rg_clampf(p->metallic, 0.0f, 1.0f);
  float t = rg_clampf(p->transmission, 0.0f, 1.0f);
  rg_float3 base = rg_max3(p->base_color, rg_make_float3(0.0f, 0.0f, 0.0f));
  l.eta = rg_principled_eta(p);
  l.alpha = rg_ggx_alpha(p->roughness);
  float fs = rg_fresnel_dielectric(rg_fabs(wo.z), l.eta);
  float opaque = (1.0f - m) * (1.0f - t);
  l.w_diffuse = base * (opaque * (1.0f - fs));
  l.w_spec = opaque;
  l.w_metal = m;
  l.w_trans = (1.0f - m) * t;
  float q0 = rg_avg3(l.w_diffuse);
  float q1 = opaque * fs;
  float q2 = m * rg_avg3(rg_fresnel_schlick(base, wo.z));
  float q3 = l.w_trans * (fs + (1.0f - fs) * rg_avg3(base));
  if (wo.z <= 0.0f) { /* from inside only transmission can answer */
    q0 = 0.0f;
    q1 = 0.0f;
    q2 = 0.0f;
  }
  float sum = q0 + q1 + q2 + q3;
  float inv = sum > 0.0f ? 1.0f / sum : 0.0f;
  l.p[0] = q0 * inv;
  l.p[1] = q1 * inv;
  l.p[2] = q2 * inv;
  l.p[3] = q3 * inv;
  return l;
}

RG_INLINE rg_float3 rg_principled_eval_lobes(const RgPrincipled* p, const RgPrincipledLobes* l, rg_float3 wo,
                                             rg_float3 wi) {
  rg_float3 f = rg_make_float3(0.0f, 0.0f, 0.0f);
  rg_float3 one = rg_make_float3(1.0f, 1.0f, 1.0f);
  float a = l->alpha;
  if (l->p[0] > 0.0f) f += rg_lambert_eval(l->w_diffuse, wo, wi);
  if (l->w_spec > 0.0f && wo.z > 0.0f && wi.z > 0.0f)
    f += one * (l->w_spec * rg_dielectric_eval(l->eta, a, a, wo, wi));
  if (l->w_metal > 0.0f) f += rg_conductor_eval(p->base_color, a, a, wo, wi) * l->w_metal;
  if (l->w_trans > 0.0f) {
    float d = l->w_trans * rg_dielectric_eval(l->eta, a, a, wo, wi);
    if (wo.z * wi.z < 0.0f)
      f += p->base_color * d;
    else
      f += one * d;
  }
  return f;
}

RG_INLINE float rg_principled_pdf_lobes(const RgPrincipledLobes* l, rg_float3 wo, rg_float3 wi) {
  float a = l->alpha;
  float pdf = 0.0f;
  if (l->p[0] > 0.0f) pdf += l->p[0] * rg_lambert_pdf(wo, wi);
  /* the specular layer samples GGX reflection (visible normals), as the conductor */
  if (l->p[1] > 0.0f) pdf += l->p[1] * rg_conductor_pdf(a, a, wo, wi);
  if (l->p[2] > 0.0f) pdf += l->p[2] * rg_conductor_pdf(a, a, wo, wi);
  if (l->p[3] > 0.0f) pdf += l->p[3] * rg_dielectric_pdf(l->eta, a, a, wo, wi);
  return pdf;
}

RG_INLINE rg_float3 rg_principled_eval(const RgPrincipled* p, rg_float3 wo, rg_float3 wi) {
  RgPrincipledLobes l = rg_principled_lobes(p, wo);
  return rg_principled_eval_lobes(p, &l, wo, wi);
}

RG_INLINE float rg_principled_pdf(const RgPrincipled* p, rg_float3 wo, rg_float3 wi) {
  RgPrincipledLobes l = rg_principled_lobes(p, wo);
  return rg_principled_pdf_lobes(&l, wo, wi);
}

/* Emitted radiance (Blender's Emission colour times strength), independent of
 * direction on the front side. */
RG_INLINE rg_float3 rg_principled_emission(const RgPrincipled* p, rg_float3 wo) {
  if (!(wo.z > 0.0f)) return rg_make_float3(0.0f, 0.0f, 0.0f);
  return p->emission;
}

/* One-sample mixture: uc picks the lobe (and is reused, rescaled, for the
 * dielectric's reflect/refract choice); continuous lobes return the weight of
 * the whole mixture (eval of all lobes / pdf of all lobes). */
RG_INLINE RgBsdfSample rg_principled_sample(const RgPrincipled* p, rg_float3 wo, float uc, float u1, float u2) {
  RgBsdfSample s = rg_bsdf_sample_none();
  if (wo.z == 0.0f || !(wo.z == wo.z)) return s;
  RgPrincipledLobes l = rg_principled_lobes(p, wo);
  float a = l.alpha;
  float c0 = l.p[0], c1 = c0 + l.p[1], c2 = c1 + l.p[2];
  int lobe = 3;
  float pl = l.p[3], lo = c2;
  if (uc < c0) {
    lobe = 0;
    pl = l.p[0];
    lo = 0.0f;
  } else if (uc < c1) {
    lobe = 1;
    pl = l.p[1];
    lo = c0;
  } else if (uc < c2) {
    lobe = 2;
    pl = l.p[2];
    lo = c1;
  }
  if (!(pl > 0.0f)) return s;
  float ur = rg_clampf((uc - lo) / pl, 0.0f, 0.99999994f);
  RgBsdfSample ls;
  if (lobe == 0) {
    ls = rg_lambert_sample(l.w_diffuse, wo, u1, u2);
  } else if (lobe == 1) {
    ls = rg_conductor_sample(rg_make_float3(1.0f, 1.0f, 1.0f), a, a, wo, u1, u2);
    if (ls.flags & RG_BSDF_DELTA) { /* mirror with the dielectric Fresnel */
      float r = rg_fresnel_dielectric(wo.z, l.eta) * l.w_spec;
      ls.weight = rg_make_float3(r, r, r);
    }
  } else if (lobe == 2) {
    ls = rg_conductor_sample(p->base_color, a, a, wo, u1, u2);
    if (ls.flags & RG_BSDF_DELTA) ls.weight = ls.weight * l.w_metal;
  } else {
    ls = rg_dielectric_sample(l.eta, a, a, wo, ur, u1, u2);
    if (ls.flags & RG_BSDF_DELTA) {
      ls.weight = ls.weight * l.w_trans;
      if (ls.flags & RG_BSDF_TRANSMISSION) ls.weight = ls.weight * p->base_color;
    }
  }
  if (ls.flags == 0u) return s;
  if (ls.flags & RG_BSDF_DELTA) {
    ls.weight = ls.weight * (1.0f / pl);
    ls.pdf = ls.pdf * pl;
    return ls;
  }
  float pdf = rg_principled_pdf_lobes(&l, wo, ls.wi);
  if (!(pdf > 0.0f) || !rg_isfinite(pdf)) return s;
  rg_float3 f = rg_principled_eval_lobes(p, &l, wo, ls.wi);
  ls.weight = f * (rg_fabs(ls.wi.z) / pdf);
  ls.pdf = pdf;
  return ls;
}

#endif /* RG_BSDF_H */
