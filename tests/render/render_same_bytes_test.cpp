// SPDX-License-Identifier: LGPL-3.0-or-later
// The render session with change tracking (after commit 0d30580) changed how
// the hosts build and upload a frame, not what a frame is: the console renders
// the bundled scenes to the same PNG bytes as the console of 0d30580 did.
// The reference images were rendered by that console on the first CPU device
// (PoCL); references/console_0d30580/make.sh regenerates them and README.txt
// lists each case's command line and the device they came from.
//
// Every case here frames its scene from OUTSIDE the scene's bounding box. The
// default light for a camera INSIDE the bounds changed on purpose after
// 0d30580 (now a headlight at the eye instead of a point above and behind the
// camera), so an inside camera without --light renders differently by design
// and has no place in this comparison.
//
// Other OpenCL implementations (a GPU, another PoCL build or CPU ISA) may round
// differently from the one the references came from: the comparison runs on
// the first CPU device, and a difference there is news only where that device
// matches README.txt's.
#include <rendergirl/frame.h>
#include <rendergirl/image_io.h>

#include "support/run_program.h"
#include "support/test_paths.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace rg {
namespace {

// One reference image: the console is run as
//   rendergirl render scenes/<scene> -o <name>.png --device <device> <args>
// The same table is in references/console_0d30580/make.sh, which writes these
// command lines into README.txt; ReadmeListsEveryCase keeps the two in step.
struct Case {
  const char* name;
  const char* scene;
  const char* device;
  const char* args;
};

#define RG_SMALL "--width 96 --height 72"
#define RG_README_VIEW "--camera-pos 278,273,-800 --camera-target 278,273,0 --fov 39"
#define RG_README_CORNELL RG_SMALL " --spp 4 " RG_README_VIEW " --light point:278,500,280"

const Case kCases[] = {
    // The default camera (the bounds framed from +Z, outside them) and the
    // default light, for every bundled scene.
    {"default_cornell_box", "cornell_box/cornell_box.obj", "cpu", RG_SMALL},
    {"default_teapot", "teapot/teapot.obj", "cpu", RG_SMALL},
    {"default_stanford_bunny", "stanford_bunny/stanford-bunny.obj", "cpu", RG_SMALL},
    {"default_fish_blub", "fish_blub/fish.obj", "cpu", RG_SMALL},
    {"default_hyperion", "hyperion/hyperion.obj", "cpu", RG_SMALL},
    {"default_armadillo", "armadillo/armadillo.obj", "cpu", RG_SMALL},
    // The view of hyperion_sphere_light.scene: above the bounds (y 15 against
    // a top of 3.06), so still the outside-camera default light.
    {"hyperion_above_default_light", "hyperion/hyperion.obj", "cpu",
     RG_SMALL " --camera-pos -15,15,0 --camera-target 0,0,0 --fov 60"},
    // The README's Cornell box view in every BVH mode, and with spatial splits.
    {"cornell_readme_paper", "cornell_box/cornell_box.obj", "cpu", RG_README_CORNELL " --bvh paper"},
    {"cornell_readme_sah", "cornell_box/cornell_box.obj", "cpu", RG_README_CORNELL " --bvh sah"},
    {"cornell_readme_ordered", "cornell_box/cornell_box.obj", "cpu", RG_README_CORNELL " --bvh ordered"},
    {"cornell_readme_wide", "cornell_box/cornell_box.obj", "cpu", RG_README_CORNELL " --bvh wide"},
    {"cornell_readme_wide_spatial", "cornell_box/cornell_box.obj", "cpu",
     RG_README_CORNELL " --bvh wide --spatial-splits"},
    {"bunny_ordered_spatial", "stanford_bunny/stanford-bunny.obj", "cpu", RG_SMALL " --bvh ordered --spatial-splits"},
    // A sun and a spot light (auto intensity), and a world colour.
    {"cornell_sun_spot", "cornell_box/cornell_box.obj", "cpu",
     RG_SMALL " --spp 4 " RG_README_VIEW
              " --light sun:0.2,-0.4,1:1,0.95,0.9:2 --light spot:278,540,280:278,0,280:0.9,0.9,1"},
    {"cornell_world", "cornell_box/cornell_box.obj", "cpu", RG_README_CORNELL " --world 0.2,0.25,0.3"},
    // One frame over several devices: the CPU split in two, and device 0 twice.
    {"cornell_readme_cpu_split_2", "cornell_box/cornell_box.obj", "cpu/2", RG_README_CORNELL},
    {"cornell_readme_devices_0_0", "cornell_box/cornell_box.obj", "0,0", RG_README_CORNELL},
};

// ctest shows the parameter: the case's name, not the struct's bytes.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

#undef RG_README_CORNELL
#undef RG_README_VIEW
#undef RG_SMALL

constexpr const char* kCommit = "0d30580";

std::string ReferenceDir() {
  return (std::filesystem::path(test::SourceDir()) / "tests" / "render" / "references" /
          (std::string("console_") + kCommit))
      .string();
}

// The command line README.txt lists for a case (paths relative to the source tree).
std::string ReadmeLine(const Case& c) {
  return fmt::format("{}.png: rendergirl render scenes/{} -o {}.png --device {} {}", c.name, c.scene, c.name, c.device,
                     c.args);
}

// What `rendergirl devices` says about CPU devices: the index of the first, and
// whether device 0 is one. Empty when there is none (or no OpenCL at all).
// `error` is set when the console itself could not be run (not built, crashed).
struct CpuDevices {
  std::optional<int> first;
  bool zeroIsCpu = false;
  std::string error;
};

CpuDevices FindCpuDevices(const std::string& dir) {
  CpuDevices found;
  const test::ProgramResult r = test::RunProgram(test::ConsolePath(), "devices", dir);
  if (r.code != 0) {
    // Exit 1 with "no OpenCL platform or device found" is a machine without
    // OpenCL; anything else is a console that does not work.
    if (r.code != 1 || r.err.find("no OpenCL") == std::string::npos)
      found.error = fmt::format("'{}' devices exited {}: {}", test::ConsolePath(), r.code, r.err);
    return found;
  }
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(" | cpu | ") == std::string::npos) continue;
    const int index = std::atoi(line.c_str());
    if (!found.first) found.first = index;
    if (line.rfind("0: ", 0) == 0) found.zeroIsCpu = true;
  }
  return found;
}

// An encoded 8-bit value of a decoded (linear) channel: ReadPng decodes colour
// through the sRGB curve and alpha as is.
long Encoded(float v, int channel) {
  const float e = channel < 3 ? LinearToSrgb(v) : std::clamp(v, 0.0f, 1.0f);
  return std::lround(e * 255.0f);
}

// Why two PNGs whose bytes differ differ: sizes, or how many pixels and by how much.
std::string DescribeDifference(const std::string& expectedPath, const std::string& actualPath) {
  Frame expected, actual;
  try {
    expected = ReadPng(expectedPath);
    actual = ReadPng(actualPath);
  } catch (const std::exception& e) {
    return fmt::format("cannot decode: {}", e.what());
  }
  if (expected.width != actual.width || expected.height != actual.height)
    return fmt::format("size {}x{} against the reference's {}x{}", actual.width, actual.height, expected.width,
                       expected.height);
  size_t differing = 0;
  long largest = 0;
  std::string first;
  const size_t pixels = static_cast<size_t>(expected.width) * expected.height;
  for (size_t i = 0; i < pixels; ++i) {
    bool differs = false;
    for (int c = 0; c < 4; ++c) {
      const long a = Encoded(expected.rgba[4 * i + c], c), b = Encoded(actual.rgba[4 * i + c], c);
      if (a == b) continue;
      differs = true;
      largest = std::max(largest, std::labs(a - b));
    }
    if (!differs) continue;
    if (differing++ == 0) {
      const auto px = [&](const Frame& f) {
        return fmt::format("({},{},{},{})", Encoded(f.rgba[4 * i], 0), Encoded(f.rgba[4 * i + 1], 1),
                           Encoded(f.rgba[4 * i + 2], 2), Encoded(f.rgba[4 * i + 3], 3));
      };
      first = fmt::format("; first at x {} y {}: {} against the reference's {}", i % expected.width, i / expected.width,
                          px(actual), px(expected));
    }
  }
  if (differing == 0) return "the same pixels in a different PNG encoding (metadata or compression)";
  return fmt::format("{} of {} pixels differ, the largest channel difference {} of 255{}", differing, pixels, largest,
                     first);
}

class ConsoleSameBytes : public ::testing::TestWithParam<Case> {};

TEST_P(ConsoleSameBytes, RendersTheReferenceBytes) {
  const Case& c = GetParam();
  const std::string dir = test::TempDir(fmt::format("same_bytes_{}_{}", c.name, getpid()));
  const CpuDevices cpus = FindCpuDevices(dir);
  ASSERT_TRUE(cpus.error.empty()) << cpus.error;
  if (!cpus.first) GTEST_SKIP() << "no OpenCL CPU device: the references were rendered on one";
  if (std::string(c.device) == "0,0" && !cpus.zeroIsCpu) GTEST_SKIP() << "device 0 is not a CPU device here";

  const std::string reference = ReferenceDir() + "/" + c.name + ".png";
  ASSERT_TRUE(std::filesystem::exists(reference)) << c.name << ": no reference " << reference;
  const std::string output = dir + "/" + c.name + ".png";
  const std::string args =
      fmt::format("render '{}' -o '{}' --device {} {}", test::BundledScene(c.scene), output, c.device, c.args);
  const test::ProgramResult r = test::RunProgram(test::ConsolePath(), args, dir);
  ASSERT_EQ(r.code, 0) << c.name << ": rendergirl " << args << "\n" << r.err;

  const std::string want = test::ReadWholeFile(reference), got = test::ReadWholeFile(output);
  ASSERT_FALSE(want.empty()) << c.name << ": cannot read " << reference;
  if (got == want) return;
  ADD_FAILURE() << c.name << ": the PNG differs from the " << kCommit << " reference (" << got.size()
                << " bytes against " << want.size() << "): " << DescribeDifference(reference, output)
                << "\n  command: rendergirl " << args << "\n  reference: " << reference << "\n  new image kept at "
                << output;
}

INSTANTIATE_TEST_SUITE_P(Console0d30580, ConsoleSameBytes, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

// README.txt lists every case of the table with its exact command line, and
// the folder holds no image that the table lacks.
TEST(ConsoleSameBytesReferences, ReadmeListsEveryCase) {
  const std::string readme = test::ReadWholeFile(ReferenceDir() + "/README.txt");
  ASSERT_FALSE(readme.empty()) << "no " << ReferenceDir() << "/README.txt";
  EXPECT_NE(readme.find(std::string("commit ") + kCommit), std::string::npos) << readme;
  std::set<std::string> names;
  for (const Case& c : kCases) {
    EXPECT_TRUE(names.insert(c.name).second) << "the case " << c.name << " appears twice";
    EXPECT_NE(readme.find(ReadmeLine(c) + "\n"), std::string::npos) << "README.txt lacks: " << ReadmeLine(c);
  }
  size_t listed = 0;
  std::istringstream lines(readme);
  for (std::string line; std::getline(lines, line);)
    if (line.find(".png: rendergirl render ") != std::string::npos) ++listed;
  EXPECT_EQ(listed, names.size()) << "README.txt lists cases the table lacks";
  uintmax_t bytes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ReferenceDir())) {
    if (entry.path().extension() != ".png") continue;
    bytes += entry.file_size();
    EXPECT_TRUE(names.count(entry.path().stem().string())) << "no case renders " << entry.path();
  }
  EXPECT_LT(bytes, 1024u * 1024u) << "the reference images should stay small";
}

}  // namespace
}  // namespace rg
