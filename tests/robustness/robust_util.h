// SPDX-License-Identifier: LGPL-3.0-or-later
// Our tracer as the robustness tests run it, and the counters they print.
#pragma once

#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "shared/rg_types.h"

namespace rg::test {

/// Closest hits from the CPU run of the kernel headers (SAH); where the host
/// has an OpenCL device the device's hits are required to be bit-identical.
std::vector<RgHit> OurHits(const Scene& scene, std::span<const RgRay> rays);

/// A ray with an unnormalised direction (t = 1 at `target`).
RgRay RayTo(Vec3 origin, Vec3 target, float tmin = 0.0f);

/// "[ counted  ] name: ours F of N, naive G of N" printed beside each test.
void PrintCounts(const std::string& name, uint64_t rays, uint64_t oursFailed, uint64_t naiveFailed);

/// World-space hit point from barycentrics, as the kernels make it.
Vec3 HitPoint(const Scene& scene, const RgHit& hit);
/// Geometric unit normal of a load-order triangle (identity instances).
Vec3 TriangleNormal(const Scene& scene, uint32_t triangle);

}  // namespace rg::test
