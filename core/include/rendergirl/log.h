// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <fmt/format.h>

#include <functional>
#include <string>
#include <string_view>

namespace rg {

/// Severity of a log line.
enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

/// Receives every log line at or above the current level. Must be thread-safe
/// if renders run on a worker thread.
using LogSink = std::function<void(LogLevel, std::string_view)>;

/// Replaces the sink. The default writes "warning: ..." style lines to stderr.
/// Passing an empty function restores the default.
void SetLogSink(LogSink sink);
/// Lines below this level are dropped (default: Warning).
void SetLogLevel(LogLevel level);
/// Current minimum level.
LogLevel GetLogLevel();
/// Sends one line to the sink if its level is enabled.
void Log(LogLevel level, std::string_view message);
/// Lower-case name of a level ("debug", "info", "warning", "error").
std::string_view LogLevelName(LogLevel level);

/// fmt-style convenience wrappers.
template <typename... Args>
void LogDebug(fmt::format_string<Args...> f, Args&&... args) {
  if (GetLogLevel() <= LogLevel::Debug) Log(LogLevel::Debug, fmt::format(f, std::forward<Args>(args)...));
}
/// @copydoc LogDebug
template <typename... Args>
void LogInfo(fmt::format_string<Args...> f, Args&&... args) {
  if (GetLogLevel() <= LogLevel::Info) Log(LogLevel::Info, fmt::format(f, std::forward<Args>(args)...));
}
/// @copydoc LogDebug
template <typename... Args>
void LogWarning(fmt::format_string<Args...> f, Args&&... args) {
  if (GetLogLevel() <= LogLevel::Warning) Log(LogLevel::Warning, fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace rg
