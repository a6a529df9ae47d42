// SPDX-License-Identifier: LGPL-3.0-or-later
// Primary-ray hits of every bundled scene, traced on the device, against three
// references: Embree (independent, robust mode), the CPU run of the same
// kernel headers (must be bit-identical), and the other BVH mode (must name
// the same triangle at the same t).
#include <gtest/gtest.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "support/kernel_values.h"
#include "support/cpu_reference.h"
#include "support/embree_reference.h"
#include "support/shared_renderer.h"
#include "support/test_paths.h"

namespace rg::test {
namespace {

constexpr uint32_t kSize = 256;  // primary rays per side
// Paper mode tests every triangle of each object whose box a ray meets, so its
// rays are thinned to keep rays x triangles near this many tests per trace.
constexpr double kPaperWork = 2e8;

// Budgets, in rays per million, against Embree (robust mode). Both tracers are
// watertight, so on a closed mesh a ray that Embree sees hit the surface can
// only be missed if it passes within rounding of a silhouette: none of 65k
// rays do, and closed meshes get a false-miss budget of 0. Open meshes and
// multi-object scenes have boundary edges, T-junctions and cracks (the bunny's
// holes, the teapot's rim, the Cornell box's separate walls, Sponza's 381
// parts, the conference room's triangle soup): a ray exactly through such an
// unshared edge is decided by each tracer's own rounding, so a few rays per
// million may go either way. Different triangles at clearly different t mean
// one tracer saw through an edge the other closed; the same argument bounds them.
struct SceneCase {
  const char* name;
  const char* path;   // relative to scenes/ (bundled) or ../shared/scenes
  bool bundled;       // else only under ../shared/scenes, skipped when absent
  bool closed;        // every edge shared by exactly two triangles (checked in the test)
  double missBudget;  // false misses and false hits, per million rays
  double idBudget;    // id disagreements per million rays
  int insideCamera;   // 0: none; 1: hyperion's own camera; 2: inside the bounds looking along +x
};

const SceneCase kScenes[] = {
    {"cornell_box", "cornell_box/cornell_box.obj", true, false, 100.0, 100.0, 0},
    {"teapot", "teapot/teapot.obj", true, false, 100.0, 100.0, 0},
    {"fish", "fish_blub/fish.obj", true, true, 0.0, 100.0, 0},
    {"armadillo", "armadillo/armadillo.obj", true, true, 0.0, 100.0, 0},
    {"bunny", "stanford_bunny/stanford-bunny.obj", true, false, 100.0, 100.0, 0},
    {"hyperion", "hyperion/hyperion.obj", true, false, 100.0, 100.0, 1},
    {"sponza", "crytek_sponza/sponza.obj", false, false, 100.0, 100.0, 2},
    {"conference", "conference/conference.obj", false, false, 100.0, 100.0, 2},
};

// Test names and failure messages show the scene, not the struct's bytes.
void PrintTo(const SceneCase& c, std::ostream* os) {
  *os << c.name;
}

std::string ScenePath(const SceneCase& c) {
  if (c.bundled) {
    const std::string bundled = BundledScene(c.path);
    if (std::filesystem::exists(bundled)) return bundled;
  }
  return SharedScene(c.path);  // empty when absent
}

// True when every edge (by vertex position) is used by exactly two triangles.
bool IsClosed(const Scene& scene) {
  struct Key {
    float a[3], b[3];
    bool operator<(const Key& o) const { return std::memcmp(this, &o, sizeof(Key)) < 0; }
  };
  std::map<Key, int> uses;
  const auto& v = scene.Vertices();
  for (const Triangle& t : scene.Triangles())
    for (int k = 0; k < 3; ++k) {
      Vec3 p = v[t.v[k]], q = v[t.v[(k + 1) % 3]];
      if (std::memcmp(&p, &q, sizeof p) > 0) std::swap(p, q);
      Key key{{p.x, p.y, p.z}, {q.x, q.y, q.z}};
      ++uses[key];
    }
  return std::all_of(uses.begin(), uses.end(), [](const auto& e) { return e.second == 2; });
}

std::string Describe(const RgHit& h) {
  std::ostringstream s;
  s.precision(9);
  s << "{tri " << h.triangle << " inst " << h.instance << " t " << h.t << " u " << h.u << " v " << h.v << "}";
  return s.str();
}

// Everything the tests of one scene look at, computed once per scene.
struct View {
  std::string name;
  std::vector<RgRay> rays;
  std::vector<RgHit> deviceSah, cpuSah, embree;
  std::vector<RgHit> deviceAny;
  std::vector<uint8_t> embreeOccluded;
  std::vector<RgRay> paperRays;  // every paperStride-th ray
  uint32_t paperStride = 1;
  std::vector<RgHit> devicePaper, cpuPaper, deviceSahOfPaperRays;
  std::vector<RgHit> deviceOrdered, cpuOrdered, deviceOrderedAny;
  std::vector<RgHit> deviceWide, cpuWide, deviceWideAny;
  // Bottom levels with spatial splits: sah, ordered, wide.
  std::vector<RgHit> deviceSpatial[3], cpuSpatial[3], deviceSpatialAny[3];
};

const char* const kSpatialModes[3] = {"sah", "ordered", "wide"};

struct SceneHits {
  std::string skip;  // non-empty: why the scene is not available
  uint64_t triangles = 0;
  bool closed = false;
  std::vector<View> views;
};

const SceneHits& Hits(const SceneCase& c, Renderer& renderer) {
  static std::map<std::string, std::unique_ptr<SceneHits>> cache;
  auto& slot = cache[c.name];
  if (slot) return *slot;
  slot = std::make_unique<SceneHits>();
  SceneHits& out = *slot;
  const std::string path = ScenePath(c);
  if (path.empty()) {
    out.skip = std::string(c.path) + " is not present";
    return out;
  }
  Scene scene;
  LoadObj(path, scene);
  out.triangles = scene.Triangles().size();
  out.closed = IsClosed(scene);
  SnapshotBuilder builder;
  const SceneSnapshot sah = builder.Build(scene, BvhMode::Sah);
  const SceneSnapshot paper = builder.Build(scene, BvhMode::Paper);
  const SceneSnapshot ordered = builder.Build(scene, BvhMode::Ordered);
  const SceneSnapshot wide = builder.Build(scene, BvhMode::Wide);
  const SceneSnapshot spatial[3] = {builder.Build(scene, BvhMode::Sah, true),
                                    builder.Build(scene, BvhMode::Ordered, true),
                                    builder.Build(scene, BvhMode::Wide, true)};
  const EmbreeReference embree(scene);

  const Bounds bounds = scene.WorldBounds();
  std::vector<std::pair<std::string, Camera>> cameras = {{"framing", FrameBounds(bounds, 45.0f, 1.0f)}};
  if (c.insideCamera == 1) cameras.push_back({"own", Camera{{-15, 15, 0}, {0, 0, 0}, {0, 1, 0}, 60.0f}});
  if (c.insideCamera == 2) {
    const Vec3 centre = bounds.Centre(), ext = bounds.Extent();
    const Vec3 eye{centre.x - 0.4f * ext.x, centre.y - 0.25f * ext.y, centre.z};
    cameras.push_back({"inside", Camera{eye, {centre.x + 0.4f * ext.x, eye.y, eye.z}, {0, 1, 0}, 60.0f}});
  }
  for (const auto& [name, camera] : cameras) {
    View v;
    v.name = name;
    v.rays = CameraRays(camera, kSize, kSize);
    v.deviceSah = renderer.Trace(sah, v.rays);
    v.deviceAny = renderer.Trace(sah, v.rays, true);
    v.cpuSah = CpuTrace(sah, v.rays);
    v.deviceOrdered = renderer.Trace(ordered, v.rays);
    v.deviceOrderedAny = renderer.Trace(ordered, v.rays, true);
    v.cpuOrdered = CpuTrace(ordered, v.rays);
    v.deviceWide = renderer.Trace(wide, v.rays);
    v.deviceWideAny = renderer.Trace(wide, v.rays, true);
    v.cpuWide = CpuTrace(wide, v.rays);
    for (int m = 0; m < 3; ++m) {
      v.deviceSpatial[m] = renderer.Trace(spatial[m], v.rays);
      v.deviceSpatialAny[m] = renderer.Trace(spatial[m], v.rays, true);
      v.cpuSpatial[m] = CpuTrace(spatial[m], v.rays);
    }
    v.embree = embree.Intersect(v.rays);
    v.embreeOccluded = embree.Occluded(v.rays);
    v.paperStride = static_cast<uint32_t>(
        std::max(1.0, std::ceil(static_cast<double>(v.rays.size()) * out.triangles / kPaperWork)));
    for (size_t i = 0; i < v.rays.size(); i += v.paperStride) {
      v.paperRays.push_back(v.rays[i]);
      v.deviceSahOfPaperRays.push_back(v.deviceSah[i]);
    }
    v.devicePaper = renderer.Trace(paper, v.paperRays);
    v.cpuPaper = CpuTrace(paper, v.paperRays);
    out.views.push_back(std::move(v));
  }
  return out;
}

// Every closest hit of another mode or tree against the sah mode's (triangle,
// instance and t bits, and u and v bits too when `barycentrics`), and every
// any-hit answer.
void ExpectSameHitsAsSah(const char* scene, const View& v, const std::vector<RgHit>& closest,
                         const std::vector<RgHit>& any, const std::string& label, bool barycentrics) {
  uint64_t differ = 0, anyDiffer = 0;
  std::ostringstream examples;
  for (size_t i = 0; i < v.rays.size(); ++i) {
    const RgHit& o = closest[i];
    const RgHit& s = v.deviceSah[i];
    if ((any[i].triangle == RG_INVALID_ID) != (v.deviceAny[i].triangle == RG_INVALID_ID)) ++anyDiffer;
    if (o.triangle == s.triangle && o.instance == s.instance && SameBits(o.t, s.t) &&
        (!barycentrics || (SameBits(o.u, s.u) && SameBits(o.v, s.v))))
      continue;
    if (differ++ < 8) examples << "\n  ray " << i << ": " << label << " " << Describe(o) << " sah " << Describe(s);
  }
  std::cout << "[ hits     ] " << scene << " (" << v.name << "): " << label << " vs sah differ on " << differ
            << ", any-hit on " << anyDiffer << "\n";
  EXPECT_EQ(differ, 0u) << label << examples.str();
  EXPECT_EQ(anyDiffer, 0u) << label;
}

class DeviceHits : public ::testing::TestWithParam<SceneCase> {
 protected:
  // The scene's hits, or nullptr after GTEST_SKIP-worthy conditions.
  const SceneHits* Get(std::string* skip) {
    Renderer* renderer = SharedRenderer();
    if (!renderer) {
      *skip = "no OpenCL device on this host";
      return nullptr;
    }
    const SceneHits& h = Hits(GetParam(), *renderer);
    if (!h.skip.empty()) {
      *skip = h.skip;
      return nullptr;
    }
    return &h;
  }
};

TEST_P(DeviceHits, AgreeWithEmbreeWithinBudget) {
  std::string skip;
  const SceneHits* h = Get(&skip);
  if (!h) GTEST_SKIP() << skip;
  const SceneCase& c = GetParam();
  EXPECT_EQ(h->closed, c.closed) << c.name << ": the closed/open classification behind its budget is wrong";
  for (const View& v : h->views) {
    SCOPED_TRACE(std::string(c.name) + ", " + v.name + " camera");
    const HitComparison cmp = CompareHits(v.deviceSah, v.embree);
    uint64_t anyDisagree = 0;
    for (size_t i = 0; i < v.rays.size(); ++i)
      anyDisagree += (v.deviceAny[i].triangle != RG_INVALID_ID) != (v.embreeOccluded[i] != 0);
    std::cout << "[ hits     ] " << c.name << " (" << h->triangles << " triangles, " << v.name
              << " camera) vs Embree: " << cmp.Summary() << "; any-hit disagreements " << anyDisagree << "\n";
    RecordProperty(std::string("embree_") + v.name, cmp.Summary());
    // (Hyperion's framing camera sees its 200 x 200 floor edge-on and the
    // objects small: a few hundred hits, still a comparison.)
    EXPECT_GE(cmp.bothHit, 100u) << "the camera sees almost nothing; the comparison would be empty";
    auto examples = [&](const std::vector<uint64_t>& rays) {
      std::ostringstream s;
      for (uint64_t i : rays)
        s << "\n  ray " << i << " (x " << i % kSize << ", y " << i / kSize << "): ours " << Describe(v.deviceSah[i])
          << " embree " << Describe(v.embree[i]);
      return s.str();
    };
    EXPECT_LE(cmp.PerMillion(cmp.falseMisses), c.missBudget) << "false misses:" << examples(cmp.falseMissRays);
    EXPECT_LE(cmp.PerMillion(cmp.falseHits), c.missBudget) << "false hits:" << examples(cmp.falseHitRays);
    EXPECT_LE(cmp.PerMillion(cmp.idDisagreements), c.idBudget)
        << "id disagreements:" << examples(cmp.idDisagreementRays);
    EXPECT_EQ(cmp.tMismatch, 0u) << "same triangle, different t:" << examples(cmp.tMismatchRays);
    EXPECT_LE(1e6 * static_cast<double>(anyDisagree) / v.rays.size(), c.missBudget) << "any-hit vs rtcOccluded1";
  }
}

TEST_P(DeviceHits, EqualTheCpuReferenceBitForBit) {
  // Same kernel source on both sides, IEEE single precision with contraction
  // off (FP_CONTRACT OFF on the device, -ffp-contract=off on the host),
  // correctly rounded division on the device, and only +, -, *, / and
  // comparisons in traversal (the double fallback of the triangle test runs on
  // both sides when the device has fp64): every hit must be the same bits, not
  // merely close. A difference means the two compilers disagree on the maths.
  std::string skip;
  const SceneHits* h = Get(&skip);
  if (!h) GTEST_SKIP() << skip;
  const SceneCase& c = GetParam();
  for (const View& v : h->views) {
    SCOPED_TRACE(std::string(c.name) + ", " + v.name + " camera");
    for (auto [device, cpu, mode] :
         {std::tuple{&v.deviceSah, &v.cpuSah, "sah"}, std::tuple{&v.devicePaper, &v.cpuPaper, "paper"},
          std::tuple{&v.deviceOrdered, &v.cpuOrdered, "ordered"}, std::tuple{&v.deviceWide, &v.cpuWide, "wide"},
          std::tuple{&v.deviceSpatial[0], &v.cpuSpatial[0], "sah, spatial splits"},
          std::tuple{&v.deviceSpatial[1], &v.cpuSpatial[1], "ordered, spatial splits"},
          std::tuple{&v.deviceSpatial[2], &v.cpuSpatial[2], "wide, spatial splits"}}) {
      ASSERT_EQ(device->size(), cpu->size());
      uint64_t differ = 0;
      std::string first;
      for (size_t i = 0; i < device->size(); ++i) {
        const RgHit& a = (*device)[i];
        const RgHit& b = (*cpu)[i];
        const bool same = a.triangle == b.triangle && a.instance == b.instance && a.slot == b.slot &&
                          SameBits(a.t, b.t) && SameBits(a.u, b.u) && SameBits(a.v, b.v);
        if (same) continue;
        if (differ++ == 0) first = "ray " + std::to_string(i) + ": device " + Describe(a) + " cpu " + Describe(b);
      }
      std::cout << "[ hits     ] " << c.name << " (" << v.name << ", " << mode << ", " << device->size()
                << " rays): device vs CPU differ on " << differ << "\n";
      EXPECT_EQ(differ, 0u) << mode << ": first " << first;
    }
  }
}

TEST_P(DeviceHits, PaperAndSahModesNameTheSameTriangles) {
  // Ties at equal t are ordered by triangle id, then instance, and a
  // triangle's t does not depend on the walk, so both modes must give the same
  // triangle, instance and t (bits) for every ray.
  std::string skip;
  const SceneHits* h = Get(&skip);
  if (!h) GTEST_SKIP() << skip;
  const SceneCase& c = GetParam();
  for (const View& v : h->views) {
    SCOPED_TRACE(std::string(c.name) + ", " + v.name + " camera");
    uint64_t differ = 0;
    std::ostringstream examples;
    for (size_t i = 0; i < v.paperRays.size(); ++i) {
      const RgHit& p = v.devicePaper[i];
      const RgHit& s = v.deviceSahOfPaperRays[i];
      if (p.triangle == s.triangle && p.instance == s.instance && SameBits(p.t, s.t)) continue;
      if (differ++ < 8) {
        const size_t ray = i * v.paperStride;
        examples << "\n  ray " << ray << " (x " << ray % kSize << ", y " << ray / kSize << "): paper " << Describe(p)
                 << " sah " << Describe(s);
      }
    }
    std::cout << "[ hits     ] " << c.name << " (" << v.name << ", " << v.paperRays.size() << " rays, stride "
              << v.paperStride << "): paper vs sah differ on " << differ << "\n";
    EXPECT_EQ(differ, 0u) << examples.str();
  }
}

TEST_P(DeviceHits, OrderedAndWideModesGiveTheSameHitsAsSah) {
  // The ordered and wide modes walk the same bottom-level trees (merged or
  // not), as two- and four-child nodes, in another order: the same triangle,
  // instance and t bits for every ray, and the same any-hit answers.
  std::string skip;
  const SceneHits* h = Get(&skip);
  if (!h) GTEST_SKIP() << skip;
  const SceneCase& c = GetParam();
  for (const View& v : h->views) {
    SCOPED_TRACE(std::string(c.name) + ", " + v.name + " camera");
    ExpectSameHitsAsSah(c.name, v, v.deviceOrdered, v.deviceOrderedAny, "ordered", false);
    ExpectSameHitsAsSah(c.name, v, v.deviceWide, v.deviceWideAny, "wide", false);
  }
}

TEST_P(DeviceHits, SpatialSplitsGiveTheSameHits) {
  // Spatial splits reference a cut triangle in several leaves, each with the
  // box of its part there; the walks need only that every point of a triangle
  // lies in the box of a leaf that holds it. Triangle, instance, t, u and v
  // bits of every closest hit, and every any-hit answer, must equal the plain
  // tree's (the hit's slot may name another copy of the same triangle).
  std::string skip;
  const SceneHits* h = Get(&skip);
  if (!h) GTEST_SKIP() << skip;
  const SceneCase& c = GetParam();
  for (const View& v : h->views) {
    SCOPED_TRACE(std::string(c.name) + ", " + v.name + " camera");
    for (int m = 0; m < 3; ++m)
      ExpectSameHitsAsSah(c.name, v, v.deviceSpatial[m], v.deviceSpatialAny[m],
                          std::string(kSpatialModes[m]) + " with spatial splits", true);
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, DeviceHits, ::testing::ValuesIn(kScenes),
                         [](const ::testing::TestParamInfo<SceneCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rg::test
