// SPDX-License-Identifier: LGPL-3.0-or-later
// The kernel program's build options per device and BVH mode: a program per
// mode on GPUs, NVIDIA's register cap per mode (overridden by
// RENDERGIRL_NV_MAXRREGCOUNT), the CPU and PoCL switches, and which modes
// share a program.
#include <rendergirl/error.h>

#include "render/program_options.h"
#include "shared/rg_types.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace rg {
namespace {

DeviceInfo Device(const char* platform, const char* type) {
  DeviceInfo d;
  d.platform = platform;
  d.name = "a device";
  d.type = type;
  return d;
}
DeviceInfo Nvidia() { return Device("NVIDIA CUDA", "gpu"); }
DeviceInfo Pocl() { return Device("Portable Computing Language", "cpu"); }

// Sets (or with nullptr unsets) one variable for the test's lifetime.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : m_name(name) {
    if (const char* old = std::getenv(name)) m_old = old, m_had = true;
    if (value) setenv(name, value, 1);
    else unsetenv(name);
  }
  ~ScopedEnv() {
    if (m_had) setenv(m_name.c_str(), m_old.c_str(), 1);
    else unsetenv(m_name.c_str());
  }

 private:
  std::string m_name, m_old;
  bool m_had = false;
};

bool Has(const std::string& options, const std::string& part) { return options.find(part) != std::string::npos; }

TEST(ProgramOptions, NvidiaCapsTwoChildWalksAt72AndTheWideOneAt88) {
  ScopedEnv env("RENDERGIRL_NV_MAXRREGCOUNT", nullptr);
  for (uint32_t mode : {RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_PAPER}) {
    EXPECT_EQ(NvRegisterCap(Nvidia(), mode), 72u) << mode;
    EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), mode), " -cl-nv-maxrregcount=72")) << mode;
  }
  EXPECT_EQ(NvRegisterCap(Nvidia(), RG_BVH_WIDE), 88u);
  EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), " -cl-nv-maxrregcount=88"));
}

TEST(ProgramOptions, GpusGetAProgramPerModeCpusOneForAll) {
  ScopedEnv env("RENDERGIRL_KERNEL_PER_MODE", nullptr);
  const uint32_t modes[] = {RG_BVH_PAPER, RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_WIDE};
  for (uint32_t a : modes) {
    EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), a), " -DRG_KERNEL_MODE=" + std::to_string(a))) << a;
    EXPECT_FALSE(Has(KernelBuildOptions(Pocl(), a), "RG_KERNEL_MODE")) << a;
    for (uint32_t b : modes) {
      if (a != b) {
        EXPECT_NE(KernelBuildOptions(Nvidia(), a), KernelBuildOptions(Nvidia(), b)) << a << " " << b;
      }
    }
  }
  ScopedEnv on("RENDERGIRL_KERNEL_PER_MODE", "1");
  EXPECT_TRUE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), " -DRG_KERNEL_MODE=3"));
  ScopedEnv off("RENDERGIRL_KERNEL_PER_MODE", "0");
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_KERNEL_MODE"));
}

TEST(ProgramOptions, TheVariableSetsTheCapForEveryMode) {
  {
    ScopedEnv env("RENDERGIRL_NV_MAXRREGCOUNT", "0");
    for (uint32_t mode : {RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_WIDE, RG_BVH_PAPER})
      EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), mode), "maxrregcount")) << mode;
  }
  {
    ScopedEnv env("RENDERGIRL_NV_MAXRREGCOUNT", "96");
    EXPECT_EQ(NvRegisterCap(Nvidia(), RG_BVH_WIDE), 96u);
    EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), RG_BVH_ORDERED), " -cl-nv-maxrregcount=96"));
  }
}

TEST(ProgramOptions, ANonNumericCapIsAClearError) {
  for (const char* bad : {"lots", "72x", "-1", "300"}) {
    ScopedEnv env("RENDERGIRL_NV_MAXRREGCOUNT", bad);
    try {
      KernelBuildOptions(Nvidia(), RG_BVH_SAH);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_TRUE(Has(e.what(), std::string("RENDERGIRL_NV_MAXRREGCOUNT=") + bad)) << e.what();
    }
  }
}

TEST(ProgramOptions, OtherPlatformsNeverGetTheCapAndShareOneProgram) {
  ScopedEnv env("RENDERGIRL_NV_MAXRREGCOUNT", "64");
  ScopedEnv perMode("RENDERGIRL_KERNEL_PER_MODE", nullptr);
  for (uint32_t mode : {RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_WIDE, RG_BVH_PAPER}) {
    EXPECT_EQ(NvRegisterCap(Pocl(), mode), 0u);
    EXPECT_EQ(KernelBuildOptions(Pocl(), mode), KernelBuildOptions(Pocl(), RG_BVH_SAH));
  }
}

TEST(ProgramOptions, CpuAndPoclSwitches) {
  ScopedEnv tuning("RENDERGIRL_CPU_TUNING", nullptr);
  ScopedEnv loads("RENDERGIRL_VECTOR_LOADS", nullptr);
  ScopedEnv method("POCL_WORK_GROUP_METHOD", "cbs");
  const std::string pocl = KernelBuildOptions(Pocl(), RG_BVH_WIDE);
  EXPECT_TRUE(Has(pocl, "-DRG_FAST_MINMAX=1"));
  EXPECT_TRUE(Has(pocl, "-DRG_FORCE_INLINE=1"));
  EXPECT_TRUE(Has(pocl, "-DRG_VECTOR_LOADS=1"));
  EXPECT_TRUE(Has(pocl, "-DRG_POCL_WORK_GROUP_cbs"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_FAST_MINMAX"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_FORCE_INLINE"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_POCL_WORK_GROUP"));
  ScopedEnv off("RENDERGIRL_CPU_TUNING", "0");
  EXPECT_FALSE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), "RG_FAST_MINMAX"));
  EXPECT_FALSE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), "RG_FORCE_INLINE"));
}

}  // namespace
}  // namespace rg
