// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>

#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "support/io_test_util.h"
#include "support/test_paths.h"

namespace rg {
namespace {

using test::ErrorMessage;
using test::WriteTextFile;

using Corners = std::array<uint32_t, 3>;

Corners CornersOf(const Triangle& t) {
  return {t.v[0], t.v[1], t.v[2]};
}

std::vector<Corners> MeshCorners(const Scene& scene, uint32_t mesh) {
  std::vector<Corners> out;
  const Mesh& m = scene.Meshes()[mesh];
  for (uint32_t i = 0; i < m.triangleCount; ++i) out.push_back(CornersOf(scene.Triangles()[m.firstTriangle + i]));
  return out;
}

/// Writes `obj` as `name` into a fresh directory, loads it and returns the
/// rg::Error message (the test fails if nothing is thrown).
std::string LoadError(const std::string& dirName, const std::string& name, const std::string& obj) {
  const std::string path = WriteTextFile(test::TempDir(dirName), name, obj);
  Scene scene;
  return ErrorMessage([&] { LoadObj(path, scene); });
}

/// Expects the message to have the "file:line: " form for this file and line,
/// and to mention `value`.
void ExpectLocated(const std::string& message, const std::string& fileName, int line, const std::string& value) {
  EXPECT_NE(message.find(fileName + ":" + std::to_string(line) + ":"), std::string::npos) << message;
  EXPECT_NE(message.find(value), std::string::npos) << message;
}

/// Collects log lines for the lifetime of the object.
class LogCapture {
 public:
  LogCapture() {
    SetLogSink([this](LogLevel level, std::string_view line) {
      std::lock_guard lock(m_mutex);
      if (level == LogLevel::Warning) m_warnings.emplace_back(line);
    });
  }
  ~LogCapture() { SetLogSink({}); }
  std::vector<std::string> Warnings() {
    std::lock_guard lock(m_mutex);
    return m_warnings;
  }

 private:
  std::mutex m_mutex;
  std::vector<std::string> m_warnings;
};

const char kSquare[] =
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 1 1 0\n"
    "v 0 1 0\n";

TEST(ObjLoader, CornellBoxLoads) {
  Scene scene;
  const ObjLoadReport report = LoadObj(test::BundledScene("cornell_box/cornell_box.obj"), scene);
  EXPECT_EQ(report.triangles, 36u);
  // Nine "o" statements, but front_wall's only face is commented out, so
  // tinyobjloader makes no shape of it.
  EXPECT_EQ(report.meshes, 8u);
  EXPECT_EQ(report.materials, 5u);
  EXPECT_EQ(report.nonFiniteVertices, 0u);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();

  EXPECT_EQ(scene.Vertices().size(), 76u);
  EXPECT_EQ(scene.Triangles().size(), 36u);
  ASSERT_EQ(scene.Meshes().size(), 8u);
  ASSERT_EQ(scene.Instances().size(), 8u);
  const char* names[] = {"floor",      "light",    "ceiling",     "back_wall",
                         "green_wall", "red_wall", "short_block", "tall_block"};
  const uint32_t counts[] = {6, 2, 2, 2, 2, 2, 10, 10};
  for (uint32_t i = 0; i < 8; ++i) {
    EXPECT_EQ(scene.Meshes()[i].name, names[i]);
    EXPECT_EQ(scene.Meshes()[i].triangleCount, counts[i]) << names[i];
    EXPECT_EQ(scene.Instances()[i].mesh, i);
    EXPECT_EQ(scene.Instances()[i].name, names[i]);
    EXPECT_TRUE(scene.Instances()[i].transform.IsIdentity());
  }

  ASSERT_EQ(scene.Materials().size(), 6u) << "default plus five from the MTL";
  EXPECT_EQ(scene.Materials()[0].name, "default");
  const char* materialNames[] = {"white", "red", "green", "blue", "light"};
  for (uint32_t i = 0; i < 5; ++i) EXPECT_EQ(scene.Materials()[i + 1].name, materialNames[i]);
  EXPECT_EQ(scene.Materials()[2].kd, (Vec3{1, 0, 0}));
  // Fields the MTL leaves out keep rg::Material's defaults, not tinyobjloader's zeros.
  EXPECT_EQ(scene.Materials()[1].illum, Material{}.illum);
  EXPECT_FLOAT_EQ(scene.Materials()[1].ns, Material{}.ns);
  EXPECT_FLOAT_EQ(scene.Materials()[1].ni, Material{}.ni);

  auto materialOf = [&](uint32_t mesh) { return scene.Triangles()[scene.Meshes()[mesh].firstTriangle].material; };
  EXPECT_EQ(materialOf(0), 1u);  // floor: white
  EXPECT_EQ(materialOf(1), 5u);  // light
  EXPECT_EQ(materialOf(4), 3u);  // green_wall
  EXPECT_EQ(materialOf(5), 2u);  // red_wall

  const Bounds b = scene.WorldBounds();
  EXPECT_EQ(b.lo, (Vec3{0, 0, 0}));
  EXPECT_FLOAT_EQ(b.hi.x, 556.0f);
  EXPECT_FLOAT_EQ(b.hi.y, 548.8f);
  EXPECT_FLOAT_EQ(b.hi.z, 559.2f);
}

TEST(ObjLoader, NegativeIndicesResolve) {
  // The cornell box's light is "f -4 -3 -2 -1" right after its four vertices (13..16).
  Scene cornell;
  LoadObj(test::BundledScene("cornell_box/cornell_box.obj"), cornell);
  for (const Corners& c : MeshCorners(cornell, 1))
    for (uint32_t v : c) {
      EXPECT_GE(v, 12u);
      EXPECT_LE(v, 15u);
      EXPECT_FLOAT_EQ(cornell.Vertices()[v].y, 548.0f);
    }

  const std::string path = WriteTextFile(test::TempDir("obj_negative"), "negative.obj",
                                         std::string(kSquare) + "f -4 -3 -2\nv 5 5 5\nf -1 1 -3\n");
  Scene scene;
  const std::vector<Vec3> existing = {{9, 9, 9}, {8, 8, 8}};
  scene.AddVertices(existing);
  LoadObj(path, scene);
  ASSERT_EQ(scene.Triangles().size(), 2u);
  EXPECT_EQ(CornersOf(scene.Triangles()[0]), (Corners{2, 3, 4}));
  EXPECT_EQ(CornersOf(scene.Triangles()[1]), (Corners{6, 2, 4}));
  EXPECT_EQ(scene.Vertices()[6], (Vec3{5, 5, 5}));
}

TEST(ObjLoader, AppendsToAnExistingScene) {
  Scene scene;
  const std::string cornell = test::BundledScene("cornell_box/cornell_box.obj");
  LoadObj(cornell, scene);
  const ObjLoadReport second = LoadObj(cornell, scene);
  EXPECT_EQ(second.triangles, 36u);
  EXPECT_EQ(scene.Vertices().size(), 152u);
  EXPECT_EQ(scene.Meshes().size(), 16u);
  EXPECT_EQ(scene.Instances().size(), 16u);
  ASSERT_EQ(scene.Materials().size(), 11u);
  const Mesh& light2 = scene.Meshes()[9];
  EXPECT_EQ(light2.name, "light");
  EXPECT_EQ(light2.firstTriangle, 36u + 6u);
  const Triangle& t = scene.Triangles()[light2.firstTriangle];
  EXPECT_GE(t.v[0], 76u + 12u);
  EXPECT_EQ(t.material, 10u) << "second copy of 'light' is material 5 + 5";
}

TEST(ObjLoader, ConvexPolygonIsFanTriangulated) {
  // Off the origin, where tinyobjloader's own ear clipping would not cut a fan.
  const std::string path = WriteTextFile(test::TempDir("obj_pentagon"), "pentagon.obj",
                                         "v 11 5 0\n"
                                         "v 10.309 5.951 0\n"
                                         "v 9.191 5.588 0\n"
                                         "v 9.191 4.412 0\n"
                                         "v 10.309 4.049 0\n"
                                         "f 1 2 3 4 5\n");
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  EXPECT_EQ(report.triangles, 3u);
  EXPECT_EQ(MeshCorners(scene, 0), (std::vector<Corners>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}}));
}

TEST(ObjLoader, QuadsAreFannedWhateverTheirShape) {
  // Triangle ids must not depend on vertex positions: both quads are cut
  // along their first diagonal, whichever diagonal is shorter.
  const std::string path = WriteTextFile(test::TempDir("obj_quads"), "quads.obj",
                                         "v 0 0 0\nv 1 0 0\nv 1 1 0\nv -2 1 0\n"
                                         "f 1 2 3 4\n"
                                         "v 10 0 0\nv 12 0 0\nv 13 1 0\nv 10 1 0\n"
                                         "f 5 6 7 8\n");
  Scene scene;
  LoadObj(path, scene);
  EXPECT_EQ(MeshCorners(scene, 0), (std::vector<Corners>{{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}}));
}

TEST(ObjLoader, NormalsAndTexcoordsAreIndexed) {
  const std::string path = WriteTextFile(test::TempDir("obj_normals"), "normals.obj",
                                         std::string(kSquare) +
                                             "vn 0 0 1\nvn 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\n"
                                             "f 1//1 2//1 3//2\n"
                                             "f 1/1/2 3/3/1 4/2/2\n"
                                             "f 1/1 3/2 4/3\n");
  Scene scene;
  const std::vector<Vec3> existing = {{0, 1, 0}};
  scene.AddNormals(existing);
  LoadObj(path, scene);
  ASSERT_EQ(scene.Normals().size(), 3u);
  ASSERT_EQ(scene.Triangles().size(), 3u);
  const Triangle& a = scene.Triangles()[0];
  EXPECT_EQ(a.n[0], 1);
  EXPECT_EQ(a.n[2], 2);
  const Triangle& b = scene.Triangles()[1];
  EXPECT_EQ(b.n[0], 2);
  EXPECT_EQ(b.n[1], 1);
  const Triangle& c = scene.Triangles()[2];
  EXPECT_EQ(c.n[0], -1);
  EXPECT_EQ(scene.Normals()[2], (Vec3{0, 0, -1}));
}

TEST(ObjLoader, MissingFileNamesThePath) {
  const std::string path = test::TempDir("obj_missing") + "/absent.obj";
  Scene scene;
  const std::string message = ErrorMessage([&] { LoadObj(path, scene); });
  EXPECT_NE(message.find("cannot open '" + path + "'"), std::string::npos) << message;
  EXPECT_NE(message.find("No such file"), std::string::npos) << message;
}

TEST(ObjLoader, MalformedVertexNumberIsLocated) {
  const std::string message = LoadError("obj_bad_v", "bad_v.obj", "# header\nv 0 0 0\nv 1.0 2.x 3\n");
  ExpectLocated(message, "bad_v.obj", 3, "'2.x'");
}

TEST(ObjLoader, MalformedNormalAndTexcoordAreLocated) {
  ExpectLocated(LoadError("obj_bad_vn", "bad_vn.obj", "v 0 0 0\nvn 0 0 1,0\n"), "bad_vn.obj", 2, "'1,0'");
  ExpectLocated(LoadError("obj_bad_vt", "bad_vt.obj", "v 0 0 0\n\nvt abc 0\n"), "bad_vt.obj", 3, "'abc'");
  ExpectLocated(LoadError("obj_short_vn", "short_vn.obj", "vn 0 1\n"), "short_vn.obj", 1, "2 numbers");
}

TEST(ObjLoader, VertexWithTooFewCoordinatesIsLocated) {
  ExpectLocated(LoadError("obj_short_v", "short_v.obj", "v 0 0 0\nv 1 2\nv 0 1 0\n"), "short_v.obj", 2,
                "2 coordinates");
}

TEST(ObjLoader, FaceWithTooFewVerticesIsLocated) {
  ExpectLocated(LoadError("obj_short_f", "short_f.obj", std::string(kSquare) + "f 1 2\nf 1 2 3\n"), "short_f.obj", 5,
                "2 vertices");
}

TEST(ObjLoader, FaceIndexZeroIsLocated) {
  ExpectLocated(LoadError("obj_zero", "zero.obj", std::string(kSquare) + "f 1 2 3\nf 0 1 2\n"), "zero.obj", 6,
                "index 0");
}

TEST(ObjLoader, NonNumericFaceIndexIsLocated) {
  ExpectLocated(LoadError("obj_alpha", "alpha.obj", std::string(kSquare) + "f 1 two 3\n"), "alpha.obj", 5, "'two'");
  ExpectLocated(LoadError("obj_float_idx", "float_idx.obj", std::string(kSquare) + "f 1 2.5 3\n"), "float_idx.obj", 5,
                "'2.5'");
  ExpectLocated(LoadError("obj_empty_vt", "empty_vt.obj", std::string(kSquare) + "f 1/ 2 3\n"), "empty_vt.obj", 5,
                "'1/'");
}

TEST(ObjLoader, OutOfRangePositiveIndexIsLocated) {
  // Index 5 is out of range at line 5 even though a fifth vertex follows.
  const std::string message = LoadError("obj_range", "range.obj", std::string(kSquare) + "f 1 2 5\nv 2 2 2\n");
  ExpectLocated(message, "range.obj", 5, "5");
  EXPECT_NE(message.find("4 vertices"), std::string::npos) << message;
}

TEST(ObjLoader, OutOfRangeNegativeIndexIsLocated) {
  const std::string message = LoadError("obj_neg_range", "neg_range.obj", std::string(kSquare) + "f -1 -2 -5\n");
  ExpectLocated(message, "neg_range.obj", 5, "-5");
}

TEST(ObjLoader, OutOfRangeNormalAndTexcoordIndicesAreLocated) {
  ExpectLocated(LoadError("obj_vn_range", "vn_range.obj", std::string(kSquare) + "vn 0 0 1\nf 1//1 2//2 3//1\n"),
                "vn_range.obj", 6, "normal index 2");
  ExpectLocated(LoadError("obj_vt_range", "vt_range.obj", std::string(kSquare) + "f 1/1 2/1 3/1\n"), "vt_range.obj", 5,
                "texture coordinate index 1");
}

TEST(ObjLoader, TruncatedLastLinesAreLocated) {
  ExpectLocated(LoadError("obj_trunc_f", "trunc_f.obj", std::string(kSquare) + "f 1 2"), "trunc_f.obj", 5,
                "2 vertices");
  ExpectLocated(LoadError("obj_trunc_v", "trunc_v.obj", "v 0 0 0\nv 1.0"), "trunc_v.obj", 2, "1 coordinate");
  ExpectLocated(LoadError("obj_trunc_bare", "trunc_bare.obj", std::string(kSquare) + "f"), "trunc_bare.obj", 5,
                "0 vertices");
}

TEST(ObjLoader, LineNumbersCountCrLfAndLoneCr) {
  ExpectLocated(LoadError("obj_crlf", "crlf.obj", "v 0 0 0\r\nv 1 0 0\r\n\r\nf 1 2 x\r\n"), "crlf.obj", 4, "'x'");
  ExpectLocated(LoadError("obj_cr", "cr.obj", "v 0 0 0\rv 1 0 0\rf 1 2 x\r"), "cr.obj", 3, "'x'");
}

TEST(ObjLoader, MalformedMtlNumberIsLocatedInTheMtl) {
  const std::string dir = test::TempDir("obj_bad_mtl");
  WriteTextFile(dir, "bad.mtl", "newmtl a\nKd 1 0.x 0\n");
  const std::string path = WriteTextFile(dir, "uses_bad.obj", "mtllib bad.mtl\n" + std::string(kSquare) + "f 1 2 3\n");
  Scene scene;
  const std::string message = ErrorMessage([&] { LoadObj(path, scene); });
  ExpectLocated(message, "bad.mtl", 2, "'0.x'");
  EXPECT_TRUE(scene.Meshes().empty()) << "a failed load leaves the scene as it was";
  ASSERT_EQ(scene.Materials().size(), 1u);
}

TEST(ObjLoader, OtherMalformedMtlStatementsAreLocated) {
  const std::string dir = test::TempDir("obj_bad_mtl2");
  const std::string obj = WriteTextFile(dir, "m.obj", "mtllib m.mtl\n" + std::string(kSquare) + "f 1 2 3\n");
  const std::pair<const char*, const char*> cases[] = {
      {"newmtl a\nNs high\n", "'high'"}, {"newmtl a\nd\n", "found 0"},      {"newmtl a\nillum 2.5\n", "'2.5'"},
      {"newmtl a\nNi 1.5x\n", "'1.5x'"}, {"newmtl a\nKe 1 1\n", "found 2"}, {"newmtl a\nKs nan 0 0\n", "non-finite"}};
  for (const auto& [mtl, value] : cases) {
    WriteTextFile(dir, "m.mtl", mtl);
    Scene scene;
    ExpectLocated(ErrorMessage([&] { LoadObj(obj, scene); }), "m.mtl", 2, value);
  }
}

TEST(ObjLoader, MtlFieldsMapToMaterials) {
  const std::string dir = test::TempDir("obj_mtl_fields");
  WriteTextFile(dir, "fields.mtl",
                "# comment\n"
                "newmtl glass\n"
                "Kd 0.1 0.2 0.3\nKs 0.9 0.9 0.9\nKe 0 0 0\nNs 100\nd 0.25\nNi 1.33\nillum 7\n"
                "\n"
                "newmtl lamp\n"
                "Kd 0.5\nKe 4 3 2\nTr 0.75\n");
  const std::string path =
      WriteTextFile(dir, "fields.obj",
                    "mtllib fields.mtl\n" + std::string(kSquare) + "usemtl lamp\nf 1 2 3\nusemtl glass\nf 1 3 4\n");
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  EXPECT_EQ(report.materials, 2u);
  ASSERT_EQ(scene.Materials().size(), 3u);
  const Material& glass = scene.Materials()[1];
  EXPECT_EQ(glass.name, "glass");
  EXPECT_EQ(glass.kd, (Vec3{0.1f, 0.2f, 0.3f}));
  EXPECT_EQ(glass.ks, (Vec3{0.9f, 0.9f, 0.9f}));
  EXPECT_FLOAT_EQ(glass.ns, 100.0f);
  EXPECT_FLOAT_EQ(glass.d, 0.25f);
  EXPECT_FLOAT_EQ(glass.ni, 1.33f);
  EXPECT_EQ(glass.illum, 7);
  const Material& lamp = scene.Materials()[2];
  EXPECT_EQ(lamp.kd, (Vec3{0.5f, 0.5f, 0.5f})) << "one Kd value applies to all channels";
  EXPECT_EQ(lamp.ke, (Vec3{4, 3, 2}));
  EXPECT_FLOAT_EQ(lamp.d, 0.25f) << "Tr is 1 - d";
  EXPECT_EQ(lamp.illum, Material{}.illum);
  ASSERT_EQ(scene.Triangles().size(), 2u);
  EXPECT_EQ(scene.Triangles()[0].material, 2u);
  EXPECT_EQ(scene.Triangles()[1].material, 1u);
}

TEST(ObjLoader, MissingMtlIsAWarning) {
  LogCapture log;
  const std::string path = WriteTextFile(test::TempDir("obj_no_mtl"), "lonely.obj",
                                         "mtllib nowhere.mtl\nusemtl red\n" + std::string(kSquare) + "f 1 2 3\n");
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("lonely.obj:1:"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("nowhere.mtl"), std::string::npos) << report.warnings[0];
  EXPECT_EQ(report.triangles, 1u);
  EXPECT_EQ(report.materials, 0u);
  EXPECT_EQ(scene.Triangles()[0].material, 0u);
  const std::vector<std::string> logged = log.Warnings();
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_EQ(logged[0], report.warnings[0]);
}

// MTL's PBR extension: Pr and Pm are read (clamped to 0..1); without them the
// roughness stays absent (< 0), for the path tracer to derive from Ns.
TEST(ObjLoader, PbrRoughnessAndMetallicAreRead) {
  const std::string dir = test::TempDir("obj_mtl_pbr");
  WriteTextFile(dir, "pbr.mtl", "newmtl metal\nKd 0.9 0.6 0.2\nPr 0.3\nPm 1\nnewmtl plain\nKd 0.5\nNs 10\n"
                                "newmtl wild\nPr 7\nPm -2\n");
  const std::string path = WriteTextFile(
      dir, "pbr.obj", "mtllib pbr.mtl\n" + std::string(kSquare) + "usemtl metal\nf 1 2 3\nusemtl plain\nf 1 3 4\n");
  Scene scene;
  LoadObj(path, scene);
  ASSERT_EQ(scene.Materials().size(), 4u);
  EXPECT_FLOAT_EQ(scene.Materials()[1].roughness, 0.3f);
  EXPECT_FLOAT_EQ(scene.Materials()[1].metallic, 1.0f);
  EXPECT_LT(scene.Materials()[2].roughness, 0.0f) << "absent";
  EXPECT_FLOAT_EQ(scene.Materials()[2].metallic, 0.0f);
  EXPECT_FLOAT_EQ(scene.Materials()[3].roughness, 1.0f) << "clamped";
  EXPECT_FLOAT_EQ(scene.Materials()[3].metallic, 0.0f) << "clamped";
}

TEST(ObjLoader, UndefinedMaterialIsAWarning) {
  const std::string dir = test::TempDir("obj_undefined_mtl");
  WriteTextFile(dir, "one.mtl", "newmtl one\nKd 1 1 1\n");
  const std::string path =
      WriteTextFile(dir, "undefined.obj", "mtllib one.mtl\n" + std::string(kSquare) + "usemtl two\nf 1 2 3\n");
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("undefined.obj:6:"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("'two'"), std::string::npos) << report.warnings[0];
  EXPECT_EQ(scene.Triangles()[0].material, 0u);
}

TEST(ObjLoader, NonFiniteVerticesAreKeptAndCounted) {
  const std::string path = WriteTextFile(test::TempDir("obj_nan"), "nan.obj",
                                         "v nan 0 0\nv 0 inf 0\nv 0 0 -inf\nv 1 1 1\nv 1e39 0 0\n"
                                         "f 1 2 3\nf 2 3 4\nf 4 1 5\n");
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  EXPECT_EQ(report.nonFiniteVertices, 4u);
  EXPECT_EQ(report.triangles, 3u);
  ASSERT_EQ(scene.Vertices().size(), 5u);
  EXPECT_TRUE(std::isnan(scene.Vertices()[0].x));
  EXPECT_EQ(scene.Vertices()[1].y, std::numeric_limits<float>::infinity());
  EXPECT_EQ(scene.Vertices()[2].z, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(scene.Vertices()[3], (Vec3{1, 1, 1}));
  EXPECT_EQ(scene.Vertices()[4].x, std::numeric_limits<float>::infinity()) << "overflowing a float is infinite";
  ASSERT_EQ(report.warnings.size(), 4u);
  EXPECT_NE(report.warnings[0].find("nan.obj:1: vertex 1 has a non-finite coordinate"), std::string::npos)
      << report.warnings[0];
  EXPECT_NE(report.warnings[3].find("nan.obj:5: vertex 5 has a non-finite coordinate"), std::string::npos)
      << report.warnings[3];
  const Bounds b = scene.MeshBounds(0);
  EXPECT_EQ(b.hi, (Vec3{1, 1, 1}));
}

TEST(ObjLoader, NonFiniteWarningsAreCapped) {
  std::string obj;
  for (int i = 0; i < 25; ++i) obj += "v nan 0 0\n";
  const std::string path = WriteTextFile(test::TempDir("obj_many_nan"), "many_nan.obj", obj);
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  EXPECT_EQ(report.nonFiniteVertices, 25u);
  ASSERT_EQ(report.warnings.size(), 12u) << "ten located warnings, one summary, and 'no faces'";
  EXPECT_NE(report.warnings[10].find("25"), std::string::npos) << report.warnings[10];
  EXPECT_NE(report.warnings[11].find("no faces"), std::string::npos) << report.warnings[11];
}

// A file of only comments or grouping statements is an (intended) empty
// scene, with a warning; a 0-byte file is an error (a failed copy or download
// far more often than a wish for an empty scene).
TEST(ObjLoader, CommentOnlyFileGivesAnEmptySceneWithAWarning) {
  const std::string dir = test::TempDir("obj_empty");
  for (const char* content : {"# only a comment\n\n   \n", "o nothing\ng group\ns off\n"}) {
    Scene scene;
    const ObjLoadReport report = LoadObj(WriteTextFile(dir, "empty.obj", content), scene);
    EXPECT_EQ(report.meshes, 0u);
    EXPECT_EQ(report.triangles, 0u);
    ASSERT_EQ(report.warnings.size(), 1u);
    EXPECT_NE(report.warnings[0].find("empty.obj: the file has no geometry"), std::string::npos) << report.warnings[0];
    EXPECT_TRUE(scene.Meshes().empty());
    EXPECT_EQ(scene.Materials().size(), 1u);
  }
  Scene scene;
  const std::string message = ErrorMessage([&] { LoadObj(WriteTextFile(dir, "zero.obj", ""), scene); });
  EXPECT_NE(message.find("zero.obj"), std::string::npos) << message;
  EXPECT_NE(message.find("empty"), std::string::npos) << message;
}

TEST(ObjLoader, UnknownStatementsAndCommentsAreIgnored) {
  const std::string path = WriteTextFile(test::TempDir("obj_unknown"), "unknown.obj",
                                         "\xEF\xBB\xBF# byte order mark first\n" + std::string(kSquare) +
                                             "vp 0.5 0.5\ncstype bezier\nfoo bar baz\nv 2 2 2 # trailing comment\n"
                                             "s 1\ng part\nf 1 2 3\nl 1 2\n");
  Scene scene;
  const ObjLoadReport report = LoadObj(path, scene);
  EXPECT_EQ(report.triangles, 1u);
  EXPECT_EQ(scene.Vertices().size(), 5u);
  EXPECT_EQ(scene.Meshes()[0].name, "part");
}

TEST(ObjLoader, BundledScenesLoad) {
  struct Expected {
    const char* path;
    uint32_t triangles, meshes;
  };
  const Expected scenes[] = {{"teapot/teapot.obj", 6320, 1},
                             {"fish_blub/fish.obj", 21568, 1},
                             {"armadillo/armadillo.obj", 29170, 1},
                             {"stanford_bunny/stanford-bunny.obj", 69451, 1},
                             {"hyperion/hyperion.obj", 107534, 11}};
  for (const Expected& e : scenes) {
    Scene scene;
    const ObjLoadReport report = LoadObj(test::BundledScene(e.path), scene);
    EXPECT_EQ(report.triangles, e.triangles) << e.path;
    EXPECT_EQ(report.meshes, e.meshes) << e.path;
    EXPECT_TRUE(report.warnings.empty()) << e.path << ": " << report.warnings.front();
  }
}

// ---- Inputs that used to be mangled, read outside the scene or taken silently ----

/// A regular n-gon in the z = 0 plane, as one face, then one triangle after it.
std::string Polygon(uint32_t n) {
  std::string obj;
  for (uint32_t i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979 * i / n;
    obj += fmt::format("v {} {} 0\n", std::cos(a), std::sin(a));
  }
  obj += "f";
  for (uint32_t i = 1; i <= n; ++i) obj += fmt::format(" {}", i);
  obj += "\nf 1 2 3\n";
  return obj;
}

// tinyobjloader counts a face's vertices in an unsigned char: 256 vertices
// loaded as 0 triangles and the face after a big one was cut wrongly.
TEST(ObjLoader, PolygonsOfAnySizeAreFanTriangulated) {
  const std::string dir = test::TempDir("obj_big_polygon");
  for (uint32_t n : {255u, 256u, 257u, 300u, 511u, 512u, 513u, 1000u}) {
    Scene scene;
    const ObjLoadReport report = LoadObj(WriteTextFile(dir, "big.obj", Polygon(n)), scene);
    ASSERT_EQ(report.triangles, n - 2 + 1) << n << "-gon and one triangle";
    const std::vector<Corners> corners = MeshCorners(scene, 0);
    ASSERT_EQ(corners.size(), n - 1) << n;
    for (uint32_t k = 1; k + 1 < n; ++k) ASSERT_EQ(corners[k - 1], (Corners{0, k, k + 1})) << n << "-gon, k " << k;
    EXPECT_EQ(corners.back(), (Corners{0, 1, 2})) << "the face after a " << n << "-gon";
  }
}

TEST(ObjLoader, IndexPast64BitsIsReportedAsWritten) {
  const std::pair<const char*, const char*> cases[] = {
      {"f 9223372036854775808 1 2", "9223372036854775808"},
      {"f 1 2 -9223372036854775809", "-9223372036854775809"},
      {"f 1 99999999999999999999999999 2", "99999999999999999999999999"},
      {"f 1/18446744073709551616 2 3", "18446744073709551616"}};
  for (const auto& [face, value] : cases) {
    const std::string message = LoadError("obj_huge_index", "huge.obj", std::string(kSquare) + "vt 0 0\n" + face + "\n");
    ExpectLocated(message, "huge.obj", 6, value);
    EXPECT_EQ(message.find("index 0"), std::string::npos) << message;
  }
}

TEST(ObjLoader, NulBytesAreRefusedAndEscaped) {
  const std::string obj = std::string(kSquare) + std::string("v 0 1\0 0 after\n", 15) + "f 1 2 3\n";
  const std::string message = LoadError("obj_nul", "nul.obj", obj);
  ExpectLocated(message, "nul.obj", 5, "NUL byte");
  EXPECT_NE(message.find("0 1\\0 0 after"), std::string::npos) << "escaped, and not cut at the NUL: " << message;
  EXPECT_EQ(message.find('\0'), std::string::npos);
}

TEST(ObjLoader, ControlCharactersAreEscapedInMessages) {
  const std::string message =
      LoadError("obj_escape", "esc.obj", std::string(kSquare) + "v 0 0 \x1b[31mred\xff\r\n");
  ExpectLocated(message, "esc.obj", 5, "\\x1b[31mred\\xff");
  EXPECT_EQ(message.find('\x1b'), std::string::npos) << message;
}

TEST(ObjLoader, RepeatedWarningsAreSummarised) {
  const std::string dir = test::TempDir("obj_many_usemtl");
  WriteTextFile(dir, "one.mtl", "newmtl one\nKd 1 1 1\n");
  std::string obj = "mtllib one.mtl\n" + std::string(kSquare);
  for (int i = 0; i < 1000; ++i) obj += fmt::format("usemtl missing{}\nf 1 2 3\n", i);
  Scene scene;
  const ObjLoadReport report = LoadObj(WriteTextFile(dir, "many.obj", obj), scene);
  EXPECT_EQ(report.triangles, 1000u);
  ASSERT_EQ(report.warnings.size(), 6u) << "five in full and one summary";
  EXPECT_NE(report.warnings[0].find("'missing0'"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[5].find("995 more like this"), std::string::npos) << report.warnings[5];
}

TEST(ObjLoader, VerticesWithoutFacesAreAWarning) {
  Scene scene;
  const ObjLoadReport report =
      LoadObj(WriteTextFile(test::TempDir("obj_no_faces"), "points.obj", std::string(kSquare) + "l 1 2\n"), scene);
  EXPECT_EQ(report.triangles, 0u);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("4 vertices but no faces"), std::string::npos) << report.warnings[0];
}

TEST(ObjLoader, JunkAndCompressedFilesAreErrors) {
  const std::string dir = test::TempDir("obj_junk");
  std::string junk;
  uint32_t x = 12345;
  for (int i = 0; i < 4096; ++i) {
    x = x * 1664525u + 1013904223u;
    junk += static_cast<char>(x >> 24);
  }
  const std::pair<std::string, const char*> cases[] = {
      {std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00", 8) + junk, "gzip"},
      {"PK\x03\x04" + junk, "ZIP"},
      {junk, "junk.obj"},
      {"hello world\nthis is not an OBJ file\n", "junk.obj:1:"},
      {"<html><body>404</body></html>\n", "junk.obj:1:"}};
  for (const auto& c : cases) {
    const std::string& content = c.first;  // a named copy: clang 14 cannot capture a structured binding
    const char* value = c.second;
    Scene scene;
    const std::string message = ErrorMessage([&] { LoadObj(WriteTextFile(dir, "junk.obj", content), scene); });
    EXPECT_NE(message.find("junk.obj"), std::string::npos) << message;
    EXPECT_NE(message.find(value), std::string::npos) << message;
    EXPECT_TRUE(scene.Meshes().empty());
  }
}

TEST(ObjLoader, DevicesAndDirectoriesAreRefused) {
  for (const std::string& path : {std::string("/dev/null"), test::TempDir("obj_dir")}) {
    Scene scene;
    const std::string message = ErrorMessage([&] { LoadObj(path, scene); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("not a regular file"), std::string::npos) << message;
  }
}

/// dir/outside.mtl defines "red"; dir/scene/ holds the OBJ files.
/// (One directory per test: ctest runs tests in parallel processes.)
struct OutsideFixture {
  std::string root, sceneDir;
  explicit OutsideFixture(const std::string& name) : root(test::TempDir(name)), sceneDir(root + "/scene") {
    ::mkdir(sceneDir.c_str(), 0755);
    ::mkdir((sceneDir + "/mats").c_str(), 0755);
    WriteTextFile(root, "outside.mtl", "newmtl red\nKd 1 0 0\n");
    WriteTextFile(sceneDir + "/mats", "inside.mtl", "newmtl red\nKd 1 0 0\n");
    ::unlink((sceneDir + "/link.mtl").c_str());
    EXPECT_EQ(::symlink("../outside.mtl", (sceneDir + "/link.mtl").c_str()), 0);
  }
  std::string Obj(const std::string& mtllib) {
    return WriteTextFile(sceneDir, "s.obj", "mtllib " + mtllib + "\nusemtl red\n" + std::string(kSquare) + "f 1 2 3\n");
  }
};

TEST(ObjLoader, MaterialLibrariesOutsideTheSceneAreNotRead) {
  OutsideFixture f("obj_outside_refused");
  for (const std::string& name : {std::string("../outside.mtl"), f.root + "/outside.mtl", std::string("link.mtl"),
                                 std::string("mats/../../outside.mtl"), std::string("../../../../../etc/passwd"),
                                 std::string("/etc/passwd"), std::string("/proc/self/environ")}) {
    Scene scene;
    const ObjLoadReport report = LoadObj(f.Obj(name), scene);
    EXPECT_EQ(report.materials, 0u) << name;
    EXPECT_EQ(report.triangles, 1u) << name;
    ASSERT_EQ(report.warnings.size(), 1u) << name;
    EXPECT_NE(report.warnings[0].find("outside the scene's directory"), std::string::npos) << report.warnings[0];
    EXPECT_NE(report.warnings[0].find("--allow-outside-paths"), std::string::npos) << report.warnings[0];
    EXPECT_EQ(report.warnings[0].find("root:"), std::string::npos) << "no file contents: " << report.warnings[0];
  }
}

TEST(ObjLoader, MaterialLibrariesInsideTheSceneAreRead) {
  OutsideFixture f("obj_outside_inside");
  for (const char* name : {"mats/inside.mtl", "./mats/../mats/inside.mtl", "mats//inside.mtl"}) {
    Scene scene;
    const ObjLoadReport report = LoadObj(f.Obj(name), scene);
    EXPECT_EQ(report.materials, 1u) << name;
    EXPECT_TRUE(report.warnings.empty()) << name << ": " << report.warnings.front();
  }
}

TEST(ObjLoader, AllowOutsidePathsReadsThem) {
  OutsideFixture f("obj_outside_allowed");
  ObjLoadOptions options;
  options.allowOutsidePaths = true;
  for (const std::string& name : {std::string("../outside.mtl"), f.root + "/outside.mtl", std::string("link.mtl")}) {
    Scene scene;
    const ObjLoadReport report = LoadObj(f.Obj(name), scene, options);
    EXPECT_EQ(report.materials, 1u) << name;
    EXPECT_EQ(scene.Triangles()[0].material, 1u) << name;
  }
  // Still only regular files.
  Scene scene;
  const ObjLoadReport report = LoadObj(f.Obj("/dev/zero"), scene, options);
  EXPECT_EQ(report.materials, 0u);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("not a regular file"), std::string::npos) << report.warnings[0];
}

TEST(ScenePath, ResolvesInsideAndRefusesOutside) {
  OutsideFixture f("obj_outside_resolve");
  using Status = ScenePathResolution::Status;
  const ScenePathResolution inside = ResolveScenePath(f.sceneDir, "mats/inside.mtl", false);
  ASSERT_EQ(inside.status, Status::Ok) << inside.reason;
  EXPECT_EQ(inside.path.substr(inside.path.size() - 16), "/mats/inside.mtl");
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "../outside.mtl", false).status, Status::Outside);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "../nonexistent.mtl", false).status, Status::Outside)
      << "refused on the name alone, before the file system is asked";
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "link.mtl", false).status, Status::Outside);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "/etc/passwd", false).status, Status::Outside);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "nonexistent.mtl", false).status, Status::NotFound);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "", false).status, Status::Invalid);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, std::string_view("a\0b", 3), false).status, Status::Invalid);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, std::string(5000, 'a'), false).status, Status::Invalid);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "link.mtl", true).status, Status::Ok);
  EXPECT_EQ(ResolveScenePath(f.sceneDir, "../outside.mtl", true).status, Status::Ok);
}

TEST(ScenePath, EscapeExcerptEscapesAndCuts) {
  EXPECT_EQ(EscapeExcerpt(std::string_view("a\0b\tc\x1b", 6)), "a\\0b\\tc\\x1b");
  EXPECT_EQ(EscapeExcerpt("caf\xc3\xa9"), "caf\xc3\xa9") << "valid UTF-8 stays";
  EXPECT_EQ(EscapeExcerpt("\xff\xc3"), "\\xff\\xc3") << "invalid UTF-8 is escaped";
  EXPECT_EQ(EscapeExcerpt(std::string(100, 'x'), 10), std::string(10, 'x') + "...");
}

}  // namespace
}  // namespace rg
