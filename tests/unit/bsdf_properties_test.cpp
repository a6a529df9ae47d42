// SPDX-License-Identifier: LGPL-3.0-or-later
// Physical properties of the BSDFs of kernels/shared/rg_bsdf.h: frames,
// reciprocity of the reflection lobes (and Veach's generalised reciprocity of
// the rough transmission), energy bounds (directional albedo <= 1), white
// furnaces (Lambert exactly 1, smooth dielectric exactly 1, GGX conductor of
// F0 = 1 equal to 1 minus the single-scattering loss tabulated in
// docs/BSDF.md), and finite results for degenerate inputs. Fixed seeds.
// RG_BSDF_VERBOSE=1 prints the measured tables.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "shared/rg_bsdf.h"
#include "support/chi_square.h"

namespace rg::test {
namespace {

bool Verbose() { return std::getenv("RG_BSDF_VERBOSE") != nullptr; }

rg_float3 Dir(float cos_theta, float phi = 0.3f) {
  float s = std::sqrt(std::fmax(0.0f, 1.0f - cos_theta * cos_theta));
  return rg_make_float3(s * std::cos(phi), s * std::sin(phi), cos_theta);
}

rg_float3 RandomDir(Pcg32& rng, bool upper) {
  float z = upper ? rng.Next() : 2.0f * rng.Next() - 1.0f;
  return Dir(z, 2.0f * RG_PI * rng.Next());
}

bool Finite(rg_float3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
float MaxC(rg_float3 v) { return std::fmax(v.x, std::fmax(v.y, v.z)); }

// Mean weight (max channel) of n samples: the directional albedo. `energy`
// multiplies transmitted samples by eta^2, undoing radiance compression.
struct Albedo {
  double mean = 0.0, sigma = 0.0;
};
template <class Sampler>
Albedo MeasureAlbedo(Sampler sample, int n, uint64_t seed) {
  Pcg32 rng(seed);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    float uc = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
    RgBsdfSample s = sample(uc, u1, u2);
    if (s.flags == 0u) continue;
    double w = MaxC(s.weight);
    if (s.flags & RG_BSDF_TRANSMISSION) w *= double(s.eta) * s.eta;
    sum += w;
    sum2 += w * w;
  }
  Albedo a;
  a.mean = sum / n;
  a.sigma = std::sqrt(std::fmax(sum2 / n - a.mean * a.mean, 0.0) / n);
  return a;
}

TEST(BsdfProperties, FramesAreOrthonormalAndRoundTrip) {
  Pcg32 rng(7);
  std::vector<rg_float3> normals = {rg_make_float3(0, 0, 1), rg_make_float3(0, 0, -1), rg_make_float3(1, 0, 0),
                                    rg_make_float3(0, -1, 0)};
  for (int i = 0; i < 1000; ++i) normals.push_back(RandomDir(rng, false));
  for (rg_float3 n : normals) {
    RgFrame f = rg_make_frame(n);
    EXPECT_NEAR(rg_dot(f.t, f.t), 1.0f, 1e-5f);
    EXPECT_NEAR(rg_dot(f.b, f.b), 1.0f, 1e-5f);
    EXPECT_NEAR(rg_dot(f.t, f.b), 0.0f, 1e-5f);
    EXPECT_NEAR(rg_dot(f.t, n), 0.0f, 1e-5f);
    EXPECT_NEAR(rg_dot(f.b, n), 0.0f, 1e-5f);
    rg_float3 c = rg_cross(f.t, f.b);  // right-handed
    EXPECT_NEAR(rg_dot(c, n), 1.0f, 1e-5f);
    rg_float3 v = RandomDir(rng, false);
    rg_float3 l = rg_to_local(&f, v);
    EXPECT_NEAR(l.z, rg_dot(v, n), 1e-6f);
    rg_float3 w = rg_to_world(&f, l);
    EXPECT_NEAR(w.x, v.x, 1e-5f);
    EXPECT_NEAR(w.y, v.y, 1e-5f);
    EXPECT_NEAR(w.z, v.z, 1e-5f);
  }
}

TEST(BsdfProperties, ReflectionLobesAreReciprocal) {
  Pcg32 rng(3);
  const rg_float3 f0 = rg_make_float3(0.9f, 0.5f, 0.2f);
  for (int i = 0; i < 20000; ++i) {
    rg_float3 wo = RandomDir(rng, true), wi = RandomDir(rng, true);
    float r = rng.Next();
    float a = rg_ggx_alpha(0.05f + 0.95f * r), ay = rg_ggx_alpha(0.05f + 0.95f * rng.Next());
    float eta = 1.1f + rng.Next();
    rg_float3 l1 = rg_lambert_eval(f0, wo, wi), l2 = rg_lambert_eval(f0, wi, wo);
    EXPECT_EQ(l1.x, l2.x);
    rg_float3 c1 = rg_conductor_eval(f0, a, ay, wo, wi), c2 = rg_conductor_eval(f0, a, ay, wi, wo);
    ASSERT_NEAR(c1.y, c2.y, 1e-4f * std::fmax(c1.y, 1.0f)) << i;
    float d1 = rg_dielectric_eval(eta, a, a, wo, wi), d2 = rg_dielectric_eval(eta, a, a, wi, wo);
    ASSERT_NEAR(d1, d2, 1e-4f * std::fmax(d1, 1.0f)) << i;
    // Below the surface the reflection is reciprocal as well (inside the medium).
    rg_float3 wo_in = rg_make_float3(wo.x, wo.y, -wo.z), wi_in = rg_make_float3(wi.x, wi.y, -wi.z);
    float e1 = rg_dielectric_eval(eta, a, a, wo_in, wi_in), e2 = rg_dielectric_eval(eta, a, a, wi_in, wo_in);
    ASSERT_NEAR(e1, e2, 1e-4f * std::fmax(e1, 1.0f)) << i;
  }
}

// Radiance-mode transmission obeys f(wo, wi) eta'^2 = f(wi, wo), eta' the
// relative IOR along wo -> wi (Veach 1997, eq. 5.12).
TEST(BsdfProperties, RoughTransmissionObeysGeneralisedReciprocity) {
  Pcg32 rng(4);
  int nonzero = 0;
  for (int i = 0; i < 20000; ++i) {
    rg_float3 wo = RandomDir(rng, true), wi = RandomDir(rng, true);
    wi.z = -wi.z;
    float a = rg_ggx_alpha(0.1f + 0.9f * rng.Next());
    float eta = rng.Next() < 0.5f ? 1.5f : 1.0f / 1.5f;
    float f1 = rg_dielectric_eval(eta, a, a, wo, wi), f2 = rg_dielectric_eval(eta, a, a, wi, wo);
    ASSERT_NEAR(f1 * eta * eta, f2, 2e-4f * std::fmax(f2, 1.0f)) << i;
    nonzero += f1 > 0.0f;
  }
  EXPECT_GT(nonzero, 3000);
}

TEST(BsdfProperties, LambertWhiteFurnaceIsExactlyOne) {
  const rg_float3 one = rg_make_float3(1, 1, 1);
  for (float ct : {1.0f, 0.5f, 0.01f}) {
    rg_float3 wo = Dir(ct);
    Pcg32 rng(5);
    for (int i = 0; i < 10000; ++i) {
      RgBsdfSample s = rg_lambert_sample(one, wo, rng.Next(), rng.Next());
      ASSERT_EQ(s.flags, RG_BSDF_REFLECTION);
      ASSERT_EQ(s.weight.x, 1.0f);
      ASSERT_EQ(s.weight.z, 1.0f);
    }
  }
}

// The single-scattering directional albedo E(mu, roughness) of a GGX
// conductor with F0 = 1: docs/BSDF.md's table (measured with 400k samples);
// the rest (1 - E) is the energy that multiple scattering between microfacets
// would return and this BSDF loses.
constexpr float kRough[] = {0.0f, 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 1.0f};
constexpr float kMu[] = {1.0f, 0.8f, 0.5f, 0.2f, 0.05f};
constexpr float kConductorAlbedo[11][5] = {
    {1.0000f, 1.0000f, 1.0000f, 1.0000f, 1.0000f},  // roughness 0.0
    {0.9999f, 0.9999f, 0.9998f, 0.9986f, 0.9762f},  // roughness 0.1
    {0.9983f, 0.9977f, 0.9954f, 0.9751f, 0.8907f},  // roughness 0.2
    {0.9908f, 0.9876f, 0.9751f, 0.9138f, 0.9073f},  // roughness 0.3
    {0.9681f, 0.9579f, 0.9267f, 0.8695f, 0.9283f},  // roughness 0.4
    {0.9154f, 0.8972f, 0.8579f, 0.8474f, 0.9328f},  // roughness 0.5
    {0.8244f, 0.8049f, 0.7818f, 0.8253f, 0.9271f},  // roughness 0.6
    {0.6974f, 0.6895f, 0.7040f, 0.7921f, 0.9139f},  // roughness 0.7
    {0.5548f, 0.5706f, 0.6219f, 0.7489f, 0.8951f},  // roughness 0.8
    {0.4203f, 0.4555f, 0.5357f, 0.6976f, 0.8726f},  // roughness 0.9
    {0.3062f, 0.3516f, 0.4507f, 0.6426f, 0.8474f},  // roughness 1.0
};
constexpr float kConductorAlbedoTolerance = 0.004f;

TEST(BsdfProperties, ConductorWhiteFurnaceMatchesDocumentedLoss) {
  const rg_float3 one = rg_make_float3(1, 1, 1);
  if (Verbose()) std::printf("roughness | E(mu=1) | E(0.8) | E(0.5) | E(0.2) | E(0.05)\n");
  for (int r = 0; r < 11; ++r) {
    const float a = rg_ggx_alpha(kRough[r]);
    if (Verbose()) std::printf("%.1f", kRough[r]);
    for (int m = 0; m < 5; ++m) {
      const rg_float3 wo = Dir(kMu[m]);
      Albedo e = MeasureAlbedo(
          [&](float, float u1, float u2) { return rg_conductor_sample(one, a, a, wo, u1, u2); }, 400000,
          100 + 5 * r + m);
      if (Verbose()) std::printf(" | %.4f", e.mean);
      EXPECT_LE(e.mean, 1.0 + 1e-6) << "roughness " << kRough[r] << " mu " << kMu[m];
      EXPECT_NEAR(e.mean, kConductorAlbedo[r][m], kConductorAlbedoTolerance)
          << "roughness " << kRough[r] << " mu " << kMu[m];
    }
    if (Verbose()) std::printf("\n");
  }
}

// A smooth dielectric splits each path into reflection (weight 1) and
// transmission (weight 1 / eta^2, radiance compression) with Fresnel's
// probabilities: reflection + transmission carry exactly all the energy.
TEST(BsdfProperties, SmoothDielectricConservesEnergy) {
  for (float eta : {1.5f, 1.0f / 1.5f, 1.33f, 1.0f}) {
    for (float ct : {1.0f, 0.7f, 0.3f, 0.05f, -0.2f, -0.6f, -1.0f}) {
      const rg_float3 wo = Dir(ct);
      const float fr = rg_fresnel_dielectric(ct, eta);
      Pcg32 rng(9);
      const int n = 20000;
      int reflected = 0;
      for (int i = 0; i < n; ++i) {
        RgBsdfSample s = rg_dielectric_sample(eta, 0.0f, 0.0f, wo, rng.Next(), rng.Next(), rng.Next());
        ASSERT_NE(s.flags, 0u) << eta << " " << ct;
        ASSERT_TRUE(s.flags & RG_BSDF_DELTA);
        if (s.flags & RG_BSDF_REFLECTION) {
          ++reflected;
          ASSERT_EQ(s.weight.x, 1.0f);
          ASSERT_NEAR(s.wi.z, wo.z, 1e-6f);
          ASSERT_NEAR(s.pdf, fr, 1e-6f);
        } else {
          ASSERT_NEAR(s.weight.x * s.eta * s.eta, 1.0f, 1e-5f);
          ASSERT_LT(s.wi.z * wo.z, 0.0f);
          ASSERT_NEAR(s.pdf, 1.0f - fr, 1e-6f);
          // Snell: eta_o sin_o = eta_i sin_i
          float so = std::sqrt(1.0f - wo.z * wo.z), si = std::sqrt(std::fmax(0.0f, 1.0f - s.wi.z * s.wi.z));
          ASSERT_NEAR(so, s.eta * si, 1e-4f);
        }
      }
      const double sigma = std::sqrt(fr * (1.0 - fr) / n);
      EXPECT_NEAR(double(reflected) / n, fr, 5.0 * sigma + 1e-6) << eta << " " << ct;
    }
  }
  EXPECT_NEAR(rg_fresnel_dielectric(1.0f, 1.5f), 0.04f, 1e-6f);
  EXPECT_EQ(rg_fresnel_dielectric(-0.3f, 1.5f), 1.0f);  // total internal reflection
  EXPECT_NEAR(rg_fresnel_dielectric(0.3f, 1.0f), 0.0f, 1e-7f);
}

// Directional albedo <= 1 (energy; transmission times eta^2) for every BSDF,
// and the white furnace of the smooth Principled plastic of base colour 1.
TEST(BsdfProperties, DirectionalAlbedoIsBounded) {
  const rg_float3 one = rg_make_float3(1, 1, 1);
  const int n = 40000;
  uint64_t seed = 1000;
  auto check = [&](const char* what, float r, float ct, Albedo e) {
    if (Verbose()) std::printf("%-28s r %.2f mu %5.2f  albedo %.4f +- %.4f\n", what, r, ct, e.mean, e.sigma);
    EXPECT_LE(e.mean, 1.0 + 4.0 * e.sigma + 1e-4) << what << " roughness " << r << " mu " << ct;
  };
  for (float r : {0.0f, 0.1f, 0.3f, 0.6f, 1.0f}) {
    const float a = rg_ggx_alpha(r);
    for (float ct : {1.0f, 0.5f, 0.1f, -0.3f, -0.9f}) {
      const rg_float3 wo = Dir(ct);
      for (float eta : {1.5f, 1.0f / 1.5f}) {
        check(eta > 1 ? "dielectric 1.5" : "dielectric 1/1.5", r, ct,
              MeasureAlbedo([&](float uc, float u1, float u2) { return rg_dielectric_sample(eta, a, a, wo, uc, u1, u2); },
                            n, seed++));
      }
      if (ct < 0.0f) continue;
      check("conductor", r, ct,
            MeasureAlbedo([&](float, float u1, float u2) { return rg_conductor_sample(one, a, a, wo, u1, u2); }, n,
                          seed++));
      for (int k = 0; k < 4; ++k) {
        RgPrincipled p = rg_principled_default();
        p.base_color = one;
        p.roughness = r;
        p.metallic = k == 1 ? 1.0f : (k == 3 ? 0.4f : 0.0f);
        p.transmission = k == 2 ? 1.0f : (k == 3 ? 0.3f : 0.0f);
        p.specular_ior_level = k == 3 ? 0.8f : 0.5f;
        static const char* names[] = {"principled plastic", "principled metal", "principled glass",
                                      "principled mix"};
        Albedo e = MeasureAlbedo([&](float uc, float u1, float u2) { return rg_principled_sample(&p, wo, uc, u1, u2); },
                                 n, seed++);
        check(names[k], r, ct, e);
        if (k == 0 && r == 0.0f) {
          EXPECT_NEAR(e.mean, 1.0, 4.0 * e.sigma + 1e-4) << "smooth plastic furnace";
        }
      }
    }
  }
}

// No NaN or infinity for grazing and degenerate inputs: wo exactly tangent,
// exactly normal or below, roughness 0 / tiny / at the smooth threshold / 1,
// IOR 1, and the extreme random numbers.
TEST(BsdfProperties, DegenerateInputsStayFinite) {
  const rg_float3 col = rg_make_float3(0.9f, 0.5f, 0.1f);
  std::vector<rg_float3> dirs = {rg_make_float3(0, 0, 1),  rg_make_float3(1, 0, 0),       rg_make_float3(0, 1, 0),
                                 rg_make_float3(0.6f, 0.8f, 0), rg_make_float3(0, 0, -1), rg_make_float3(-1, 0, 0),
                                 rg_normalize3(rg_make_float3(1, 0, 1e-7f)),
                                 rg_normalize3(rg_make_float3(1, 0, -1e-7f)), Dir(0.5f), Dir(-0.5f)};
  const float us[] = {0.0f, 0.5f, 0.99999994f};
  const float roughs[] = {0.0f, 0.01f, 0.0316f, 0.0317f, 0.5f, 1.0f};
  const float etas[] = {1.0f, 1.5f, 1.0f / 1.5f, 1.0001f};
  int checked = 0;
  auto check_sample = [&](const RgBsdfSample& s) {
    ++checked;
    if (s.flags == 0u) return;
    ASSERT_TRUE(Finite(s.wi) && Finite(s.weight) && std::isfinite(s.pdf));
    ASSERT_GT(s.pdf, 0.0f);
    ASSERT_GE(s.weight.x, 0.0f);
    ASSERT_NEAR(rg_dot(s.wi, s.wi), 1.0f, 1e-4f);
  };
  auto check_value = [&](rg_float3 f, float pdf) {
    ++checked;
    ASSERT_TRUE(Finite(f) && std::isfinite(pdf));
    ASSERT_GE(pdf, 0.0f);
    ASSERT_GE(f.x, 0.0f);
  };
  for (rg_float3 wo : dirs) {
    for (float r : roughs) {
      const float a = rg_ggx_alpha(r);
      for (float uc : us)
        for (float u1 : us)
          for (float u2 : us) {
            SCOPED_TRACE(::testing::Message() << "wo (" << wo.x << ", " << wo.y << ", " << wo.z << ") r " << r
                                              << " u " << uc << " " << u1 << " " << u2);
            check_sample(rg_lambert_sample(col, wo, u1, u2));
            check_sample(rg_conductor_sample(col, a, a, wo, u1, u2));
            for (float eta : etas) check_sample(rg_dielectric_sample(eta, a, a, wo, uc, u1, u2));
            RgPrincipled p = rg_principled_default();
            p.roughness = r;
            p.metallic = u1;
            p.transmission = u2;
            p.ior = 1.0f + uc;
            check_sample(rg_principled_sample(&p, wo, uc, u1, u2));
          }
      for (rg_float3 wi : dirs) {
        check_value(rg_lambert_eval(col, wo, wi), rg_lambert_pdf(wo, wi));
        check_value(rg_conductor_eval(col, a, a, wo, wi), rg_conductor_pdf(a, a, wo, wi));
        for (float eta : etas) {
          float f = rg_dielectric_eval(eta, a, a, wo, wi);
          check_value(rg_make_float3(f, f, f), rg_dielectric_pdf(eta, a, a, wo, wi));
        }
        RgPrincipled p = rg_principled_default();
        p.roughness = r;
        p.metallic = 0.3f;
        p.transmission = 0.4f;
        check_value(rg_principled_eval(&p, wo, wi), rg_principled_pdf(&p, wo, wi));
      }
    }
  }
  EXPECT_GT(checked, 10000);
  // IOR 1 is a pass-through at any roughness.
  RgBsdfSample s = rg_dielectric_sample(1.0f, 0.5f, 0.5f, Dir(0.4f), 0.3f, 0.2f, 0.1f);
  EXPECT_EQ(s.flags, RG_BSDF_TRANSMISSION | RG_BSDF_DELTA);
  EXPECT_NEAR(s.wi.z, -0.4f, 1e-6f);
  EXPECT_EQ(s.weight.x, 1.0f);
  // Exactly tangent wo: nothing is sampled.
  EXPECT_EQ(rg_conductor_sample(col, 0.25f, 0.25f, rg_make_float3(1, 0, 0), 0.5f, 0.5f).flags, 0u);
  EXPECT_EQ(rg_dielectric_sample(1.5f, 0.25f, 0.25f, rg_make_float3(1, 0, 0), 0.5f, 0.5f, 0.5f).flags, 0u);
}

}  // namespace
}  // namespace rg::test
