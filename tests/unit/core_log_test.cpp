// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/log.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace rg {
namespace {

struct SinkGuard {
  ~SinkGuard() {
    SetLogSink({});
    SetLogLevel(LogLevel::Warning);
  }
};

TEST(Log, ReplaceableSinkReceivesLinesAtOrAboveTheLevel) {
  SinkGuard guard;
  std::vector<std::pair<LogLevel, std::string>> lines;
  SetLogSink([&](LogLevel level, std::string_view message) { lines.emplace_back(level, std::string(message)); });
  SetLogLevel(LogLevel::Info);
  LogDebug("hidden {}", 1);
  LogInfo("shown {}", 2);
  LogWarning("careful {}", 3);
  Log(LogLevel::Error, "broken");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], (std::pair<LogLevel, std::string>{LogLevel::Info, "shown 2"}));
  EXPECT_EQ(lines[1].first, LogLevel::Warning);
  EXPECT_EQ(lines[1].second, "careful 3");
  EXPECT_EQ(lines[2].first, LogLevel::Error);
}

TEST(Log, DefaultLevelIsWarning) {
  SinkGuard guard;
  int count = 0;
  SetLogSink([&](LogLevel, std::string_view) { ++count; });
  LogInfo("not shown");
  LogWarning("shown");
  EXPECT_EQ(count, 1);
  EXPECT_EQ(GetLogLevel(), LogLevel::Warning);
}

TEST(Log, LevelNamesMatchTheConsoleContract) {
  EXPECT_EQ(LogLevelName(LogLevel::Warning), "warning");
  EXPECT_EQ(LogLevelName(LogLevel::Error), "error");
  EXPECT_EQ(LogLevelName(LogLevel::Info), "info");
  EXPECT_EQ(LogLevelName(LogLevel::Debug), "debug");
}

}  // namespace
}  // namespace rg
