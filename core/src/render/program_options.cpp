// SPDX-License-Identifier: LGPL-3.0-or-later
#include "render/program_options.h"

#include <rendergirl/error.h>

#include "shared/rg_types.h"

#include <fmt/format.h>

#include <cctype>
#include <cstdlib>
#include <mutex>
#include <string>

namespace rg {
namespace {

bool IsNvidia(const DeviceInfo& info) { return info.platform.find("NVIDIA") != std::string::npos; }

// The overrides are process-wide (renderers on several threads read them), so
// they are copied out under a lock.
std::mutex g_overridesMutex;
KernelOverrides g_overrides;

}  // namespace

void SetKernelOverrides(const KernelOverrides& overrides) {
  if (overrides.nvRegisterCap && *overrides.nvRegisterCap > 255)
    throw Error(fmt::format("register cap {} is out of range (0 to 255)", *overrides.nvRegisterCap));
  std::lock_guard lock(g_overridesMutex);
  g_overrides = overrides;
}

KernelOverrides GetKernelOverrides() {
  std::lock_guard lock(g_overridesMutex);
  return g_overrides;
}

uint32_t ParseRegisterCap(const std::string& option, const std::string& text) {
  bool digits = !text.empty() && text.size() <= 3;
  for (char c : text) digits = digits && std::isdigit(static_cast<unsigned char>(c));
  const unsigned long v = digits ? std::strtoul(text.c_str(), nullptr, 10) : 256;
  if (v > 255) throw Error(fmt::format("{}={} is not a register count (0 to 255)", option, text));
  return static_cast<uint32_t>(v);
}

bool KernelPerMode(const DeviceInfo& info) {
  if (const std::optional<bool> set = GetKernelOverrides().perMode) return *set;
  return info.type == "gpu";
}

uint32_t NvRegisterCap(const DeviceInfo& info, uint32_t kernelMode) {
  if (!IsNvidia(info)) return 0;
  if (const std::optional<uint32_t> set = GetKernelOverrides().nvRegisterCap) return *set;
  return kernelMode == RG_BVH_WIDE ? 88u : 72u;
}

std::string WithPathIntegrator(const std::string& options) { return options + " -DRG_WITH_PATH=1"; }

std::string KernelBuildOptions(const DeviceInfo& info, uint32_t kernelMode) {
  const KernelOverrides overrides = GetKernelOverrides();
  std::string options = "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt";
  // Nodes and triangles in 16-byte loads (RG_VECTOR_LOADS, kernels/shared/
  // rg_traverse.h): a struct of floats is only known to be 4-byte aligned, so
  // its fields compile to a 4-byte load each, while the buffers are 64-byte
  // aligned and every record a multiple of 16 bytes. Same values either way.
  if (overrides.vectorLoads.value_or(true)) options += " -DRG_VECTOR_LOADS=1";
  // GPUs get a program per BVH mode, holding only that mode's walk
  // (RG_KERNEL_MODE, kernels/shared/rg_traverse.h): registers are allocated
  // per kernel, and with every walk in one kernel the widest walk's needs set
  // the count (and the stack frame) for all. CPUs have no register file to
  // share out, and one program saves compiles there.
  if (KernelPerMode(info)) options += " -DRG_KERNEL_MODE=" + std::to_string(kernelMode);
  if (const uint32_t cap = NvRegisterCap(info, kernelMode)) options += " -cl-nv-maxrregcount=" + std::to_string(cap);
  // On CPUs fmin/fmax cost a compare and a blend each for their NaN rule; the
  // slab tests, which never see a NaN, take plain min/max there
  // (RG_FAST_MINMAX, kernels/shared/rg_compat.h), while GPUs have a
  // one-instruction fmin. PoCL leaves the traversal's small helpers as calls
  // inside the hot loop, so they are forced inline there (RG_FORCE_INLINE);
  // GPU compilers inline them anyway. The whole walks are left to the
  // compiler: forcing them inline bought no speed and multiplied PoCL's first
  // compile time (docs/KERNELS.md).
  if (info.type == "cpu" && overrides.cpuTuning.value_or(true)) options += " -DRG_FAST_MINMAX=1 -DRG_FORCE_INLINE=1";
  // PoCL's work-group method (POCL_WORK_GROUP_METHOD, the user's to set; the
  // library reads it and never sets it: docs/KERNELS.md) changes the compiled
  // program. Naming it in the options keys our program cache and PoCL's own
  // kernel cache on it, so a binary built under one method is not reused
  // under another.
  if (info.platform.find("Portable Computing Language") != std::string::npos) {
    const char* set = std::getenv("POCL_WORK_GROUP_METHOD");
    std::string method = set && *set ? set : "default";
    for (char& c : method)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    options += " -DRG_POCL_WORK_GROUP_" + method;
  }
  if (!overrides.extraOptions.empty()) options += " " + overrides.extraOptions;
  return options;
}

}  // namespace rg
