// SPDX-License-Identifier: LGPL-3.0-or-later
// The OpenCL build options of the kernel program for one device, and which
// BVH modes need a program of their own. Pure C++ (environment and device
// description in, option string out), so its rules are tested without a device.
#pragma once

#include <rendergirl/device.h>

#include <cstdint>
#include <string>

namespace rg {

/// NVIDIA's register cap for the kernels of one kernel mode (RG_BVH_*): 0 for
/// none. The ordered, sah and paper walks run fastest capped at 72 registers
/// on an H100 (trace-only and shaded, docs/PERFORMANCE.md); the wide walk
/// spills under that cap and halves its speed, so it runs uncapped.
/// RENDERGIRL_NV_MAXRREGCOUNT=N sets N for every mode (0: no cap anywhere).
/// Always 0 on other platforms.
uint32_t NvRegisterCap(const DeviceInfo& info, uint32_t kernelMode);

/// Every build option of the kernel program for `info` and kernel mode
/// `kernelMode`; modes whose options are equal share one program.
std::string KernelBuildOptions(const DeviceInfo& info, uint32_t kernelMode);

}  // namespace rg
