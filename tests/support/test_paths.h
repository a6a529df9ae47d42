// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <optional>
#include <string>

namespace rg::test {

/// The project's source tree: RG_TEST_SOURCE_DIR from the environment when set
/// (test binaries carried to another machine), else the tree they were built from.
std::string SourceDir();
/// Absolute path of a file under the project's scenes/ folder.
std::string BundledScene(const std::string& relative);
/// Absolute path under ../shared/scenes (large scenes not bundled); empty when absent.
std::string SharedScene(const std::string& relative);
/// The `rendergirl` console: RG_TEST_CONSOLE from the environment when set
/// (test binaries carried to another machine), else the one built beside them.
std::string ConsolePath();
/// Sets an environment variable for the life of the object, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value);
  ~ScopedEnv();
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* m_name;
  std::optional<std::string> m_old;
};

/// A fresh, empty temporary directory for one test.
std::string TempDir(const std::string& name);

}  // namespace rg::test
