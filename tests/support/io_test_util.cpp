// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/io_test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace rg::test {

std::string WriteTextFile(const std::string& dir, const std::string& name, const std::string& content) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  // Binary mode: tests about line endings need the bytes exactly as given.
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  if (!out) ADD_FAILURE() << "could not write " << path;
  return path;
}

std::string ErrorMessage(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected rg::Error, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected rg::Error, nothing was thrown";
  return {};
}

}  // namespace rg::test
