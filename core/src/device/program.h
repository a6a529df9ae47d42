// SPDX-License-Identifier: LGPL-3.0-or-later
// Kernel sources (embedded at build time or read from an override directory)
// and program builds cached on disk.
#pragma once

#include "device/cl_handle.h"

#include <string>

namespace rg::cl {

/// Environment variable naming a directory that replaces the embedded kernels/ tree.
inline constexpr const char* kKernelDirEnv = "RENDERGIRL_KERNEL_DIR";
/// Environment variable naming the program cache directory ("off" disables it).
inline constexpr const char* kCacheDirEnv = "RENDERGIRL_CACHE_DIR";

/// The source of kernels/<entry> with every #include "..." inlined once.
std::string LoadKernelSource(const std::string& entry);

/// Result of BuildProgram.
struct BuiltProgram {
  Program program;
  bool fromCache = false;
  double buildMs = 0.0;
};

/// Builds `source` for `device`, or loads the binary cached under a key made of
/// source, options, device, platform and driver. Throws rg::Error carrying the
/// compiler log on a build failure.
BuiltProgram BuildProgram(cl_context context, cl_device_id device, cl_platform_id platform,
                          const std::string& source, const std::string& options);

}  // namespace rg::cl
