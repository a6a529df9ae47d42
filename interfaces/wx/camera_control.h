// SPDX-License-Identifier: LGPL-3.0-or-later
// Camera moves of the preview's mouse controls, and the text form of vectors
// in the app's fields. Pure functions: no wx, no OpenCL.
#pragma once

#include <rendergirl/scene.h>

#include <string>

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

/// "x, y, z" with up to 6 significant digits.
std::string FormatVec3(Vec3 v);

/// Parses "X,Y,Z" (spaces allowed); throws rg::Error naming `field` and the text otherwise.
Vec3 ParseVec3(const std::string& field, const std::string& text);

}  // namespace rg::wx
