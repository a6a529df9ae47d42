// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/cpu_reference.h"

namespace rg::test {

HostViews MakeViews(const SceneSnapshot& s) {
  HostViews v{};
  v.scene.top = s.topNodes.data();
  v.scene.bottom = s.bottomNodes.data();
  v.scene.top2 = s.topPairs.data();
  v.scene.bottom2 = s.bottomPairs.data();
  v.scene.bottom4 = s.bottomQuads.data();
  v.scene.tris = s.triangles.data();
  v.scene.meshes = s.meshes.data();
  v.scene.instances = s.instances.data();
  v.scene.top_count = s.TopCount();
  v.scene.mode = s.KernelMode();
  v.scene.top_cond = s.topCond;
  v.scene.top_extent = s.topExtent;
  v.shade.faces = s.faces.data();
  v.shade.normals = s.normals.data();
  v.shade.materials = s.materials.data();
  v.shade.lights = s.lights.data();
  v.shade.light_count = static_cast<rg_uint>(s.lights.size());
  v.shade.has_normals = s.normals.empty() ? 0u : 1u;
  v.shade.world = rg_make_float3(s.world.x, s.world.y, s.world.z);
  return v;
}

std::vector<RgHit> CpuTrace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, bool anyHit) {
  HostViews v = MakeViews(snapshot);
  std::vector<RgHit> hits(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const RgRay& r = rays[i];
    hits[i] = rg_trace(&v.scene, rg_make_float3(r.ox, r.oy, r.oz), rg_make_float3(r.dx, r.dy, r.dz), r.tmin, r.tmax,
                       anyHit ? 1 : 0);
  }
  return hits;
}

std::vector<RgRay> CameraRays(const Camera& camera, uint32_t width, uint32_t height) {
  return PixelCentreRays(camera, width, height);
}

Frame CpuRender(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings) {
  ValidateSettings(settings);
  HostViews v = MakeViews(snapshot);
  const RgRenderParams p = MakeRenderParams(snapshot, MakeDeviceCamera(camera, settings.width, settings.height), settings);
  Frame f;
  f.width = settings.width;
  f.height = settings.height;
  const size_t pixels = static_cast<size_t>(f.width) * f.height;
  f.rgba.assign(pixels * 4, 0.0f);
  for (uint32_t y = 0; y < f.height; ++y)
    for (uint32_t x = 0; x < f.width; ++x) {
      float* px = f.rgba.data() + (static_cast<size_t>(y) * f.width + x) * 4;
      for (uint32_t s = 0; s < settings.spp; ++s) {
        RgRayCounts counts{0u, 0u};
        rg_float3 c = rg_render_sample(&v.scene, &v.shade, &p, x, y, s, &counts);
        px[0] += c.x;
        px[1] += c.y;
        px[2] += c.z;
        px[3] += 1.0f;
      }
      float inv = 1.0f / static_cast<float>(settings.spp);
      for (int c = 0; c < 4; ++c) px[c] *= inv;
    }
  if (settings.aovs != kAovNone) {
    f.depth.resize(pixels);
    f.normal.resize(pixels * 3);
    f.object.resize(pixels);
    f.triangle.resize(pixels);
    for (uint32_t y = 0; y < f.height; ++y)
      for (uint32_t x = 0; x < f.width; ++x) {
        size_t i = static_cast<size_t>(y) * f.width + x;
        rg_float3 n;
        RgHit h = rg_aov_pixel(&v.scene, &v.shade, &p, x, y, &n);
        f.depth[i] = h.t;
        f.normal[i * 3] = n.x;
        f.normal[i * 3 + 1] = n.y;
        f.normal[i * 3 + 2] = n.z;
        f.object[i] = h.instance;
        f.triangle[i] = h.triangle;
      }
  }
  return f;
}

}  // namespace rg::test
