// SPDX-License-Identifier: LGPL-3.0-or-later
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <limits>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "support/io_test_util.h"
#include "support/run_program.h"
#include "support/test_paths.h"

namespace rg {
namespace {

using test::ErrorMessage;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr uint32_t kMiss = 0xFFFFFFFFu;

/// A small frame with distinct values in every pixel and channel.
Frame Gradient(uint32_t width, uint32_t height) {
  Frame f;
  f.width = width;
  f.height = height;
  f.rgba.resize(size_t(width) * height * 4);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      float* p = &f.rgba[(size_t(y) * width + x) * 4];
      p[0] = float(x) / float(width - 1);
      p[1] = float(y) / float(height - 1);
      p[2] = 0.5f * float(x + y) / float(width + height - 2);
      p[3] = 1.0f - 0.25f * float(y) / float(height - 1);
    }
  return f;
}

/// Adds every AOV, with misses in the top-left pixel.
void AddAovs(Frame& f) {
  const size_t n = size_t(f.width) * f.height;
  f.depth.resize(n);
  f.normal.resize(n * 3);
  f.object.resize(n);
  f.triangle.resize(n);
  for (size_t i = 0; i < n; ++i) {
    f.depth[i] = 0.5f + float(i) * 1.25f;
    f.normal[3 * i + 0] = -0.25f;
    f.normal[3 * i + 1] = float(i) / float(n);
    f.normal[3 * i + 2] = 0.75f;
    f.object[i] = uint32_t(i % 3);
    f.triangle[i] = uint32_t(1000000 + i * 7);
  }
  f.depth[0] = kInf;
  f.normal[0] = f.normal[1] = f.normal[2] = 0.0f;
  f.object[0] = kMiss;
  f.triangle[0] = kMiss;
}

/// A frame of noise: it does not compress, so its PNG and EXR are large.
Frame Noise(uint32_t width, uint32_t height, uint32_t seed) {
  Frame f;
  f.width = width;
  f.height = height;
  f.rgba.resize(size_t(width) * height * 4);
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (float& v : f.rgba) v = unit(random);
  return f;
}

/// The frame as it reads back from a PNG (8-bit sRGB), via `dir`/expected.png.
Frame ReadPngAfterWrite(const std::string& dir, const Frame& frame) {
  WritePng(dir + "/expected.png", frame);
  return ReadPng(dir + "/expected.png");
}

/// The names in a directory.
std::set<std::string> Listing(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.insert(entry.path().filename().string());
  return names;
}

/// Files larger than `bytes` cannot be written while it lives: writes past
/// the limit fail with EFBIG (SIGXFSZ ignored), as on a full disk, for root too.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &m_old);
    m_oldHandler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = m_old;
    limit.rlim_cur = bytes;
    m_ok = setrlimit(RLIMIT_FSIZE, &limit) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &m_old);
    std::signal(SIGXFSZ, m_oldHandler);
  }
  bool Ok() const { return m_ok; }

 private:
  rlimit m_old{};
  void (*m_oldHandler)(int) = nullptr;
  bool m_ok = false;
};

TEST(ImageIo, SrgbTransferFunction) {
  EXPECT_FLOAT_EQ(LinearToSrgb(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(LinearToSrgb(1.0f), 1.0f);
  EXPECT_NEAR(LinearToSrgb(0.5f), 0.735357f, 1e-5f);
  EXPECT_NEAR(LinearToSrgb(0.002f), 0.002f * 12.92f, 1e-7f) << "linear segment near black";
  EXPECT_NEAR(SrgbToLinear(0.735357f), 0.5f, 1e-5f);
  EXPECT_FLOAT_EQ(LinearToSrgb(2.0f), 1.0f);
  EXPECT_FLOAT_EQ(LinearToSrgb(-1.0f), 0.0f);
  EXPECT_FLOAT_EQ(LinearToSrgb(std::nanf("")), 0.0f);
  for (int i = 0; i <= 255; ++i) {
    const float e = float(i) / 255.0f;
    EXPECT_NEAR(LinearToSrgb(SrgbToLinear(e)), e, 1e-5f) << i;
  }
}

TEST(ImageIo, PngRoundTrip) {
  const Frame frame = Gradient(7, 5);
  const std::string path = test::TempDir("png_round_trip") + "/gradient.png";
  WritePng(path, frame);
  const Frame back = ReadPng(path);
  ASSERT_EQ(back.width, 7u);
  ASSERT_EQ(back.height, 5u);
  ASSERT_EQ(back.rgba.size(), frame.rgba.size());
  EXPECT_TRUE(back.depth.empty());
  for (size_t i = 0; i < frame.rgba.size(); ++i) {
    if (i % 4 == 3) {
      EXPECT_NEAR(back.rgba[i], frame.rgba[i], 0.5f / 255.0f + 1e-6f) << i;
    } else {
      // Exact 8-bit sRGB codes: the encoded values must round to the same byte.
      EXPECT_EQ(std::lround(LinearToSrgb(back.rgba[i]) * 255.0f), std::lround(LinearToSrgb(frame.rgba[i]) * 255.0f))
          << i;
    }
  }
  // Row 0 is the top row: the first pixel is (0, 0), the last (1, 1).
  EXPECT_FLOAT_EQ(back.rgba[0], 0.0f);
  EXPECT_FLOAT_EQ(back.rgba[back.rgba.size() - 4], 1.0f);
  EXPECT_FLOAT_EQ(back.rgba[back.rgba.size() - 3], 1.0f);
}

TEST(ImageIo, PngEncodesSrgbAndClamps) {
  Frame f;
  f.width = 4;
  f.height = 1;
  f.rgba = {0.5f, 0.5f, 0.5f, 0.5f,  5.0f,       -1.0f, std::nanf(""), 2.0f,
            kInf, 0.0f, 1.0f, -3.0f, 0.0031308f, 0.2f,  0.8f,          1.0f};
  const std::string path = test::TempDir("png_clamp") + "/clamp.png";
  WritePng(path, f);
  const Frame back = ReadPng(path);
  // 0.5 linear is sRGB code 188; alpha stays linear (code 128).
  EXPECT_FLOAT_EQ(back.rgba[0], SrgbToLinear(188.0f / 255.0f));
  EXPECT_FLOAT_EQ(back.rgba[3], 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(back.rgba[4], 1.0f);
  EXPECT_FLOAT_EQ(back.rgba[5], 0.0f);
  EXPECT_FLOAT_EQ(back.rgba[6], 0.0f) << "NaN writes as black";
  EXPECT_FLOAT_EQ(back.rgba[7], 1.0f);
  EXPECT_FLOAT_EQ(back.rgba[8], 1.0f);
  EXPECT_FLOAT_EQ(back.rgba[11], 0.0f);
}

TEST(ImageIo, ExrRoundTripWithoutAovs) {
  Frame frame = Gradient(6, 4);
  frame.rgba[5] = 17.5f;  // EXR keeps values above 1
  const std::string path = test::TempDir("exr_plain") + "/plain.exr";
  WriteExr(path, frame);
  const Frame back = ReadExr(path);
  ASSERT_EQ(back.width, 6u);
  ASSERT_EQ(back.height, 4u);
  EXPECT_EQ(back.rgba, frame.rgba) << "FLOAT channels are lossless";
  EXPECT_TRUE(back.depth.empty());
  EXPECT_TRUE(back.normal.empty());
  EXPECT_TRUE(back.object.empty());
  EXPECT_TRUE(back.triangle.empty());
}

TEST(ImageIo, ExrRoundTripWithAovs) {
  Frame frame = Gradient(5, 3);
  AddAovs(frame);
  const std::string path = test::TempDir("exr_aovs") + "/aovs.exr";
  WriteExr(path, frame);
  const Frame back = ReadExr(path);
  EXPECT_EQ(back.rgba, frame.rgba);
  EXPECT_EQ(back.depth, frame.depth);
  EXPECT_EQ(back.depth[0], kInf) << "+inf marks a miss";
  EXPECT_EQ(back.normal, frame.normal);
  EXPECT_EQ(back.object, frame.object);
  EXPECT_EQ(back.triangle, frame.triangle);
  EXPECT_EQ(back.triangle[0], kMiss) << "UINT channels keep 0xFFFFFFFF exactly";
}

TEST(ImageIo, ExrWritesOnlyTheAovsPresent) {
  Frame frame = Gradient(3, 3);
  AddAovs(frame);
  frame.normal.clear();
  frame.object.clear();
  const std::string path = test::TempDir("exr_some_aovs") + "/some.exr";
  WriteExr(path, frame);
  const Frame back = ReadExr(path);
  EXPECT_EQ(back.depth, frame.depth);
  EXPECT_EQ(back.triangle, frame.triangle);
  EXPECT_TRUE(back.normal.empty());
  EXPECT_TRUE(back.object.empty());
}

TEST(ImageIo, WriteImageDispatchesOnLowerCasedExtension) {
  const Frame frame = Gradient(4, 4);
  const std::string dir = test::TempDir("write_image");
  WriteImage(dir + "/upper.PNG", frame);
  EXPECT_EQ(ReadPng(dir + "/upper.PNG").width, 4u);
  WriteImage(dir + "/mixed.Exr", frame);
  EXPECT_EQ(ReadExr(dir + "/mixed.Exr").rgba, frame.rgba);
}

TEST(ImageIo, UnknownExtensionThrows) {
  const Frame frame = Gradient(2, 2);
  const std::string dir = test::TempDir("unknown_ext");
  for (const char* name : {"out.jpg", "out", "out.png.bak"}) {
    const std::string path = dir + "/" + name;
    const std::string message = ErrorMessage([&] { WriteImage(path, frame); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_FALSE(std::filesystem::exists(path));
  }
}

TEST(ImageIo, UnwritablePathThrowsWithThePath) {
  const Frame frame = Gradient(2, 2);
  const std::string dir = test::TempDir("unwritable");
  // Tests may run as root, so permissions prove nothing: use a missing
  // directory and a path that is a directory.
  for (const std::string& path : {dir + "/missing/out.png", dir + "/missing/out.exr"}) {
    const std::string message = ErrorMessage([&] { WriteImage(path, frame); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
  }
  std::filesystem::create_directories(dir + "/taken.png");
  std::filesystem::create_directories(dir + "/taken.exr");
  EXPECT_NE(ErrorMessage([&] { WritePng(dir + "/taken.png", frame); }).find("taken.png"), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { WriteExr(dir + "/taken.exr", frame); }).find("taken.exr"), std::string::npos);
}

TEST(ImageIo, MismatchedFrameThrowsBeforeWriting) {
  Frame frame = Gradient(3, 2);
  frame.rgba.pop_back();
  const std::string dir = test::TempDir("mismatch");
  EXPECT_THROW(WritePng(dir + "/a.png", frame), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.png"));
  frame = Gradient(3, 2);
  frame.depth.resize(5);
  const std::string message = ErrorMessage([&] { WriteExr(dir + "/b.exr", frame); });
  EXPECT_NE(message.find("depth"), std::string::npos) << message;
  EXPECT_THROW(WritePng(dir + "/c.png", Frame{}), Error);
}

TEST(ImageIo, ReadingBadFilesThrowsWithThePath) {
  const std::string dir = test::TempDir("read_bad");
  const std::string text = test::WriteTextFile(dir, "text.png", "this is not an image\n");
  EXPECT_NE(ErrorMessage([&] { ReadPng(text); }).find(text), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { ReadExr(text); }).find(text), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { ReadPng(dir + "/absent.png"); }).find("absent.png"), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { ReadExr(dir + "/absent.exr"); }).find("absent.exr"), std::string::npos);
  // A PNG cut short fails inside libpng, which must come back as rg::Error.
  WritePng(dir + "/whole.png", Gradient(16, 16));
  const auto size = std::filesystem::file_size(dir + "/whole.png");
  std::filesystem::copy_file(dir + "/whole.png", dir + "/cut.png");
  std::filesystem::resize_file(dir + "/cut.png", size / 2);
  EXPECT_NE(ErrorMessage([&] { ReadPng(dir + "/cut.png"); }).find("cut.png"), std::string::npos);
}

TEST(ImageIo, FailedWriteKeepsTheOldFileAndNoTemporary) {
  const std::string dir = test::TempDir("atomic_failure");
  for (const char* name : {"old.png", "old.exr"}) {
    const std::string path = dir + "/" + name;
    WriteImage(path, Gradient(4, 4));
    const std::string before = test::ReadWholeFile(path);
    ASSERT_FALSE(before.empty());
    const std::set<std::string> listing = Listing(dir);
    {
      // The old file fits under the limit; a 256 x 256 frame of noise does not.
      FileSizeLimit limit(before.size() + 4096);
      ASSERT_TRUE(limit.Ok());
      const std::string message = ErrorMessage([&] { WriteImage(path, Noise(256, 256, 7)); });
      EXPECT_NE(message.find(path), std::string::npos) << message;
    }
    EXPECT_EQ(test::ReadWholeFile(path), before) << name << ": the old image's bytes are untouched";
    EXPECT_EQ(Listing(dir), listing) << name << ": no temporary left behind";
  }
  // A directory that stops taking files; permissions bind only a non-root user.
  if (geteuid() != 0) {
    const std::string locked = test::TempDir("atomic_locked");
    WritePng(locked + "/old.png", Gradient(4, 4));
    const std::string before = test::ReadWholeFile(locked + "/old.png");
    std::filesystem::permissions(locked, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    EXPECT_THROW(WritePng(locked + "/old.png", Gradient(8, 8)), Error);
    std::filesystem::permissions(locked, std::filesystem::perms::owner_all);
    EXPECT_EQ(test::ReadWholeFile(locked + "/old.png"), before);
    EXPECT_EQ(Listing(locked), std::set<std::string>{"old.png"});
  }
}

TEST(ImageIo, WriteThroughASymlinkKeepsTheLinkAndUpdatesItsTarget) {
  namespace fs = std::filesystem;
  const std::string dir = test::TempDir("atomic_symlink");
  fs::create_directories(dir + "/images");
  WritePng(dir + "/images/real.png", Gradient(4, 4));
  fs::create_symlink("images/real.png", dir + "/link.png");  // relative, resolved from the link's folder
  fs::create_symlink(dir + "/link.png", dir + "/chain.png");
  const Frame frame = Gradient(6, 5);
  WritePng(dir + "/chain.png", frame);
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir + "/chain.png")));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir + "/link.png")));
  EXPECT_EQ(fs::read_symlink(dir + "/link.png"), fs::path("images/real.png"));
  EXPECT_EQ(ReadPng(dir + "/images/real.png").width, 6u) << "the link's target holds the new image";
  EXPECT_EQ(Listing(dir), (std::set<std::string>{"chain.png", "images", "link.png"}));
  EXPECT_EQ(Listing(dir + "/images"), std::set<std::string>{"real.png"});
  // A dangling link: the write creates its target.
  fs::create_symlink("images/new.exr", dir + "/dangling.exr");
  WriteImage(dir + "/dangling.exr", frame);
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir + "/dangling.exr")));
  EXPECT_EQ(ReadExr(dir + "/images/new.exr").rgba, frame.rgba);
}

TEST(ImageIo, ReplacedFileKeepsItsPermissions) {
  const std::string path = test::TempDir("atomic_mode") + "/kept.png";
  WritePng(path, Gradient(4, 4));
  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  WritePng(path, Gradient(5, 5));
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(ReadPng(path).width, 5u);
}

TEST(ImageIo, DevicesAreWrittenInPlaceAndReadOnlyFilesRefused) {
  // Nothing to replace in a device: /dev/null takes the bytes and stays a device.
  EXPECT_NO_THROW(WritePng("/dev/null", Gradient(4, 4)));
  EXPECT_NO_THROW(WriteExr("/dev/null", Gradient(4, 4)));
  EXPECT_NO_THROW(CheckOutputFile("/dev/null"));
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/null"));
  if (geteuid() != 0) {
    // The rename could replace a read-only file; the write refuses it as fopen would.
    const std::string path = test::TempDir("atomic_read_only") + "/locked.png";
    WritePng(path, Gradient(4, 4));
    ASSERT_EQ(chmod(path.c_str(), 0444), 0);
    const std::string before = test::ReadWholeFile(path);
    EXPECT_NE(ErrorMessage([&] { WritePng(path, Gradient(5, 5)); }).find(path), std::string::npos);
    EXPECT_EQ(test::ReadWholeFile(path), before);
  }
}

TEST(ImageIo, RacingWritersLeaveAWholePng) {
  // Writers replace one path while a reader decodes it: every read sees a
  // whole image (the old or a new one), never a file cut short.
  const std::string dir = test::TempDir("atomic_race");
  const std::string path = dir + "/race.png";
  std::vector<Frame> frames;
  for (uint32_t i = 0; i < 3; ++i) frames.push_back(Noise(96, 64, 100 + i));
  WritePng(path, frames[0]);
  std::atomic<bool> done{false};
  std::atomic<int> reads{0}, badReads{0}, writeErrors{0};
  std::string firstBad;
  std::thread reader([&] {
    while (!done) {
      try {
        if (ReadPng(path).width != 96) ++badReads;
      } catch (const Error& e) {
        if (badReads++ == 0) firstBad = e.what();
      }
      ++reads;
    }
  });
  std::vector<std::thread> writers;
  for (size_t w = 0; w < frames.size(); ++w)
    writers.emplace_back([&, w] {
      for (int i = 0; i < 15; ++i) {
        try {
          WritePng(path, frames[w]);
        } catch (const Error&) {
          ++writeErrors;
        }
      }
    });
  for (std::thread& t : writers) t.join();
  done = true;
  reader.join();
  EXPECT_EQ(writeErrors, 0);
  EXPECT_EQ(badReads, 0) << "of " << reads << " reads; first: " << firstBad;
  const Frame last = ReadPng(path);
  bool matches = false;
  for (const Frame& f : frames) {
    const Frame expected = ReadPngAfterWrite(dir, f);
    matches = matches || expected.rgba == last.rgba;
  }
  EXPECT_TRUE(matches) << "the file is one writer's image whole";
  EXPECT_EQ(Listing(dir), (std::set<std::string>{"race.png", "expected.png"})) << "no temporary left behind";
}

TEST(ImageIo, CheckImageOutputRefusesBeforeAnyWrite) {
  const std::string dir = test::TempDir("check_output");
  std::filesystem::create_directories(dir + "/taken.png");
  EXPECT_NO_THROW(CheckImageOutput(dir + "/fine.png"));
  EXPECT_NO_THROW(CheckImageOutput(dir + "/FINE.EXR"));
  EXPECT_NO_THROW(CheckOutputFile(dir + "/row.json"));
  EXPECT_EQ(Listing(dir), std::set<std::string>{"taken.png"}) << "checking writes nothing";
  struct Bad {
    std::string path, mention;
  } cases[] = {{dir + "/.png", "extension without a file name"},
               {dir + "/x.tiff", "'.tiff'"},
               {dir + "/missing/x.png", "does not exist"},
               {dir + "/taken.png", "is a directory"},
               {dir, "is a directory"},
               {"/sys/x.png", "not writable"}};
  for (const Bad& b : cases) {
    const std::string message = ErrorMessage([&] { CheckImageOutput(b.path); });
    EXPECT_NE(message.find(b.path), std::string::npos) << message;
    EXPECT_NE(message.find(b.mention), std::string::npos) << message;
  }
  EXPECT_NE(ErrorMessage([&] { WriteImage(dir + "/.png", Gradient(2, 2)); }).find("without a file name"),
            std::string::npos);
}

}  // namespace
}  // namespace rg
