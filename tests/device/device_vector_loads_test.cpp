// SPDX-License-Identifier: LGPL-3.0-or-later
// Paths GPUs take by default and CPU devices do not: kernels built with
// RG_VECTOR_LOADS (nodes and triangles read in 16-byte loads), and frames read
// back through pinned staging. Each must give the same bits as the other path,
// so both are also run here, on whatever device this host has.
#include <rendergirl/defaults.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/renderer.h>
#include <rendergirl/snapshot.h>

#include "support/shared_renderer.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

namespace rg {
namespace {

bool SameHit(const RgHit& a, const RgHit& b) {
  return a.triangle == b.triangle && a.instance == b.instance && a.slot == b.slot &&
         std::memcmp(&a.t, &b.t, sizeof a.t) == 0 && std::memcmp(&a.u, &b.u, sizeof a.u) == 0 &&
         std::memcmp(&a.v, &b.v, sizeof a.v) == 0;
}

class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : m_name(name) {
    if (const char* old = std::getenv(m_name)) m_old = old, m_had = true;
    setenv(m_name, value, 1);
  }
  ~ScopedEnv() {
    if (m_had) setenv(m_name, m_old.c_str(), 1);
    else unsetenv(m_name);
  }

 private:
  const char* m_name;
  std::string m_old;
  bool m_had = false;
};

class VectorLoadsEnv {
 public:
  explicit VectorLoadsEnv(const char* value) {
    if (const char* old = std::getenv(kName)) m_old = old, m_had = true;
    setenv(kName, value, 1);
  }
  ~VectorLoadsEnv() {
    if (m_had) setenv(kName, m_old.c_str(), 1);
    else unsetenv(kName);
  }

 private:
  static constexpr const char* kName = "RENDERGIRL_VECTOR_LOADS";
  std::string m_old;
  bool m_had = false;
};

TEST(DeviceVectorLoads, SameHitsAsFieldReadsInEveryMode) {
  RG_REQUIRE_RENDERER(shared);
  Scene scene;
  LoadObj(test::BundledScene("stanford_bunny/stanford-bunny.obj"), scene);
  const Camera camera = FrameBounds(scene.WorldBounds(), 40.0f, 1.0f);
  SnapshotBuilder builder;
  const BvhMode modes[] = {BvhMode::Sah, BvhMode::Ordered, BvhMode::Paper};
  std::vector<RgHit> hits[2][3];
  std::vector<RgRay> rays[3];
  for (int m = 0; m < 3; ++m)  // paper mode tests every triangle a ray's object box admits: fewer rays
    rays[m] = PixelCentreRays(camera, modes[m] == BvhMode::Paper ? 24 : 96, modes[m] == BvhMode::Paper ? 24 : 96);
  for (int vector = 0; vector < 2; ++vector) {
    VectorLoadsEnv env(vector ? "1" : "0");
    Renderer r;
    r.Open(shared->Device().name);
    for (int m = 0; m < 3; ++m) hits[vector][m] = r.Trace(builder.Build(scene, modes[m]), rays[m]);
    r.Shutdown();
  }
  for (int m = 0; m < 3; ++m) {
    SCOPED_TRACE(BvhModeName(modes[m]));
    ASSERT_EQ(hits[0][m].size(), hits[1][m].size());
    size_t differ = 0, hit = 0;
    for (size_t i = 0; i < rays[m].size(); ++i) {
      differ += !SameHit(hits[0][m][i], hits[1][m][i]);
      hit += hits[0][m][i].triangle != RG_INVALID_ID;
    }
    EXPECT_GT(hit, rays[m].size() / 8) << "the camera must see the bunny";
    EXPECT_EQ(differ, 0u) << "16-byte loads and field reads traced different hits";
  }
}

TEST(DevicePinnedReadback, SameFrameAsAPlainRead) {
  RG_REQUIRE_RENDERER(shared);
  Scene scene;
  LoadObj(test::BundledScene("teapot/teapot.obj"), scene);
  const Camera camera = FrameBounds(scene.WorldBounds(), 40.0f, 1.0f);
  scene.AddLight(DefaultLight(camera, scene.WorldBounds()));
  SnapshotBuilder builder;
  const SceneSnapshot snap = builder.Build(scene, BvhMode::Sah);
  RenderSettings s;
  s.width = 40;
  s.height = 30;
  s.spp = 3;  // 1/3 is inexact: the division must be the host's to the bit
  Frame frames[2];
  for (int pinned = 0; pinned < 2; ++pinned) {
    ScopedEnv env("RENDERGIRL_PINNED_READBACK", pinned ? "1" : "0");
    Renderer r;
    r.Open(shared->Device().name);
    frames[pinned] = r.Render(snap, camera, s);
    Frame again = r.Render(snap, camera, s);  // the staging buffer is reused
    EXPECT_EQ(0, std::memcmp(again.rgba.data(), frames[pinned].rgba.data(), again.rgba.size() * sizeof(float)));
    r.Shutdown();
  }
  ASSERT_EQ(frames[0].rgba.size(), frames[1].rgba.size());
  EXPECT_TRUE(frames[0].complete && frames[1].complete);
  EXPECT_EQ(0, std::memcmp(frames[0].rgba.data(), frames[1].rgba.data(), frames[0].rgba.size() * sizeof(float)));
  double sum = 0.0;
  for (float v : frames[0].rgba) sum += v;
  EXPECT_GT(sum, 0.0) << "the frame must not be black";
}

}  // namespace
}  // namespace rg
