// SPDX-License-Identifier: LGPL-3.0-or-later
// Low memory: the console run under an address-space limit (`ulimit -v`, in a
// child shell, stopped by timeout(1) if it hangs). Every case must end within
// its time with exit code 1 and one clean "error: ..." line that names the
// figure and the limit: never a hang (exit 124), an abort (134) or a crash.
#include <gtest/gtest.h>
#include <rendergirl/device.h>

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "support/run_program.h"
#include "support/test_paths.h"

// The cases run the console; a build without it (the ThreadSanitizer build)
// has none of them.
#ifdef RG_CONSOLE_PATH

namespace rg::test {
namespace {

namespace fs = std::filesystem;

bool HaveDevice() { return !ListDevices().empty(); }

// This process's own folder (ctest runs test processes in parallel).
const std::string& WorkDir() {
  static const std::string dir = TempDir("low_memory_" + std::to_string(getpid()));
  return dir;
}

struct Limited {
  ProgramResult result;
  double seconds = 0.0;
};

// Runs `rendergirl ARGS` with the address space limited to `kib` KiB,
// stopped after `timeoutSeconds`. `env` is shell text put before the command.
Limited RunLimited(uint64_t kib, const std::string& args, const std::string& env = "", int timeoutSeconds = 60) {
  const auto start = std::chrono::steady_clock::now();
  Limited l;
  // ulimit applies to the console alone; timeout(1) stays outside it.
  l.result = RunProgram("timeout",
                        fmt::format("-k 5 {} sh -c 'ulimit -v {} && exec \"$0\" \"$@\"' '{}' {}", timeoutSeconds, kib,
                                    ConsolePath(), args),
                        WorkDir(), env);
  l.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return l;
}

std::string Cornell() { return fmt::format("'{}'", BundledScene("cornell_box/cornell_box.obj")); }

// Kernels are cached per test process (the kernel build's own limit is a case
// of its own, with the cache off).
std::string CacheEnv() { return fmt::format("RENDERGIRL_CACHE_DIR='{}/kernel-cache'", WorkDir()); }

// Exit 1 within the time, the first stderr line "error: ..." holding each of `parts`.
void ExpectCleanRefusal(const Limited& l, const std::vector<std::string>& parts, double withinSeconds) {
  const std::string first = l.result.err.substr(0, l.result.err.find('\n'));
  EXPECT_EQ(l.result.code, 1) << (l.result.code == 124 ? "hung (stopped by timeout)"
                                  : l.result.code == 134 ? "aborted"
                                                         : "unexpected exit")
                              << "; stderr: " << l.result.err;
  EXPECT_EQ(first.rfind("error: ", 0), 0u) << l.result.err;
  for (const std::string& p : parts) EXPECT_NE(first.find(p), std::string::npos) << "missing '" << p << "': " << first;
  EXPECT_LT(l.seconds, withinSeconds) << first;
  std::cout << "[ measured ] " << fmt::format("{:.2f}", l.seconds) << " s: " << first << "\n";
}

// Under ulimit -v 400000 the kernel compile ran out of memory inside PoCL,
// and releasing the failed program blocked forever on PoCL's lock (the
// render hung); other limits aborted in LLVM. Now the compile is refused
// before it starts. PoCL's own kernel cache is a fresh folder, so PoCL
// really compiles where the refusal is missing.
TEST(LowMemory, KernelCompileUnderTheLimitIsRefusedNotHung) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  const std::string pocl = WorkDir() + "/pocl-cache";
  fs::remove_all(pocl);
  for (uint64_t kib : {400000u, 500000u}) {
    const Limited l = RunLimited(kib, fmt::format("render {} -o '{}/k.png' --width 16 --height 16", Cornell(), WorkDir()),
                                 fmt::format("RENDERGIRL_CACHE_DIR=off POCL_CACHE_DIR='{}'", pocl), 30);
    ExpectCleanRefusal(l, {"compile the kernels", fmt::format("{} MiB limit", kib >> 10), "ulimit -v"}, 25);
    EXPECT_FALSE(fs::exists(WorkDir() + "/k.png"));
  }
}

// So little address space that the ICD loader cannot map PoCL and its LLVM
// (the 8 M triangle scene at 2 GB left that little): not "install a driver"
// alone, but the limit.
TEST(LowMemory, DriverThatCannotLoadNamesTheLimit) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  const Limited l =
      RunLimited(200000, fmt::format("render {} -o '{}/d.png' --width 16 --height 16", Cornell(), WorkDir()), CacheEnv(),
                 30);
  ExpectCleanRefusal(l, {"no OpenCL platform or device", "address-space limit of 195 MiB", "ulimit -v"}, 25);
}

// Images whose buffers cannot fit the limit are refused before any work,
// with the figure and the limit. PoCL keeps a CPU device's buffers in host
// memory, so they count beside the Frame's own. (Before: 16384^2 at 4 GB
// and a 4096^2 EXR with AOVs at 1 GB aborted in PoCL,
// pocl_create_migration_commands: Assertion; 8192^2 at 2 GB rendered for
// 20 s and then said std::bad_alloc.)
struct ImageCase {
  const char* name;
  uint64_t kib;
  uint32_t size;
  const char* extra;
};

void PrintTo(const ImageCase& c, std::ostream* os) { *os << c.name << " at " << c.kib << " KiB"; }

class LowMemoryImage : public ::testing::TestWithParam<ImageCase> {};

TEST_P(LowMemoryImage, IsRefusedBeforeAnyWork) {
  if (!HaveDevice()) GTEST_SKIP() << "no OpenCL device on this host";
  const ImageCase& c = GetParam();
  const std::string out = fmt::format("{}/{}", WorkDir(), c.name);
  // The kernels are compiled (cached) first, so the limit meets the render.
  const Limited warm = RunLimited(
      2000000, fmt::format("render {} -o '{}/warm.png' --width 8 --height 8", Cornell(), WorkDir()), CacheEnv(), 120);
  ASSERT_EQ(warm.result.code, 0) << warm.result.err;
  const Limited l = RunLimited(
      c.kib, fmt::format("render {} -o '{}' --width {} --height {} {}", Cornell(), out, c.size, c.size, c.extra),
      CacheEnv(), 60);
  ExpectCleanRefusal(l, {"host memory", fmt::format("{} MiB", c.kib >> 10), "ulimit -v"}, 10);
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(Cases, LowMemoryImage,
                         ::testing::Values(ImageCase{"i16384.png", 4000000, 16384, ""},
                                           ImageCase{"i4096_aov.exr", 1000000, 4096,
                                                     "--aov depth,normal,object,triangle"},
                                           ImageCase{"i8192.png", 2000000, 8192, ""}),
                         [](const ::testing::TestParamInfo<ImageCase>& i) {
                           return fmt::format("{}px_{}MB", i.param.size, i.param.kib / 1000);
                         });

}  // namespace
}  // namespace rg::test

#endif  // RG_CONSOLE_PATH
