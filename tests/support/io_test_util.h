// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/error.h>

#include <functional>
#include <string>

namespace rg::test {

/// Writes `content` byte for byte to `dir`/`name` and returns the file's path.
std::string WriteTextFile(const std::string& dir, const std::string& name, const std::string& content);

/// Runs `fn`, which must throw rg::Error, and returns the error's message
/// (empty, with a test failure recorded, when it throws nothing or something else).
std::string ErrorMessage(const std::function<void()>& fn);

}  // namespace rg::test
