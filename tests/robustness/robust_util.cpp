// SPDX-License-Identifier: LGPL-3.0-or-later
#include "robust_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include <rendergirl/snapshot.h>

#include "support/cpu_reference.h"
#include "support/kernel_values.h"
#include "support/shared_renderer.h"

namespace rg::test {

std::vector<RgHit> OurHits(const Scene& scene, std::span<const RgRay> rays) {
  // The sah mode's CPU hits are the answer; every other mode must give the
  // same triangle, instance and t bits (paper where its work stays small), and
  // the device the same as the CPU run of the same headers in each mode.
  constexpr double kPaperWork = 5e8;  // rays x triangles
  SnapshotBuilder builder;
  std::vector<RgHit> answer;
  for (BvhMode mode : {BvhMode::Sah, BvhMode::Ordered, BvhMode::Wide, BvhMode::Paper}) {
    if (mode == BvhMode::Paper && double(rays.size()) * double(scene.Triangles().size()) > kPaperWork) continue;
    SCOPED_TRACE(BvhModeName(mode));
    const SceneSnapshot snapshot = builder.Build(scene, mode);
    std::vector<RgHit> cpu = CpuTrace(snapshot, rays);
    if (Renderer* renderer = SharedRenderer()) {
      const std::vector<RgHit> device = renderer->Trace(snapshot, rays);
      uint64_t differing = 0;
      for (size_t i = 0; i < rays.size(); ++i)
        differing += cpu[i].triangle != device[i].triangle || !SameBits(cpu[i].t, device[i].t);
      EXPECT_EQ(differing, 0u) << "device hits equal the CPU run of the same headers";
    }
    if (answer.empty()) {
      answer = std::move(cpu);
      continue;
    }
    uint64_t differing = 0;
    for (size_t i = 0; i < rays.size(); ++i)
      differing += cpu[i].triangle != answer[i].triangle || cpu[i].instance != answer[i].instance ||
                   !SameBits(cpu[i].t, answer[i].t);
    EXPECT_EQ(differing, 0u) << "hits differ from the sah mode's";
  }
  return answer;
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
