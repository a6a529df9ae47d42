// SPDX-License-Identifier: LGPL-3.0-or-later
// The one parser of numbers and X,Y,Z vectors that the console and the wx app share.
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/parse.h>

#include <clocale>
#include <string>

#include "support/io_test_util.h"

namespace rg {
namespace {

using test::ErrorMessage;

TEST(CoreParse, FloatAcceptsDecimalForms) {
  EXPECT_EQ(ParseFloat("--fov", "45"), 45.0f);
  EXPECT_EQ(ParseFloat("--fov", "-2.5"), -2.5f);
  EXPECT_EQ(ParseFloat("--fov", "+1.25"), 1.25f);
  EXPECT_EQ(ParseFloat("--fov", "3e2"), 300.0f);
  EXPECT_EQ(ParseFloat("--fov", ".5"), 0.5f);
  EXPECT_EQ(ParseFloat("--fov", " 7 \t"), 7.0f) << "spaces around the number";
  EXPECT_FLOAT_EQ(ParseFloat("--fov", "1e-40"), 1e-40f) << "a denormal float is a float";
}

TEST(CoreParse, FloatRefusesWithTheOptionAndTheText) {
  for (const char* bad : {"", " ", "x", "1x", "1.5.2", "1,5", "--1", "+-1", "++1", "0x10", "inf", "-inf", "nan",
                          "infinity", "1e39", "-1e39", "1e400", "1e-400"}) {
    const std::string message = ErrorMessage([&] { ParseFloat("--light intensity", bad); });
    EXPECT_EQ(message.rfind("--light intensity: ", 0), 0u) << bad << ": " << message;
    EXPECT_NE(message.find(std::string("'") + bad + "'"), std::string::npos) << bad << ": " << message;
  }
  EXPECT_NE(ErrorMessage([&] { ParseFloat("--fov", "inf"); }).find("not a finite number"), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { ParseFloat("--fov", "1e39"); }).find("out of range"), std::string::npos)
      << "finite as a double, not as a float";
}

TEST(CoreParse, Vec3AcceptsSpacesAndSigns) {
  EXPECT_EQ(ParseVec3("Camera position", " 1.5, -2 ,3e2"), (Vec3{1.5f, -2.0f, 300.0f}));
  EXPECT_EQ(ParseVec3("--camera-pos", "278,273,-800"), (Vec3{278.0f, 273.0f, -800.0f}));
  EXPECT_EQ(ParseVec3("--world", "+0.25,0.5,.75"), (Vec3{0.25f, 0.5f, 0.75f}));
}

TEST(CoreParse, Vec3RefusesWithTheFieldAndTheText) {
  for (const char* bad : {"", "1", "1,2", "1,2,3,4", "1,x,3", "1,,3", ",2,3", "1,2,3,", "1,2,inf", "nan,0,0", "1;2;3",
                          "1 2 3", "1,2,1e39"}) {
    const std::string message = ErrorMessage([&] { ParseVec3("--camera-pos", bad); });
    EXPECT_EQ(message.rfind("--camera-pos: ", 0), 0u) << bad << ": " << message;
    EXPECT_NE(message.find(std::string("'") + bad + "'"), std::string::npos) << bad << ": " << message;
  }
  // A bad component is named on its own, with the whole value for context.
  const std::string message = ErrorMessage([&] { ParseVec3("--world", "0.1, bad ,0.3"); });
  EXPECT_NE(message.find("'bad'"), std::string::npos) << message;
  EXPECT_NE(message.find("'0.1, bad ,0.3'"), std::string::npos) << message;
  EXPECT_NE(ErrorMessage([&] { ParseVec3("--world", "1,2"); }).find("expected X,Y,Z"), std::string::npos);
}

TEST(CoreParse, FormatVec3ReadsBack) {
  const Vec3 v{0.25f, -1.5f, 278.0f};
  EXPECT_EQ(FormatVec3(v), "0.25, -1.5, 278");
  EXPECT_EQ(ParseVec3("field", FormatVec3(v)), v);
  const Vec3 small{1e-7f, 123456.0f, -0.333333f};
  const Vec3 back = ParseVec3("field", FormatVec3(small));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], small[i], std::abs(small[i]) * 1e-5f) << i;
}

TEST(CoreParse, NumbersDoNotFollowTheLocale) {
  // A GUI toolkit may switch LC_NUMERIC to a locale whose decimal point is a
  // comma; the text of options and fields keeps its meaning.
  const std::string old = std::setlocale(LC_NUMERIC, nullptr);
  bool switched = false;
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8"})
    if (std::setlocale(LC_NUMERIC, name)) {
      switched = true;
      break;
    }
  const float f = ParseFloat("--fov", "1.5");
  const Vec3 v = ParseVec3("--world", "0.5,0.25,1.5");
  const std::string text = FormatVec3({0.5f, 0.25f, 1.5f});
  std::setlocale(LC_NUMERIC, old.c_str());
  EXPECT_EQ(f, 1.5f);
  EXPECT_EQ(v, (Vec3{0.5f, 0.25f, 1.5f}));
  EXPECT_EQ(text, "0.5, 0.25, 1.5");
  if (!switched) GTEST_SKIP() << "no comma-decimal locale installed; checked in the C locale only";
}

}  // namespace
}  // namespace rg
