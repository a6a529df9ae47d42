// SPDX-License-Identifier: LGPL-3.0-or-later
// Kernel sources (embedded at build time or read from an override directory)
// and program builds cached on disk.
#pragma once

#include "device/cl_handle.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace rg::cl {

/// Environment variable naming a directory that replaces the embedded kernels/ tree.
inline constexpr const char* kKernelDirEnv = "RENDERGIRL_KERNEL_DIR";
/// Environment variable naming the program cache directory ("off" disables it).
inline constexpr const char* kCacheDirEnv = "RENDERGIRL_CACHE_DIR";

/// The source of kernels/<entry> with every #include "..." inlined once.
std::string LoadKernelSource(const std::string& entry);

/// One program cache entry as it lies on disk (little-endian):
///   0  8  magic "RGPROGC\0"
///   8  4  format version (kCacheFormatVersion)
///  12  4  zero
///  16  8  key length K
///  24  8  binary length B (nonzero)
///  32  8  FNV-1a 64 over bytes 0..31, the key and the binary
///  40  K  the full key (source, options, device, driver, platform)
///  40+K B the driver's binary
/// The file is exactly 40 + K + B bytes long.
inline constexpr uint32_t kCacheFormatVersion = 1;
inline constexpr size_t kCacheHeaderBytes = 40;

/// Views into the bytes DecodeCacheEntry was given.
struct CacheEntry {
  std::string_view key;
  std::string_view binary;
};

/// The file contents for `key` and `binary`.
std::string EncodeCacheEntry(std::string_view key, std::string_view binary);

/// Parses a cache file. Returns an empty string and fills `entry` when the
/// header, the lengths and the checksum hold; otherwise the reason ("truncated:
/// ...", "checksum mismatch", ...) and `entry` is left empty. Never throws on
/// any input.
std::string DecodeCacheEntry(std::string_view bytes, CacheEntry& entry);

/// Writes `bytes` to `file` through a temporary beside it and a rename, so a
/// reader never sees half a file. Returns an empty string, or the reason it
/// failed; the temporary is removed on every failure path.
std::string WriteCacheFile(const std::filesystem::path& file, std::string_view bytes);

/// Fault injection for tests: the next `count` WriteCacheFile calls fail their
/// write() with `error` (an errno value, e.g. ENOSPC) after `afterBytes` bytes,
/// as a full disk does. count 0 disarms.
void InjectCacheWriteFailure(int error, size_t afterBytes = 0, int count = 1);

/// Result of BuildProgram.
struct BuiltProgram {
  Program program;
  bool fromCache = false;
  double buildMs = 0.0;
};

/// Builds `source` for `device`, or loads the binary cached under a key made of
/// source, options, device, platform and driver. A cache file that does not
/// decode, holds another key or is refused by the driver is never handed on:
/// one warning names it, the program is rebuilt and the file rewritten.
/// Throws rg::Error carrying the compiler log on a build failure.
BuiltProgram BuildProgram(cl_context context, cl_device_id device, cl_platform_id platform,
                          const std::string& source, const std::string& options);

}  // namespace rg::cl
