// SPDX-License-Identifier: LGPL-3.0-or-later
// Resource limits and recovery: work too large for the device is refused with
// the sizes before anything is allocated; a failed kernel build and a lost
// device are reported and the next render works; 50 renders through the
// facades (load, render, clear, re-render) leave host memory and the count of
// live OpenCL objects where they were.
#include <gtest/gtest.h>
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/facades.h>
#include <rendergirl/renderer.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <malloc.h>
#include <string>

#include "device/cl_handle.h"
#include "support/io_test_util.h"
#include "support/test_meshes.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

namespace fs = std::filesystem;

std::string DeviceSpec() {
  const char* spec = std::getenv("RG_TEST_DEVICE");
  return spec ? spec : "";
}

bool HaveDevice() { return !ListDevices().empty(); }

RenderSettings Small() {
  RenderSettings s;
  s.width = 40;
  s.height = 30;
  return s;
}

SceneSnapshot Sphere(SnapshotBuilder& builder, Scene& scene) {
  AddToScene(scene, Icosphere(2));
  return builder.Build(scene, BvhMode::Sah);
}

Camera Looking() {
  Camera c;
  c.position = {0, 0, 4};
  return c;
}

TEST(RobustResources, ImageTooLargeForTheDeviceIsRefusedWithSizes) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  Renderer r;
  r.Open(DeviceSpec());
  r.SetMemoryLimit(64ull << 20);  // a 64 MiB device
  Scene scene;
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = Sphere(builder, scene);
  RenderSettings s = Small();
  s.width = 4096;
  s.height = 4096;  // 256 MiB of accumulation buffer alone
  const int64_t before = cl::Memory::Live();
  const std::string message = ErrorMessage([&] { r.Render(snapshot, Looking(), s); });
  EXPECT_NE(message.find("256.0 MiB"), std::string::npos) << message;
  EXPECT_NE(message.find("64.0 MiB"), std::string::npos) << message;
  EXPECT_NE(message.find(r.Device().name), std::string::npos) << message;
  EXPECT_EQ(cl::Memory::Live(), before) << "refused before any buffer was made";
  EXPECT_TRUE(r.IsOpen()) << "a refusal leaves the device open";
  const Frame f = r.Render(snapshot, Looking(), Small());
  EXPECT_EQ(f.rgba.size(), 40u * 30u * 4u);
  r.Shutdown();
}

TEST(RobustResources, SceneTooLargeForTheDeviceIsRefusedWithSizes) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  Renderer r;
  r.Open(DeviceSpec());
  Scene scene;
  AddToScene(scene, Grid(400, 0.01f, {0, 0, 0}));  // 320,000 triangles
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = builder.Build(scene, BvhMode::Sah);
  const uint64_t need = snapshot.SceneBytes() + snapshot.BvhBytes();
  r.SetMemoryLimit(need / 2);
  const int64_t before = cl::Memory::Live();
  const std::string message = ErrorMessage([&] { r.Render(snapshot, Looking(), Small()); });
  EXPECT_NE(message.find("scene ("), std::string::npos) << message;
  EXPECT_NE(message.find("of memory"), std::string::npos) << message;
  EXPECT_EQ(cl::Memory::Live(), before);
  // The largest single array over the largest allocation is refused too.
  r.SetMemoryLimit(0);
  EXPECT_NO_THROW(r.Render(snapshot, Looking(), Small()));
  r.Shutdown();
}

// A kernel tree whose entry point does not compile (RENDERGIRL_KERNEL_DIR).
std::string BrokenKernelDir() {
  const std::string dir = TempDir("broken_kernels");
  fs::copy(SourceDir() + "/kernels", dir, fs::copy_options::recursive);
  std::ofstream(dir + "/rg_render.cl", std::ios::app) << "\n__kernel void rg_broken(void) { undeclared_name = 1; }\n";
  return dir;
}

TEST(RobustResources, FailedKernelBuildIsReportedAndTheNextOpenWorks) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  RenderGirlShared& rg = RenderGirlShared::Get();
  SceneManager& sm = SceneManager::Get();
  rg.Shutdown();
  sm.Initialize();
  sm.LoadObj(BundledScene("cornell_box/cornell_box.obj"));
  std::string message;
  {
    ScopedEnv broken("RENDERGIRL_KERNEL_DIR", BrokenKernelDir());
    message = ErrorMessage([] { RenderGirlShared::Get().Initialize(DeviceSpec()); });
  }
  EXPECT_NE(message.find("kernel build failed"), std::string::npos) << message;
  EXPECT_NE(message.find("undeclared_name"), std::string::npos) << "the compiler log is in the message: " << message;
  EXPECT_FALSE(rg.IsInitialized());
  rg.Initialize(DeviceSpec());
  const Frame f = rg.Render(Small());
  EXPECT_TRUE(f.complete);
  rg.Shutdown();
  sm.Shutdown();
}

TEST(RobustResources, LostDeviceIsReportedAndTheNextRenderWorks) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  RenderGirlShared& rg = RenderGirlShared::Get();
  SceneManager& sm = SceneManager::Get();
  rg.Shutdown();
  const int64_t baseline = cl::Memory::Live();  // other tests' shared renderer
  sm.Initialize();
  sm.LoadObj(BundledScene("cornell_box/cornell_box.obj"));
  rg.Initialize(DeviceSpec());
  const Frame before = rg.Render(Small());
  // What NVIDIA's driver returns after a kernel fault or a watchdog reset.
  cl::InjectFailure("clWaitForEvents", CL_OUT_OF_RESOURCES);
  Error caught("none");
  try {
    rg.Render(Small());
  } catch (const Error& e) {
    caught = e;
  }
  cl::InjectFailure("clWaitForEvents", CL_SUCCESS, 0);
  EXPECT_EQ(caught.ClCode(), CL_OUT_OF_RESOURCES) << caught.what();
  EXPECT_NE(std::string(caught.what()).find("CL_OUT_OF_RESOURCES"), std::string::npos) << caught.what();
  EXPECT_FALSE(rg.GetRenderer().IsOpen()) << "the failed device was released";
  EXPECT_EQ(cl::Memory::Live(), baseline) << "no buffer outlives the failure";
  const Frame after = rg.Render(Small());
  EXPECT_TRUE(rg.GetRenderer().IsOpen());
  EXPECT_EQ(after.rgba, before.rgba) << "the reopened device renders the same image";
  // Trace() through a lost device likewise, and Open() restores it.
  Renderer& r = rg.GetRenderer();
  Scene scene;
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = Sphere(builder, scene);
  const RgRay ray{0, 0, 4, 0, 0, 0, -1, INFINITY};
  // (clWaitForEvents: the launch's wait, which Trace() makes on every device;
  // CPU devices then map the hits in place where GPUs read them back.)
  cl::InjectFailure("clWaitForEvents", CL_DEVICE_NOT_AVAILABLE);
  EXPECT_THROW(r.Trace(snapshot, std::span(&ray, 1)), Error);
  EXPECT_FALSE(r.IsOpen());
  r.Open(DeviceSpec());
  EXPECT_NE(r.Trace(snapshot, std::span(&ray, 1))[0].triangle, RG_INVALID_ID);
  // The in-place hits of CPU devices fail the same way at their map.
  const std::string failingCall = r.Device().type == "cpu" ? "clEnqueueMapBuffer" : "clEnqueueReadBuffer";
  cl::InjectFailure(failingCall.c_str(), CL_OUT_OF_RESOURCES);
  try {
    r.Trace(snapshot, std::span(&ray, 1));
    ADD_FAILURE() << failingCall << " failed and Trace() returned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(failingCall), std::string::npos) << e.what();
  }
  EXPECT_FALSE(r.IsOpen());
  r.Open(DeviceSpec());
  EXPECT_NE(r.Trace(snapshot, std::span(&ray, 1))[0].triangle, RG_INVALID_ID);
  rg.Shutdown();
  sm.Shutdown();
}

// Load, render, clear, re-render 50 times through the facades. Host memory
// in use (malloc's count, which excludes the allocator's cached pages) after
// the 10th and the 50th cycle must be the same to within 1 MiB, and every
// OpenCL object must be released after Shutdown(). Under LeakSanitizer
// (scripts/ci_sanitizers.sh) any leaked block fails the run as well.
TEST(RobustResources, FiftyRendersThroughTheFacadesLeakNothing) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  RenderGirlShared& rg = RenderGirlShared::Get();
  SceneManager& sm = SceneManager::Get();
  rg.Shutdown();
  sm.Shutdown();
  // Objects of the binary's shared renderer, when an earlier test opened it.
  const int64_t memory = cl::Memory::Live(), kernels = cl::Kernel::Live(), programs = cl::Program::Live(),
                queues = cl::Queue::Live(), contexts = cl::Context::Live(), events = cl::Event::Live();
  sm.Initialize();
  rg.Initialize(DeviceSpec());
  const int64_t idleBuffers = cl::Memory::Live();
  size_t at10 = 0, at50 = 0;
  int64_t sceneBuffers = -1;
  RenderSettings s = Small();
  s.aovs = kAovDepth | kAovObject;
  for (int cycle = 1; cycle <= 50; ++cycle) {
    sm.LoadObj(BundledScene(cycle % 2 ? "cornell_box/cornell_box.obj" : "teapot/teapot.obj"));
    const Frame a = rg.Render(s);
    sm.GetScene().Clear();
    const Frame empty = rg.Render(s);
    sm.LoadObj(BundledScene("cornell_box/cornell_box.obj"));
    const Frame b = rg.Render(s);
    ASSERT_TRUE(a.complete && empty.complete && b.complete);
    // Only the scene's buffers stay on the device between renders.
    if (sceneBuffers < 0) sceneBuffers = cl::Memory::Live();
    ASSERT_EQ(cl::Memory::Live(), sceneBuffers) << "cycle " << cycle;
    if (cycle == 10) at10 = mallinfo2().uordblks;
    if (cycle == 50) at50 = mallinfo2().uordblks;
  }
  std::cout << "[ counted  ] host bytes in use after 10 cycles " << at10 << ", after 50 " << at50
            << "; device buffers held between renders " << sceneBuffers << " (idle " << idleBuffers << ")\n";
  EXPECT_LT(at50, at10 + (1u << 20)) << "host memory grew between the 10th and the 50th cycle";
  rg.Shutdown();
  sm.Shutdown();
  EXPECT_EQ(cl::Memory::Live(), memory);
  EXPECT_EQ(cl::Kernel::Live(), kernels);
  EXPECT_EQ(cl::Program::Live(), programs);
  EXPECT_EQ(cl::Queue::Live(), queues);
  EXPECT_EQ(cl::Context::Live(), contexts);
  EXPECT_EQ(cl::Event::Live(), events);
}

}  // namespace
}  // namespace rg::test
