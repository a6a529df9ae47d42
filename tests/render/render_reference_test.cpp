// SPDX-License-Identifier: LGPL-3.0-or-later
// Images of the bundled scenes against reviewed references (tests/render/references).
//
// Thresholds, in sRGB-encoded units (1/255 = one 8-bit step):
//  - RMSE over all colour channels <= 0.01 (2.6 steps): a changed light, material or
//    camera moves it by far more, while PoCL builds and CPUs that round pow/exp
//    differently in the specular term move it by well under one step;
//  - at most 0.5% of pixels may differ by more than 0.1 (25 steps): a pixel whose
//    centre lies exactly on a silhouette or shadow edge can flip between two
//    surfaces under a last-bit change of a ray direction, and nothing else may.
// References are regenerated with RG_UPDATE_REFERENCES=1 and reviewed by eye.
#include <rendergirl/defaults.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/snapshot.h>

#include "support/image_compare.h"
#include "support/shared_renderer.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <optional>

namespace rg {
namespace {

constexpr double kMaxRmse = 0.01;
constexpr double kPixelTolerance = 0.1;
constexpr double kMaxFractionOver = 0.005;

struct Case {
  std::string name;
  std::string obj;
  std::optional<Camera> camera;
  std::vector<Light> lights;  // empty: rg::DefaultLight
  uint32_t width = 160, height = 120, spp = 4, maxDepth = 4;
};

// Test names and failure messages show the case's name, not its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

Frame RenderCase(Renderer& renderer, Scene& scene, const Case& c, BvhMode mode = BvhMode::Sah) {
  const Bounds bounds = scene.WorldBounds();
  Camera camera = c.camera ? *c.camera : FrameBounds(bounds, 45.0f, static_cast<float>(c.width) / c.height);
  for (Light l : c.lights) {
    if (l.type != Light::Type::Sun) l.intensity = AutoPointIntensity(l.position, bounds);
    scene.AddLight(l);
  }
  if (scene.Lights().empty()) scene.AddLight(DefaultLight(camera, bounds));
  SnapshotBuilder builder;
  SceneSnapshot snapshot = builder.Build(scene, mode);
  RenderSettings settings;
  settings.width = c.width;
  settings.height = c.height;
  settings.spp = c.spp;
  settings.maxDepth = c.maxDepth;
  settings.bvh = mode;
  return renderer.Render(snapshot, camera, settings);
}

void ExpectMatchesReference(const Frame& frame, const std::string& name) {
  bool updated = false;
  test::ImageDiff diff = test::CompareWithReference(frame, name, kPixelTolerance, &updated);
  if (updated) GTEST_SKIP() << "reference " << name << ".png rewritten";
  ::testing::Test::RecordProperty("rmse", std::to_string(diff.rmse));
  std::cout << name << ": rmse " << diff.rmse << ", max " << diff.maxAbs << ", over " << diff.fractionOver << "\n";
  ASSERT_FALSE(diff.sizeMismatch) << name;
  EXPECT_LE(diff.rmse, kMaxRmse) << name;
  EXPECT_LE(diff.fractionOver, kMaxFractionOver) << name;
}

Light PointAt(Vec3 p) {
  Light l;
  l.position = p;
  return l;
}

class BundledScene : public ::testing::TestWithParam<Case> {};

TEST_P(BundledScene, MatchesReviewedReference) {
  RG_REQUIRE_RENDERER(renderer);
  const Case& c = GetParam();
  Scene scene;
  LoadObj(test::BundledScene(c.obj), scene);
  ExpectMatchesReference(RenderCase(*renderer, scene, c), c.name);
}

Camera MakeCamera(Vec3 pos, Vec3 target, float fov) {
  Camera c;
  c.position = pos;
  c.target = target;
  c.fovYDeg = fov;
  return c;
}

Light Sun(Vec3 dir, float intensity) {
  Light l;
  l.type = Light::Type::Sun;
  l.direction = dir;
  l.intensity = intensity;
  return l;
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, BundledScene,
    ::testing::Values(
        Case{"cornell_box", "cornell_box/cornell_box.obj",
             MakeCamera({278.0f, 273.0f, -800.0f}, {278.0f, 273.0f, 0.0f}, 39.0f), {PointAt({278.0f, 500.0f, 280.0f})},
             160, 160},
        Case{"teapot", "teapot/teapot.obj", std::nullopt, {}},
        Case{"fish", "fish_blub/fish.obj", std::nullopt, {}},
        Case{"armadillo", "armadillo/armadillo.obj", std::nullopt, {}},
        Case{"bunny", "stanford_bunny/stanford-bunny.obj", std::nullopt, {}},
        Case{"hyperion", "hyperion/hyperion.obj", MakeCamera({-15.0f, 15.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 60.0f),
             {Sun({0.4f, -1.0f, -0.6f}, 3.0f)}, 200, 150, 2}),
    [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

// Mirror, glass and diffuse spheres on a floor: reflection, Fresnel refraction
// and shadows through the recursion, on a scene built through the API.
TEST(RenderReference, WhittedSpheres) {
  RG_REQUIRE_RENDERER(renderer);
  Scene scene;
  Material floor;
  floor.name = "floor";
  floor.kd = {0.7f, 0.7f, 0.65f};
  Material mirror;
  mirror.name = "mirror";
  mirror.kd = {0.05f, 0.05f, 0.05f};
  mirror.ks = {0.9f, 0.9f, 0.9f};
  mirror.ns = 200.0f;
  mirror.illum = 3;
  Material glass;
  glass.name = "glass";
  glass.kd = {0.0f, 0.0f, 0.0f};
  glass.ks = {1.0f, 1.0f, 1.0f};
  glass.ns = 300.0f;
  glass.ni = 1.5f;
  glass.d = 0.0f;
  glass.illum = 7;
  Material red;
  red.name = "red";
  red.kd = {0.8f, 0.15f, 0.1f};
  red.ks = {0.3f, 0.3f, 0.3f};
  red.ns = 60.0f;
  const uint32_t mFloor = scene.AddMaterial(floor), mMirror = scene.AddMaterial(mirror),
                 mGlass = scene.AddMaterial(glass), mRed = scene.AddMaterial(red);
  auto withMaterial = [](test::MeshData mesh, uint32_t material) {
    for (Triangle& t : mesh.triangles) t.material = material;
    return mesh;
  };
  test::MeshData ground = withMaterial(test::Grid(8, 1.0f, {-4.0f, -4.0f, 0.0f}), mFloor);
  // Grid lies in z; turn it into the y = 0 floor.
  Mat4 toFloor;
  toFloor(1, 1) = 0.0f;
  toFloor(1, 2) = 1.0f;
  toFloor(2, 1) = -1.0f;
  toFloor(2, 2) = 0.0f;
  test::AddToScene(scene, ground, toFloor, "floor");
  // Spheres with vertex normals, so the recursion sees smooth surfaces.
  auto addSphere = [&](int subdivisions, float radius, Vec3 centre, uint32_t material, const char* name) {
    test::MeshData mesh = test::Icosphere(subdivisions, radius, centre);
    std::vector<Vec3> normals;
    for (Vec3 v : mesh.vertices) normals.push_back(Normalize(v - centre));
    const uint32_t firstVertex = scene.AddVertices(mesh.vertices);
    const uint32_t firstNormal = scene.AddNormals(normals);
    for (Triangle& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k) {
        t.n[k] = static_cast<int32_t>(firstNormal + t.v[k]);
        t.v[k] += firstVertex;
      }
      t.material = material;
    }
    scene.AddInstance(scene.AddMesh(name, mesh.triangles), Mat4::Identity(), name);
  };
  addSphere(3, 1.0f, {-1.3f, 1.0f, 0.0f}, mMirror, "mirror");
  addSphere(3, 0.8f, {1.2f, 0.8f, 0.8f}, mGlass, "glass");
  addSphere(2, 0.5f, {0.6f, 0.5f, -1.5f}, mRed, "red");
  scene.SetWorldColor({0.25f, 0.3f, 0.4f});
  Case c{"whitted_spheres", "", MakeCamera({0.0f, 2.5f, 6.0f}, {0.0f, 0.7f, 0.0f}, 40.0f),
         {PointAt({3.0f, 6.0f, 4.0f})}, 200, 150, 4, 6};
  ExpectMatchesReference(RenderCase(*renderer, scene, c), c.name);
}

// Every mode traces the same hits, so it renders the same image.
TEST(RenderReference, EveryModeRendersTheSameImage) {
  RG_REQUIRE_RENDERER(renderer);
  for (const char* obj : {"teapot/teapot.obj", "cornell_box/cornell_box.obj"}) {
    Case c{"same", obj, MakeCamera({278.0f, 273.0f, -800.0f}, {278.0f, 273.0f, 0.0f}, 39.0f), {}, 96, 72};
    if (std::string(obj) == "teapot/teapot.obj") c.camera.reset();
    Scene a;
    LoadObj(test::BundledScene(c.obj), a);
    const Frame sah = RenderCase(*renderer, a, c, BvhMode::Sah);
    for (BvhMode mode : {BvhMode::Paper, BvhMode::Ordered, BvhMode::Wide}) {
      Scene b;
      LoadObj(test::BundledScene(c.obj), b);
      const Frame other = RenderCase(*renderer, b, c, mode);
      test::ImageDiff diff = test::CompareImages(sah, other, 1.0 / 255.0);
      EXPECT_EQ(diff.maxAbs, 0.0) << obj << ", " << BvhModeName(mode) << ": rmse " << diff.rmse
                                  << ", pixels over one step " << diff.fractionOver;
    }
  }
}

}  // namespace
}  // namespace rg
