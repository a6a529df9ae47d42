// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/run_program.h"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace rg::test {

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ProgramResult RunProgram(const std::string& program, const std::string& args, const std::string& dir,
                         const std::string& env, int timeoutSeconds) {
  // ctest runs test processes in parallel and a test may run several programs: pid and counter keep their files apart.
  static std::atomic<int> counter{0};
  const std::string tag = fmt::format("{}/run_{}_{}", dir, getpid(), ++counter);
  const std::string timeout = timeoutSeconds > 0 ? fmt::format("timeout {} ", timeoutSeconds) : std::string();
  const std::string cmd =
      fmt::format("{} {}'{}' {} >'{}.out' 2>'{}.err' </dev/null", env, timeout, program, args, tag, tag);
  const int status = std::system(cmd.c_str());
  ProgramResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = ReadWholeFile(tag + ".out");
  r.err = ReadWholeFile(tag + ".err");
  return r;
}

}  // namespace rg::test
