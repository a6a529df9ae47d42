// SPDX-License-Identifier: LGPL-3.0-or-later
// Kernel programs: the on-disk cache, the development override directory and
// compiler errors reported with the compiler's log.
#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/renderer.h>

#include "support/io_test_util.h"
#include "support/test_paths.h"

#include "device/program.h"

#include <rendergirl/log.h>

#include <gtest/gtest.h>

#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <string_view>
#include <vector>

namespace rg {
namespace {

namespace fs = std::filesystem;


std::string DeviceSpec() {
  const char* spec = std::getenv("RG_TEST_DEVICE");
  return spec ? spec : "";
}

// Collects warning lines for the lifetime of the object.
class WarningCapture {
 public:
  WarningCapture() {
    SetLogSink([this](LogLevel level, std::string_view line) {
      std::lock_guard lock(m_mutex);
      if (level == LogLevel::Warning) m_lines.emplace_back(line);
    });
  }
  ~WarningCapture() { SetLogSink({}); }
  std::vector<std::string> Lines() {
    std::lock_guard lock(m_mutex);
    return m_lines;
  }

 private:
  std::mutex m_mutex;
  std::vector<std::string> m_lines;
};

// A directory of this process's own (ctest runs test processes in parallel,
// and other build trees run the same tests).
std::string OwnDir(const std::string& name) { return test::TempDir(name + "_" + std::to_string(getpid())); }

std::vector<fs::path> FilesIn(const std::string& dir) {
  std::vector<fs::path> out;
  for (const auto& entry : fs::directory_iterator(dir)) out.push_back(entry.path());
  return out;
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Opens a renderer on the cache in `dir` and returns the one cache file it holds.
fs::path PopulateCache(const std::string& dir) {
  Renderer r;
  r.Open(DeviceSpec());
  r.Shutdown();
  std::vector<fs::path> files = FilesIn(dir);
  EXPECT_EQ(files.size(), 1u);
  return files.empty() ? fs::path() : files[0];
}

// With the cache file damaged by `damage`, the next open builds the kernels
// (not from the cache), warns once naming the file, renders (probes the
// layout), and rewrites the entry so that the open after it loads it.
void ExpectDamagedEntryIsRebuilt(const std::string& name, const std::function<std::string(std::string)>& damage,
                                 const std::string& reason) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  const std::string dir = OwnDir(name);
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", dir);
  const fs::path file = PopulateCache(dir);
  ASSERT_FALSE(file.empty());
  WriteBytes(file, damage(ReadBytes(file)));
  {
    WarningCapture log;
    Renderer r;
    r.Open(DeviceSpec());
    EXPECT_FALSE(r.KernelsFromCache());
    EXPECT_FALSE(r.ProbeLayout().empty());
    r.Shutdown();
    const std::vector<std::string> lines = log.Lines();
    ASSERT_EQ(lines.size(), 1u) << "one warning, not " << lines.size();
    EXPECT_NE(lines[0].find(file.string()), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find(reason), std::string::npos) << lines[0];
  }
  cl::CacheEntry entry;
  const std::string bytes = ReadBytes(file);
  EXPECT_EQ(cl::DecodeCacheEntry(bytes, entry), "") << "the entry was rewritten";
  EXPECT_EQ(FilesIn(dir).size(), 1u) << "no temporary left";
  WarningCapture quiet;
  Renderer again;
  again.Open(DeviceSpec());
  EXPECT_TRUE(again.KernelsFromCache());
  EXPECT_FALSE(again.ProbeLayout().empty());
  again.Shutdown();
  EXPECT_TRUE(quiet.Lines().empty());
  fs::remove_all(dir);
}

TEST(ProgramCacheFormat, RoundTripsAndRejectsEveryDamage) {
  const std::string key = "source\x1foptions\x1f";
  const std::string binary(1000, '\x5a');
  const std::string good = cl::EncodeCacheEntry(key, binary);
  ASSERT_EQ(good.size(), cl::kCacheHeaderBytes + key.size() + binary.size());
  cl::CacheEntry entry;
  ASSERT_EQ(cl::DecodeCacheEntry(good, entry), "");
  EXPECT_EQ(entry.key, key);
  EXPECT_EQ(entry.binary, binary);
  auto reason = [](const std::string& bytes) {
    cl::CacheEntry e;
    std::string why = cl::DecodeCacheEntry(bytes, e);
    EXPECT_TRUE(e.key.empty() && e.binary.empty());
    return why;
  };
  EXPECT_NE(reason("").find("truncated"), std::string::npos);
  EXPECT_NE(reason(good.substr(0, 39)).find("truncated"), std::string::npos);
  EXPECT_NE(reason(good.substr(0, good.size() - 1)).find("truncated"), std::string::npos);
  EXPECT_NE(reason(good + "x").find("stray"), std::string::npos);
  std::string flipped = good;
  flipped[good.size() - 3] ^= 1;
  EXPECT_EQ(reason(flipped), "checksum mismatch");
  std::string keyFlipped = good;
  keyFlipped[cl::kCacheHeaderBytes] ^= 1;
  EXPECT_EQ(reason(keyFlipped), "checksum mismatch");
  std::string magic = good;
  magic[0] = 'X';
  EXPECT_NE(reason(magic).find("magic"), std::string::npos);
  std::string version = good;
  version[8] = 2;
  EXPECT_NE(reason(version).find("version 2"), std::string::npos);
  // Lengths that would wrap when added.
  std::string huge = good;
  for (int i = 0; i < 8; ++i) huge[16 + i] = huge[24 + i] = '\xff';
  EXPECT_NE(reason(huge).find("truncated"), std::string::npos);
  EXPECT_NE(reason(cl::EncodeCacheEntry(key, "")).find("no binary"), std::string::npos);
  // A raw driver binary (the format before the header) is refused.
  EXPECT_NE(reason(std::string(4096, '\x01')).find("magic"), std::string::npos);
}

TEST(ProgramCache, TruncatedFileIsRebuiltWithOneWarning) {
  ExpectDamagedEntryIsRebuilt(
      "program_cache_truncated", [](std::string b) { return b.substr(0, b.size() / 2); }, "truncated");
}

TEST(ProgramCache, TruncatedToLessThanAHeaderIsRebuilt) {
  ExpectDamagedEntryIsRebuilt(
      "program_cache_short", [](std::string b) { return b.substr(0, 7); }, "truncated");
}

TEST(ProgramCache, RandomBytesAfterAValidHeaderAreRebuilt) {
  ExpectDamagedEntryIsRebuilt(
      "program_cache_random",
      [](std::string b) {
        std::mt19937 rng(7);
        for (size_t i = cl::kCacheHeaderBytes; i < b.size(); ++i) b[i] = static_cast<char>(rng());
        return b;
      },
      "checksum mismatch");
}

TEST(ProgramCache, RawDriverBinaryOfTheOldFormatIsRebuilt) {
  // What the cache held before it had a header: PoCL's own binary, here cut
  // short (PoCL asserted "len > 0" in deserialize_file on such a file).
  ExpectDamagedEntryIsRebuilt(
      "program_cache_raw",
      [](std::string b) {
        cl::CacheEntry e;
        if (!cl::DecodeCacheEntry(b, e).empty()) return b;
        return std::string(e.binary.substr(0, e.binary.size() / 3));
      },
      "magic");
}

TEST(ProgramCache, ProgramOfAnotherKeyIsNotServed) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  const std::string dir = OwnDir("program_cache_other_key");
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", dir);
  // Program A: kernels with an extra kernel that the real ones lack (a
  // different key); program B: the real kernels.
  const std::string kernels = OwnDir("kernel_override_other_key");
  fs::copy(fs::path(test::SourceDir()) / "kernels", kernels, fs::copy_options::recursive);
  {
    std::ofstream out(fs::path(kernels) / "rg_render.cl", std::ios::app);
    out << "\n__kernel void rg_other_key(__global int* p) { p[0] = 1; }\n";
  }
  fs::path fileA;
  {
    test::ScopedEnv override("RENDERGIRL_KERNEL_DIR", kernels);
    fileA = PopulateCache(dir);
  }
  const std::string bytesA = ReadBytes(fileA);
  fs::remove(fileA);
  const fs::path fileB = PopulateCache(dir);
  ASSERT_NE(fileA, fileB);
  WriteBytes(fileB, bytesA);  // A's valid entry under B's name
  WarningCapture log;
  Renderer r;
  r.Open(DeviceSpec());
  EXPECT_FALSE(r.KernelsFromCache());
  EXPECT_FALSE(r.ProbeLayout().empty());
  r.Shutdown();
  const std::vector<std::string> lines = log.Lines();
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find(fileB.string()), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("another key"), std::string::npos) << lines[0];
  EXPECT_NE(ReadBytes(fileB), bytesA) << "B's entry was rewritten";
  fs::remove_all(dir);
  fs::remove_all(kernels);
}

// Only the cache entry and no temporary beside it.
void ExpectNoTemporaries(const std::string& dir) {
  for (const fs::path& p : FilesIn(dir))
    EXPECT_EQ(p.filename().string().find(".tmp"), std::string::npos) << "left behind: " << p;
}

TEST(ProgramCache, FailedWriteLeavesNoTemporary) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  const std::string dir = OwnDir("program_cache_write_fails");
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", dir);
  for (size_t after : {size_t{0}, size_t{100000}}) {
    cl::InjectCacheWriteFailure(ENOSPC, after);
    WarningCapture log;
    Renderer r;
    r.Open(DeviceSpec());
    EXPECT_FALSE(r.ProbeLayout().empty()) << "the render does not depend on the cache";
    r.Shutdown();
    cl::InjectCacheWriteFailure(0, 0, 0);
    EXPECT_TRUE(FilesIn(dir).empty()) << "after " << after << " bytes";
    const std::vector<std::string> lines = log.Lines();
    ASSERT_EQ(lines.size(), 1u);
    EXPECT_NE(lines[0].find("cannot write program cache file"), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find(std::strerror(ENOSPC)), std::string::npos) << lines[0];
  }
  // Straight through WriteCacheFile as well.
  cl::InjectCacheWriteFailure(ENOSPC, 10);
  EXPECT_NE(cl::WriteCacheFile(fs::path(dir) / "program-x.bin", std::string(100, 'x')), "");
  EXPECT_TRUE(FilesIn(dir).empty());
  fs::remove_all(dir);
}

// The cache directory on a real 64 KiB filesystem (tmpfs): the program's
// entry does not fit. Needs the right to mount (root); skipped otherwise.
TEST(ProgramCache, FullFilesystemLeavesNoTemporary) {
  if (ListDevices().empty()) GTEST_SKIP() << "no OpenCL device on this host";
  const std::string dir = OwnDir("program_cache_full_fs");
  if (mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=64k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  struct Unmount {
    std::string dir;
    ~Unmount() { umount(dir.c_str()); }
  } unmount{dir};
  test::ScopedEnv cache("RENDERGIRL_CACHE_DIR", dir);
  for (int round = 0; round < 2; ++round) {
    WarningCapture log;
    Renderer r;
    r.Open(DeviceSpec());
    EXPECT_FALSE(r.KernelsFromCache());
    EXPECT_FALSE(r.ProbeLayout().empty());
    r.Shutdown();
    EXPECT_TRUE(FilesIn(dir).empty()) << "round " << round;
    const std::vector<std::string> lines = log.Lines();
    ASSERT_EQ(lines.size(), 1u);
    EXPECT_NE(lines[0].find(dir), std::string::npos) << lines[0];
  }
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
