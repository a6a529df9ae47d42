// SPDX-License-Identifier: LGPL-3.0-or-later
// Bundled scenes moved 1e3 to 1e6 from the origin and scaled: hits still agree
// with Embree; a lit plane far away shows no shadow acne; degenerate, needle
// and duplicate triangles neither crash, hit, nor produce NaN.
#include <gtest/gtest.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "naive_tracer.h"
#include "robust_util.h"
#include "shared/rg_intersect.h"
#include "support/cpu_reference.h"
#include "support/embree_reference.h"
#include "support/kernel_values.h"
#include "support/shared_renderer.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

// The loaded scene with every vertex mapped by p * scale + offset (in the
// vertex data: Embree and ours then see the very same floats).
Scene Transformed(const std::string& path, float scale, Vec3 offset) {
  Scene loaded;
  LoadObj(path, loaded);
  std::vector<Vec3> v = loaded.Vertices();
  for (Vec3& p : v) p = p * scale + offset;
  loaded.SetVertices(0, v);
  return loaded;
}

struct ScaleCase {
  const char* scene;
  float scale;
  float offset;
};

TEST(RobustScale, MovedAndScaledScenesAgreeWithEmbree) {
  const ScaleCase cases[] = {{"stanford_bunny/stanford-bunny.obj", 1.0f, 1e3f},
                             {"stanford_bunny/stanford-bunny.obj", 100.0f, 1e4f},
                             {"stanford_bunny/stanford-bunny.obj", 1000.0f, 1e5f},
                             {"teapot/teapot.obj", 10.0f, 1e5f},
                             {"teapot/teapot.obj", 1000.0f, 1e6f},
                             {"cornell_box/cornell_box.obj", 1e-3f, 1e3f},
                             {"cornell_box/cornell_box.obj", 10.0f, 1e6f}};
  for (const ScaleCase& k : cases) {
    const Vec3 offset{k.offset, -0.5f * k.offset, 0.25f * k.offset};
    const Scene scene = Transformed(BundledScene(k.scene), k.scale, offset);
    const Bounds b = scene.WorldBounds();
    const Camera camera = FrameBounds(b, 45.0f, 1.0f);
    const std::vector<RgRay> rays = PixelCentreRays(camera, 96, 96);
    const EmbreeReference embree(scene);
    const HitComparison c = CompareHits(OurHits(scene, rays), embree.Intersect(rays));
    const std::string name = std::string(k.scene) + " x" + std::to_string(k.scale) + " at " + Str(F3(offset));
    std::cout << "[ counted  ] " << name << ": " << c.Summary() << "\n";
    EXPECT_GT(c.bothHit, rays.size() / 20) << name;
    // Budgets of docs/TESTING.md for open scenes: 100 per million rays.
    EXPECT_LE(c.PerMillion(c.falseMisses), 100.0) << name;
    EXPECT_LE(c.PerMillion(c.falseHits), 100.0) << name;
    EXPECT_LE(c.PerMillion(c.idDisagreements), 100.0) << name;
  }
}

// A tilted plane lit by a low sun, far from the origin: every pixel on the
// plane is lit alike (the sun has no falloff, the plane is flat), so one
// darker pixel is acne. The naive count: shadow rays from the same hit
// points, started at the point with tmin = epsilon, that hit the plane.
TEST(RobustScale, NoShadowAcneOnALitPlaneFarFromTheOrigin) {
  for (const float far : {0.0f, 1e3f, 1e5f, 1e6f}) {
    const Vec3 offset{far, 0.5f * far, -far};
    const float size = std::max(1.0f, far * 1e-3f);
    Scene scene;
    MeshData plane = Grid(8, size / 8.0f, {0, 0, 0}, [&](int i, int) { return 0.2f * size * i / 8.0f; });
    for (Vec3& v : plane.vertices) v = v + offset;
    AddToScene(scene, plane);
    Light sun;
    sun.type = Light::Type::Sun;
    sun.direction = Normalize(Vec3{0.2f, 1.0f, -0.12f});  // about 7 degrees above the plane
    scene.AddLight(sun);
    scene.SetWorldColor({0, 0, 0});
    SnapshotBuilder builder;
    const SceneSnapshot snapshot = builder.Build(scene, BvhMode::Sah);
    Camera camera;
    camera.position = offset + Vec3{0.5f * size, 0.5f * size, 1.5f * size};
    camera.target = offset + Vec3{0.5f * size, 0.5f * size, 0.0f};
    camera.fovYDeg = 30.0f;
    RenderSettings settings;
    settings.width = 48;
    settings.height = 48;
    settings.aovs = kAovObject | kAovDepth;
    const Frame frame = CpuRender(snapshot, camera, settings);
    if (Renderer* renderer = SharedRenderer()) {
      const Frame device = renderer->Render(snapshot, camera, settings);
      EXPECT_EQ(device.rgba, frame.rgba) << "device pixels equal the CPU run";
    }
    float lit = 0.0f;
    std::vector<float> values;
    for (size_t i = 0; i < frame.object.size(); ++i)
      if (frame.object[i] == 0) values.push_back(frame.rgba[i * 4]);
    ASSERT_GT(values.size(), frame.object.size() / 2);
    lit = *std::max_element(values.begin(), values.end());
    ASSERT_GT(lit, 0.01f) << "the sun lights the plane";
    uint64_t acne = 0;
    for (float v : values) acne += v < 0.999f * lit;

    const NaiveTracer naive(scene);
    const std::vector<RgRay> primary = PixelCentreRays(camera, settings.width, settings.height);
    uint64_t naiveAcne = 0, tried = 0;
    const Vec3 toSun = sun.direction * -1.0f;
    for (const RgRay& r : primary) {
      const NaiveHit h = naive.Closest({r.ox, r.oy, r.oz}, {r.dx, r.dy, r.dz}, 0.0f);
      if (h.triangle == UINT32_MAX) continue;
      ++tried;
      const Vec3 p = Vec3{r.ox, r.oy, r.oz} + Vec3{r.dx, r.dy, r.dz} * h.t;
      naiveAcne += naive.Closest(p, toSun).triangle != UINT32_MAX;
    }
    PrintCounts("acne pixels at " + std::to_string(far), values.size(), acne, naiveAcne);
    EXPECT_EQ(acne, 0u);
    if (far >= 1e5f) {
      EXPECT_GT(naiveAcne, 0u) << "of " << tried;
    }
  }
}

// Zero-area (collinear, repeated vertex), needle (width 1e-6 of the length)
// and duplicated triangles among ordinary ones, at unit scale and at the
// scale of a model in metres with millimetre detail (1e-3), where a fixed
// determinant epsilon drops real triangles.
class RobustDegenerate : public ::testing::TestWithParam<float> {};

TEST_P(RobustDegenerate, DegenerateNeedleAndDuplicateTriangles) {
  const float scale = GetParam();
  MeshData m;
  auto add = [&](Vec3 a, Vec3 b, Vec3 c) {
    const uint32_t i = static_cast<uint32_t>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a * scale, b * scale, c * scale});
    m.Add(i, i + 1, i + 2);
  };
  for (int k = 0; k < 16; ++k) {
    const float x = static_cast<float>(k);
    add({x, 0, 0}, {x + 1, 0, 0}, {x, 1, 0});                       // ordinary
    add({x, 0, 0}, {x, 0, 0}, {x + 0.5f, 0.5f, 0});                 // repeated vertex
    add({x, 0, 0}, {x + 0.5f, 0.5f, 0}, {x + 1, 1, 0});             // collinear
    add({x, 2, 0}, {x + 1, 2, 0}, {x + 0.5f, 2 + 1e-6f, 0});        // needle, 4 ulps wide
    add({x, 3, 0}, {x + 1, 3, 0}, {x, 4, 0});                       // duplicated ...
    add({x, 3, 0}, {x + 1, 3, 0}, {x, 4, 0});                       // ... exactly
    add({x, 0, 1e-3f}, {x, 0, 1e-3f}, {x, 0, 1e-3f});               // a point
  }
  Scene scene;
  AddToScene(scene, m);
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = builder.Build(scene, BvhMode::Sah);
  // Scaled, the collinear ones may round into slivers of real area; the
  // repeated-vertex and point triangles stay degenerate at any scale.
  if (scale == 1.0f) {
    EXPECT_EQ(snapshot.stats.skippedDegenerate, 48u) << "repeated-vertex, collinear and point triangles are left out";
  } else {
    EXPECT_GE(snapshot.stats.skippedDegenerate, 32u);
  }

  std::vector<RgRay> rays;
  for (int i = 0; i <= 160; ++i)
    for (int j = 0; j <= 50; ++j) {
      // Off the edges (which Embree and we may resolve differently on an open mesh).
      const Vec3 target{i / 10.0f + 0.013f, j / 10.0f + 0.007f, 0.0f};
      rays.push_back(RayTo((target + Vec3{0.1f, 0.2f, 1.0f}) * scale, target * scale));
      rays.push_back(RayTo((target + Vec3{0.0f, 0.0f, -1.0f}) * scale, target * scale));
    }
  for (int k = 0; k < 16; ++k)  // along the needles' long axis and across them
    for (float y : {2.0f + 2.5e-7f, 2.0f + 5e-7f}) rays.push_back(RayTo(Vec3{k + 0.5f, y, 0.5f} * scale, Vec3{k + 0.5f, y, 0.0f} * scale));
  const std::vector<RgHit> ours = OurHits(scene, rays);
  const NaiveTracer naive(scene);
  const EmbreeReference embree(scene);
  const HitComparison c = CompareHits(ours, embree.Intersect(rays));
  uint64_t bad = 0, naiveBad = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RgHit& h = ours[i];
    if (h.triangle != RG_INVALID_ID) {
      const uint32_t kind = h.triangle % 7;
      bad += kind == 1 || (kind == 2 && scale == 1.0f) || kind == 6;  // a degenerate triangle was hit
      bad += std::isnan(h.t) || std::isnan(h.u) || std::isnan(h.v) || h.u < 0 || h.v < 0 || h.u + h.v > 1.0001f;
    }
    const RgRay& r = rays[i];
    const NaiveHit n = naive.Closest({r.ox, r.oy, r.oz}, {r.dx, r.dy, r.dz}, 0.0f);
    naiveBad += (n.triangle != UINT32_MAX) != (h.triangle != RG_INVALID_ID);
  }
  PrintCounts("degenerate/needle/duplicate wrong answers at scale " + std::to_string(scale), rays.size(), bad,
              naiveBad);
  std::cout << "[ counted  ] against Embree: " << c.Summary() << "\n";
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(c.falseMisses, 0u);
  EXPECT_EQ(c.falseHits, 0u);
  if (scale < 1.0f) {
    EXPECT_GT(naiveBad, 0u) << "a fixed determinant epsilon drops small triangles";
  }
}

INSTANTIATE_TEST_SUITE_P(Scales, RobustDegenerate, ::testing::Values(1.0f, 1e-3f));

}  // namespace
}  // namespace rg::test
