// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/scene.h>

namespace rg {

/// Intensity that gives a point light at `position` an irradiance of pi at the
/// centre of `bounds`, so a white diffuse surface there shows its own albedo.
float AutoPointIntensity(Vec3 position, const Bounds& bounds);

/// The light used when a scene has none, auto-scaled with AutoPointIntensity:
/// for a camera inside `bounds` a point light at the camera (a headlight, so
/// an interior is lit wherever the camera looks); for one outside, a point
/// light above and behind the camera's right shoulder.
Light DefaultLight(const Camera& camera, const Bounds& bounds);

}  // namespace rg
