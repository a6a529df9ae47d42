// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/log.h>

#include <atomic>
#include <cstdio>
#include <mutex>

namespace rg {
namespace {

std::mutex g_sinkMutex;
LogSink g_sink;
std::atomic<int> g_level{static_cast<int>(LogLevel::Warning)};

}  // namespace

std::string_view LogLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::Debug: return "debug";
    case LogLevel::Info: return "info";
    case LogLevel::Warning: return "warning";
    case LogLevel::Error: return "error";
  }
  return "log";
}

void SetLogSink(LogSink sink) {
  std::lock_guard lock(g_sinkMutex);
  g_sink = std::move(sink);
}

void SetLogLevel(LogLevel level) { g_level.store(static_cast<int>(level)); }

LogLevel GetLogLevel() { return static_cast<LogLevel>(g_level.load()); }

void Log(LogLevel level, std::string_view message) {
  if (static_cast<int>(level) < g_level.load()) return;
  std::lock_guard lock(g_sinkMutex);
  if (g_sink) {
    g_sink(level, message);
    return;
  }
  std::string_view name = LogLevelName(level);
  std::fprintf(stderr, "%.*s: %.*s\n", static_cast<int>(name.size()), name.data(),
               static_cast<int>(message.size()), message.data());
}

}  // namespace rg
