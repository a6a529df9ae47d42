// SPDX-License-Identifier: LGPL-3.0-or-later
// Procedural meshes for the paper and scale experiments, built straight into
// an rg::Scene so their triangle counts are exact and need no files.
#pragma once

#include <rendergirl/scene.h>

#include <cstdint>

namespace rg::bench {

/// Triangles AddDisplacedSphere makes for a target: 12 n^2 with n the
/// nearest whole subdivision (within a few percent of the target above ~1000).
uint64_t DisplacedSphereTriangles(uint64_t targetTriangles);

/// Appends a cube-mapped sphere of `radius` around `centre`, each face an
/// n x n grid, pushed in and out by a smooth sum of sines (so the BVH sees
/// a bumpy surface, not a perfect sphere), with one identity instance.
/// Returns the mesh index.
uint32_t AddDisplacedSphere(Scene& scene, uint64_t targetTriangles, Vec3 centre, float radius);

/// Appends a flat, finely tessellated square floor: `cells` x `cells` quads
/// (2 cells^2 triangles) at height `y`, centred on (cx, cz), of half-size
/// `halfExtent`, with one identity instance. Returns the mesh index.
uint32_t AddFloorGrid(Scene& scene, uint32_t cells, float cx, float cz, float y, float halfExtent);

}  // namespace rg::bench
