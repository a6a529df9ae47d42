// SPDX-License-Identifier: LGPL-3.0-or-later
// Device choice by index, name, type and default, on made-up device lists.
#include <rendergirl/device.h>
#include <rendergirl/error.h>

#include "support/io_test_util.h"

#include <gtest/gtest.h>

namespace rg {
namespace {

std::vector<DeviceInfo> Devices(std::initializer_list<std::pair<const char*, const char*>> list) {
  std::vector<DeviceInfo> out;
  for (auto [name, type] : list) {
    DeviceInfo d;
    d.index = static_cast<uint32_t>(out.size());
    d.name = name;
    d.type = type;
    d.platform = std::string(type) == "gpu" ? "NVIDIA CUDA" : "Portable Computing Language";
    out.push_back(d);
  }
  return out;
}

TEST(DeviceSelect, DefaultIsFirstGpuElseFirstCpu) {
  EXPECT_EQ(SelectDevice(Devices({{"pthread-cpu", "cpu"}, {"H100", "gpu"}, {"A100", "gpu"}}), ""), 1u);
  EXPECT_EQ(SelectDevice(Devices({{"fpga", "accelerator"}, {"pthread-cpu", "cpu"}}), ""), 1u);
  EXPECT_EQ(SelectDevice(Devices({{"fpga", "accelerator"}}), ""), 0u);
}

TEST(DeviceSelect, ByIndexTypeAndNameSubstring) {
  auto devices = Devices({{"pthread-skylake", "cpu"}, {"NVIDIA H100 80GB HBM3", "gpu"}});
  EXPECT_EQ(SelectDevice(devices, "0"), 0u);
  EXPECT_EQ(SelectDevice(devices, "1"), 1u);
  EXPECT_EQ(SelectDevice(devices, "cpu"), 0u);
  EXPECT_EQ(SelectDevice(devices, "GPU"), 1u);
  EXPECT_EQ(SelectDevice(devices, "h100"), 1u);
  EXPECT_EQ(SelectDevice(devices, "portable"), 0u) << "platform names match too";
}

TEST(DeviceSelect, UnknownChoicesNameTheValueAndListDevices) {
  auto devices = Devices({{"pthread-skylake", "cpu"}});
  std::string m = test::ErrorMessage([&] { SelectDevice(devices, "7"); });
  EXPECT_NE(m.find("7"), std::string::npos) << m;
  EXPECT_NE(m.find("pthread-skylake"), std::string::npos) << m;
  m = test::ErrorMessage([&] { SelectDevice(devices, "gpu"); });
  EXPECT_NE(m.find("no gpu device"), std::string::npos) << m;
  m = test::ErrorMessage([&] { SelectDevice(devices, "radeon"); });
  EXPECT_NE(m.find("'radeon'"), std::string::npos) << m;
  m = test::ErrorMessage([&] { SelectDevice(devices, "99999999999999999999"); });
  EXPECT_NE(m.find("out of range"), std::string::npos) << m;
}

TEST(DeviceSelect, NoDeviceAtAllIsAClearError) {
  std::string m = test::ErrorMessage([] { SelectDevice({}, ""); });
  EXPECT_NE(m.find("no OpenCL platform"), std::string::npos) << m;
}

}  // namespace
}  // namespace rg
