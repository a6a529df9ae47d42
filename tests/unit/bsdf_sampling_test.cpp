// SPDX-License-Identifier: LGPL-3.0-or-later
// Chi-square goodness-of-fit of every BSDF sampler of kernels/shared/rg_bsdf.h
// against its pdf (Mitsuba / pbrt style, tests/support/chi_square.h), for
// several incident directions (normal to grazing, and from inside for the
// dielectrics) and roughnesses. In the same pass: the pdf integrates over the
// sphere to the fraction of samples that succeed, and every sample's pdf and
// weight agree with pdf(wo, wi) and eval(wo, wi) |cos| / pdf. A deliberately
// wrong sampler must be rejected (the test's power).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "shared/rg_bsdf.h"
#include "support/chi_square.h"

namespace rg::test {
namespace {

struct Lobe {
  std::string name;
  std::function<RgBsdfSample(rg_float3 wo, float uc, float u1, float u2)> sample;
  std::function<float(rg_float3 wo, rg_float3 wi)> pdf;
  std::function<rg_float3(rg_float3 wo, rg_float3 wi)> eval;
};

rg_float3 Dir(float cos_theta, float phi = 0.3f) {
  float s = std::sqrt(std::fmax(0.0f, 1.0f - cos_theta * cos_theta));
  return rg_make_float3(s * std::cos(phi), s * std::sin(phi), cos_theta);
}

Lobe Lambert() {
  rg_float3 a = rg_make_float3(0.7f, 0.5f, 0.3f);
  return {"lambert",
          [=](rg_float3 wo, float, float u1, float u2) { return rg_lambert_sample(a, wo, u1, u2); },
          [](rg_float3 wo, rg_float3 wi) { return rg_lambert_pdf(wo, wi); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_lambert_eval(a, wo, wi); }};
}

Lobe Conductor(float roughness) {
  rg_float3 f0 = rg_make_float3(0.9f, 0.6f, 0.3f);
  float a = rg_ggx_alpha(roughness);
  return {"conductor r=" + std::to_string(roughness),
          [=](rg_float3 wo, float, float u1, float u2) { return rg_conductor_sample(f0, a, a, wo, u1, u2); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_conductor_pdf(a, a, wo, wi); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_conductor_eval(f0, a, a, wo, wi); }};
}

Lobe AnisoConductor(float ax, float ay) {
  rg_float3 f0 = rg_make_float3(1.0f, 1.0f, 1.0f);
  return {"conductor ax=" + std::to_string(ax) + " ay=" + std::to_string(ay),
          [=](rg_float3 wo, float, float u1, float u2) { return rg_conductor_sample(f0, ax, ay, wo, u1, u2); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_conductor_pdf(ax, ay, wo, wi); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_conductor_eval(f0, ax, ay, wo, wi); }};
}

Lobe Dielectric(float eta, float roughness) {
  float a = rg_ggx_alpha(roughness);
  return {"dielectric eta=" + std::to_string(eta) + " r=" + std::to_string(roughness),
          [=](rg_float3 wo, float uc, float u1, float u2) { return rg_dielectric_sample(eta, a, a, wo, uc, u1, u2); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_dielectric_pdf(eta, a, a, wo, wi); },
          [=](rg_float3 wo, rg_float3 wi) {
            float f = rg_dielectric_eval(eta, a, a, wo, wi);
            return rg_make_float3(f, f, f);
          }};
}

Lobe Principled(const std::string& name, RgPrincipled p) {
  return {"principled " + name,
          [=](rg_float3 wo, float uc, float u1, float u2) { return rg_principled_sample(&p, wo, uc, u1, u2); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_principled_pdf(&p, wo, wi); },
          [=](rg_float3 wo, rg_float3 wi) { return rg_principled_eval(&p, wo, wi); }};
}

RgPrincipled Params(rg_float3 base, float metallic, float roughness, float transmission, float ior = 1.5f,
                    float level = 0.5f) {
  RgPrincipled p = rg_principled_default();
  p.base_color = base;
  p.metallic = metallic;
  p.roughness = roughness;
  p.transmission = transmission;
  p.ior = ior;
  p.specular_ior_level = level;
  return p;
}

struct Case {
  Lobe lobe;
  rg_float3 wo;
};

std::vector<Case> Cases() {
  std::vector<Case> c;
  for (float ct : {1.0f, 0.7f, 0.05f}) c.push_back({Lambert(), Dir(ct)});
  for (float r : {0.15f, 0.3f, 0.6f, 1.0f})
    for (float ct : {1.0f, 0.6f, 0.2f, 0.02f}) c.push_back({Conductor(r), Dir(ct)});
  c.push_back({AnisoConductor(0.1f, 0.5f), Dir(0.5f)});
  c.push_back({AnisoConductor(0.6f, 0.2f), Dir(0.1f, 1.2f)});
  for (float eta : {1.5f, 1.0f / 1.5f, 1.33f})
    for (float r : {0.2f, 0.5f, 1.0f})
      for (float ct : {0.9f, 0.3f, -0.5f, -0.05f}) c.push_back({Dielectric(eta, r), Dir(ct)});
  rg_float3 base = rg_make_float3(0.8f, 0.5f, 0.3f);
  c.push_back({Principled("plastic r=0.2", Params(base, 0.0f, 0.2f, 0.0f)), Dir(0.8f)});
  c.push_back({Principled("plastic r=0.5 level 1", Params(base, 0.0f, 0.5f, 0.0f, 1.5f, 1.0f)), Dir(0.1f)});
  c.push_back({Principled("mix", Params(base, 0.3f, 0.4f, 0.5f)), Dir(0.6f)});
  c.push_back({Principled("mix from inside", Params(base, 0.3f, 0.4f, 0.5f)), Dir(-0.6f)});
  c.push_back({Principled("metal r=0.6", Params(base, 1.0f, 0.6f, 0.0f)), Dir(0.3f)});
  c.push_back({Principled("glass r=0.3", Params(base, 0.0f, 0.3f, 1.0f, 1.45f)), Dir(0.5f)});
  return c;
}

struct Outcome {
  ChiSquareResult chi;
  double integral = 0.0;          // of the pdf over the sphere
  double success = 0.0;           // fraction of samples that succeeded
  int inconsistent = 0;           // samples whose pdf or weight disagrees with pdf() / eval()
  std::string first_inconsistent; // the first such, described
};

bool Near(double a, double b, double rel) { return std::fabs(a - b) <= rel * std::fmax(std::fabs(a), std::fabs(b)) + 1e-6; }

Outcome RunChiSquare(const Lobe& lobe, rg_float3 wo, uint64_t seed, double significance, int samples = 200000) {
  Outcome o;
  const SphereGrid grid{20, 40};
  std::vector<double> observed(grid.Cells() + 1, 0.0);
  Pcg32 rng(seed);
  int ok = 0;
  for (int i = 0; i < samples; ++i) {
    float uc = rng.Next(), u1 = rng.Next(), u2 = rng.Next();
    RgBsdfSample s = lobe.sample(wo, uc, u1, u2);
    if (s.flags == 0u) {
      observed[grid.Cells()] += 1.0;
      continue;
    }
    ++ok;
    observed[grid.Cell(s.wi.x, s.wi.y, s.wi.z)] += 1.0;
    const float pdf = lobe.pdf(wo, s.wi);
    const rg_float3 f = lobe.eval(wo, s.wi);
    const float c = std::fabs(s.wi.z);
    bool good = (s.flags & RG_BSDF_DELTA) == 0u && std::isfinite(s.pdf) && s.pdf > 0.0f && Near(s.pdf, pdf, 2e-3);
    if (good && pdf > 0.0f) {
      good = Near(s.weight.x, f.x * c / pdf, 2e-3) && Near(s.weight.y, f.y * c / pdf, 2e-3) &&
             Near(s.weight.z, f.z * c / pdf, 2e-3);
    }
    if (!good) {
      if (o.inconsistent++ == 0) {
        std::ostringstream m;
        m.precision(9);
        m << "wi (" << s.wi.x << ", " << s.wi.y << ", " << s.wi.z << ") sample pdf " << s.pdf << " pdf() " << pdf
          << " weight " << s.weight.x << " eval*cos/pdf " << f.x * c / pdf << " flags " << s.flags;
        o.first_inconsistent = m.str();
      }
    }
  }
  std::vector<double> expected = IntegratePdfOverCells(
      grid, [&](double x, double y, double z) {
        return static_cast<double>(lobe.pdf(wo, rg_make_float3(float(x), float(y), float(z))));
      });
  for (double e : expected) o.integral += e;
  for (double& e : expected) e *= samples;
  expected.push_back(std::fmax(0.0, 1.0 - o.integral) * samples);
  o.success = double(ok) / samples;
  o.chi = ChiSquareTest(observed, expected, significance);
  return o;
}

TEST(BsdfSampling, ChiSquareEverySampler) {
  const std::vector<Case> cases = Cases();
  const double significance = SidakSignificance(0.01, static_cast<int>(cases.size()));
  uint64_t seed = 1;
  for (const Case& c : cases) {
    std::ostringstream where;
    where << c.lobe.name << ", wo (" << c.wo.x << ", " << c.wo.y << ", " << c.wo.z << ")";
    SCOPED_TRACE(where.str());
    Outcome o = RunChiSquare(c.lobe, c.wo, seed++, significance);
    if (std::getenv("RG_BSDF_VERBOSE"))
      std::printf("%-40s wo.z %6.3f  integral %.5f success %.5f  %s\n", c.lobe.name.c_str(), c.wo.z, o.integral,
                  o.success, o.chi.message.c_str());
    EXPECT_TRUE(o.chi.passed) << o.chi.message;
    // The pdf integrates to the fraction of samples that succeed (1 for
    // samplers that never fail); 5 binomial sigmas plus the quadrature error.
    const double sigma = std::sqrt(std::fmax(o.success * (1.0 - o.success), 1e-12) / 200000.0);
    EXPECT_NEAR(o.integral, o.success, 5.0 * sigma + 2e-3) << o.chi.message;
    EXPECT_LE(o.integral, 1.0 + 2e-3);
    EXPECT_EQ(o.inconsistent, 0) << o.first_inconsistent;
  }
}

// The test's power: samplers whose distribution is slightly off their pdf are
// rejected at the same significance.
TEST(BsdfSampling, ChiSquareRejectsWrongSamplers) {
  const double significance = SidakSignificance(0.01, 4);
  rg_float3 a = rg_make_float3(1.0f, 1.0f, 1.0f);
  Lobe lambert_skewed = Lambert();
  lambert_skewed.sample = [=](rg_float3 wo, float, float u1, float u2) {
    return rg_lambert_sample(a, wo, std::pow(u1, 0.95f), u2);  // slightly too many near the normal
  };
  Lobe ggx_alpha = Conductor(0.5f);
  ggx_alpha.sample = [=](rg_float3 wo, float, float u1, float u2) {
    float al = rg_ggx_alpha(0.5f) * 1.05f;  // samples 5% rougher than the pdf says
    return rg_conductor_sample(a, al, al, wo, u1, u2);
  };
  Lobe ggx_d_only = Conductor(0.5f);
  ggx_d_only.sample = [=](rg_float3 wo, float, float u1, float u2) {
    // the visible normals seen from the normal, whatever wo (a classic mistake)
    float al = rg_ggx_alpha(0.5f);
    RgBsdfSample s = rg_bsdf_sample_none();
    rg_float3 m = rg_ggx_sample_vndf(rg_make_float3(0.0f, 0.0f, 1.0f), al, al, u1, u2);
    s.wi = rg_reflect(wo, m);
    if (s.wi.z > 0.0f) s.flags = RG_BSDF_REFLECTION;
    return s;
  };
  Lobe glass_fresnel = Dielectric(1.5f, 0.5f);
  glass_fresnel.sample = [=](rg_float3 wo, float uc, float u1, float u2) {
    float al = rg_ggx_alpha(0.5f);
    return rg_dielectric_sample(1.5f, al, al, wo, std::fmin(uc * 1.1f, 0.99999994f), u1, u2);  // refracts too often
  };
  EXPECT_FALSE(RunChiSquare(lambert_skewed, Dir(0.7f), 11, significance).chi.passed);
  EXPECT_FALSE(RunChiSquare(ggx_alpha, Dir(0.6f), 12, significance).chi.passed);
  EXPECT_FALSE(RunChiSquare(ggx_d_only, Dir(0.4f), 13, significance).chi.passed);
  EXPECT_FALSE(RunChiSquare(glass_fresnel, Dir(0.3f), 14, significance).chi.passed);
}

}  // namespace
}  // namespace rg::test
