// SPDX-License-Identifier: LGPL-3.0-or-later
// Camera moves of the preview's mouse controls. Pure functions: no wx, no
// OpenCL. The text form of vectors in the app's fields is rg::ParseVec3 and
// rg::FormatVec3 (rendergirl/parse.h), as in the console.
#pragma once

#include <rendergirl/scene.h>

namespace rg::wx {

/// Turns the camera about its target: `yawDeg` about the up vector, `pitchDeg`
/// about the camera's right axis. Pitch stops short of the up vector so the
/// view never flips.
Camera Orbit(const Camera& camera, float yawDeg, float pitchDeg);

/// Moves position and target together in the image plane by a drag of
/// (dx, dy) pixels on a view `viewHeight` pixels tall, so the point at the
/// target follows the mouse.
Camera Pan(const Camera& camera, float dx, float dy, float viewHeight);

/// Moves the camera towards (steps > 0) or away from its target by 15% of the
/// distance per step; never reaches the target.
Camera Zoom(const Camera& camera, float steps);

}  // namespace rg::wx
