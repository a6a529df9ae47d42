// SPDX-License-Identifier: LGPL-3.0-or-later
// Checks shared by the fuzz targets: what must hold for any scene the core
// accepted, whatever the input was.
#pragma once

#include <rendergirl/scene.h>

#include <cstdint>
#include <span>
#include <string>

#include "shared/rg_types.h"

namespace rg::fuzz {

/// Aborts (a crash libFuzzer records) with `what` when `ok` is false.
void Require(bool ok, const std::string& what);

/// Every index of the scene's buffers is in range and every mesh range lies
/// inside the triangle buffer.
void CheckSceneInvariants(const Scene& scene);

/// Builds the snapshot in each BVH mode (bad geometry must be an rg::Error,
/// never a crash), traces `rays` plus rays aimed at the scene's vertices with
/// the CPU run of the kernel headers, and requires well-formed hits that every
/// mode agrees on: same hit or miss and the same t.
void CheckTracing(const Scene& scene, std::span<const RgRay> extraRays);

}  // namespace rg::fuzz
