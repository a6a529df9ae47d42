// SPDX-License-Identifier: LGPL-3.0-or-later
// Host-side conversions into the shared device layout.
#include <rendergirl/error.h>
#include <rendergirl/snapshot.h>

#include "shared/rg_camera.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

namespace rg {
namespace {

float Luminance(Vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

}  // namespace

RgMaterial ToDeviceMaterial(const Material& m) {
  RgMaterial d{};
  d.kd_r = m.kd.x; d.kd_g = m.kd.y; d.kd_b = m.kd.z;
  d.ks_r = m.ks.x; d.ks_g = m.ks.y; d.ks_b = m.ks.z;
  d.ke_r = m.ke.x; d.ke_g = m.ke.y; d.ke_b = m.ke.z;
  d.ns = std::fmax(m.ns, 0.0f);
  d.ni = m.ni > 0.0f ? m.ni : 1.0f;
  d.dissolve = std::fmin(std::fmax(m.d, 0.0f), 1.0f);
  d.illum = static_cast<rg_uint>(std::max(m.illum, 0));
  // MTL illumination models: 3 ray-traced reflection; 4 and 6 add
  // transparency; 5 and 7 use Fresnel; 7 refracts. Mirror weight comes from Ks.
  const int illum = m.illum;
  const bool reflects = illum >= 3 && illum <= 7;
  const bool refracts = illum == 4 || illum == 6 || illum == 7 || (illum >= 3 && d.dissolve < 1.0f);
  d.reflectivity = reflects ? std::fmin(Luminance(m.ks), 1.0f) : 0.0f;
  d.transmission = refracts ? 1.0f - d.dissolve : 0.0f;
  if (illum == 7 && d.transmission == 0.0f) d.transmission = 1.0f;  // illum 7 is glass even without d
  d.fresnel = (illum == 5 || illum == 7) ? 1u : 0u;
  d.roughness = m.roughness < 0.0f ? -1.0f : std::fmin(m.roughness, 1.0f);
  d.metallic = std::fmin(std::fmax(m.metallic, 0.0f), 1.0f);
  return d;
}

RgLight ToDeviceLight(const Light& l) {
  RgLight d{};
  d.px = l.position.x; d.py = l.position.y; d.pz = l.position.z;
  Vec3 dir = Normalize(l.direction);
  d.dx = dir.x; d.dy = dir.y; d.dz = dir.z;
  d.r = l.color.x; d.g = l.color.y; d.b = l.color.z;
  d.intensity = l.intensity;
  switch (l.type) {
    case Light::Type::Point: d.type = RG_LIGHT_POINT; break;
    case Light::Type::Sun: d.type = RG_LIGHT_SUN; break;
    case Light::Type::Spot: d.type = RG_LIGHT_SPOT; break;
  }
  const float deg = std::numbers::pi_v<float> / 180.0f;
  float outer = std::fmin(std::fmax(l.outerConeDeg, 0.0f), 180.0f);
  float inner = std::fmin(std::fmax(l.innerConeDeg, 0.0f), outer);
  d.cos_inner = std::cos(inner * deg);
  d.cos_outer = std::cos(outer * deg);
  return d;
}

RgCamera MakeDeviceCamera(const Camera& c, uint32_t width, uint32_t height) {
  if (!IsFinite(c.position) || !IsFinite(c.target) || !IsFinite(c.up))
    throw Error("camera position, target and up must be finite");
  Vec3 forward = c.target - c.position;
  if (Length(forward) == 0.0f)
    throw Error(fmt::format("camera position and target are the same point ({}, {}, {})", c.position.x,
                            c.position.y, c.position.z));
  forward = Normalize(forward);
  Vec3 right = Cross(forward, c.up);
  if (!(Length(right) > 1e-6f * Length(c.up)))
    throw Error(fmt::format("camera up ({}, {}, {}) is zero or parallel to the view direction", c.up.x, c.up.y,
                            c.up.z));
  right = Normalize(right);
  Vec3 up = Cross(right, forward);
  if (!(c.fovYDeg > 0.0f && c.fovYDeg < 180.0f))
    throw Error(fmt::format("field of view {} degrees out of range (0, 180)", c.fovYDeg));
  if (width == 0 || height == 0) throw Error("camera image size must be at least 1x1");
  if (!std::isfinite(c.shiftX) || !std::isfinite(c.shiftY))
    throw Error(fmt::format("camera lens shift ({}, {}) must be finite", c.shiftX, c.shiftY));
  const float tanHalf = std::tan(c.fovYDeg * std::numbers::pi_v<float> / 360.0f);
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  RgCamera d{};
  d.px = c.position.x; d.py = c.position.y; d.pz = c.position.z;
  d.rx = right.x * tanHalf * aspect; d.ry = right.y * tanHalf * aspect; d.rz = right.z * tanHalf * aspect;
  d.ux = up.x * tanHalf; d.uy = up.y * tanHalf; d.uz = up.z * tanHalf;
  // A shift moves the image plane's centre within the plane: folding it into
  // the forward term keeps the kernels' ray formula unchanged (they normalise).
  const float sx = 2.0f * c.shiftX, sy = 2.0f * c.shiftY;
  d.fx = forward.x + d.rx * sx + d.ux * sy;
  d.fy = forward.y + d.ry * sx + d.uy * sy;
  d.fz = forward.z + d.rz * sx + d.uz * sy;
  d.width = width;
  d.height = height;
  return d;
}

RgRenderParams MakeRenderParams(const SceneSnapshot& s, const RgCamera& camera, const RenderSettings& settings) {
  RgRenderParams p{};
  p.camera = camera;
  p.y0 = 0;
  p.rows = camera.height;
  p.sample = 0;
  p.spp = settings.spp;
  p.max_depth = settings.maxDepth;
  p.light_count = static_cast<rg_uint>(s.lights.size());
  p.bvh_mode = s.KernelMode();
  p.aov_flags = settings.aovs;
  p.count_rays = settings.countRays ? 1u : 0u;
  p.top_node_count = s.TopCount();
  p.instance_count = static_cast<rg_uint>(s.instances.size());
  p.seed = 0x5EEDu;
  p.world_r = s.world.x;
  p.world_g = s.world.y;
  p.world_b = s.world.z;
  p.top_cond = s.topCond;
  p.top_extent = s.topExtent;
  p.integrator = settings.integrator == Integrator::Path ? RG_INTEGRATOR_PATH : RG_INTEGRATOR_WHITTED;
  return p;
}

void ValidateCamera(const Camera& camera, uint32_t width, uint32_t height) {
  (void)MakeDeviceCamera(camera, width, height);
}

std::vector<RgRay> PixelCentreRays(const Camera& camera, uint32_t width, uint32_t height) {
  RgCamera cam = MakeDeviceCamera(camera, width, height);
  std::vector<RgRay> rays;
  rays.reserve(static_cast<size_t>(width) * height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x)
      rays.push_back(rg_camera_ray(&cam, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f));
  return rays;
}

}  // namespace rg

#include <rendergirl/defaults.h>

namespace rg {

float AutoPointIntensity(Vec3 position, const Bounds& bounds) {
  if (!bounds.Valid()) return std::numbers::pi_v<float>;
  float d = Length(bounds.Centre() - position);
  return std::numbers::pi_v<float> * std::fmax(d * d, 1e-12f);
}

Light DefaultLight(const Camera& camera, const Bounds& bounds) {
  Light light;
  light.type = Light::Type::Point;
  const Vec3 p = camera.position;
  const bool inside = bounds.Valid() && p.x > bounds.lo.x && p.x < bounds.hi.x && p.y > bounds.lo.y &&
                      p.y < bounds.hi.y && p.z > bounds.lo.z && p.z < bounds.hi.z;
  if (inside) {
    // A camera inside the scene (a room, an atrium) gets a headlight: at the
    // eye, every point the camera sees has an unoccluded path to the light,
    // where a light placed by the scene's size would land behind a wall or
    // above the roof.
    light.position = p;
  } else {
    // From outside, above and behind the camera's right shoulder, so the
    // light models the shapes it frames.
    const Vec3 forward = Normalize(camera.target - camera.position);
    const Vec3 right = Normalize(Cross(forward, camera.up));
    const Vec3 up = Cross(right, forward);
    const float size = bounds.Valid() ? Length(bounds.Extent()) : 1.0f;
    light.position = p + (right * 0.25f + up * 0.5f) * size;
  }
  light.intensity = AutoPointIntensity(light.position, bounds);
  return light;
}

}  // namespace rg
