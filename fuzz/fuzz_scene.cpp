// SPDX-License-Identifier: LGPL-3.0-or-later
// Fuzzes the scene API as a front end drives it: the input is a program of
// calls (vertices with NaN/inf/huge values, meshes with any indices, singular
// and huge transforms, vertex and triangle edits, lights, camera, clear),
// followed by BVH builds in every mode, camera set-up and CPU tracing. Every
// call either succeeds or throws rg::Error; what was accepted must hold the
// scene's invariants and trace the same in every mode.
#include <fuzzer/FuzzedDataProvider.h>
#include <rendergirl/error.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include "fuzz_common.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace {

using rg::Vec3;

constexpr size_t kMaxVertices = 4096;
constexpr size_t kMaxTriangles = 4096;

float Value(FuzzedDataProvider& in) {
  static const float kSpecial[] = {0.0f,
                                   -0.0f,
                                   1.0f,
                                   -1.0f,
                                   0.5f,
                                   1e-30f,
                                   1e-38f,
                                   1e-45f,
                                   1e6f,
                                   -1e6f,
                                   1e30f,
                                   std::numeric_limits<float>::max(),
                                   std::numeric_limits<float>::quiet_NaN(),
                                   std::numeric_limits<float>::infinity(),
                                   -std::numeric_limits<float>::infinity()};
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: return in.PickValueInArray(kSpecial);
    case 1: return static_cast<float>(in.ConsumeIntegralInRange<int>(-4, 4));  // shared edges on a grid
    case 2: return in.ConsumeFloatingPointInRange<float>(-10.0f, 10.0f);
    default: {
      const uint32_t bits = in.ConsumeIntegral<uint32_t>();
      float f;
      static_assert(sizeof f == sizeof bits);
      __builtin_memcpy(&f, &bits, sizeof f);
      return f;
    }
  }
}

Vec3 Point(FuzzedDataProvider& in) { return {Value(in), Value(in), Value(in)}; }

uint32_t Index(FuzzedDataProvider& in, size_t count) {
  switch (in.ConsumeIntegralInRange<int>(0, 7)) {
    case 0: return in.ConsumeIntegral<uint32_t>();  // anything, usually out of range
    case 1: return static_cast<uint32_t>(count);    // one past the end
    default: return count ? in.ConsumeIntegralInRange<uint32_t>(0, static_cast<uint32_t>(count - 1)) : 0u;
  }
}

rg::Triangle MakeTriangle(FuzzedDataProvider& in, const rg::Scene& s) {
  rg::Triangle t;
  for (int k = 0; k < 3; ++k) t.v[k] = Index(in, s.Vertices().size());
  for (int k = 0; k < 3; ++k)
    t.n[k] = in.ConsumeBool() ? -1 : static_cast<int32_t>(Index(in, s.Normals().size()));
  t.material = Index(in, s.Materials().size());
  return t;
}

rg::Mat4 Transform(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 4)) {
    case 0: return rg::Mat4::Identity();
    case 1: return rg::Mat4::Translate(Point(in));
    case 2: return rg::Mat4::Scale(Point(in));
    case 3: return rg::Mat4::Translate(Point(in)) * rg::Mat4::Scale(Point(in));
    default: {
      rg::Mat4 m;
      for (int i = 0; i < (in.ConsumeBool() ? 12 : 16); ++i) m.m[static_cast<size_t>(i)] = Value(in);
      return m;
    }
  }
}

void Step(FuzzedDataProvider& in, rg::Scene& s) {
  switch (in.ConsumeIntegralInRange<int>(0, 9)) {
    case 0: {
      std::vector<Vec3> v(in.ConsumeIntegralInRange<size_t>(0, 48));
      for (Vec3& p : v) p = Point(in);
      if (s.Vertices().size() + v.size() <= kMaxVertices) s.AddVertices(v);
      break;
    }
    case 1: {
      std::vector<Vec3> n(in.ConsumeIntegralInRange<size_t>(0, 8));
      for (Vec3& p : n) p = Point(in);
      s.AddNormals(n);
      break;
    }
    case 2: {
      rg::Material m;
      m.kd = Point(in);
      m.ks = Point(in);
      m.ke = Point(in);
      m.ns = Value(in);
      m.d = Value(in);
      m.ni = Value(in);
      m.illum = in.ConsumeIntegralInRange<int>(-2, 12);
      s.AddMaterial(m);
      break;
    }
    case 3: {
      std::vector<rg::Triangle> tris(in.ConsumeIntegralInRange<size_t>(0, 64));
      for (rg::Triangle& t : tris) t = MakeTriangle(in, s);
      if (s.Triangles().size() + tris.size() <= kMaxTriangles) s.AddMesh("m", tris);
      break;
    }
    case 4: {
      if (s.Meshes().empty()) break;
      const uint32_t mesh = Index(in, s.Meshes().size());
      const size_t n = mesh < s.Meshes().size() && in.ConsumeBool() ? s.Meshes()[mesh].triangleCount
                                                                     : in.ConsumeIntegralInRange<size_t>(0, 8);
      std::vector<rg::Triangle> tris(n);
      for (rg::Triangle& t : tris) t = MakeTriangle(in, s);
      s.SetMeshTriangles(mesh, tris);
      break;
    }
    case 5: {
      std::vector<Vec3> v(in.ConsumeIntegralInRange<size_t>(0, 8));
      for (Vec3& p : v) p = Point(in);
      s.SetVertices(Index(in, s.Vertices().size()), v);
      break;
    }
    case 6: s.AddInstance(Index(in, s.Meshes().size()), Transform(in), "i"); break;
    case 7: {
      rg::Light l;
      l.type = static_cast<rg::Light::Type>(in.ConsumeIntegralInRange<int>(0, 2));
      l.position = Point(in);
      l.direction = Point(in);
      l.color = Point(in);
      l.intensity = Value(in);
      l.innerConeDeg = Value(in);
      l.outerConeDeg = Value(in);
      s.AddLight(l);
      break;
    }
    case 8: s.SetCamera(rg::Camera{Point(in), Point(in), Point(in), Value(in)}); break;
    default:
      if (in.ConsumeIntegralInRange<int>(0, 15) == 0) s.Clear();
      break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  rg::Scene scene;
  for (int step = 0; step < 64 && in.remaining_bytes() > 0; ++step) {
    try {
      Step(in, scene);
    } catch (const rg::Error&) {
      // Refused with a message: the scene must be as it was, checked below.
    }
  }
  rg::fuzz::CheckSceneInvariants(scene);
  (void)scene.Stats();

  // The camera the renderer would use, and a few rays of it.
  std::vector<RgRay> rays;
  try {
    const rg::Camera camera = scene.HasCamera() ? scene.GetCamera() : rg::FrameBounds(scene.WorldBounds(), 45.0f, 1.5f);
    rays = rg::PixelCentreRays(camera, 6, 4);
  } catch (const rg::Error&) {
  }
  for (int i = 0; i < 8 && in.remaining_bytes() > 0; ++i) {
    const Vec3 o = Point(in), d = Point(in);
    rays.push_back({o.x, o.y, o.z, in.ConsumeBool() ? 0.0f : Value(in), d.x, d.y, d.z,
                    in.ConsumeBool() ? std::numeric_limits<float>::infinity() : Value(in)});
  }
  // Rays whose tmin/tmax are themselves NaN are outside the contract; keep ordered ones.
  std::erase_if(rays, [](const RgRay& r) { return !(r.tmin <= r.tmax) || std::isnan(r.tmin); });
  rg::fuzz::CheckTracing(scene, rays);
  return 0;
}
