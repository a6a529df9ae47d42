// SPDX-License-Identifier: LGPL-3.0-or-later
// Kernel programs: the on-disk cache, the development override directory and
// compiler errors reported with the compiler's log.
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/renderer.h>

#include "support/io_test_util.h"
#include "support/test_paths.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace rg {
namespace {

namespace fs = std::filesystem;


std::string DeviceSpec() {
  const char* spec = std::getenv("RG_TEST_DEVICE");
  return spec ? spec : "";
}

TEST(ProgramCache, SecondOpenLoadsTheCachedBinary) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  std::string dir = test::TempDir("program_cache");
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", dir);
  Renderer first;
  first.Open(DeviceSpec());
  EXPECT_FALSE(first.KernelsFromCache());
  first.Shutdown();
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".bin") ++files;
  EXPECT_EQ(files, 1u);
  Renderer second;
  second.Open(DeviceSpec());
  EXPECT_TRUE(second.KernelsFromCache());
  // The cached program must still work: probe the layout through it.
  EXPECT_FALSE(second.ProbeLayout().empty());
  second.Shutdown();
}

TEST(ProgramCache, ChangedSourceIsNotServedFromCache) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  std::string dir = test::TempDir("program_cache_changed");
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", dir);
  std::string kernels = test::TempDir("kernel_override_changed");
  fs::copy(fs::path(test::SourceDir()) / "kernels", kernels, fs::copy_options::recursive);
  test::ScopedEnv override("RENDERGIRL_KERNEL_DIR", kernels);
  Renderer a;
  a.Open(DeviceSpec());
  a.Shutdown();
  {
    std::ofstream out(fs::path(kernels) / "rg_render.cl", std::ios::app);
    out << "\n/* a comment changes the key */\n";
  }
  Renderer b;
  b.Open(DeviceSpec());
  EXPECT_FALSE(b.KernelsFromCache());
  b.Shutdown();
}

TEST(ProgramBuild, CompilerErrorsComeBackWithTheLog) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", "off");
  std::string kernels = test::TempDir("kernel_override_broken");
  fs::copy(fs::path(test::SourceDir()) / "kernels", kernels, fs::copy_options::recursive);
  {
    std::ofstream out(fs::path(kernels) / "rg_render.cl", std::ios::app);
    out << "\n__kernel void rg_broken(void) { this_is_not_declared = 1; }\n";
  }
  test::ScopedEnv override("RENDERGIRL_KERNEL_DIR", kernels);
  Renderer r;
  std::string message = test::ErrorMessage([&] { r.Open(DeviceSpec()); });
  EXPECT_NE(message.find("kernel build failed"), std::string::npos) << message;
  EXPECT_NE(message.find("this_is_not_declared"), std::string::npos) << message;
  EXPECT_FALSE(r.IsOpen());
}

TEST(ProgramBuild, MissingOverrideFileIsNamed) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  std::string kernels = test::TempDir("kernel_override_empty");
  test::ScopedEnv override("RENDERGIRL_KERNEL_DIR", kernels);
  Renderer r;
  std::string message = test::ErrorMessage([&] { r.Open(DeviceSpec()); });
  EXPECT_NE(message.find("rg_render.cl"), std::string::npos) << message;
}

}  // namespace
}  // namespace rg
