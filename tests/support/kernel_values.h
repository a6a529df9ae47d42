// SPDX-License-Identifier: LGPL-3.0-or-later
// Conversions and printing of the shared kernel headers' host types in tests.
#pragma once

#include <rendergirl/math.h>

#include "shared/rg_compat.h"

#include <cstring>
#include <sstream>
#include <string>

namespace rg::test {

/// A Vec3 as the kernel headers' vector type.
inline rg_float3 F3(Vec3 v) { return rg_make_float3(v.x, v.y, v.z); }

/// True when a and b are the same float to the bit (NaNs and signed zeros included).
inline bool SameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// "(x, y, z)" with every float digit that matters, for failure messages.
inline std::string Str(rg_float3 v) {
  std::ostringstream s;
  s.precision(9);
  s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return s.str();
}

}  // namespace rg::test
