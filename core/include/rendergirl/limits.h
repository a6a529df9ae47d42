// SPDX-License-Identifier: LGPL-3.0-or-later
// The largest renders the core accepts. Every front end takes its bounds from
// here (the console's help, the wx app's fields and script steps), so a value
// one front end allows is never refused by another or by the core.
#pragma once

#include <cstdint>

namespace rg {

/// Largest image width or height in pixels.
inline constexpr uint32_t kMaxImageSide = 32768;
/// Largest width * height: a 16384 x 16384 RGBA float frame is 4 GiB, the most
/// a device buffer and the host copy are sized for before any allocation.
inline constexpr uint64_t kMaxImagePixels = 16384ull * 16384ull;
/// Largest samples per pixel.
inline constexpr uint32_t kMaxSamplesPerPixel = 65536;
/// Largest reflection/refraction depth: RG_MAX_DEPTH_LIMIT of kernels/shared/rg_types.h,
/// which sizes the kernels' path stack (settings.cpp asserts the two agree).
inline constexpr uint32_t kMaxDepth = 8;

}  // namespace rg
