// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <cstdint>
#include <vector>

namespace rg {

/// A rendered image: linear float RGBA (row 0 at the top) and the AOVs that
/// were asked for (empty vectors otherwise). AOVs come from the pixel-centre ray.
struct Frame {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<float> rgba;          ///< width * height * 4, linear
  std::vector<float> depth;         ///< ray t, +inf on a miss
  std::vector<float> normal;        ///< width * height * 3, world-space shading normal (0 on a miss)
  std::vector<uint32_t> object;     ///< instance index, 0xFFFFFFFF on a miss
  std::vector<uint32_t> triangle;   ///< load-order triangle id, 0xFFFFFFFF on a miss
  bool complete = true;             ///< false when the render was cancelled part way
};

}  // namespace rg
