// SPDX-License-Identifier: LGPL-3.0-or-later
// The CPU run of the shared kernel headers: the reference for the device code.
#pragma once

#include <rendergirl/frame.h>
#include <rendergirl/scene.h>
#include <rendergirl/settings.h>
#include <rendergirl/snapshot.h>

#include "shared/rg_render.h"

#include <span>
#include <vector>

namespace rg::test {

/// Views of a snapshot's host arrays, shaped as the kernels see their buffers.
struct HostViews {
  RgSceneView scene;
  RgShadeView shade;
};

/// Views over `snapshot`, which must outlive them.
HostViews MakeViews(const SceneSnapshot& snapshot);

/// Closest (or any) hits computed on the CPU with rg_trace.
std::vector<RgHit> CpuTrace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, bool anyHit = false);

/// Pixel-centre camera rays, row-major from the top row, as the device makes them.
std::vector<RgRay> CameraRays(const Camera& camera, uint32_t width, uint32_t height);

/// The whole render on the CPU, accumulated in the device's order.
Frame CpuRender(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings);

}  // namespace rg::test
