// SPDX-License-Identifier: LGPL-3.0-or-later
// The console's contract: exit codes, one-line error messages naming the bad
// file/line/value, outputs written as asked.
#include <rendergirl/image_io.h>

#include "support/io_test_util.h"
#include "support/run_program.h"
#include "support/test_paths.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace rg {
namespace {

#ifndef RG_CONSOLE_PATH
#error "the console tests need the rendergirl target"
#endif

using Result = test::ProgramResult;
using test::ReadWholeFile;

// Runs the console with `args` (already shell-quoted where needed).
Result RunConsole(const std::string& args, const std::string& envPrefix = "") {
  // One folder per test process: ctest runs them in parallel.
  static const std::string dir = test::TempDir("cli_" + std::to_string(getpid()));
  return test::RunProgram(test::ConsolePath(), args, dir, envPrefix);
}

std::string Cornell() { return fmt::format("'{}'", test::BundledScene("cornell_box/cornell_box.obj")); }

// The first line of stderr, which the contract says starts with "error: ".
std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

TEST(ConsoleCli, HelpExitsZeroForEveryCommand) {
  for (const char* cmd : {"--help", "render --help", "devices --help", "info --help", "bench --help"}) {
    Result r = RunConsole(cmd);
    EXPECT_EQ(r.code, 0) << cmd << ": " << r.err;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << cmd;
  }
}

TEST(ConsoleCli, UnknownCommandAndMissingArgumentsExitOne) {
  for (const char* cmd : {"", "paint x.obj", "render", "render scene.obj", "render --width 10"}) {
    Result r = RunConsole(cmd);
    EXPECT_EQ(r.code, 1) << cmd;
    EXPECT_EQ(FirstLine(r.err).rfind("error: ", 0), 0u) << cmd << ": " << r.err;
  }
}

TEST(ConsoleCli, RendersPngAndPrintsSummary) {
  std::string out = test::TempDir("cli_png") + "/cornell.png";
  Result r = RunConsole("render " + Cornell() + " -o '" + out + "' --width 64 --height 48 --camera-pos 278,273,-800 " +
                 "--camera-target 278,273,0 --light point:278,500,280 --device cpu");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("bvh sah"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rays/s"), std::string::npos) << r.out;
  Frame f = ReadPng(out);
  EXPECT_EQ(f.width, 64u);
  EXPECT_EQ(f.height, 48u);
}

TEST(ConsoleCli, ExrCarriesRequestedAovs) {
  std::string out = test::TempDir("cli_exr") + "/cornell.exr";
  Result r = RunConsole("render " + Cornell() + " -o '" + out + "' --width 32 --height 24 --aov depth,normal,object,triangle " +
                 "--camera-pos 278,273,-800 --camera-target 278,273,0");
  ASSERT_EQ(r.code, 0) << r.err;
  Frame f = ReadExr(out);
  ASSERT_EQ(f.depth.size(), 32u * 24u);
  ASSERT_EQ(f.normal.size(), 32u * 24u * 3u);
  ASSERT_EQ(f.object.size(), 32u * 24u);
  ASSERT_EQ(f.triangle.size(), 32u * 24u);
  // The camera looks through the open side at the back wall: the centre hits it.
  size_t centre = 12 * 32 + 16;
  EXPECT_TRUE(std::isfinite(f.depth[centre]));
  EXPECT_LT(f.triangle[centre], 36u);
  EXPECT_LT(f.object[centre], 8u);
}

TEST(ConsoleCli, MissingSceneNamesThePath) {
  Result r = RunConsole("render /nonexistent/scene.obj -o /tmp/x.png");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(FirstLine(r.err).find("/nonexistent/scene.obj"), std::string::npos) << r.err;
}

TEST(ConsoleCli, MalformedObjNamesFileAndLine) {
  std::string dir = test::TempDir("cli_bad_obj");
  std::string path = test::WriteTextFile(dir, "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n");
  Result r = RunConsole("render '" + path + "' -o '" + dir + "/x.png'");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(FirstLine(r.err).find("bad.obj:3"), std::string::npos) << r.err;
  EXPECT_NE(FirstLine(r.err).find("zero"), std::string::npos) << r.err;
}

TEST(ConsoleCli, FaceIndexOutOfRangeNamesTheIndex) {
  std::string dir = test::TempDir("cli_range");
  std::string path = test::WriteTextFile(dir, "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  Result r = RunConsole("render '" + path + "' -o '" + dir + "/x.png'");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(FirstLine(r.err).find("range.obj:4"), std::string::npos) << r.err;
  EXPECT_NE(FirstLine(r.err).find("7"), std::string::npos) << r.err;
}

TEST(ConsoleCli, NonFiniteVerticesWarnAndStillRender) {
  std::string dir = test::TempDir("cli_nan");
  std::string path = test::WriteTextFile(dir, "nan.obj",
                                         "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nv 0 inf 0\n"
                                         "f 1 2 3\nf 1 4 5\n");
  Result r = RunConsole("render '" + path + "' -o '" + dir + "/x.png' --width 16 --height 16");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("non-finite"), std::string::npos) << r.err;
}

TEST(ConsoleCli, EmptySceneRendersTheBackground) {
  std::string dir = test::TempDir("cli_empty");
  std::string path = test::WriteTextFile(dir, "empty.obj", "# nothing here\n");
  Result r = RunConsole("render '" + path + "' -o '" + dir + "/x.exr' --width 8 --height 8 --world 0.25,0.5,0.75");
  ASSERT_EQ(r.code, 0) << r.err;
  Frame f = ReadExr(dir + "/x.exr");
  ASSERT_EQ(f.rgba.size(), 8u * 8u * 4u);
  for (size_t i = 0; i < 64; ++i) {
    EXPECT_FLOAT_EQ(f.rgba[i * 4 + 0], 0.25f);
    EXPECT_FLOAT_EQ(f.rgba[i * 4 + 1], 0.5f);
    EXPECT_FLOAT_EQ(f.rgba[i * 4 + 2], 0.75f);
  }
}

TEST(ConsoleCli, ZeroAndAbsurdResolutionsAreRefusedBeforeLoading) {
  // The scene path does not exist: the size check must come first.
  for (const char* size : {"--width 0", "--height 0", "--width 100000 --height 100000", "--width 32768 --height 32768",
                           "--spp 0"}) {
    Result r = RunConsole(std::string("render /nonexistent.obj -o /tmp/x.png ") + size);
    EXPECT_EQ(r.code, 1) << size;
    EXPECT_EQ(FirstLine(r.err).find("/nonexistent.obj"), std::string::npos) << size << ": " << r.err;
    EXPECT_EQ(FirstLine(r.err).rfind("error: ", 0), 0u) << r.err;
  }
}

TEST(ConsoleCli, BadOptionValuesNameTheValue) {
  struct Bad {
    const char* args;
    const char* mention;
  } cases[] = {
      {"--camera-pos 1,2", "1,2"},
      {"--camera-pos 1,2,x", "x"},
      {"--light lamp:1,2,3", "lamp"},
      {"--light point:1,2,3:1,1", "1,1"},
      {"--bvh octree", "octree"},
      {"--fov 190", "190"},
      {"--camera-pos 278,273,0 --camera-target 278,273,0", "same point"},
      {"--device no-such-device", "no-such-device"},
      {"--max-depth 99", "99"},
  };
  std::string dir = test::TempDir("cli_values");
  for (const Bad& b : cases) {
    Result r = RunConsole("render " + Cornell() + " -o '" + dir + "/x.png' --width 8 --height 8 " + b.args);
    EXPECT_EQ(r.code, 1) << b.args;
    EXPECT_NE(FirstLine(r.err).find(b.mention), std::string::npos) << b.args << ": " << r.err;
  }
}

TEST(ConsoleCli, OutputExtensionMustBePngOrExr) {
  Result r = RunConsole("render " + Cornell() + " -o /tmp/x.jpg");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(FirstLine(r.err).find("x.jpg"), std::string::npos) << r.err;
}

TEST(ConsoleCli, UnwritableOutputIsReported) {
  Result r = RunConsole("render " + Cornell() + " -o /nonexistent-dir/x.png --width 8 --height 8");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(FirstLine(r.err).find("/nonexistent-dir/x.png"), std::string::npos) << r.err;
}

TEST(ConsoleCli, DevicesListsAtLeastOneDevice) {
  Result r = RunConsole("devices");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("0: ", 0), 0u) << r.out;
}

TEST(ConsoleCli, NoOpenClPlatformIsAClearError) {
  // An ICD loader that finds no vendor file behaves as a host without OpenCL.
  std::string empty = test::TempDir("cli_no_icd");
  std::string env = "OCL_ICD_VENDORS='" + empty + "' OPENCL_VENDOR_PATH='" + empty + "'";
  Result devices = RunConsole("devices", env);
  // Some hosts' OpenCL (a loader that ignores these variables, or PoCL built
  // as libOpenCL itself) still lists devices: nothing to check there.
  if (devices.code == 0 && devices.out.rfind("0: ", 0) == 0)
    GTEST_SKIP() << "this host's OpenCL loader ignores OCL_ICD_VENDORS: " << FirstLine(devices.out);
  EXPECT_EQ(devices.code, 1);
  EXPECT_NE(FirstLine(devices.err).find("no OpenCL platform"), std::string::npos) << devices.err;
  Result render = RunConsole("render " + Cornell() + " -o /tmp/x.png --width 8 --height 8", env);
  EXPECT_EQ(render.code, 1) << render.err;
  EXPECT_NE(FirstLine(render.err).find("no OpenCL platform"), std::string::npos) << render.err;
}

TEST(ConsoleCli, InfoReportsCountsAndBothBvhModes) {
  Result r = RunConsole("info " + Cornell());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("triangles: 36"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("objects: 8"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bvh paper"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bvh sah"), std::string::npos) << r.out;
}

TEST(ConsoleCli, BenchWritesTheContractedJsonFields) {
  std::string json = test::TempDir("cli_bench") + "/bench.json";
  Result r = RunConsole("bench " + Cornell() + " --width 32 --height 32 --repeat 2 --trace-only --json '" + json + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  std::string text = ReadWholeFile(json);
  for (const char* key : {"device", "bvh", "width", "height", "spp", "triangles", "build_ms", "bvh_bytes",
                          "scene_bytes", "kernel_ms_median", "total_ms_median", "primary_rays_per_s"})
    EXPECT_NE(text.find(std::string("\"") + key + "\":"), std::string::npos) << key << " in " << text;
}

TEST(ConsoleCli, SpatialSplitsRenderTheSameImage) {
  // They change the tree, not the hits: the same PNG bytes in every SAH mode.
  const std::string dir = test::TempDir("cli_spatial");
  const std::string view = " --width 64 --height 48 --camera-pos 278,273,-800 --camera-target 278,273,0 "
                           "--light point:278,500,280 --spp 2 --device cpu";
  for (const char* bvh : {"sah", "ordered", "wide"}) {
    const std::string plain = dir + "/" + bvh + ".png", spatial = dir + "/" + bvh + "_spatial.png";
    Result a = RunConsole("render " + Cornell() + " -o '" + plain + "' --bvh " + bvh + view);
    Result b = RunConsole("render " + Cornell() + " -o '" + spatial + "' --bvh " + bvh + " --spatial-splits" + view);
    ASSERT_EQ(a.code, 0) << a.err;
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_EQ(ReadWholeFile(plain), ReadWholeFile(spatial)) << bvh;
  }
  Result info = RunConsole("info " + Cornell() + " --bvh wide --spatial-splits");
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("bvh wide (spatial splits): build"), std::string::npos) << info.out;
  const std::string json = dir + "/bench.json";
  Result bench = RunConsole("bench " + Cornell() + " --width 32 --height 32 --repeat 1 --trace-only --bvh wide " +
                            "--spatial-splits --json '" + json + "'");
  ASSERT_EQ(bench.code, 0) << bench.err;
  const std::string text = ReadWholeFile(json);
  EXPECT_NE(text.find("\"spatial_splits\": true"), std::string::npos) << text;
  EXPECT_NE(text.find("\"references\": "), std::string::npos) << text;
}

}  // namespace
}  // namespace rg
