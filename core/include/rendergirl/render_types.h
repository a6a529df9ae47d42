// SPDX-License-Identifier: LGPL-3.0-or-later
// Figures and callbacks of builds and renders: what front ends read, with no
// device layout in sight.
#pragma once

#include <rendergirl/settings.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rg {

/// Figures of a built acceleration structure.
struct BvhStats {
  BvhOptions bvh;                ///< the choices it was built with
  uint64_t topNodes = 0;
  uint64_t bottomNodes = 0;
  uint64_t leaves = 0;           ///< bottom-level leaves (paper mode: top-level leaves)
  uint32_t maxDepth = 0;         ///< deepest bottom-level leaf (paper: top level)
  uint64_t triangles = 0;        ///< distinct triangles placed in leaves
  uint64_t references = 0;       ///< entries of the triangle array (more than triangles with spatial splits)
  bool spatialSplits = false;    ///< bottom levels built with spatial splits (SBVH)
  uint64_t skippedDegenerate = 0;  ///< zero-area triangles left out
  uint64_t skippedNonFinite = 0;   ///< triangles with NaN/inf vertices left out
  uint64_t skippedOutOfRange = 0;  ///< triangles with a coordinate beyond ±1e18 left out (products would overflow)
  double topSahCost = 0.0;       ///< SAH cost of the top level
  double bottomSahCost = 0.0;    ///< triangle-count-weighted SAH cost of the bottom levels
  double buildMs = 0.0;          ///< time spent building in this call (cached levels cost nothing)
  uint32_t meshesRebuilt = 0;    ///< bottom levels built in this call (others came from the cache)
  uint32_t topRebuilt = 0;       ///< 1 when this call built the top level, 0 when it was kept
  uint64_t bvhBytes = 0;         ///< bytes of BVH nodes at both levels
  uint64_t sceneBytes = 0;       ///< bytes of geometry and shading data (without BVH nodes)
};

/// Bytes sent to the devices by one render, by what changed (all 0 when nothing did).
struct UploadBytes {
  uint64_t geometry = 0;   ///< bottom-level nodes, triangles, faces, normals and the mesh table
  uint64_t top = 0;        ///< top-level nodes and instances
  uint64_t materials = 0;  ///< the material table
  uint64_t lights = 0;     ///< the light table
  /// Their sum.
  uint64_t Total() const { return geometry + top + materials + lights; }
  /// Adds another upload's bytes, group by group.
  UploadBytes& operator+=(const UploadBytes& o) {
    geometry += o.geometry;
    top += o.top;
    materials += o.materials;
    lights += o.lights;
    return *this;
  }
};

/// Receives the completed fraction (0..1) after each launch, on the render thread.
using ProgressFn = std::function<void(float fraction)>;

/// One device's share of the last render (see RenderStats::devices).
struct DeviceRenderStats {
  std::string name;          ///< DeviceInfo::name of the device
  uint32_t rows = 0;         ///< image rows it rendered to the end (all their samples)
  uint64_t samples = 0;      ///< pixel samples it rendered, bands it lost to a failure included
  uint32_t bands = 0;        ///< bands of rows it took
  double kernelMs = 0.0;     ///< sum of its profiled kernel times
  double busyMs = 0.0;       ///< host clock around its bands (launches, waits and read-back)
  double uploadMs = 0.0;     ///< its scene upload (0 once cached)
  bool failed = false;       ///< it failed mid-frame; its rows went to the other devices
};

/// Timing and counts of the last render.
struct RenderStats {
  double uploadMs = 0.0;
  UploadBytes uploaded;      ///< scene bytes sent, summed over devices
  double kernelMs = 0.0;     ///< sum of profiled kernel times
  double totalMs = 0.0;      ///< host clock around the whole render
  double launchMs = 0.0;     ///< host clock around the launches (kernels, their waits and the progress calls)
  double readbackMs = 0.0;   ///< host clock around reading the frame back and dividing by the samples
  uint64_t primaryRays = 0;  ///< camera rays traced
  uint64_t shadowRays = 0;     ///< shadow rays traced (only with RenderSettings::countRays)
  uint64_t secondaryRays = 0;  ///< reflection and refraction rays (only with RenderSettings::countRays)
  uint32_t launches = 0;
  /// Per device, in Devices() order (one entry on one device). On several
  /// devices kernelMs and launches are sums over them, uploadMs the slowest
  /// device's upload, launchMs the wall time of the shared band phase.
  std::vector<DeviceRenderStats> devices;
};

/// How Render() shares a frame among several devices. The default balances by
/// each device's measured speed; the fixed forms are for tests and experiments.
/// The image is the same whatever the split.
struct DeviceSplit {
  /// Rows of every band each device takes (Devices() order); 0 or absent: sized from its speed.
  std::vector<uint32_t> bandRows;
  /// When not empty: device i renders rowShares[i] consecutive rows (they must add up to the
  /// height), cut into bands of bandRows[i]; a device takes rows of another only when that one fails.
  std::vector<uint32_t> rowShares;
};

}  // namespace rg
