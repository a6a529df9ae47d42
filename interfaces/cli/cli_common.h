// SPDX-License-Identifier: LGPL-3.0-or-later
// What the command-line front ends (the rendergirl console and rg_bench) share:
// parsing with one-line errors, and library messages on stderr. Header-only,
// so the core library stays free of CLI11.
#pragma once

#include <rendergirl/log.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <string>
#include <string_view>

namespace rg::cli {

/// Parses argv into `app`. Returns -1 when the program should go on;
/// otherwise the exit code: 0 after --help, --help-all or --version (printed
/// by CLI11), 1 after a usage error, printed as one line on stderr.
inline int Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    std::fprintf(stderr, "error: %s (see --help)\n", msg.c_str());
    return 1;
  }
  return -1;
}

/// Sends the library's messages to stderr as "LEVEL: message".
inline void LogToStderr() {
  SetLogSink([](LogLevel level, std::string_view message) {
    std::fprintf(stderr, "%s: %.*s\n", std::string(LogLevelName(level)).c_str(), static_cast<int>(message.size()),
                 message.data());
  });
}

}  // namespace rg::cli
