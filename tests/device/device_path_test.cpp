// SPDX-License-Identifier: LGPL-3.0-or-later
// The path integrator: a white furnace returns the environment exactly, no
// pixel is NaN or infinite, the device agrees with the CPU run of the same
// kernel headers, and the error falls with the sample count.
#include <gtest/gtest.h>
#include <rendergirl/defaults.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "support/cpu_reference.h"
#include "support/shared_renderer.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

RenderSettings PathSettings(uint32_t size, uint32_t spp) {
  RenderSettings s;
  s.width = size;
  s.height = size;
  s.spp = spp;
  s.maxDepth = 6;
  s.integrator = Integrator::Path;
  return s;
}

double Mean(const Frame& f) {
  double sum = 0.0;
  for (size_t i = 0; i < f.rgba.size(); i += 4) sum += f.rgba[i] + f.rgba[i + 1] + f.rgba[i + 2];
  return sum / static_cast<double>(f.rgba.size() / 4 * 3);
}

// Relative RMSE of a against b over the colour channels.
double RelativeRmse(const Frame& a, const Frame& b) {
  double err = 0.0, ref = 0.0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    if (i % 4 == 3) continue;
    err += (a.rgba[i] - b.rgba[i]) * (a.rgba[i] - b.rgba[i]);
    ref += b.rgba[i] * b.rgba[i];
  }
  return std::sqrt(err / ref);
}

// Diffuse spheres (no specular) alone under a uniform white world.
Scene FurnaceScene(float albedo, bool pair) {
  Scene scene;
  Material m;
  m.kd = {albedo, albedo, albedo};
  m.ks = {0.0f, 0.0f, 0.0f};
  const uint32_t mat = scene.AddMaterial(m);
  MeshData sphere = Icosphere(3, 1.0f);
  for (auto& t : sphere.triangles) t.material = mat;
  const uint32_t first = AddToScene(scene, sphere, pair ? Mat4::Translate({-1.02f, 0.0f, 0.0f}) : Mat4::Identity());
  if (pair) scene.AddInstance(scene.Instances()[first].mesh, Mat4::Translate({1.02f, 0.0f, 0.0f}));
  scene.SetWorldColor({1.0f, 1.0f, 1.0f});
  return scene;
}

// One convex sphere: every ray that leaves it escapes, so each pixel on the
// sphere is exactly its albedo and the background exactly 1.
TEST(PathIntegrator, WhiteFurnaceOfOneSphereIsExact) {
  RG_REQUIRE_RENDERER(renderer);
  for (float albedo : {1.0f, 0.5f}) {
    const Scene scene = FurnaceScene(albedo, false);
    SnapshotBuilder builder;
    const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
    const Camera camera{{0.0f, 0.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, 45.0f};
    const Frame f = renderer->Render(snap, camera, PathSettings(24, 4));
    ASSERT_TRUE(f.complete);
    size_t onSphere = 0;
    for (size_t i = 0; i < f.rgba.size(); i += 4) {
      const float v = f.rgba[i];
      // A pixel is sphere, background, or a silhouette mix of the two.
      EXPECT_GE(v, albedo - 1e-4f) << i / 4;
      EXPECT_LE(v, 1.0f + 1e-4f) << i / 4;
      if (std::fabs(v - albedo) < 1e-4f) ++onSphere;
    }
    EXPECT_GT(onSphere, 24u * 24u / 4) << "the sphere fills much of the frame, at exactly its albedo";
  }
}

// Two nearly touching spheres: light bounces between them. Of albedo 1 they
// return the environment everywhere (energy is neither made nor lost but by
// the bounce limit); of albedo 0.5 each shadows the other, so the pixels near
// the gap fall below 0.5, which an ambient term without occlusion never shows.
TEST(PathIntegrator, WhiteFurnaceOfTwoSpheres) {
  RG_REQUIRE_RENDERER(renderer);
  const Camera camera{{0.0f, 0.0f, 4.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, 50.0f};
  SnapshotBuilder builder;
  RenderSettings s = PathSettings(32, 256);
  s.maxDepth = 8;
  const Scene white = FurnaceScene(1.0f, true);
  const Frame w = renderer->Render(builder.Build(white, BvhMode::Sah), camera, s);
  double sum = 0.0, worst = 0.0;
  for (size_t i = 0; i < w.rgba.size(); i += 4) {
    sum += w.rgba[i];
    worst = std::max(worst, std::fabs(w.rgba[i] - 1.0));
  }
  EXPECT_NEAR(sum / static_cast<double>(w.rgba.size() / 4), 1.0, 0.005) << "mean over the frame";
  EXPECT_LT(worst, 0.06) << "every pixel within the noise of 1";
  const Scene grey = FurnaceScene(0.5f, true);
  const Frame g = renderer->Render(builder.Build(grey, BvhMode::Sah), camera, s);
  size_t shadowed = 0;
  for (size_t i = 0; i < g.rgba.size(); i += 4) {
    EXPECT_LE(g.rgba[i], 1.0f + 1e-4f);
    if (g.rgba[i] < 0.45f) ++shadowed;
  }
  EXPECT_GT(shadowed, 10u) << "the spheres shadow each other near the gap";
}

// Cornell box scenes and grazing views: every pixel finite.
TEST(PathIntegrator, NoPixelIsNanOrInfinite) {
  RG_REQUIRE_RENDERER(renderer);
  for (const char* relative : {"cornell_box/cornell_box.obj", "teapot/teapot.obj", "fish_blub/fish.obj"}) {
    Scene scene;
    LoadObj(BundledScene(relative), scene);
    const Bounds b = scene.WorldBounds();
    scene.SetWorldColor({0.3f, 0.3f, 0.35f});
    scene.AddLight(DefaultLight(FrameBounds(b, 45.0f, 1.0f), b));
    SnapshotBuilder builder;
    const SceneSnapshot snap = builder.Build(scene, BvhMode::Wide);
    // The framing view and one grazing along the bounds' floor.
    const Camera framing = FrameBounds(b, 45.0f, 1.0f);
    const Vec3 c = b.Centre();
    const Camera grazing{{b.lo.x - b.Extent().x, b.lo.y + 1e-3f * b.Extent().y, c.z},
                         {b.hi.x, b.lo.y + 1e-3f * b.Extent().y, c.z},
                         {0.0f, 1.0f, 0.0f},
                         40.0f};
    for (const Camera& camera : {framing, grazing}) {
      const Frame f = renderer->Render(snap, camera, PathSettings(24, 8));
      for (float v : f.rgba) ASSERT_TRUE(std::isfinite(v)) << relative;
    }
  }
}

// The Cornell box under a point light below its ceiling, and the README's view into it.
SceneSnapshot LitCornellBox() {
  Scene scene;
  LoadObj(BundledScene("cornell_box/cornell_box.obj"), scene);
  Light light;
  light.position = {278.0f, 500.0f, 280.0f};
  light.intensity = AutoPointIntensity(light.position, scene.WorldBounds());
  scene.AddLight(light);
  SnapshotBuilder builder;
  return builder.Build(scene, BvhMode::Sah);
}

Camera CornellView() { return Camera{{278.0f, 273.0f, -800.0f}, {278.0f, 273.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, 39.0f}; }

// The device against the CPU run of the same headers: the same estimator, so
// the same mean within noise (transcendental functions may round differently,
// which changes individual paths).
TEST(PathIntegrator, DeviceAgreesWithTheCpuRun) {
  RG_REQUIRE_RENDERER(renderer);
  const SceneSnapshot snap = LitCornellBox();
  const Camera camera = CornellView();
  const RenderSettings s = PathSettings(32, 16);
  const Frame device = renderer->Render(snap, camera, s);
  const Frame cpu = CpuRender(snap, camera, s);
  const double md = Mean(device), mc = Mean(cpu);
  EXPECT_NEAR(md / mc, 1.0, 0.02) << md << " against " << mc;
  EXPECT_LT(RelativeRmse(device, cpu), 0.35) << "the same estimator, noise apart";
}

// Against the integrator's own converged image, the error falls about as
// 1 / sqrt(N) or faster (low-discrepancy samples), and the mean does not move
// with the sample count (no bias from the count).
TEST(PathIntegrator, ErrorFallsWithTheSampleCount) {
  RG_REQUIRE_RENDERER(renderer);
  const SceneSnapshot snap = LitCornellBox();
  const Camera camera = CornellView();
  const Frame converged = renderer->Render(snap, camera, PathSettings(24, 1024));
  std::vector<double> logN, logE;
  for (uint32_t n : {4u, 16u, 64u}) {
    const Frame f = renderer->Render(snap, camera, PathSettings(24, n));
    const double e = RelativeRmse(f, converged);
    logN.push_back(std::log(static_cast<double>(n)));
    logE.push_back(std::log(e));
    EXPECT_NEAR(Mean(f) / Mean(converged), 1.0, 0.03) << n << " spp";
  }
  const double slope = (logE.back() - logE.front()) / (logN.back() - logN.front());
  EXPECT_LT(slope, -0.4) << "relative RMSE " << std::exp(logE.front()) << " at 4 spp, " << std::exp(logE.back())
                         << " at 64 spp";
}

}  // namespace
}  // namespace rg::test
