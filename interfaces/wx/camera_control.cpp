// SPDX-License-Identifier: LGPL-3.0-or-later
#include "camera_control.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rg::wx {
namespace {

constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;

// Rodrigues' rotation of v about the unit axis k.
Vec3 Rotate(Vec3 v, Vec3 k, float radians) {
  const float c = std::cos(radians), s = std::sin(radians);
  return v * c + Cross(k, v) * s + k * (Dot(k, v) * (1.0f - c));
}

struct Frame3 {
  Vec3 forward, right, up;
};

Frame3 CameraFrame(const Camera& camera) {
  Frame3 f;
  f.forward = Normalize(camera.target - camera.position);
  f.right = Normalize(Cross(f.forward, camera.up));
  f.up = Cross(f.right, f.forward);
  return f;
}

}  // namespace

Camera Orbit(const Camera& camera, float yawDeg, float pitchDeg) {
  const Vec3 offset = camera.position - camera.target;
  const float distance = Length(offset);
  const Vec3 up = Normalize(camera.up);
  if (!(distance > 0.0f) || !(Length(up) > 0.0f)) return camera;
  Vec3 dir = Rotate(offset * (1.0f / distance), up, -yawDeg * kDegToRad);
  // Limit the pitch so the view direction stays at least 1 degree off the up axis.
  const float current = std::acos(std::clamp(Dot(dir, up), -1.0f, 1.0f));
  const float lo = 1.0f * kDegToRad, hi = 179.0f * kDegToRad;
  const float wanted = std::clamp(current - pitchDeg * kDegToRad, lo, hi);
  Vec3 right = Cross(up, dir);
  if (Length(right) > 1e-6f) dir = Rotate(dir, Normalize(right), wanted - current);
  Camera out = camera;
  out.position = camera.target + dir * distance;
  return out;
}

Camera Pan(const Camera& camera, float dx, float dy, float viewHeight) {
  const float distance = Length(camera.target - camera.position);
  if (!(distance > 0.0f) || !(viewHeight > 0.0f)) return camera;
  const Frame3 f = CameraFrame(camera);
  const float perPixel = 2.0f * distance * std::tan(0.5f * camera.fovYDeg * kDegToRad) / viewHeight;
  const Vec3 move = (f.right * -dx + f.up * dy) * perPixel;
  Camera out = camera;
  out.position = camera.position + move;
  out.target = camera.target + move;
  return out;
}

Camera Zoom(const Camera& camera, float steps) {
  const Vec3 offset = camera.position - camera.target;
  const float scale = std::pow(0.85f, steps);
  if (!(Length(offset * scale) > 1e-6f)) return camera;
  Camera out = camera;
  out.position = camera.target + offset * scale;
  return out;
}

}  // namespace rg::wx
