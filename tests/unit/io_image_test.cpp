// SPDX-License-Identifier: LGPL-3.0-or-later
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "support/io_test_util.h"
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

}  // namespace
}  // namespace rg
