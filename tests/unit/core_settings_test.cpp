// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/settings.h>

#include "support/io_test_util.h"

#include <gtest/gtest.h>

namespace rg {
namespace {

TEST(RenderSettings, DefaultsAreValid) { EXPECT_NO_THROW(ValidateSettings(RenderSettings{})); }

TEST(RenderSettings, EmptyAndAbsurdSizesAreRefusedWithTheValues) {
  RenderSettings s;
  s.width = 0;
  EXPECT_NE(test::ErrorMessage([&] { ValidateSettings(s); }).find("0x600"), std::string::npos);
  s.width = 100000;
  s.height = 100000;
  EXPECT_NE(test::ErrorMessage([&] { ValidateSettings(s); }).find("100000x100000"), std::string::npos);
  s.width = 20000;
  s.height = 20000;  // each side fine, too many pixels
  EXPECT_NE(test::ErrorMessage([&] { ValidateSettings(s); }).find("too large"), std::string::npos);
}

TEST(RenderSettings, SamplesAndDepthRanges) {
  RenderSettings s;
  s.spp = 0;
  EXPECT_NE(test::ErrorMessage([&] { ValidateSettings(s); }).find("samples per pixel 0"), std::string::npos);
  s.spp = 1;
  s.maxDepth = 9;
  EXPECT_NE(test::ErrorMessage([&] { ValidateSettings(s); }).find("max depth 9"), std::string::npos);
}

TEST(RenderSettings, BvhModeNamesRoundTrip) {
  EXPECT_EQ(ParseBvhMode("paper"), BvhMode::Paper);
  EXPECT_EQ(ParseBvhMode("sah"), BvhMode::Sah);
  EXPECT_STREQ(BvhModeName(BvhMode::Paper), "paper");
  for (BvhMode mode : kBvhModes) EXPECT_EQ(ParseBvhMode(BvhModeName(mode)), mode);
  EXPECT_EQ(BvhModeList(), "paper, sah, ordered, wide");
  const std::string message = test::ErrorMessage([] { ParseBvhMode("kd"); });
  EXPECT_NE(message.find("'kd'"), std::string::npos);
  EXPECT_NE(message.find("(expected paper, sah, ordered, wide)"), std::string::npos) << message;
}

}  // namespace
}  // namespace rg
