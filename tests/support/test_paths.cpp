// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/test_paths.h"

#include <cstdlib>
#include <filesystem>

namespace rg::test {

std::string SourceDir() {
  const char* dir = std::getenv("RG_TEST_SOURCE_DIR");
  return dir && *dir ? std::string(dir) : std::string(RG_SOURCE_DIR);
}

std::string BundledScene(const std::string& relative) {
  return (std::filesystem::path(SourceDir()) / "scenes" / relative).string();
}

ScopedEnv::ScopedEnv(const char* name, const std::string& value) : m_name(name) {
  if (const char* old = std::getenv(name)) m_old = old;
  setenv(name, value.c_str(), 1);
}

ScopedEnv::~ScopedEnv() {
  if (m_old) setenv(m_name, m_old->c_str(), 1);
  else unsetenv(m_name);
}

std::string ConsolePath() {
  const char* path = std::getenv("RG_TEST_CONSOLE");
  if (path && *path) return path;
#ifdef RG_CONSOLE_PATH
  return RG_CONSOLE_PATH;
#else
  return "rendergirl";
#endif
}

std::string SharedScene(const std::string& relative) {
  auto p = std::filesystem::path(SourceDir()).parent_path() / "shared" / "scenes" / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

std::string TempDir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / ("rendergirl_test_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

}  // namespace rg::test
