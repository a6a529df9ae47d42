// SPDX-License-Identifier: LGPL-3.0-or-later
// The console's contract: exit codes, one-line error messages naming the bad
// file/line/value, outputs written as asked.
#include <rendergirl/image_io.h>
#include <rendergirl/limits.h>

#include "support/io_test_util.h"
#include "support/run_program.h"
#include "support/test_paths.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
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

// A JSON text parsed, or a test failure naming the text.
nlohmann::json ParseJson(const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << "not JSON (" << e.what() << "): " << text;
    return nlohmann::json::object();
  }
}

// The last line of stdout, where `bench` prints its row.
std::string LastLine(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const size_t nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

// The fields the console contract names, with their JSON types, as bench/check_rows.py reads them.
void ExpectContractedFields(const nlohmann::json& row) {
  for (const char* key : {"device", "platform", "scene", "bvh"})
    EXPECT_TRUE(row.contains(key) && row[key].is_string()) << key << " in " << row.dump();
  for (const char* key : {"width", "height", "spp", "max_depth", "repeat", "triangles", "references", "top_nodes",
                          "bottom_nodes", "bvh_bytes", "scene_bytes", "primary_rays", "shadow_rays", "secondary_rays"})
    EXPECT_TRUE(row.contains(key) && row[key].is_number_integer()) << key << " in " << row.dump();
  for (const char* key : {"build_ms", "top_sah_cost", "bottom_sah_cost", "bytes_per_triangle", "kernel_ms_median",
                          "total_ms_median", "primary_rays_per_s", "shadow_rays_per_s", "secondary_rays_per_s",
                          "rays_per_s"})
    EXPECT_TRUE(row.contains(key) && row[key].is_number_float()) << key << " in " << row.dump();
  for (const char* key : {"trace_only", "spatial_splits"})
    EXPECT_TRUE(row.contains(key) && row[key].is_boolean()) << key << " in " << row.dump();
}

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

TEST(ConsoleCli, BadOutputsAreRefusedBeforeTheSceneLoads) {
  // The scene does not exist: an error that names the output, not the scene,
  // shows the output was checked first, before any loading or rendering.
  const std::string dir = test::TempDir("cli_outputs_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir + "/taken.png");
  struct Bad {
    std::string output, mention;
  } cases[] = {
      {".png", "extension without a file name"},
      {dir + "/.EXR", "extension without a file name"},
      {"x.tiff", "unknown image extension '.tiff'"},
      {dir + "/x", "unknown image extension 'none'"},
      {dir + "/missing/x.png", "does not exist"},
      {dir + "/taken.png/x.png/y.png", "does not exist"},
      {dir, "is a directory"},
      {dir + "/taken.png", "is a directory"},
      {dir + "/taken.png/", "is a directory"},
      // Permission bits do not stop root; sysfs refuses new files to everyone.
      {"/sys/x.png", "not writable"},
  };
  for (const Bad& b : cases) {
    Result r = RunConsole("render /nonexistent.obj -o '" + b.output + "' --width 8 --height 8");
    EXPECT_EQ(r.code, 1) << b.output;
    EXPECT_EQ(FirstLine(r.err).rfind("error: ", 0), 0u) << b.output << ": " << r.err;
    EXPECT_NE(FirstLine(r.err).find(b.output), std::string::npos) << b.output << ": " << r.err;
    EXPECT_NE(FirstLine(r.err).find(b.mention), std::string::npos) << b.output << ": " << r.err;
    EXPECT_EQ(r.err.find("/nonexistent.obj"), std::string::npos) << b.output << ": " << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir + "/taken.png")) << "nothing written inside the directory";
  if (geteuid() != 0) {
    const std::string locked = dir + "/locked";
    std::filesystem::create_directories(locked);
    std::filesystem::permissions(locked, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    Result r = RunConsole("render /nonexistent.obj -o '" + locked + "/x.png'");
    std::filesystem::permissions(locked, std::filesystem::perms::owner_all);
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(FirstLine(r.err).find("not writable"), std::string::npos) << r.err;
  }
  // The same check for bench's --json, before the scene loads.
  Result bench = RunConsole("bench /nonexistent.obj --json '" + dir + "/missing/row.json'");
  EXPECT_EQ(bench.code, 1);
  EXPECT_NE(FirstLine(bench.err).find("does not exist"), std::string::npos) << bench.err;
}

TEST(ConsoleCli, LimitsAreTheCoresLimits) {
  // rendergirl/limits.h: the largest values pass the option checks, one more is refused before loading.
  const std::string dir = test::TempDir("cli_limits_" + std::to_string(getpid()));
  Result deepest = RunConsole("render " + Cornell() + " -o '" + dir + "/deep.png' --width 8 --height 8 --max-depth " +
                              std::to_string(kMaxDepth));
  EXPECT_EQ(deepest.code, 0) << deepest.err;
  for (const std::string& args : {"--max-depth " + std::to_string(kMaxDepth + 1),
                                  "--spp " + std::to_string(kMaxSamplesPerPixel + 1),
                                  "--width " + std::to_string(kMaxImageSide + 1) + " --height 1"}) {
    Result r = RunConsole("render /nonexistent.obj -o '" + dir + "/x.png' " + args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_EQ(FirstLine(r.err).find("/nonexistent.obj"), std::string::npos) << args << ": " << r.err;
  }
  Result help = RunConsole("render --help");
  EXPECT_NE(help.out.find(fmt::format("(0..{})", kMaxDepth)), std::string::npos) << help.out;
  EXPECT_NE(help.out.find(fmt::format("(1..{})", kMaxImageSide)), std::string::npos) << help.out;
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
  const std::string text = ReadWholeFile(json);
  const nlohmann::json row = ParseJson(text);
  ExpectContractedFields(row);
  EXPECT_EQ(row.value("width", 0), 32);
  EXPECT_EQ(row.value("triangles", 0), 36);
  EXPECT_EQ(row.value("trace_only", false), true);
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "one row, one line: " << text;
  EXPECT_EQ(text.rfind("{\"device\": \"", 0), 0u) << "the layout scripts match: " << text;
  EXPECT_NE(text.find(", \"width\": 32, "), std::string::npos) << "the layout scripts match: " << text;
  EXPECT_EQ(ParseJson(LastLine(r.out)), row) << "stdout and the file hold the same row";
}

TEST(ConsoleCli, BenchJsonQuotesAPathWithQuotesAndBackslashes) {
  // A copy of a bundled scene in a folder whose name JSON must escape.
  const std::string dir = test::TempDir("cli_bench_quote") + "/a \"quoted\" \\ back\\slash";
  std::filesystem::create_directories(dir);
  for (const char* file : {"cornell_box.obj", "cornell_box.mtl"})
    std::filesystem::copy_file(test::BundledScene(std::string("cornell_box/") + file), dir + "/" + file);
  const std::string scene = dir + "/cornell_box.obj", json = dir + "/row.json";
  Result r = RunConsole("bench '" + scene + "' --width 16 --height 16 --repeat 1 --json '" + json + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const std::string& text : {ReadWholeFile(json), LastLine(r.out)}) {
    const nlohmann::json row = ParseJson(text);
    EXPECT_EQ(row.value("scene", std::string()), scene) << text;
    ExpectContractedFields(row);
    EXPECT_TRUE(row.contains("upload_ms_median") && row["upload_ms_median"].is_number()) << text;
  }
}

// --integrator path renders through the path integrator (its own program):
// with an emissive-free box lit by a point light it differs from the Whitted
// image (indirect light), and an unknown name is refused before any work.
TEST(ConsoleCli, IntegratorPathRendersAndBadNamesAreRefused) {
  const std::string dir = test::TempDir("cli_integrator");
  const std::string view = " --width 32 --height 32 --spp 4 --camera-pos 278,273,-800 --camera-target 278,273,0 "
                           "--light point:278,500,280";
  Result path = RunConsole("render " + Cornell() + " -o '" + dir + "/path.png' --integrator path" + view);
  ASSERT_EQ(path.code, 0) << path.err;
  Result whitted = RunConsole("render " + Cornell() + " -o '" + dir + "/whitted.png'" + view);
  ASSERT_EQ(whitted.code, 0) << whitted.err;
  EXPECT_NE(ReadWholeFile(dir + "/path.png"), ReadWholeFile(dir + "/whitted.png"));
  Result bad = RunConsole("render " + Cornell() + " -o '" + dir + "/bad.png' --integrator photon" + view);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(FirstLine(bad.err).find("photon"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.png"));
}

// The session's counters, as bench reports them: the warm-up builds every
// mesh's level and uploads the scene once; the timed renders, which change
// nothing, build and upload nothing.
TEST(ConsoleCli, BenchReRendersBuildAndUploadNothing) {
  for (const char* bvh : {"sah", "ordered", "wide"}) {
    Result r = RunConsole("bench " + Cornell() + " --width 16 --height 16 --repeat 3 --bvh " + bvh);
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json row = ParseJson(LastLine(r.out));
    ASSERT_TRUE(row.contains("session")) << r.out;
    const nlohmann::json& s = row["session"];
    EXPECT_EQ(s.value("renders", 0), 4) << bvh;
    EXPECT_EQ(s.value("meshes_exported", 0), 8) << bvh << ": the Cornell box's eight objects";
    EXPECT_GE(s.value("bottom_builds", 0), 1) << bvh;
    EXPECT_EQ(s.value("top_builds", 0), 1) << bvh;
    EXPECT_GT(s.value("uploaded_bytes", 0), 0) << bvh;
    EXPECT_EQ(s.value("repeat_builds", -1), 0) << bvh;
    EXPECT_EQ(s.value("repeat_uploaded_bytes", -1), 0) << bvh;
  }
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
  const nlohmann::json row = ParseJson(ReadWholeFile(json));
  EXPECT_EQ(row.value("spatial_splits", false), true) << row.dump();
  EXPECT_GE(row.value("references", 0), row.value("triangles", 1)) << row.dump();
}

// Files that are not OBJ text fail with the file named, at once: a FIFO is not
// waited on, /dev/null and junk do not render a black image with exit 0.
TEST(ConsoleCli, UnreadableScenesAreErrorsNamingTheFile) {
  const std::string dir = test::TempDir("cli_unreadable");
  const std::string fifo = dir + "/pipe.obj";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string junk(4096, '\0');
  uint32_t x = 7;
  for (char& c : junk) c = static_cast<char>((x = x * 1664525u + 1013904223u) >> 24);
  const std::string scenes[] = {fifo, "/dev/null", "/dev/zero", test::WriteTextFile(dir, "junk.obj", junk),
                                test::WriteTextFile(dir, "gz.obj", std::string("\x1f\x8b\x08\x00", 4) + junk), dir};
  for (const std::string& scene : scenes) {
    Result r = test::RunProgram(test::ConsolePath(), "render '" + scene + "' -o '" + dir + "/x.png' --width 8 --height 8",
                                dir, "", 60);
    EXPECT_EQ(r.code, 1) << scene << " (124: it hung): " << r.err;
    EXPECT_EQ(FirstLine(r.err).rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(FirstLine(r.err).find(scene), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir + "/x.png")) << scene;
  }
}

// mtllib is confined to the scene's directory unless --allow-outside-paths
// (render, info and bench all take it).
TEST(ConsoleCli, AllowOutsidePathsLetsMtllibLeaveTheSceneDirectory) {
  const std::string root = test::TempDir("cli_outside");
  const std::string sceneDir = root + "/scene";
  std::filesystem::create_directories(sceneDir);
  test::WriteTextFile(root, "outside.mtl", "newmtl red\nKd 1 0 0\n");
  const std::string obj = test::WriteTextFile(
      sceneDir, "s.obj", "mtllib ../outside.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  Result confined = RunConsole("info '" + obj + "' --bvh sah");
  ASSERT_EQ(confined.code, 0) << confined.err;
  EXPECT_NE(confined.err.find("outside the scene's directory"), std::string::npos) << confined.err;
  EXPECT_NE(confined.out.find("materials: 1\n"), std::string::npos) << confined.out;
  Result allowed = RunConsole("info '" + obj + "' --bvh sah --allow-outside-paths");
  ASSERT_EQ(allowed.code, 0) << allowed.err;
  EXPECT_EQ(allowed.err.find("warning"), std::string::npos) << allowed.err;
  EXPECT_NE(allowed.out.find("materials: 2\n"), std::string::npos) << allowed.out;
  for (const std::string& cmd : {"render '" + obj + "' -o '" + root + "/x.png'", "bench '" + obj + "' --repeat 1"}) {
    Result r = RunConsole(cmd + " --width 8 --height 8 --allow-outside-paths");
    EXPECT_EQ(r.code, 0) << cmd << ": " << r.err;
    EXPECT_EQ(r.err.find("outside the scene's directory"), std::string::npos) << cmd << ": " << r.err;
  }
}

}  // namespace
}  // namespace rg
