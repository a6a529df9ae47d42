// SPDX-License-Identifier: LGPL-3.0-or-later
// rg_bench: the experiments behind docs/bench. Glue between CLI11 and
// experiments.h; every subcommand prints JSON rows (one object per line).
#include <rendergirl/error.h>
#include <rendergirl/log.h>

#include <CLI/CLI.hpp>

#include "cli_common.h"
#include "render/program_options.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "experiments.h"

namespace {

using namespace rg::bench;

void AddCommon(CLI::App* cmd, CommonOptions& c, bool device = true, bool repeat = true) {
  if (device)
    cmd->add_option("--device", c.device, "INDEX | NAME substring | gpu | cpu (default: first GPU, else CPU)");
  if (repeat) cmd->add_option("--repeat", c.repeat, "timed runs after one warm-up")->capture_default_str();
  cmd->add_option("--out", c.out, "also append the rows to this JSONL file");
}

void AddScene(CLI::App* cmd, SceneOptions& s) {
  cmd->add_option("scene", s.scene, "OBJ file")->required();
  cmd->add_option("--width", s.width, "image width in pixels")->capture_default_str();
  cmd->add_option("--height", s.height, "image height in pixels")->capture_default_str();
  cmd->add_option("--bvh", s.bvh, rg::BvhModeList(" | "))->capture_default_str();
  cmd->add_flag("--spatial-splits", s.spatialSplits, "build the bottom levels with spatial splits (SBVH)");
  cmd->add_option("--camera-pos", s.camera.position, "camera position X,Y,Z (default: frame the scene from +Z)");
  cmd->add_option("--camera-target", s.camera.target, "point the camera looks at X,Y,Z");
  cmd->add_option("--camera-up", s.camera.up, "camera up vector X,Y,Z (default 0,1,0)");
  cmd->add_option("--fov", s.camera.fovYDeg, "vertical field of view in degrees")->capture_default_str();
}

// Options of the kernel build that the library's front ends never vary: the
// harness sets them for its own process (render/program_options.h), so a
// measurement can compare them against the shipped rules.
struct OverrideOptions {
  std::string perMode, nvRegisterCap, vectorLoads, cpuTuning, extraOptions;
};

void AddOverrides(CLI::App& app, OverrideOptions& o) {
  const auto onOff = CLI::IsMember({"0", "1"});
  app.add_option("--kernel-per-mode", o.perMode, "1/0: a program per BVH mode on any device (shipped: GPUs)")
      ->check(onOff);
  app.add_option("--nv-maxrregcount", o.nvRegisterCap,
                 "NVIDIA register cap for every mode, 0 none (shipped: 72, wide 88)");
  app.add_option("--vector-loads", o.vectorLoads, "1/0: nodes and triangles in 16-byte loads (shipped: 1)")
      ->check(onOff);
  app.add_option("--cpu-tuning", o.cpuTuning, "1/0: RG_FAST_MINMAX and RG_FORCE_INLINE on CPUs (shipped: 1)")
      ->check(onOff);
  app.add_option("--kernel-options", o.extraOptions,
                 "appended to the kernels' build options (e.g. the -D switches of a kernel tree of another "
                 "commit, read through RENDERGIRL_KERNEL_DIR)");
}

void ApplyOverrides(const OverrideOptions& o) {
  rg::KernelOverrides k;
  if (!o.perMode.empty()) k.perMode = o.perMode == "1";
  if (!o.nvRegisterCap.empty()) k.nvRegisterCap = rg::ParseRegisterCap("--nv-maxrregcount", o.nvRegisterCap);
  if (!o.vectorLoads.empty()) k.vectorLoads = o.vectorLoads == "1";
  if (!o.cpuTuning.empty()) k.cpuTuning = o.cpuTuning == "1";
  k.extraOptions = o.extraOptions;
  rg::SetKernelOverrides(k);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rg_bench: RenderGirl benchmarks (JSON rows on stdout, see bench/README.md)"};
  app.require_subcommand(1);

  CommonOptions common;
  OverrideOptions overrides;
  AddOverrides(app, overrides);
  SceneOptions accuracyOptions;
  CLI::App* accuracy =
      app.add_subcommand("accuracy", "primary and shadow hits of our kernels against Embree (robust), ray by ray");
  AddScene(accuracy, accuracyOptions);
  AddCommon(accuracy, common, true, false);

  EmbreeCompareOptions embreeOptions;
  CLI::App* embree = app.add_subcommand("embree", "Embree (1 and 2 threads) and our kernels on the same rays; builds");
  AddScene(embree, embreeOptions.scene);
  AddCommon(embree, common);
  embree->add_option("--embree-quality", embreeOptions.embreeQuality, "build quality of the traced Embree scene")
      ->check(CLI::IsMember({"low", "medium", "high"}))
      ->capture_default_str();
  embree->add_option("--chunk", embreeOptions.chunk, "rays per chunk handed to an Embree thread")
      ->capture_default_str();

  PaperOptions paperOptions;
  CLI::App* paper = app.add_subcommand("paper", "the 2016 paper's scene types in each BVH mode, by image size");
  paper->add_option("--type", paperOptions.type, "interior | grid | single | floor")
      ->check(CLI::IsMember({"interior", "grid", "single", "floor"}))
      ->capture_default_str();
  paper->add_option("--sizes", paperOptions.sizes, "square image sizes, comma-separated")->capture_default_str();
  paper->add_option("--bvh", paperOptions.bvh, "modes, comma-separated")->capture_default_str();
  paper->add_option("--scenes-dir", paperOptions.scenesDir,
                    "folder holding crytek_sponza/ and stanford_bunny/ (default: ../shared/scenes, then scenes/)");
  paper->add_option("--grid", paperOptions.grid, "N of the N x N grid of instanced Sponzas")->capture_default_str();
  paper->add_option("--floor-cells", paperOptions.floorCells, "floor of N x N quads (type floor)")
      ->capture_default_str();
  paper
      ->add_option("--max-paper-work", paperOptions.maxPaperWork,
                   "rays x triangle tests (upper bound) above which a paper-mode run is skipped")
      ->capture_default_str();
  paper->add_option("--hit-sample", paperOptions.hitSample, "rays of the paper = sah hit check")->capture_default_str();
  paper->add_option("--images", paperOptions.imagesDir,
                    "write each shaded render to this folder as paper_TYPE_SIZE_MODE.png (to check the views)");
  AddCommon(paper, common);

  ScaleOptions scaleOptions;
  CLI::App* scale = app.add_subcommand("scale", "build and trace of procedural meshes of growing triangle counts");
  scale->add_option("--triangles", scaleOptions.triangles, "target triangle counts, comma-separated")
      ->capture_default_str();
  scale->add_option("--size", scaleOptions.size, "square image size of the trace")->capture_default_str();
  scale->add_option("--bvh", scaleOptions.bvh, "modes, comma-separated")->capture_default_str();
  AddCommon(scale, common);

  TimeOptions timeOptions;
  CLI::App* time = app.add_subcommand(
      "time", "trace-only or shaded renders timed as `rendergirl bench` times them, under the kernel overrides");
  AddScene(time, timeOptions.scene);
  AddCommon(time, common);
  time->add_flag("--trace-only", timeOptions.traceOnly, "time closest-hit primary rays alone, no shading");
  time->add_option("--spp", timeOptions.spp, "samples per pixel of a shaded render")->capture_default_str();
  time->add_option("--max-depth", timeOptions.maxDepth, "reflection/refraction depth")->capture_default_str();
  time->add_option("--light", timeOptions.lights, "a light as `rendergirl` takes it; repeatable (default: one near "
                                                  "the camera)");

  std::string rmseA, rmseB;
  CLI::App* rmse = app.add_subcommand("rmse", "RMSE of two EXR images of the same size (linear and sRGB)");
  rmse->add_option("a", rmseA, "EXR file")->required();
  rmse->add_option("b", rmseB, "EXR file")->required();
  AddCommon(rmse, common, false, false);

  if (const int code = rg::cli::Parse(app, argc, argv); code >= 0) return code;
  rg::cli::LogToStderr();
  try {
    if (common.repeat == 0) throw rg::Error("--repeat must be at least 1");
    ApplyOverrides(overrides);
    if (*accuracy)
      RunAccuracy(common, accuracyOptions);
    else if (*embree)
      RunEmbreeCompare(common, embreeOptions);
    else if (*paper)
      RunPaper(common, paperOptions);
    else if (*scale)
      RunScale(common, scaleOptions);
    else if (*time)
      RunTime(common, timeOptions);
    else if (*rmse)
      RunRmse(common, rmseA, rmseB);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    auto nl = msg.find('\n');
    std::fprintf(stderr, "error: %s\n", msg.substr(0, nl).c_str());
    if (nl != std::string::npos) std::fprintf(stderr, "%s\n", msg.substr(nl + 1).c_str());
    return 1;
  }
  return 0;
}
