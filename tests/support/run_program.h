// SPDX-License-Identifier: LGPL-3.0-or-later
// Runs a front end (console, desktop app) as a user would, for the tests that
// check its exit code, output and messages.
#pragma once

#include <string>

namespace rg::test {

/// What a program left behind.
struct ProgramResult {
  int code = -1;  ///< exit status; 128 + signal when killed; 124 when timeout(1) stopped it
  std::string out, err;
};

/// The whole file ("" when it cannot be read).
std::string ReadWholeFile(const std::string& path);

/// Runs `env program args` through the shell with stdin closed; stdout and
/// stderr are kept in files under `dir` (which must exist). `args` and `env`
/// are shell text, already quoted; `program` is quoted here. With
/// `timeoutSeconds` > 0 a hung program is stopped by timeout(1).
ProgramResult RunProgram(const std::string& program, const std::string& args, const std::string& dir,
                         const std::string& env = "", int timeoutSeconds = 0);

}  // namespace rg::test
