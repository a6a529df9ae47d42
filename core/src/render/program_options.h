// SPDX-License-Identifier: LGPL-3.0-or-later
// The OpenCL build options of the kernel program for one device, and which
// BVH modes need a program of their own. Pure C++ (environment and device
// description in, option string out), so its rules are tested without a device.
#pragma once

#include <rendergirl/device.h>

#include <cstdint>
#include <string>

namespace rg {

/// Whether `info` gets a program per BVH mode, each holding only its mode's
/// walk: GPUs, unless RENDERGIRL_KERNEL_PER_MODE says otherwise (1/0).
bool KernelPerMode(const DeviceInfo& info);

/// NVIDIA's register cap for the kernels of one kernel mode (RG_BVH_*): 0 for
/// none. On an H100 the ordered, sah and paper walks ran fastest capped at 72
/// registers and the wide walk at 88, which spills under 72 and halves its
/// speed there (trace-only and shaded, docs/PERFORMANCE.md).
/// RENDERGIRL_NV_MAXRREGCOUNT=N sets N for every mode (0: no cap anywhere).
/// Always 0 on other platforms.
uint32_t NvRegisterCap(const DeviceInfo& info, uint32_t kernelMode);

/// Every build option of the kernel program for `info` and kernel mode
/// `kernelMode`; modes whose options are equal share one program.
std::string KernelBuildOptions(const DeviceInfo& info, uint32_t kernelMode);

}  // namespace rg
