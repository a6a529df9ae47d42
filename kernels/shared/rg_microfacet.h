/* SPDX-License-Identifier: LGPL-3.0-or-later */
/* GGX (Trowbridge-Reitz) microfacet distribution in shading space (normal =
 * +z): the normal distribution D, Smith's masking with height-correlated
 * masking-shadowing, visible-normal sampling (Heitz 2018, "Sampling the GGX
 * Distribution of Visible Normals", JCGT 7(4)), and the Fresnel terms the
 * BSDFs use. Compiled as OpenCL C 1.2 and as C++ (see rg_compat.h); float only,
 * no recursion. Roughness is Blender's: alpha = roughness^2 (rg_ggx_alpha).
 * docs/BSDF.md describes the conventions. */
#ifndef RG_MICROFACET_H
#define RG_MICROFACET_H

#include "rg_compat.h"

#ifndef RG_PI
#define RG_PI 3.14159265358979323846f
#endif
#define RG_INV_PI 0.31830988618379067154f

/* Trigonometry is not in rg_compat.h; these two are all the BSDFs need. */
#ifdef __OPENCL_VERSION__
#define rg_cosf(x) cos(x)
#define rg_sinf(x) sin(x)
#else
inline float rg_cosf(float x) { return std::cos(x); }
inline float rg_sinf(float x) { return std::sin(x); }
#endif

/* Below this alpha a microfacet lobe is treated as perfectly smooth (a delta
 * lobe), as pbrt-v4 does: the GGX peak is then narrower than float directions
 * resolve reliably. alpha 1e-3 is roughness ~0.032. */
#define RG_ALPHA_SMOOTH 1e-3f

RG_INLINE float rg_sqr(float x) { return x * x; }
RG_INLINE float rg_safe_sqrt(float x) { return rg_sqrt(rg_fmax(x, 0.0f)); }

/* Blender's roughness (0..1) to GGX alpha. */
RG_INLINE float rg_ggx_alpha(float roughness) {
  float r = rg_clampf(roughness, 0.0f, 1.0f);
  return r * r;
}

RG_INLINE int rg_ggx_is_smooth(float ax, float ay) { return rg_fmax(ax, ay) < RG_ALPHA_SMOOTH ? 1 : 0; }

/* D(m): microfacet normals per unit projected area; m in the upper hemisphere. */
RG_INLINE float rg_ggx_d(rg_float3 m, float ax, float ay) {
  if (!(m.z > 0.0f)) return 0.0f;
  float sx = m.x / ax, sy = m.y / ay;
  float k = sx * sx + sy * sy + m.z * m.z;
  return 1.0f / (RG_PI * ax * ay * k * k);
}

/* Smith's Lambda(w); symmetric in w.z's sign (the lower hemisphere masks alike). */
RG_INLINE float rg_ggx_lambda(rg_float3 w, float ax, float ay) {
  float z2 = w.z * w.z;
  if (!(z2 > 0.0f)) return RG_INFINITY;
  float a2t2 = (ax * ax * w.x * w.x + ay * ay * w.y * w.y) / z2;
  if (!rg_isfinite(a2t2)) return RG_INFINITY;
  return 0.5f * (-1.0f + rg_sqrt(1.0f + a2t2));
}

RG_INLINE float rg_ggx_g1(rg_float3 w, float ax, float ay) { return 1.0f / (1.0f + rg_ggx_lambda(w, ax, ay)); }

/* Height-correlated masking-shadowing G2(wo, wi). */
RG_INLINE float rg_ggx_g2(rg_float3 wo, rg_float3 wi, float ax, float ay) {
  return 1.0f / (1.0f + rg_ggx_lambda(wo, ax, ay) + rg_ggx_lambda(wi, ax, ay));
}

/* Distribution of normals visible from w: D_w(m) = G1(w) max(0, |w.m|) D(m) / |w.z|.
 * w may lie in either hemisphere; m is in the upper one. */
RG_INLINE float rg_ggx_dv(rg_float3 w, rg_float3 m, float ax, float ay) {
  float cz = rg_fabs(w.z);
  if (!(cz > 0.0f)) return 0.0f;
  return rg_ggx_g1(w, ax, ay) * rg_fabs(rg_dot(w, m)) * rg_ggx_d(m, ax, ay) / cz;
}

/* Samples a microfacet normal (upper hemisphere) from D_w, Heitz 2018 listing 1.
 * w in the lower hemisphere is mirrored to the upper one first. u1, u2 in [0,1). */
RG_INLINE rg_float3 rg_ggx_sample_vndf(rg_float3 w, float ax, float ay, float u1, float u2) {
  rg_float3 vh = rg_normalize3(rg_make_float3(ax * w.x, ay * w.y, w.z));
  if (vh.z < 0.0f) vh = -vh;
  float lensq = vh.x * vh.x + vh.y * vh.y;
  rg_float3 t1 = rg_make_float3(1.0f, 0.0f, 0.0f);
  if (lensq > 0.0f) t1 = rg_make_float3(-vh.y, vh.x, 0.0f) * (1.0f / rg_sqrt(lensq));
  rg_float3 t2 = rg_cross(vh, t1);
  float r = rg_sqrt(u1);
  float phi = 2.0f * RG_PI * u2;
  float p1 = r * rg_cosf(phi);
  float p2 = r * rg_sinf(phi);
  float s = 0.5f * (1.0f + vh.z);
  p2 = (1.0f - s) * rg_safe_sqrt(1.0f - p1 * p1) + s * p2;
  rg_float3 nh = t1 * p1 + t2 * p2 + vh * rg_safe_sqrt(1.0f - p1 * p1 - p2 * p2);
  rg_float3 m = rg_normalize3(rg_make_float3(ax * nh.x, ay * nh.y, rg_fmax(nh.z, 1e-7f)));
  return m;
}

/* Mirror of w about m. */
RG_INLINE rg_float3 rg_reflect(rg_float3 w, rg_float3 m) { return m * (2.0f * rg_dot(w, m)) - w; }

/* Refraction of w (pointing away from the surface) through a facet m, eta =
 * n_inside / n_outside for m's side. Returns 0 on total internal reflection;
 * otherwise *wt and *etap (the relative IOR along the path: eta when w comes
 * from m's side, 1/eta when from the other). */
RG_INLINE int rg_refract(rg_float3 w, rg_float3 m, float eta, rg_float3* wt, float* etap) {
  float ci = rg_dot(m, w);
  if (ci < 0.0f) {
    eta = 1.0f / eta;
    ci = -ci;
    m = -m;
  }
  float s2i = rg_fmax(0.0f, 1.0f - ci * ci);
  float s2t = s2i / (eta * eta);
  if (s2t >= 1.0f) return 0;
  float ct = rg_safe_sqrt(1.0f - s2t);
  *wt = w * (-1.0f / eta) + m * (ci / eta - ct);
  *etap = eta;
  return 1;
}

/* Exact unpolarised Fresnel reflectance of a dielectric interface, cos_i the
 * cosine to the normal on the incident side (negative: from inside), eta =
 * n_inside / n_outside. */
RG_INLINE float rg_fresnel_dielectric(float cos_i, float eta) {
  cos_i = rg_clampf(cos_i, -1.0f, 1.0f);
  if (cos_i < 0.0f) {
    eta = 1.0f / eta;
    cos_i = -cos_i;
  }
  float s2i = 1.0f - cos_i * cos_i;
  float s2t = s2i / (eta * eta);
  if (s2t >= 1.0f) return 1.0f;
  float ct = rg_safe_sqrt(1.0f - s2t);
  float rpa = (eta * cos_i - ct) / (eta * cos_i + ct);
  float rpe = (cos_i - eta * ct) / (cos_i + eta * ct);
  return 0.5f * (rpa * rpa + rpe * rpe);
}

/* Schlick's approximation with a colour F0 (Blender's metallic). */
RG_INLINE rg_float3 rg_fresnel_schlick(rg_float3 f0, float cos_i) {
  float c = rg_clampf(1.0f - rg_fabs(cos_i), 0.0f, 1.0f);
  float c2 = c * c;
  float w = c2 * c2 * c;
  return f0 * (1.0f - w) + rg_make_float3(w, w, w);
}

/* F0 of a dielectric of relative IOR eta, and its inverse. */
RG_INLINE float rg_ior_to_f0(float eta) { return rg_sqr((eta - 1.0f) / (eta + 1.0f)); }
RG_INLINE float rg_f0_to_ior(float f0) {
  float s = rg_sqrt(rg_clampf(f0, 0.0f, 0.9999f));
  return (1.0f + s) / (1.0f - s);
}

#endif /* RG_MICROFACET_H */
