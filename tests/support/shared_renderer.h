// SPDX-License-Identifier: LGPL-3.0-or-later
// One rg::Renderer per test binary: opening it builds (or loads from the disk
// cache) the kernels, which takes seconds on PoCL, so device tests share it.
#pragma once

#include <rendergirl/renderer.h>

namespace rg::test {

/// The binary's renderer, opened on first use on the device named by the
/// RG_TEST_DEVICE environment variable (default: rg::SelectDevice's choice).
/// Returns nullptr when the host has no OpenCL device at all; throws rg::Error
/// when devices exist but opening fails (that is a failure, never a skip).
/// Shut down by a test environment before the OpenCL ICD loader unloads.
Renderer* SharedRenderer();

}  // namespace rg::test

/// Skips the current test only when no OpenCL device exists.
#define RG_REQUIRE_RENDERER(var)                      \
  ::rg::Renderer* var = ::rg::test::SharedRenderer(); \
  if (var == nullptr) GTEST_SKIP() << "no OpenCL device on this host"
