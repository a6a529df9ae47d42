// SPDX-License-Identifier: LGPL-3.0-or-later
#include "render/program_options.h"

#include <rendergirl/error.h>

#include "shared/rg_types.h"

#include <fmt/format.h>

#include <cctype>
#include <cstdlib>
#include <string>

namespace rg {
namespace {

// The variable's value, or nullptr when it is unset or empty.
const char* Env(const char* name) {
  const char* e = std::getenv(name);
  return e && *e ? e : nullptr;
}

bool IsNvidia(const DeviceInfo& info) { return info.platform.find("NVIDIA") != std::string::npos; }

}  // namespace

bool KernelPerMode(const DeviceInfo& info) {
  if (const char* e = Env("RENDERGIRL_KERNEL_PER_MODE")) return std::string(e) != "0";
  return info.type == "gpu";
}

uint32_t NvRegisterCap(const DeviceInfo& info, uint32_t kernelMode) {
  if (!IsNvidia(info)) return 0;
  if (const char* e = Env("RENDERGIRL_NV_MAXRREGCOUNT")) {
    char* end = nullptr;
    const unsigned long v = std::strtoul(e, &end, 10);
    if (end == e || *end != '\0' || v > 255)
      throw Error(fmt::format("RENDERGIRL_NV_MAXRREGCOUNT={} is not a register count (0 to 255)", e));
    return static_cast<uint32_t>(v);
  }
  return kernelMode == RG_BVH_WIDE ? 88u : 72u;
}

std::string KernelBuildOptions(const DeviceInfo& info, uint32_t kernelMode) {
  std::string options = "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt";
  // Nodes and triangles in 16-byte loads (kernels/shared/rg_traverse.h):
  // 11% faster on GPUs, and on PoCL with its cbs work-group method no slower
  // (field reads won only under its loop vectoriser). RENDERGIRL_VECTOR_LOADS=0
  // reads field by field, for comparisons.
  bool vectorLoads = true;
  if (const char* e = Env("RENDERGIRL_VECTOR_LOADS")) vectorLoads = std::string(e) != "0";
  if (vectorLoads) options += " -DRG_VECTOR_LOADS=1";
  // GPUs get a program per BVH mode, holding only that mode's walk
  // (RG_KERNEL_MODE, kernels/shared/rg_traverse.h): registers are allocated per
  // kernel, and with every walk in one kernel the wide walk's raised them for
  // all (rg_trace_camera 115 registers and a 2 KB stack frame on sm_90).
  // RENDERGIRL_KERNEL_PER_MODE=1/0 turns it on/off on any device.
  if (KernelPerMode(info)) options += " -DRG_KERNEL_MODE=" + std::to_string(kernelMode);
  if (const uint32_t cap = NvRegisterCap(info, kernelMode)) options += " -cl-nv-maxrregcount=" + std::to_string(cap);
  // On CPUs fmin/fmax cost a compare and a blend each for their NaN rule;
  // the slab tests, which never see a NaN, take plain min/max there
  // (RG_FAST_MINMAX, kernels/shared/rg_compat.h): the wide walk ran 6% faster
  // on PoCL. GPUs have a one-instruction fmin. The traversal's inner helpers
  // are forced inline there too (RG_FORCE_INLINE, rg_compat.h): PoCL left them
  // as calls, and inlined the same rays ran 9.5% faster in the wide mode and
  // 4.4% in the ordered one; GPU compilers inline them anyway.
  // RENDERGIRL_CPU_TUNING=0 leaves both out, for comparisons.
  // (Forcing the whole walks inline measured no faster and made PoCL's first
  // compile 7.6 s instead of 2 s.)
  if (info.type == "cpu") {
    bool tuning = true;
    if (const char* e = Env("RENDERGIRL_CPU_TUNING")) tuning = std::string(e) != "0";
    if (tuning) options += " -DRG_FAST_MINMAX=1 -DRG_FORCE_INLINE=1";
  }
  // The compiled program depends on PoCL's work-group method (see device.cpp):
  // name it in the options, so the program cache keeps the two apart.
  if (info.platform.find("Portable Computing Language") != std::string::npos) {
    const char* set = Env("POCL_WORK_GROUP_METHOD");
    std::string method = set ? set : "default";
    for (char& c : method)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    options += " -DRG_POCL_WORK_GROUP_" + method;
  }
  // Development and benchmark switches of the kernels (e.g. -DRG_COUNT_STEPS).
  if (const char* e = Env("RENDERGIRL_KERNEL_DEFINES")) options += std::string(" ") + e;
  return options;
}

}  // namespace rg
