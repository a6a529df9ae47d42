// SPDX-License-Identifier: LGPL-3.0-or-later
// What the BVH layout tests share: boxes as they read them from node records,
// and the inner nodes of an escape-index array.
#pragma once

#include "../../kernels/shared/rg_types.h"

#include <cstddef>
#include <span>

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

/// Inner nodes of a flattened tree, counted from the payloads.
inline size_t InnerNodeCount(std::span<const RgBvhNode> nodes) {
  size_t inner = 0;
  for (const RgBvhNode& n : nodes) inner += n.payload == RG_INNER_NODE;
  return inner;
}

}  // namespace rg::test
