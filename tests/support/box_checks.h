// SPDX-License-Identifier: LGPL-3.0-or-later
// Axis-aligned boxes as the BVH layout tests read them from node records.
#pragma once

namespace rg::test {

struct Box {
  float lo[3], hi[3];
};

/// Every point of `inner` lies in `outer` (closed boxes).
inline bool Contains(const Box& outer, const Box& inner) {
  for (int k = 0; k < 3; ++k)
    if (inner.lo[k] < outer.lo[k] || inner.hi[k] > outer.hi[k]) return false;
  return true;
}

/// (x, y, z) lies in the closed box.
inline bool ContainsPoint(const Box& b, float x, float y, float z) {
  const float p[3] = {x, y, z};
  for (int k = 0; k < 3; ++k)
    if (p[k] < b.lo[k] || p[k] > b.hi[k]) return false;
  return true;
}

}  // namespace rg::test
