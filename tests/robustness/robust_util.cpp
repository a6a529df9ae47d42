// SPDX-License-Identifier: LGPL-3.0-or-later
#include "robust_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>

#include "support/cpu_reference.h"
#include "support/shared_renderer.h"

namespace rg::test {

std::vector<RgHit> OurHits(const Scene& scene, std::span<const RgRay> rays) {
  SnapshotBuilder builder;
  const SceneSnapshot snapshot = builder.Build(scene, BvhMode::Sah);
  std::vector<RgHit> cpu = CpuTrace(snapshot, rays);
  if (Renderer* renderer = SharedRenderer()) {
    const std::vector<RgHit> device = renderer->Trace(snapshot, rays);
    uint64_t differing = 0;
    for (size_t i = 0; i < rays.size(); ++i)
      differing += cpu[i].triangle != device[i].triangle || std::memcmp(&cpu[i].t, &device[i].t, sizeof(float)) != 0;
    EXPECT_EQ(differing, 0u) << "device hits equal the CPU run of the same headers";
  }
  return cpu;
}

RgRay RayTo(Vec3 origin, Vec3 target, float tmin) {
  const Vec3 d = target - origin;
  return RgRay{origin.x, origin.y, origin.z, tmin, d.x, d.y, d.z, INFINITY};
}

void PrintCounts(const std::string& name, uint64_t rays, uint64_t oursFailed, uint64_t naiveFailed) {
  std::cout << "[ counted  ] " << name << ": ours " << oursFailed << " of " << rays << ", naive " << naiveFailed
            << " of " << rays << "\n";
}

Vec3 HitPoint(const Scene& scene, const RgHit& hit) {
  const Triangle& t = scene.Triangles()[hit.triangle];
  const auto& v = scene.Vertices();
  const float w = 1.0f - hit.u - hit.v;
  return v[t.v[0]] * w + v[t.v[1]] * hit.u + v[t.v[2]] * hit.v;
}

Vec3 TriangleNormal(const Scene& scene, uint32_t triangle) {
  const Triangle& t = scene.Triangles()[triangle];
  const auto& v = scene.Vertices();
  return Normalize(Cross(v[t.v[1]] - v[t.v[0]], v[t.v[2]] - v[t.v[0]]));
}

}  // namespace rg::test
