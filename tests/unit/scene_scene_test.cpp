// SPDX-License-Identifier: LGPL-3.0-or-later
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/scene.h>

#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include "support/io_test_util.h"

namespace rg {
namespace {

using test::ErrorMessage;

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

/// A unit right triangle in the XY plane as mesh 0 of a fresh scene.
Scene OneTriangleScene() {
  Scene scene;
  const std::vector<Vec3> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  scene.AddVertices(v);
  const Triangle t{{0, 1, 2}, {-1, -1, -1}, 0};
  scene.AddMesh("tri", std::span(&t, 1));
  return scene;
}

Mat4 RotationZ(float degrees) {
  const float r = degrees * 3.14159265358979f / 180.0f;
  Mat4 m;
  m(0, 0) = std::cos(r);
  m(0, 1) = -std::sin(r);
  m(1, 0) = std::sin(r);
  m(1, 1) = std::cos(r);
  return m;
}

void ExpectNear(Vec3 a, Vec3 b, float eps) {
  EXPECT_NEAR(a.x, b.x, eps);
  EXPECT_NEAR(a.y, b.y, eps);
  EXPECT_NEAR(a.z, b.z, eps);
}

TEST(Scene, StartsWithDefaultMaterial) {
  Scene scene;
  ASSERT_EQ(scene.Materials().size(), 1u);
  EXPECT_EQ(scene.Materials()[0].name, "default");
  EXPECT_TRUE(scene.Vertices().empty());
  EXPECT_TRUE(scene.Meshes().empty());
  EXPECT_FALSE(scene.HasCamera());
}

TEST(Scene, AddReturnsFirstIndices) {
  Scene scene;
  const std::vector<Vec3> a = {{0, 0, 0}, {1, 0, 0}};
  const std::vector<Vec3> b = {{2, 0, 0}};
  EXPECT_EQ(scene.AddVertices(a), 0u);
  EXPECT_EQ(scene.AddVertices(b), 2u);
  EXPECT_EQ(scene.AddNormals(b), 0u);
  EXPECT_EQ(scene.AddNormals(a), 1u);
  Material red;
  red.name = "red";
  EXPECT_EQ(scene.AddMaterial(red), 1u);
  EXPECT_EQ(scene.Vertices().size(), 3u);
  EXPECT_EQ(scene.Normals().size(), 3u);
}

TEST(Scene, AddMeshAppendsToGlobalTriangleBuffer) {
  Scene scene = OneTriangleScene();
  const Triangle t[2] = {{{2, 1, 0}, {-1, -1, -1}, 0}, {{0, 2, 1}, {-1, -1, -1}, 0}};
  EXPECT_EQ(scene.AddMesh("two", t), 1u);
  ASSERT_EQ(scene.Meshes().size(), 2u);
  EXPECT_EQ(scene.Meshes()[1].name, "two");
  EXPECT_EQ(scene.Meshes()[1].firstTriangle, 1u);
  EXPECT_EQ(scene.Meshes()[1].triangleCount, 2u);
  EXPECT_EQ(scene.Triangles().size(), 3u);
  EXPECT_EQ(scene.Triangles()[2].v[0], 0u);
}

TEST(Scene, AddMeshRejectsOutOfRangeVertex) {
  Scene scene = OneTriangleScene();
  const Triangle t[2] = {{{0, 1, 2}, {-1, -1, -1}, 0}, {{0, 7, 2}, {-1, -1, -1}, 0}};
  const std::string message = ErrorMessage([&] { scene.AddMesh("bad", t); });
  EXPECT_NE(message.find("'bad'"), std::string::npos) << message;
  EXPECT_NE(message.find("triangle 1"), std::string::npos) << message;
  EXPECT_NE(message.find("7"), std::string::npos) << message;
  EXPECT_EQ(scene.Meshes().size(), 1u) << "a rejected mesh must leave the scene unchanged";
  EXPECT_EQ(scene.Triangles().size(), 1u);
}

TEST(Scene, AddMeshRejectsOutOfRangeNormal) {
  Scene scene = OneTriangleScene();
  const Triangle t{{0, 1, 2}, {0, -1, -1}, 0};
  const std::string message = ErrorMessage([&] { scene.AddMesh("n", std::span(&t, 1)); });
  EXPECT_NE(message.find("normal index 0"), std::string::npos) << message;
  const Triangle u{{0, 1, 2}, {-1, -2, -1}, 0};
  EXPECT_NE(ErrorMessage([&] { scene.AddMesh("n", std::span(&u, 1)); }).find("-2"), std::string::npos);
}

TEST(Scene, AddMeshRejectsUnknownMaterial) {
  Scene scene = OneTriangleScene();
  const Triangle t{{0, 1, 2}, {-1, -1, -1}, 3};
  const std::string message = ErrorMessage([&] { scene.AddMesh("m", std::span(&t, 1)); });
  EXPECT_NE(message.find("material index 3"), std::string::npos) << message;
}

TEST(Scene, AddInstanceRejectsUnknownMesh) {
  Scene scene = OneTriangleScene();
  const std::string message = ErrorMessage([&] { scene.AddInstance(4, Mat4::Identity(), "ghost"); });
  EXPECT_NE(message.find("mesh 4"), std::string::npos) << message;
  EXPECT_NE(message.find("ghost"), std::string::npos) << message;
}

TEST(Scene, AddInstanceRejectsSingularTransform) {
  Scene scene = OneTriangleScene();
  const std::string message = ErrorMessage([&] { scene.AddInstance(0, Mat4::Scale({1, 0, 1}), "flat"); });
  EXPECT_NE(message.find("singular"), std::string::npos) << message;
  Mat4 parallelRows = Mat4::Identity();
  parallelRows(1, 0) = 1.0f;
  parallelRows(1, 1) = 0.0f;  // row 1 == row 0
  EXPECT_THROW(scene.AddInstance(0, parallelRows), Error);
  EXPECT_TRUE(scene.Instances().empty());
}

TEST(Scene, AddInstanceRejectsNonFiniteTransform) {
  Scene scene = OneTriangleScene();
  EXPECT_THROW(scene.AddInstance(0, Mat4::Translate({kNan, 0, 0})), Error);
  EXPECT_THROW(scene.AddInstance(0, Mat4::Scale({kInf, 1, 1})), Error);
  Mat4 projective;
  projective(3, 2) = 1.0f;
  EXPECT_THROW(scene.AddInstance(0, projective), Error);
}

TEST(Scene, AddInstanceAcceptsTinyUniformScale) {
  Scene scene = OneTriangleScene();
  EXPECT_EQ(scene.AddInstance(0, Mat4::Scale({1e-4f, 1e-4f, 1e-4f}), "tiny"), 0u);
  EXPECT_EQ(scene.AddInstance(0, Mat4::Translate({5, 0, 0})), 1u);
  EXPECT_EQ(scene.Instances()[0].name, "tiny");
}

TEST(Scene, UidIsUniqueAndRenewedOnClear) {
  Scene a, b;
  EXPECT_NE(a.Uid(), b.Uid());
  const uint64_t before = a.Uid();
  a.Clear();
  EXPECT_NE(a.Uid(), before);
  EXPECT_NE(a.Uid(), b.Uid());
}

TEST(Scene, ClearRemovesEverythingButTheDefaultMaterial) {
  Scene scene = OneTriangleScene();
  Material m;
  m.name = "extra";
  scene.AddMaterial(m);
  scene.AddInstance(0, Mat4::Identity());
  scene.AddLight(Light{});
  scene.SetCamera(Camera{});
  scene.Clear();
  EXPECT_TRUE(scene.Vertices().empty());
  EXPECT_TRUE(scene.Triangles().empty());
  EXPECT_TRUE(scene.Meshes().empty());
  EXPECT_TRUE(scene.Instances().empty());
  EXPECT_TRUE(scene.Lights().empty());
  EXPECT_FALSE(scene.HasCamera());
  ASSERT_EQ(scene.Materials().size(), 1u);
  EXPECT_EQ(scene.Materials()[0].name, "default");
}

TEST(Scene, SetVerticesBumpsOnlyMeshesThatUseThem) {
  Scene scene;
  const std::vector<Vec3> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 0, 0}, {6, 0, 0}, {5, 1, 0}};
  scene.AddVertices(v);
  const Triangle a{{0, 1, 2}, {-1, -1, -1}, 0};
  const Triangle b{{3, 4, 5}, {-1, -1, -1}, 0};
  scene.AddMesh("a", std::span(&a, 1));
  scene.AddMesh("b", std::span(&b, 1));
  const uint64_t va = scene.Meshes()[0].version, vb = scene.Meshes()[1].version;
  const Vec3 moved{7, 0, 0};
  scene.SetVertices(4, std::span(&moved, 1));
  EXPECT_EQ(scene.Vertices()[4], moved);
  EXPECT_EQ(scene.Meshes()[0].version, va);
  EXPECT_NE(scene.Meshes()[1].version, vb);
  EXPECT_THROW(scene.SetVertices(6, std::span(&moved, 1)), Error);
}

TEST(Scene, SetMeshTrianglesKeepsCountAndBumpsVersion) {
  Scene scene = OneTriangleScene();
  const uint64_t version = scene.Meshes()[0].version;
  const Triangle flipped{{0, 2, 1}, {-1, -1, -1}, 0};
  scene.SetMeshTriangles(0, std::span(&flipped, 1));
  EXPECT_EQ(scene.Triangles()[0].v[1], 2u);
  EXPECT_NE(scene.Meshes()[0].version, version);
  const Triangle two[2] = {flipped, flipped};
  EXPECT_THROW(scene.SetMeshTriangles(0, two), Error);
  const Triangle bad{{0, 2, 9}, {-1, -1, -1}, 0};
  EXPECT_THROW(scene.SetMeshTriangles(0, std::span(&bad, 1)), Error);
  EXPECT_THROW(scene.SetMeshTriangles(1, std::span(&flipped, 1)), Error);
}

TEST(Scene, CopiesThatDivergeGetDistinctVersions) {
  Scene a = OneTriangleScene();
  Scene b = a;
  const Triangle t{{0, 2, 1}, {-1, -1, -1}, 0};
  a.SetMeshTriangles(0, std::span(&t, 1));
  b.SetMeshTriangles(0, std::span(&t, 1));
  EXPECT_NE(a.Meshes()[0].version, b.Meshes()[0].version);
}

TEST(Scene, MeshBoundsSkipNonFiniteVertices) {
  Scene scene;
  const std::vector<Vec3> v = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {kNan, 0, 0}, {0, kInf, 0}, {1, 1, -1}};
  scene.AddVertices(v);
  const Triangle t[2] = {{{0, 1, 2}, {-1, -1, -1}, 0}, {{3, 4, 5}, {-1, -1, -1}, 0}};
  scene.AddMesh("m", t);
  const Bounds b = scene.MeshBounds(0);
  ASSERT_TRUE(b.Valid());
  EXPECT_EQ(b.lo, (Vec3{0, 0, -1}));
  EXPECT_EQ(b.hi, (Vec3{2, 3, 0}));
  EXPECT_THROW(scene.MeshBounds(1), Error);
}

TEST(Scene, MeshBoundsOnlyCoverTheMeshsOwnVertices) {
  Scene scene = OneTriangleScene();
  const std::vector<Vec3> far = {{100, 100, 100}};
  scene.AddVertices(far);
  const Bounds b = scene.MeshBounds(0);
  EXPECT_EQ(b.hi, (Vec3{1, 1, 0}));
}

TEST(Scene, WorldBoundsTransformTheBoxCorners) {
  Scene scene;
  const std::vector<Vec3> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1}};
  scene.AddVertices(v);
  const Triangle t[2] = {{{0, 1, 2}, {-1, -1, -1}, 0}, {{1, 3, 2}, {-1, -1, -1}, 0}};
  scene.AddMesh("box", t);
  EXPECT_FALSE(scene.WorldBounds().Valid()) << "no instance, nothing in the world";
  const float h = std::sqrt(0.5f);
  scene.AddInstance(0, Mat4::Translate({10, 0, 0}) * RotationZ(45.0f));
  // The rotated unit box spans x in [-h, h] and y in [0, 2h].
  const Bounds rotated = scene.WorldBounds();
  ExpectNear(rotated.lo, {10.0f - h, 0.0f, 0.0f}, 1e-5f);
  ExpectNear(rotated.hi, {10.0f + h, 2.0f * h, 1.0f}, 1e-5f);
  scene.AddInstance(0, Mat4::Identity());
  const Bounds both = scene.WorldBounds();
  ExpectNear(both.lo, {0.0f, 0.0f, 0.0f}, 1e-5f);
  ExpectNear(both.hi, {10.0f + h, 2.0f * h, 1.0f}, 1e-5f);
}

TEST(Scene, WorldBoundsIgnoreMeshesWithoutFiniteVertices) {
  Scene scene;
  const std::vector<Vec3> v = {{kNan, 0, 0}, {kNan, 1, 0}, {kNan, 0, 1}};
  scene.AddVertices(v);
  const Triangle t{{0, 1, 2}, {-1, -1, -1}, 0};
  scene.AddMesh("nan", std::span(&t, 1));
  scene.AddInstance(0, Mat4::Translate({1, 2, 3}));
  EXPECT_FALSE(scene.WorldBounds().Valid());
}

TEST(Scene, StatsCountInstancedTriangles) {
  Scene scene = OneTriangleScene();
  scene.AddInstance(0, Mat4::Identity());
  scene.AddInstance(0, Mat4::Translate({2, 0, 0}));
  scene.AddLight(Light{});
  const SceneStats s = scene.Stats();
  EXPECT_EQ(s.vertices, 3u);
  EXPECT_EQ(s.triangles, 1u);
  EXPECT_EQ(s.meshes, 1u);
  EXPECT_EQ(s.instances, 2u);
  EXPECT_EQ(s.materials, 1u);
  EXPECT_EQ(s.lights, 1u);
  EXPECT_EQ(s.instancedTriangles, 2u);
}

TEST(Mat4, InverseAffineRoundTrips) {
  const Mat4 m = Mat4::Translate({3, -2, 7}) * RotationZ(30.0f) * Mat4::Scale({2, 0.5f, 4});
  Mat4 inv;
  ASSERT_TRUE(m.InverseAffine(inv));
  const Mat4 product = m * inv;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(product(r, c), r == c ? 1.0f : 0.0f, 1e-5f) << r << "," << c;
  const Vec3 p{1, 2, 3};
  ExpectNear(inv.TransformPoint(m.TransformPoint(p)), p, 1e-5f);
}

TEST(Mat4, InverseAffineOfSingularLeavesOutputUntouched) {
  Mat4 out = Mat4::Translate({9, 9, 9});
  EXPECT_FALSE(Mat4::Scale({1, 1, 0}).InverseAffine(out));
  EXPECT_EQ(out.m, Mat4::Translate({9, 9, 9}).m);
  Mat4 nan = Mat4::Identity();
  nan(0, 0) = kNan;
  EXPECT_FALSE(nan.InverseAffine(out));
}

}  // namespace
}  // namespace rg
