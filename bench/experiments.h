// SPDX-License-Identifier: LGPL-3.0-or-later
// The rg_bench experiments. Each prints one JSON row per measurement (see
// bench/README.md for the fields) and appends it to --out when given.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bench_common.h"

namespace rg::bench {

/// Options every experiment takes.
struct CommonOptions {
  std::string device;   ///< --device: index, name substring, gpu or cpu ("" the default device)
  uint32_t repeat = 5;  ///< timed runs after one warm-up
  std::string out;      ///< JSONL file rows are appended to ("" none)
};

/// Options of the experiments that take one OBJ scene and a camera.
struct SceneOptions {
  std::string scene;
  uint32_t width = 800;
  uint32_t height = 600;
  std::string bvh = "sah";
  bool spatialSplits = false;  ///< bottom levels with spatial splits (SnapshotBuilder::Build)
  CameraOptions camera;
};

/// `accuracy`: our primary and shadow hits against Embree's, ray by ray.
void RunAccuracy(const CommonOptions& common, const SceneOptions& options);

/// Options of `embree`.
struct EmbreeCompareOptions {
  SceneOptions scene;
  std::string embreeQuality = "high";  ///< build quality of the scene Embree traces
  uint32_t chunk = 4096;               ///< rays per chunk handed to a thread
};

/// `embree`: Embree and our kernels on the same rays (one trace row), and
/// our SAH build against Embree's single-threaded builds (one build row).
void RunEmbreeCompare(const CommonOptions& common, const EmbreeCompareOptions& options);

/// Options of `paper`.
struct PaperOptions {
  std::string type = "interior";            ///< interior | grid | single | floor
  std::string sizes = "256,512,1024,2048";  ///< square image sizes
  std::string bvh = "paper,sah";            ///< modes, comma-separated (any rg::ParseBvhMode accepts)
  std::string scenesDir;                    ///< where crytek_sponza/ and stanford_bunny/ are ("" the default)
  uint32_t grid = 3;                        ///< N of the N x N grid of Sponzas
  uint32_t floorCells = 400;                ///< floor of floorCells^2 quads (2 floorCells^2 triangles)
  double maxPaperWork = 2e10;               ///< rays x triangle tests above which a paper-mode run is skipped
  uint32_t hitSample = 4096;                ///< rays of the paper = sah hit check
  std::string imagesDir;                    ///< when set, each shaded render is written there as a PNG
};

/// `paper`: the 2016 paper's scene types, trace-only and shaded times per
/// size and mode, and whether both modes hit the same triangles.
void RunPaper(const CommonOptions& common, const PaperOptions& options);

/// Options of `scale`.
struct ScaleOptions {
  std::string triangles = "10000,100000,1000000";
  uint32_t size = 512;
  std::string bvh = "sah";  ///< modes, comma-separated (one row per count and mode)
};

/// `scale`: build and trace of procedural meshes of growing triangle counts.
void RunScale(const CommonOptions& common, const ScaleOptions& options);

/// Options of `time`.
struct TimeOptions {
  SceneOptions scene;
  bool traceOnly = false;           ///< closest-hit primary rays alone, no shading
  uint32_t spp = 1;                 ///< samples per pixel of a shaded render
  uint32_t maxDepth = 4;            ///< reflection/refraction depth of a shaded render
  std::vector<std::string> lights;  ///< --light specs as `rendergirl` takes them (none: rg::DefaultLight)
};

/// `time`: one warm-up, then timed trace-only or shaded renders, as
/// `rendergirl bench` times them, under this process's kernel overrides.
void RunTime(const CommonOptions& common, const TimeOptions& options);

/// `rmse`: colour difference of two EXR files of the same size.
void RunRmse(const CommonOptions& common, const std::string& a, const std::string& b);

}  // namespace rg::bench
