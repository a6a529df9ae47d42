// SPDX-License-Identifier: LGPL-3.0-or-later
// A front end's threads on the facades: a worker renders while the UI thread
// polls Progress(), asks to Cancel(), and shuts down under a running render.
// Meant to run under ThreadSanitizer (scripts/ci_sanitizers.sh builds it so),
// which fails the run on any data race; the assertions hold without it too.
#include <gtest/gtest.h>
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/facades.h>
#include <rendergirl/renderer.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <vector>

#include "support/test_paths.h"

namespace rg::test {
namespace {

std::string DeviceSpec() {
  const char* spec = std::getenv("RG_TEST_DEVICE");
  return spec ? spec : "";
}

RenderSettings Slow() {
  RenderSettings s;
  s.width = 160;
  s.height = 120;
  s.spp = 64;  // many launches, so the UI thread sees it in progress
  return s;
}

TEST(RobustConcurrency, WorkerRendersWhileTheUiThreadPollsAndCancels) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  RenderGirlShared& rg = RenderGirlShared::Get();
  SceneManager& sm = SceneManager::Get();
  sm.Initialize();
  sm.LoadObj(BundledScene("cornell_box/cornell_box.obj"));
  rg.Initialize(DeviceSpec());

  // First a render left to finish: progress rises monotonically to 1.
  std::atomic<bool> done{false};
  std::vector<float> seen;
  Frame full;
  std::thread worker([&] {
    RenderSettings s = Slow();
    s.spp = 4;
    full = rg.Render(s);
    done.store(true);
  });
  while (!done.load()) {
    seen.push_back(rg.Progress());
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  worker.join();
  EXPECT_TRUE(full.complete);
  EXPECT_FLOAT_EQ(rg.Progress(), 1.0f);
  for (size_t i = 1; i < seen.size(); ++i) EXPECT_LE(seen[i - 1], seen[i]) << "progress never goes back";

  // Then one cancelled from the UI thread once it is under way.
  std::atomic<bool> started{false};
  Frame partial;
  std::thread second([&] {
    partial = rg.Render(Slow(), [&](float) { started.store(true); });
  });
  while (!started.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const float atCancel = rg.Progress();
  rg.Cancel();
  second.join();
  EXPECT_FALSE(partial.complete) << "cancelled at " << atCancel;
  EXPECT_LT(rg.Progress(), 1.0f);
  EXPECT_EQ(partial.rgba.size(), 160u * 120u * 4u);

  // Shutdown from the UI thread while a render runs: it cancels and waits.
  started.store(false);
  std::thread third([&] {
    try {
      rg.Render(Slow(), [&](float) { started.store(true); });
    } catch (const Error&) {
      // Only if it had not begun before the shutdown; then it says so.
    }
  });
  while (!started.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  rg.Shutdown();
  third.join();
  EXPECT_FALSE(rg.IsInitialized());

  // The facades are usable again afterwards.
  rg.Initialize(DeviceSpec());
  RenderSettings s = Slow();
  s.spp = 1;
  EXPECT_TRUE(rg.Render(s).complete);
  rg.Shutdown();
  sm.Shutdown();
}

}  // namespace
}  // namespace rg::test
