// SPDX-License-Identifier: LGPL-3.0-or-later
// The OpenCL build options of the kernel program for one device, and which
// BVH modes need a program of their own. Pure C++ (device description in,
// option string out), so its rules are tested without a device.
#pragma once

#include <rendergirl/device.h>

#include <cstdint>
#include <optional>
#include <string>

namespace rg {

/// Whether `info` gets a program per BVH mode, each holding only its mode's
/// walk: GPUs (unless KernelOverrides::perMode says otherwise).
bool KernelPerMode(const DeviceInfo& info);

/// NVIDIA's register cap for the kernels of one kernel mode (RG_BVH_*): 0 for
/// none. A cap buys resident warps at the risk of spills, so each walk gets
/// the one that served it best (72; the wide walk, which holds four children's
/// boxes and spills under 72, 88: docs/KERNELS.md). KernelOverrides::nvRegisterCap
/// sets one for every mode. Always 0 on other platforms.
uint32_t NvRegisterCap(const DeviceInfo& info, uint32_t kernelMode);

/// Every build option of the kernel program for `info` and kernel mode
/// `kernelMode`; modes whose options are equal share one program.
std::string KernelBuildOptions(const DeviceInfo& info, uint32_t kernelMode);
/// The options with the path integrator compiled in (RG_WITH_PATH): programs
/// that render with it are built apart, so a Whitted render's program holds
/// none of its code.
std::string WithPathIntegrator(const std::string& options);

/// The build choices measurements vary, for the benchmark harness (rg_bench's
/// --kernel-* options) and the tests that compare kernel paths bit for bit.
/// The library never sets them and reads no environment for them: an unset
/// field keeps the shipped rule.
struct KernelOverrides {
  std::optional<bool> perMode;            ///< a program per BVH mode (shipped: on GPUs)
  std::optional<uint32_t> nvRegisterCap;  ///< NVIDIA's cap for every mode, 0 none (shipped: NvRegisterCap)
  std::optional<bool> vectorLoads;        ///< RG_VECTOR_LOADS (shipped: on everywhere)
  std::optional<bool> cpuTuning;          ///< RG_FAST_MINMAX and RG_FORCE_INLINE on CPUs (shipped: on)
  /// Appended to every build's options, e.g. the -D switches of a kernel tree
  /// from another commit read through RENDERGIRL_KERNEL_DIR.
  std::string extraOptions;
};

/// Replaces this process's overrides (KernelOverrides{} restores the shipped
/// rules). They are read whenever a program's options are made, so set them
/// before the renders they are meant for. Throws rg::Error for a register
/// cap above 255.
void SetKernelOverrides(const KernelOverrides& overrides);

/// This process's overrides.
KernelOverrides GetKernelOverrides();

/// Sets overrides for its lifetime and puts the previous ones back.
class ScopedKernelOverrides {
 public:
  explicit ScopedKernelOverrides(const KernelOverrides& overrides) : m_previous(GetKernelOverrides()) {
    SetKernelOverrides(overrides);
  }
  ~ScopedKernelOverrides() { SetKernelOverrides(m_previous); }
  ScopedKernelOverrides(const ScopedKernelOverrides&) = delete;
  ScopedKernelOverrides& operator=(const ScopedKernelOverrides&) = delete;

 private:
  KernelOverrides m_previous;
};

/// A register cap written as text (0 to 255, decimal digits only), as
/// rg_bench's --nv-maxrregcount takes it; throws rg::Error naming `option`
/// and the text otherwise.
uint32_t ParseRegisterCap(const std::string& option, const std::string& text);

}  // namespace rg
