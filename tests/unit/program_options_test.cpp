// SPDX-License-Identifier: LGPL-3.0-or-later
// The kernel program's build options per device and BVH mode: a program per
// mode on GPUs, NVIDIA's register cap per mode, the CPU and PoCL switches,
// which modes share a program, and the overrides the benchmark harness sets
// in place of them (KernelOverrides; the library reads no environment for them).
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

KernelOverrides PerMode(bool on) {
  KernelOverrides o;
  o.perMode = on;
  return o;
}
KernelOverrides Cap(uint32_t regs) {
  KernelOverrides o;
  o.nvRegisterCap = regs;
  return o;
}

// No test may leave overrides behind for the next one.
class ProgramOptions : public ::testing::Test {
 protected:
  void SetUp() override { SetKernelOverrides({}); }
  void TearDown() override {
    const KernelOverrides left = GetKernelOverrides();
    EXPECT_FALSE(left.perMode || left.nvRegisterCap || left.vectorLoads || left.cpuTuning ||
                 !left.extraOptions.empty())
        << "a test left kernel overrides set";
    SetKernelOverrides({});
  }
};

TEST_F(ProgramOptions, NvidiaCapsTwoChildWalksAt72AndTheWideOneAt88) {
  for (uint32_t mode : {RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_PAPER}) {
    EXPECT_EQ(NvRegisterCap(Nvidia(), mode), 72u) << mode;
    EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), mode), " -cl-nv-maxrregcount=72")) << mode;
  }
  EXPECT_EQ(NvRegisterCap(Nvidia(), RG_BVH_WIDE), 88u);
  EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), " -cl-nv-maxrregcount=88"));
}

TEST_F(ProgramOptions, GpusGetAProgramPerModeCpusOneForAll) {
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
  {
    ScopedKernelOverrides on(PerMode(true));
    EXPECT_TRUE(KernelPerMode(Pocl()));
    EXPECT_TRUE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), " -DRG_KERNEL_MODE=3"));
  }
  {
    ScopedKernelOverrides off(PerMode(false));
    EXPECT_FALSE(KernelPerMode(Nvidia()));
    EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_KERNEL_MODE"));
  }
  EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), " -DRG_KERNEL_MODE=3")) << "the scope restores the rule";
}

TEST_F(ProgramOptions, TheOverrideSetsTheCapForEveryMode) {
  {
    ScopedKernelOverrides none(Cap(0));
    for (uint32_t mode : {RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_WIDE, RG_BVH_PAPER})
      EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), mode), "maxrregcount")) << mode;
  }
  {
    ScopedKernelOverrides cap(Cap(96));
    EXPECT_EQ(NvRegisterCap(Nvidia(), RG_BVH_WIDE), 96u);
    EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), RG_BVH_ORDERED), " -cl-nv-maxrregcount=96"));
  }
}

TEST_F(ProgramOptions, ABadCapIsAClearError) {
  for (const char* bad : {"lots", "72x", "-1", "300", "", "+72"}) {
    try {
      ParseRegisterCap("--nv-maxrregcount", bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_TRUE(Has(e.what(), std::string("--nv-maxrregcount=") + bad)) << e.what();
    }
  }
  EXPECT_EQ(ParseRegisterCap("--nv-maxrregcount", "0"), 0u);
  EXPECT_EQ(ParseRegisterCap("--nv-maxrregcount", "255"), 255u);
  // Set directly, a cap out of range is refused and the overrides stay as they were.
  EXPECT_THROW(SetKernelOverrides(Cap(256)), Error);
  EXPECT_FALSE(GetKernelOverrides().nvRegisterCap);
}

TEST_F(ProgramOptions, OtherPlatformsNeverGetTheCapAndShareOneProgram) {
  ScopedKernelOverrides cap(Cap(64));
  for (uint32_t mode : {RG_BVH_SAH, RG_BVH_ORDERED, RG_BVH_WIDE, RG_BVH_PAPER}) {
    EXPECT_EQ(NvRegisterCap(Pocl(), mode), 0u);
    EXPECT_EQ(KernelBuildOptions(Pocl(), mode), KernelBuildOptions(Pocl(), RG_BVH_SAH));
  }
}

TEST_F(ProgramOptions, CpuAndPoclSwitches) {
  ScopedEnv method("POCL_WORK_GROUP_METHOD", "loops");
  const std::string pocl = KernelBuildOptions(Pocl(), RG_BVH_WIDE);
  EXPECT_TRUE(Has(pocl, "-DRG_FAST_MINMAX=1"));
  EXPECT_TRUE(Has(pocl, "-DRG_FORCE_INLINE=1"));
  EXPECT_TRUE(Has(pocl, "-DRG_VECTOR_LOADS=1"));
  EXPECT_TRUE(Has(pocl, "-DRG_POCL_WORK_GROUP_loops"));
  EXPECT_TRUE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "-DRG_VECTOR_LOADS=1"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_FAST_MINMAX"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_FORCE_INLINE"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_POCL_WORK_GROUP"));
  KernelOverrides off;
  off.cpuTuning = false;
  off.vectorLoads = false;
  ScopedKernelOverrides scope(off);
  EXPECT_FALSE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), "RG_FAST_MINMAX"));
  EXPECT_FALSE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), "RG_FORCE_INLINE"));
  EXPECT_FALSE(Has(KernelBuildOptions(Pocl(), RG_BVH_WIDE), "RG_VECTOR_LOADS"));
  EXPECT_FALSE(Has(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), "RG_VECTOR_LOADS"));
}

TEST_F(ProgramOptions, ThePoclMethodKeysTheOptionsAndIsNeverSet) {
  // Unset: "default". The library reads the variable and never writes it.
  ScopedEnv unset("POCL_WORK_GROUP_METHOD", nullptr);
  EXPECT_TRUE(Has(KernelBuildOptions(Pocl(), RG_BVH_SAH), " -DRG_POCL_WORK_GROUP_default"));
  EXPECT_EQ(std::getenv("POCL_WORK_GROUP_METHOD"), nullptr);
  ScopedEnv odd("POCL_WORK_GROUP_METHOD", "a-b");
  EXPECT_TRUE(Has(KernelBuildOptions(Pocl(), RG_BVH_SAH), " -DRG_POCL_WORK_GROUP_a_b"))
      << "a method name becomes a valid macro name";
}

TEST_F(ProgramOptions, TheEnvironmentNoLongerChangesTheOptions) {
  // The former RENDERGIRL_* switches are gone: set, they change nothing.
  const std::string nv = KernelBuildOptions(Nvidia(), RG_BVH_WIDE), cpu = KernelBuildOptions(Pocl(), RG_BVH_WIDE);
  ScopedEnv a("RENDERGIRL_KERNEL_PER_MODE", "0"), b("RENDERGIRL_NV_MAXRREGCOUNT", "64"),
      c("RENDERGIRL_VECTOR_LOADS", "0"), d("RENDERGIRL_CPU_TUNING", "0"), e("RENDERGIRL_KERNEL_DEFINES", "-DX");
  EXPECT_EQ(KernelBuildOptions(Nvidia(), RG_BVH_WIDE), nv);
  EXPECT_EQ(KernelBuildOptions(Pocl(), RG_BVH_WIDE), cpu);
}

TEST_F(ProgramOptions, ExtraOptionsComeLast) {
  KernelOverrides o;
  o.extraOptions = "-DRG_SOMETHING=2";
  ScopedKernelOverrides scope(o);
  const std::string options = KernelBuildOptions(Pocl(), RG_BVH_SAH);
  ASSERT_GE(options.size(), o.extraOptions.size());
  EXPECT_EQ(options.substr(options.size() - o.extraOptions.size() - 1), " " + o.extraOptions);
}

}  // namespace
}  // namespace rg
