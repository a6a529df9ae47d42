// SPDX-License-Identifier: LGPL-3.0-or-later
// The console with a device list: `render --device LIST` writes the file a
// one-device render writes, `bench --device LIST` reports each device's share,
// and a bad list is a one-line error.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <rendergirl/device.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "support/run_program.h"
#include "support/test_paths.h"

#ifdef RG_CONSOLE_PATH

namespace rg::test {
namespace {

using Result = ProgramResult;

Result RunConsole(const std::string& args) {
  // One folder per test process: ctest runs them in parallel.
  static const std::string dir = TempDir("multi_cli_" + std::to_string(getpid()));
  return RunProgram(ConsolePath(), args, dir);
}

// Two contexts on the test device, or RG_TEST_MULTI_DEVICE.
std::string Spec() {
  if (const char* s = std::getenv("RG_TEST_MULTI_DEVICE"); s && *s) return s;
  const char* one = std::getenv("RG_TEST_DEVICE");
  const std::string index = std::to_string(SelectDevice(ListDevices(), one ? one : ""));
  return index + "," + index;
}

std::string Scene() {
  std::string quoted = "'";
  quoted += BundledScene("teapot/teapot.obj");
  quoted += "'";
  return quoted;
}

TEST(DeviceMultiConsole, RenderOnTwoDevicesWritesTheOneDeviceFile) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  const char* envOne = std::getenv("RG_TEST_DEVICE");
  const std::string one = std::to_string(SelectDevice(ListDevices(), envOne ? envOne : ""));
  if (std::getenv("RG_TEST_MULTI_DEVICE")) GTEST_SKIP() << "mixed lists are compared with a tolerance in DeviceMulti";
  const std::string dir = TempDir("multi_cli_images");
  const std::string common = " --width 96 --height 64 --spp 2 --aov depth,normal,object,triangle";
  Result a = RunConsole("render " + Scene() + " -o '" + dir + "/one.exr' --device " + one + common);
  Result b = RunConsole("render " + Scene() + " -o '" + dir + "/two.exr' --device '" + Spec() + "'" + common);
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(b.out.find("on 2 devices ("), std::string::npos) << b.out;
  const std::string imageOne = ReadWholeFile(dir + "/one.exr"), imageTwo = ReadWholeFile(dir + "/two.exr");
  ASSERT_GT(imageOne.size(), 1000u);
  EXPECT_TRUE(imageOne == imageTwo) << "the EXR files (colour and every AOV) differ";
}

TEST(DeviceMultiConsole, BenchReportsEachDevicesShare) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Result r = RunConsole("bench " + Scene() + " --width 64 --height 48 --spp 2 --repeat 2 --device '" + Spec() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"device_count\": 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"balance\": "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"sample_share\": "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"primary_rays\": 6144"), std::string::npos) << "64 x 48 x 2 camera rays: " << r.out;
}

TEST(DeviceMultiConsole, BadDeviceListIsOneLineError) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  Result r = RunConsole("render " + Scene() + " -o /tmp/never.png --width 8 --height 8 --device 0,,0");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("error: empty entry in device list '0,,0'", 0), 0u) << r.err;
}

}  // namespace
}  // namespace rg::test

#endif
