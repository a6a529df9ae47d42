// SPDX-License-Identifier: LGPL-3.0-or-later
// One frame split over several devices (two contexts on the test device by
// default, RG_TEST_MULTI_DEVICE for others, e.g. "gpu,cpu"): the image is the
// one-device image whatever the split, a device failing mid-frame loses no
// rows, cancel and progress span the devices, sub-devices (DEVICE/N) work.
#include <gtest/gtest.h>
#include <rendergirl/defaults.h>
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/frame.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/renderer.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "device/cl_handle.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

/// The multi-device spec under test: RG_TEST_MULTI_DEVICE (e.g. "gpu,cpu" on a
/// GPU host), else two contexts on the device RG_TEST_DEVICE names ("0,0").
std::string MultiSpec() {
  if (const char* s = std::getenv("RG_TEST_MULTI_DEVICE"); s && *s) return s;
  const char* one = std::getenv("RG_TEST_DEVICE");
  const std::string index = std::to_string(SelectDevice(ListDevices(), one ? one : ""));
  return index + "," + index;
}

/// True when every device `spec` names is of one type (then images must be bit-identical).
bool OneKind(const std::string& spec) {
  const auto devices = ListDevices();
  const auto choices = SelectDevices(devices, spec);
  return std::all_of(choices.begin(), choices.end(),
                     [&](const DeviceChoice& c) { return devices[c.index].type == devices[choices[0].index].type; });
}

/// The Cornell box with its camera and light inside (as in device_render_test).
struct MultiScene {
  Scene scene;
  Camera camera;
  SnapshotBuilder builder;
  SceneSnapshot snapshot;
};

void LoadCornell(MultiScene& out) {
  std::string path = BundledScene("cornell_box/cornell_box.obj");
  if (!std::filesystem::exists(path)) path = SharedScene("cornell_box/cornell_box.obj");
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  LoadObj(path, out.scene);
  const Bounds b = out.scene.WorldBounds();
  const Vec3 centre = b.Centre();
  out.camera = Camera{centre + Vec3{0.0f, 0.0f, 0.45f * b.Extent().z}, centre, {0.0f, 1.0f, 0.0f}, 70.0f};
  out.scene.ClearLights();
  Light light;
  light.position = centre + Vec3{0.0f, 0.4f * b.Extent().y, 0.0f};
  light.intensity = AutoPointIntensity(light.position, b);
  out.scene.AddLight(light);
  out.snapshot = out.builder.Build(out.scene, BvhMode::Sah);
}

/// 64 x 48 at 2 spp with every AOV: quick on two CPU cores.
RenderSettings SmallSettings() {
  RenderSettings s;
  s.width = 64;
  s.height = 48;
  s.spp = 2;
  s.maxDepth = 4;
  s.aovs = kAovDepth | kAovNormal | kAovObject | kAovTriangle;
  return s;
}

/// Devices of one kind: every float bit-identical. Mixed GPU and CPU: the
/// tolerance of the GPU-against-CPU tests (device_render_test): colour within
/// 1e-3 of max(1, value), depth, object and triangle identical, normals 1e-6.
void ExpectSameImage(const Frame& got, const Frame& want, bool exact) {
  ASSERT_EQ(got.width, want.width);
  ASSERT_EQ(got.height, want.height);
  ASSERT_EQ(got.rgba.size(), want.rgba.size());
  ASSERT_EQ(got.depth.size(), want.depth.size());
  ASSERT_EQ(got.normal.size(), want.normal.size());
  ASSERT_EQ(got.object, want.object);
  ASSERT_EQ(got.triangle, want.triangle);
  size_t differ = 0;
  double worst = 0.0;
  for (size_t i = 0; i < want.rgba.size(); ++i) {
    if (exact) {
      differ += std::memcmp(&got.rgba[i], &want.rgba[i], sizeof(float)) != 0;
    } else {
      const double d = std::fabs(static_cast<double>(got.rgba[i]) - want.rgba[i]) /
                       std::max(1.0, std::fabs(static_cast<double>(want.rgba[i])));
      worst = std::max(worst, d);
      differ += d > 1e-3;
    }
  }
  EXPECT_EQ(differ, 0u) << "colour channels that differ (worst relative difference " << worst << ")";
  for (size_t i = 0; i < want.depth.size(); ++i)
    ASSERT_EQ(std::memcmp(&got.depth[i], &want.depth[i], sizeof(float)), 0) << "depth of pixel " << i;
  for (size_t i = 0; i < want.normal.size(); ++i) {
    if (exact) ASSERT_EQ(std::memcmp(&got.normal[i], &want.normal[i], sizeof(float)), 0) << "normal " << i / 3;
    else ASSERT_NEAR(got.normal[i], want.normal[i], 1e-6f) << "normal of pixel " << i / 3;
  }
}

bool HaveDevice() { return !ListDevices().empty(); }

// Collects log lines (thread-safe: device threads log too) while alive.
class LogCapture {
 public:
  LogCapture() {
    SetLogSink([this](LogLevel level, std::string_view line) {
      std::lock_guard lock(m_mutex);
      if (level >= LogLevel::Warning) m_lines.emplace_back(line);
    });
  }
  ~LogCapture() { SetLogSink({}); }
  std::string Joined() {
    std::lock_guard lock(m_mutex);
    std::string all;
    for (const auto& l : m_lines) all += l + "\n";
    return all;
  }

 private:
  std::mutex m_mutex;
  std::vector<std::string> m_lines;
};

// The split renderer and a one-device renderer on the first device it names,
// opened once for the suite (kernels load from the disk cache after the first).
class DeviceMulti : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!HaveDevice()) return;
    s_multi = new Renderer();
    s_one = new Renderer();
    const std::string spec = MultiSpec();
    s_multi->Open(spec);
    const auto choices = SelectDevices(ListDevices(), spec);
    s_one->Open(std::to_string(choices.front().index));
    s_exact = OneKind(spec);
    std::cout << "[ devices  ] " << spec << ":";
    for (const auto& d : s_multi->Devices()) std::cout << " [" << d.name << "]";
    std::cout << (s_exact ? " (one kind: bit-identical)" : " (mixed: GPU-against-CPU tolerance)") << "\n";
  }
  static void TearDownTestSuite() {
    for (Renderer* r : {s_multi, s_one})
      if (r) r->Shutdown();
    delete s_multi;
    delete s_one;
    s_multi = s_one = nullptr;
  }
  void SetUp() override {
    if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
    ASSERT_NO_FATAL_FAILURE(LoadCornell(m_scene));
    // A test that lost a device gets it back.
    if (s_multi->Devices().size() < 2) s_multi->Open(MultiSpec());
    ASSERT_GE(s_multi->Devices().size(), 2u);
    s_multi->SetDeviceSplit({});
    m_reference = s_one->Render(m_scene.snapshot, m_scene.camera, SmallSettings());
    ASSERT_TRUE(m_reference.complete);
  }
  Frame RenderSplit(const DeviceSplit& split, const RenderSettings& s = SmallSettings()) {
    s_multi->SetDeviceSplit(split);
    return s_multi->Render(m_scene.snapshot, m_scene.camera, s);
  }

  static Renderer* s_multi;
  static Renderer* s_one;
  static bool s_exact;
  MultiScene m_scene;
  Frame m_reference;
};

Renderer* DeviceMulti::s_multi = nullptr;
Renderer* DeviceMulti::s_one = nullptr;
bool DeviceMulti::s_exact = true;

TEST_F(DeviceMulti, EverySplitGivesTheOneDeviceImage) {
  const uint32_t h = SmallSettings().height;
  struct Case {
    const char* name;
    DeviceSplit split;
  };
  const std::vector<Case> cases = {
      {"balanced by speed", {}},
      {"bands of 1 and 5 rows", {{1, 5}, {}}},
      {"bands of 7 rows", {{7, 7}, {}}},
      {"halves", {{}, {h / 2, h - h / 2}}},
      {"1 row against the rest", {{}, {1, h - 1}}},
      {"the rest in 3-row bands against 5 rows", {{3, 0}, {h - 5, 5}}},
      {"everything on the second device", {{}, {0, h}}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Frame f = RenderSplit(c.split);
    ASSERT_TRUE(f.complete);
    ExpectSameImage(f, m_reference, s_exact);
    const RenderStats& st = s_multi->LastStats();
    ASSERT_EQ(st.devices.size(), 2u);
    EXPECT_EQ(st.devices[0].rows + st.devices[1].rows, h);
    EXPECT_EQ(st.devices[0].samples + st.devices[1].samples, uint64_t{64} * h * 2);
    EXPECT_EQ(st.primaryRays, uint64_t{64} * h * 2);
    EXPECT_FALSE(st.devices[0].failed || st.devices[1].failed);
    if (!c.split.rowShares.empty()) {
      EXPECT_EQ(st.devices[0].rows, c.split.rowShares[0]);
      EXPECT_EQ(st.devices[1].rows, c.split.rowShares[1]);
    }
    std::cout << "[ split    ] " << c.name << ": rows " << st.devices[0].rows << " + " << st.devices[1].rows
              << ", bands " << st.devices[0].bands << " + " << st.devices[1].bands << "\n";
  }
}

TEST_F(DeviceMulti, RayCountsAddUpOverDevices) {
  RenderSettings s = SmallSettings();
  s.countRays = true;
  s_one->Render(m_scene.snapshot, m_scene.camera, s);
  const RenderStats one = s_one->LastStats();
  RenderSplit({{2, 3}, {}}, s);
  const RenderStats& split = s_multi->LastStats();
  EXPECT_EQ(split.primaryRays, one.primaryRays);
  EXPECT_EQ(split.shadowRays, one.shadowRays);
  EXPECT_EQ(split.secondaryRays, one.secondaryRays);
  EXPECT_GT(one.shadowRays, 0u);
}

TEST_F(DeviceMulti, ProgressIsReportedOnTheCallersThreadAndReachesOne) {
  s_multi->SetDeviceSplit({{2, 2}, {}});
  const auto caller = std::this_thread::get_id();
  std::vector<float> seen;
  bool otherThread = false;
  const Frame f = s_multi->Render(m_scene.snapshot, m_scene.camera, SmallSettings(), [&](float p) {
    otherThread |= std::this_thread::get_id() != caller;
    seen.push_back(p);
  });
  ASSERT_TRUE(f.complete);
  EXPECT_FALSE(otherThread);
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_FLOAT_EQ(seen.back(), 1.0f);
  EXPECT_GT(seen.front(), 0.0f);
}

TEST_F(DeviceMulti, ProgressThatThrowsStopsEveryDeviceAndPropagates) {
  s_multi->SetDeviceSplit({{1, 1}, {}});
  EXPECT_THROW(s_multi->Render(m_scene.snapshot, m_scene.camera, SmallSettings(),
                               [](float) { throw Error("stop from the progress callback"); }),
               Error);
  ASSERT_EQ(s_multi->Devices().size(), 2u) << "a host-side error releases no device";
  ExpectSameImage(RenderSplit({}), m_reference, s_exact);
}

// Device 1 owns rows 24-47 in 8-row bands. It renders its first band, then a
// kernel launch fails in the second (after its AOV launch and one of its two
// samples): that band and the third go to device 0, the frame is complete and
// the same, the warning names device 1.
TEST_F(DeviceMulti, DeviceFailingMidFrameLosesNoRows) {
  const uint32_t h = SmallSettings().height;
  const std::string failing = s_multi->Devices()[1].name;
  LogCapture log;
  cl::InjectFailureOn(1, "clEnqueueNDRangeKernel", CL_OUT_OF_RESOURCES, /*skip=*/5);
  const Frame f = RenderSplit({{0, 8}, {h / 2, h / 2}});
  cl::InjectFailure("clEnqueueNDRangeKernel", CL_SUCCESS, 0);
  ASSERT_TRUE(f.complete);
  ExpectSameImage(f, m_reference, s_exact);
  const RenderStats& st = s_multi->LastStats();
  ASSERT_EQ(st.devices.size(), 2u);
  EXPECT_TRUE(st.devices[1].failed);
  EXPECT_EQ(st.devices[1].rows, 8u) << "its first band was finished before the failure";
  EXPECT_EQ(st.devices[0].rows, h - 8);
  EXPECT_EQ(st.primaryRays, uint64_t{64} * h * 2) << "lost samples are not counted twice";
  const std::string lines = log.Joined();
  EXPECT_NE(lines.find("device [1] " + failing + " failed mid-frame"), std::string::npos) << lines;
  EXPECT_NE(lines.find("CL_OUT_OF_RESOURCES"), std::string::npos) << lines;
  ASSERT_EQ(s_multi->Devices().size(), 1u) << "the failed device was released";
  // The remaining device renders on its own.
  ExpectSameImage(RenderSplit({}), m_reference, s_exact);
}

TEST_F(DeviceMulti, ReadBackFailureOnTheFirstDeviceLosesNoRows) {
  LogCapture log;
  cl::InjectFailureOn(0, "clEnqueueReadBuffer", CL_DEVICE_NOT_AVAILABLE, /*skip=*/1);
  const Frame f = RenderSplit({{4, 4}, {}});
  cl::InjectFailure("clEnqueueReadBuffer", CL_SUCCESS, 0);
  ASSERT_TRUE(f.complete);
  ExpectSameImage(f, m_reference, s_exact);
  EXPECT_TRUE(s_multi->LastStats().devices[0].failed);
  EXPECT_NE(log.Joined().find("device [0]"), std::string::npos) << log.Joined();
  ASSERT_EQ(s_multi->Devices().size(), 1u);
}

TEST_F(DeviceMulti, EveryDeviceFailingThrowsAndReleasesEverything) {
  LogCapture log;
  s_multi->Shutdown();
  const int64_t memory = cl::Memory::Live(), queues = cl::Queue::Live(), contexts = cl::Context::Live();
  s_multi->Open(MultiSpec());
  ExpectSameImage(RenderSplit({}), m_reference, s_exact);
  cl::InjectFailure("clEnqueueNDRangeKernel", CL_OUT_OF_RESOURCES, 1000);
  Error caught("none");
  try {
    RenderSplit({{4, 4}, {}});
  } catch (const Error& e) {
    caught = e;
  }
  cl::InjectFailure("clEnqueueNDRangeKernel", CL_SUCCESS, 0);
  EXPECT_EQ(caught.ClCode(), CL_OUT_OF_RESOURCES) << caught.what();
  EXPECT_FALSE(s_multi->IsOpen());
  EXPECT_EQ(cl::Memory::Live(), memory) << "no buffer outlives the devices";
  EXPECT_EQ(cl::Queue::Live(), queues);
  EXPECT_EQ(cl::Context::Live(), contexts);
  s_multi->Open(MultiSpec());
  ExpectSameImage(RenderSplit({}), m_reference, s_exact);
}

// Another thread cancels once the first band has been reported: every device
// stops within a launch, each row shows either its band's samples so far,
// divided by their count, or none, and the renderer renders the whole image
// again afterwards.
TEST_F(DeviceMulti, CancelFromAnotherThreadStopsEveryDevice) {
  RenderSettings s = SmallSettings();
  s.spp = 256;  // far more work than the cancel lets through
  s.aovs = kAovNone;
  s_multi->SetDeviceSplit({{1, 1}, {}});
  std::promise<void> started, cancelled;
  std::thread canceller([&] {
    started.get_future().wait();
    s_multi->Cancel();
    cancelled.set_value();
  });
  bool first = true;
  const Frame f = s_multi->Render(m_scene.snapshot, m_scene.camera, s, [&](float) {
    if (!first) return;
    first = false;
    started.set_value();
    cancelled.get_future().wait();
  });
  canceller.join();
  EXPECT_FALSE(f.complete);
  const RenderStats& st = s_multi->LastStats();
  EXPECT_LT(st.primaryRays, uint64_t{64} * 48 * 256 / 2) << "cancel came within a few launches";
  EXPECT_GT(st.devices[0].samples + st.devices[1].samples, 0u);
  size_t rendered = 0;
  for (uint32_t y = 0; y < 48; ++y) {
    const float alpha = f.rgba[(static_cast<size_t>(y) * 64) * 4 + 3];
    // A band stopped after n samples holds alpha n * (1 / n) in float, which
    // is 1 or, for 38 of the n up to 256 (41, 47, 55, ...), 1 - 2^-24.
    const bool resolved = alpha == 1.0f || alpha == 1.0f - 0x1p-24f;
    EXPECT_TRUE(alpha == 0.0f || resolved) << "row " << y << " alpha " << alpha;
    rendered += resolved;
  }
  EXPECT_LT(rendered, 48u);
  EXPECT_EQ(s_multi->Devices().size(), 2u);
  const Frame again = RenderSplit({});
  ASSERT_TRUE(again.complete);
  ExpectSameImage(again, m_reference, s_exact);
}

TEST_F(DeviceMulti, SubDevicesOfOneCpuGiveTheSameImage) {
  const DeviceInfo first = s_one->Device();
  if (first.type != "cpu" || first.computeUnits < 2)
    GTEST_SKIP() << first.name << " is not a CPU device of two or more compute units (partitioning is for CPUs)";
  Renderer halves;
  halves.Open(std::to_string(first.index) + "/2");
  ASSERT_EQ(halves.Devices().size(), 2u);
  EXPECT_NE(halves.Devices()[0].name.find("(1/2)"), std::string::npos) << halves.Devices()[0].name;
  EXPECT_EQ(halves.Devices()[0].computeUnits, first.computeUnits / 2);
  halves.SetDeviceSplit({{3, 2}, {}});
  const Frame f = halves.Render(m_scene.snapshot, m_scene.camera, SmallSettings());
  ASSERT_TRUE(f.complete);
  ExpectSameImage(f, m_reference, true);
  halves.Shutdown();
}

TEST_F(DeviceMulti, FrameTooLargeForEveryDeviceIsRefusedBeforeAllocating) {
  // Both devices get the limit: the frame is refused with the sizes, before
  // anything is allocated, and both stay open.
  s_multi->SetMemoryLimit(1ull << 20);
  RenderSettings big = SmallSettings();
  big.width = 1024;
  big.height = 1024;
  const int64_t before = cl::Memory::Live();
  Error caught("none");
  try {
    s_multi->Render(m_scene.snapshot, m_scene.camera, big);
  } catch (const Error& e) {
    caught = e;
  }
  s_multi->SetMemoryLimit(0);
  EXPECT_NE(std::string(caught.what()).find("1.0 MiB"), std::string::npos) << caught.what();
  EXPECT_EQ(caught.ClCode(), 0);
  EXPECT_EQ(cl::Memory::Live(), before);
  EXPECT_EQ(s_multi->Devices().size(), 2u);
  ExpectSameImage(RenderSplit({}), m_reference, s_exact);
}

TEST_F(DeviceMulti, BadSplitIsRefused) {
  EXPECT_THROW(RenderSplit({{}, {10, 10}}), Error);
  EXPECT_THROW(RenderSplit({{}, {48}}), Error);
  ASSERT_EQ(s_multi->Devices().size(), 2u);
}
}  // namespace
}  // namespace rg::test
