// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <stdexcept>
#include <string>

namespace rg {

/// The one exception type the core throws. Front ends translate it (console:
/// message and exit code 1; wx: dialog; Python: exception).
class Error : public std::runtime_error {
 public:
  /// @param message  complete, user-facing sentence naming the file/line/value at fault.
  /// @param clCode   OpenCL error code when an OpenCL call failed, else 0.
  /// @param clCall   name of the failed OpenCL call, if any.
  explicit Error(const std::string& message, int clCode = 0, std::string clCall = {})
      : std::runtime_error(message), m_clCode(clCode), m_clCall(std::move(clCall)) {}

  /// OpenCL error code (0 when the error did not come from OpenCL).
  int ClCode() const noexcept { return m_clCode; }
  /// Name of the OpenCL call that failed (empty when none).
  const std::string& ClCall() const noexcept { return m_clCall; }

 private:
  int m_clCode;
  std::string m_clCall;
};

}  // namespace rg
