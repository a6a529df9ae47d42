// SPDX-License-Identifier: LGPL-3.0-or-later
// The render session: re-renders redo only what a change touched (counted by
// SessionCounters), and every incremental render gives the pixels a fresh
// session gives for the same scene. Also its defaults (a lit interior), its
// cancel and its refusal of calls from inside a render.
#include <gtest/gtest.h>
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/session.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "support/test_meshes.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

std::string DeviceSpec() {
  const char* spec = std::getenv("RG_TEST_DEVICE");
  return spec ? spec : "";
}

RenderSettings Small(BvhMode mode = BvhMode::Sah) {
  RenderSettings s;
  s.width = 48;
  s.height = 36;
  s.bvh = mode;
  return s;
}

// Two spheres and a floor, each placed by a transform that is not the
// identity, one mesh drawn twice, and two materials.
void BuildScene(Scene& scene) {
  Material red;
  red.name = "red";
  red.kd = {0.8f, 0.1f, 0.1f};
  const uint32_t redIndex = scene.AddMaterial(red);
  const uint32_t left = AddToScene(scene, Icosphere(2, 1.0f), Mat4::Translate({-1.5f, 1.0f, 0.0f}), "left");
  scene.AddInstance(scene.Instances()[left].mesh, Mat4::Translate({1.5f, 1.0f, 0.0f}), "right");
  // A grid in the xy plane turned to lie in xz, just below y = 0.
  MeshData floor = Grid(8, 1.0f, {-4.0f, -4.0f, 0.0f});
  for (auto& t : floor.triangles) t.material = redIndex;
  Mat4 toFloor;
  toFloor.m = {1, 0, 0, 0, 0, 0, 1, -0.001f, 0, -1, 0, 0, 0, 0, 0, 1};
  AddToScene(scene, floor, toFloor, "floor");
  scene.SetCamera(Camera{{0.0f, 3.0f, 8.0f}, {0.0f, 0.5f, 0.0f}, {0.0f, 1.0f, 0.0f}, 45.0f});
  Light light;
  light.position = {2.0f, 6.0f, 4.0f};
  light.intensity = 120.0f;
  scene.AddLight(light);
}

// The counters' change over one render.
struct Delta {
  uint64_t bottom = 0, top = 0, geometry = 0, topBytes = 0, materials = 0, lights = 0;
};

Delta RenderAndCount(Session& session, const RenderSettings& settings, Frame* out = nullptr) {
  const SessionCounters before = session.Counters();
  Frame f = session.Render(settings);
  EXPECT_TRUE(f.complete);
  const SessionCounters after = session.Counters();
  if (out) *out = std::move(f);
  return Delta{after.bottomBuilds - before.bottomBuilds, after.topBuilds - before.topBuilds,
               after.uploaded.geometry - before.uploaded.geometry, after.uploaded.top - before.uploaded.top,
               after.uploaded.materials - before.uploaded.materials, after.uploaded.lights - before.uploaded.lights};
}

// What a session that never saw the earlier renders makes of the same scene.
Frame FreshRender(const Scene& scene, const RenderSettings& settings) {
  Session fresh;
  fresh.EditScene() = scene;
  fresh.Open(DeviceSpec());
  Frame f = fresh.Render(settings);
  fresh.Shutdown();
  return f;
}

class SessionTest : public ::testing::TestWithParam<BvhMode> {
 protected:
  void SetUp() override {
    if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
    BuildScene(m_session.EditScene());
    m_session.Open(DeviceSpec());
  }
  void TearDown() override { m_session.Shutdown(); }
  Session m_session;
};

TEST_P(SessionTest, ReRendersRedoOnlyWhatChanged) {
  const RenderSettings s = Small(GetParam());
  Frame first, frame;
  const Delta d0 = RenderAndCount(m_session, s, &first);
  EXPECT_EQ(d0.bottom, 2u) << "a level per mesh (no instance is untransformed, so none is merged)";
  EXPECT_EQ(d0.top, 1u);
  EXPECT_GT(d0.geometry, 0u);
  EXPECT_GT(d0.topBytes, 0u);
  EXPECT_GT(d0.materials, 0u);
  EXPECT_GT(d0.lights, 0u);

  // Nothing changed: nothing is built or sent, and the image is the same.
  const Delta same = RenderAndCount(m_session, s, &frame);
  EXPECT_EQ(same.bottom + same.top, 0u);
  EXPECT_EQ(same.geometry + same.topBytes + same.materials + same.lights, 0u);
  EXPECT_EQ(frame.rgba, first.rgba);

  // A camera change: no geometry, no top level, no tables.
  m_session.EditScene().SetCamera(Camera{{1.0f, 4.0f, 7.0f}, {0.0f, 0.5f, 0.0f}, {0.0f, 1.0f, 0.0f}, 40.0f});
  const Delta camera = RenderAndCount(m_session, s, &frame);
  EXPECT_EQ(camera.bottom + camera.top, 0u);
  EXPECT_EQ(camera.geometry + camera.topBytes + camera.materials + camera.lights, 0u);
  EXPECT_NE(frame.rgba, first.rgba);
  EXPECT_EQ(frame.rgba, FreshRender(m_session.GetScene(), s).rgba);

  // One instance moved: the top level only.
  m_session.EditScene().SetInstanceTransform(1, Mat4::Translate({1.5f, 1.6f, 0.5f}));
  const Delta moved = RenderAndCount(m_session, s, &frame);
  EXPECT_EQ(moved.bottom, 0u);
  EXPECT_EQ(moved.top, 1u);
  EXPECT_EQ(moved.geometry, 0u);
  EXPECT_GT(moved.topBytes, 0u);
  EXPECT_EQ(moved.materials + moved.lights, 0u);
  EXPECT_EQ(frame.rgba, FreshRender(m_session.GetScene(), s).rgba) << "the incremental top level renders as a fresh one";

  // A material edit: the material table only.
  Material blue = m_session.GetScene().Materials()[1];
  blue.kd = {0.1f, 0.2f, 0.9f};
  m_session.EditScene().SetMaterial(1, blue);
  const Delta material = RenderAndCount(m_session, s, &frame);
  EXPECT_EQ(material.bottom + material.top, 0u);
  EXPECT_EQ(material.geometry + material.topBytes + material.lights, 0u);
  EXPECT_GT(material.materials, 0u);
  EXPECT_EQ(frame.rgba, FreshRender(m_session.GetScene(), s).rgba);

  // A light edit: the light table only.
  Light light = m_session.GetScene().Lights()[0];
  light.position = {-2.0f, 5.0f, 3.0f};
  m_session.EditScene().SetLights(std::span(&light, 1));
  const Delta lights = RenderAndCount(m_session, s, &frame);
  EXPECT_EQ(lights.bottom + lights.top, 0u);
  EXPECT_EQ(lights.geometry + lights.topBytes + lights.materials, 0u);
  EXPECT_GT(lights.lights, 0u);
  EXPECT_EQ(frame.rgba, FreshRender(m_session.GetScene(), s).rgba);

  // New vertices for the floor: its level alone is rebuilt.
  Scene& scene = m_session.EditScene();
  const Mesh floor = scene.Meshes()[1];
  std::vector<Vec3> lifted;
  const uint32_t firstVertex = scene.Triangles()[floor.firstTriangle].v[0];
  for (uint32_t v = firstVertex; v < scene.Vertices().size(); ++v)
    lifted.push_back(scene.Vertices()[v] + Vec3{0.0f, 0.25f, 0.0f});
  scene.SetVertices(firstVertex, lifted);
  const Delta edited = RenderAndCount(m_session, s, &frame);
  EXPECT_EQ(edited.bottom, 1u);
  EXPECT_EQ(edited.top, 1u);
  EXPECT_GT(edited.geometry, 0u);
  EXPECT_EQ(frame.rgba, FreshRender(m_session.GetScene(), s).rgba);
}

INSTANTIATE_TEST_SUITE_P(Modes, SessionTest, ::testing::Values(BvhMode::Sah, BvhMode::Ordered, BvhMode::Wide),
                         [](const auto& info) { return std::string(BvhModeName(info.param)); });

TEST(Session, AnotherModeReusesTheBottomLevels) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Session session;
  BuildScene(session.EditScene());
  session.Open(DeviceSpec());
  const Frame sah = session.Render(Small(BvhMode::Sah));
  const SessionCounters before = session.Counters();
  const Frame wide = session.Render(Small(BvhMode::Wide));
  EXPECT_EQ(session.Counters().bottomBuilds, before.bottomBuilds) << "the wide mode walks the sah mode's trees";
  EXPECT_EQ(wide.rgba, sah.rgba);
  session.Shutdown();
}

TEST(Session, AnOBJReRenderBuildsAndUploadsNothing) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Session session;
  session.LoadObj(BundledScene("cornell_box/cornell_box.obj"));
  session.Open(DeviceSpec());
  const RenderSettings s = Small();
  const Frame a = session.Render(s);
  const SessionCounters first = session.Counters();
  EXPECT_EQ(first.meshesExported, session.GetScene().Meshes().size());
  const Frame b = session.Render(s);
  const SessionCounters second = session.Counters();
  EXPECT_EQ(second.renders, first.renders + 1);
  EXPECT_EQ(second.bottomBuilds, first.bottomBuilds);
  EXPECT_EQ(second.topBuilds, first.topBuilds);
  EXPECT_EQ(second.uploaded.Total(), first.uploaded.Total()) << "the default light is the same, so nothing is sent";
  EXPECT_EQ(second.meshesExported, first.meshesExported);
  EXPECT_EQ(a.rgba, b.rgba);
  session.Shutdown();
}

// A closed room seen from inside: the default light must reach what the
// camera sees. Lit by a light above the roof (the old rule) the room is black
// but for the world's ambient term.
TEST(Session, ADefaultLightLightsAnInterior) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Session session;
  Scene& scene = session.EditScene();
  MeshData room = Icosphere(2, 10.0f);
  AddToScene(scene, room, Mat4::Identity(), "room");
  const uint32_t ball = AddToScene(scene, Icosphere(1, 1.0f), Mat4::Translate({0.0f, 0.0f, -5.0f}), "ball");
  scene.AddInstance(scene.Instances()[ball].mesh, Mat4::Translate({2.0f, -1.0f, -4.0f}), "ball2");
  scene.SetCamera(Camera{{0.0f, 0.0f, 5.0f}, {0.0f, 0.0f, -5.0f}, {0.0f, 1.0f, 0.0f}, 60.0f});
  scene.SetWorldColor({0.0f, 0.0f, 0.0f});
  session.Open(DeviceSpec());
  const Frame f = session.Render(Small());
  size_t lit = 0;
  for (size_t i = 0; i < f.rgba.size(); i += 4)
    if (f.rgba[i] + f.rgba[i + 1] + f.rgba[i + 2] > 0.05f) ++lit;
  EXPECT_GT(lit, f.rgba.size() / 4 * 9 / 10) << "nine in ten pixels see a lit surface";
  session.Shutdown();
}

// The view of Crytek Sponza from inside the atrium.
TEST(Session, SponzaFromInsideIsLit) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  const std::string path = SharedScene("crytek_sponza/sponza.obj");
  if (path.empty()) GTEST_SKIP() << "Crytek Sponza is not on this host";
  Session session;
  session.LoadObj(path);
  session.EditScene().SetCamera(Camera{{-120.0f, 20.0f, 0.0f}, {100.0f, 30.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, 45.0f});
  session.Open(DeviceSpec());
  RenderSettings s = Small();
  s.width = 64;
  s.height = 36;
  const Frame f = session.Render(s);
  size_t lit = 0;
  for (size_t i = 0; i < f.rgba.size(); i += 4)
    if (f.rgba[i] + f.rgba[i + 1] + f.rgba[i + 2] > 0.3f) ++lit;
  EXPECT_GT(lit, f.rgba.size() / 4 / 2) << "most of the interior is lit";
  session.Shutdown();
}

TEST(Session, ACancelJustBeforeARenderStopsIt) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Session session;
  BuildScene(session.EditScene());
  session.Open(DeviceSpec());
  RenderSettings s = Small();
  s.spp = 64;
  session.Cancel();
  EXPECT_FALSE(session.Render(s).complete) << "a cancel that lands before the render starts is not lost";
  EXPECT_TRUE(session.Render(s).complete) << "and it is consumed by that render";
  session.Shutdown();
}

TEST(Session, CallsFromTheProgressCallbackAreRefused) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Session session;
  BuildScene(session.EditScene());
  session.Open(DeviceSpec());
  std::string message;
  try {
    session.Render(Small(), [&](float) { session.ClearScene(); });
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("progress callback"), std::string::npos) << message;
  EXPECT_EQ(session.GetScene().Meshes().size(), 2u) << "the scene was left alone";
  EXPECT_TRUE(session.Render(Small()).complete) << "the session is usable afterwards";
  session.Shutdown();
}

TEST(Session, RenderWithoutADeviceIsAnError) {
  Session session;
  BuildScene(session.EditScene());
  EXPECT_THROW(session.Render(Small()), Error);
}

}  // namespace
}  // namespace rg::test
