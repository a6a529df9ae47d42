// SPDX-License-Identifier: LGPL-3.0-or-later
// Device lists (no OpenCL): "all", comma lists, the same device twice, and
// DEVICE/N sub-devices resolve as documented; bad entries are named.
#include <gtest/gtest.h>
#include <rendergirl/device.h>
#include <rendergirl/error.h>

#include <string>
#include <vector>

namespace rg::test {
namespace {

std::vector<DeviceInfo> Host() {
  std::vector<DeviceInfo> d(3);
  d[0] = {0, "NVIDIA CUDA", "NVIDIA H100 80GB HBM3", "gpu", 132, 80ull << 30, 20ull << 30, "OpenCL 3.0", "550"};
  d[1] = {1, "NVIDIA CUDA", "NVIDIA H100 80GB HBM3", "gpu", 132, 80ull << 30, 20ull << 30, "OpenCL 3.0", "550"};
  d[2] = {2, "Portable Computing Language", "pthread-znver4", "cpu", 16, 64ull << 30, 16ull << 30, "OpenCL 3.0", "5"};
  return d;
}

std::vector<uint32_t> Indices(const std::vector<DeviceChoice>& c) {
  std::vector<uint32_t> out;
  for (const auto& x : c) out.push_back(x.index);
  return out;
}

std::string Message(const std::string& spec) {
  try {
    SelectDevices(Host(), spec);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(DeviceList, SingleSpecsAreOneDevice) {
  EXPECT_FALSE(IsMultiDeviceSpec(""));
  EXPECT_FALSE(IsMultiDeviceSpec("gpu"));
  EXPECT_FALSE(IsMultiDeviceSpec("2"));
  EXPECT_EQ(Indices(SelectDevices(Host(), "")), std::vector<uint32_t>{0});
  EXPECT_EQ(Indices(SelectDevices(Host(), "cpu")), std::vector<uint32_t>{2});
  EXPECT_EQ(SelectDevices(Host(), "pthread")[0].parts, 1u);
}

TEST(DeviceList, AllAndListsResolveInOrder) {
  EXPECT_TRUE(IsMultiDeviceSpec("all"));
  EXPECT_TRUE(IsMultiDeviceSpec(" ALL "));
  EXPECT_EQ(Indices(SelectDevices(Host(), "all")), (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(Indices(SelectDevices(Host(), "0,2")), (std::vector<uint32_t>{0, 2}));
  EXPECT_EQ(Indices(SelectDevices(Host(), "cpu, gpu")), (std::vector<uint32_t>{2, 0}));
  EXPECT_EQ(Indices(SelectDevices(Host(), "2,2")), (std::vector<uint32_t>{2, 2})) << "two contexts on one device";
}

TEST(DeviceList, SlashSplitsIntoSubDevices) {
  EXPECT_TRUE(IsMultiDeviceSpec("cpu/2"));
  const auto c = SelectDevices(Host(), "cpu/2");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].index, 2u);
  EXPECT_EQ(c[0].parts, 2u);
  EXPECT_EQ(c[0].part, 0u);
  EXPECT_EQ(c[1].part, 1u);
  EXPECT_EQ(Indices(SelectDevices(Host(), "gpu,cpu/3")), (std::vector<uint32_t>{0, 2, 2, 2}));
}

TEST(DeviceList, BadEntriesAreNamed) {
  EXPECT_NE(Message("0,,2").find("empty entry in device list '0,,2'"), std::string::npos) << Message("0,,2");
  EXPECT_NE(Message("0,").find("empty entry"), std::string::npos);
  EXPECT_NE(Message("0,7").find("device index 7 out of range"), std::string::npos) << Message("0,7");
  EXPECT_NE(Message("cpu/0").find("'cpu/0'"), std::string::npos) << Message("cpu/0");
  EXPECT_NE(Message("all/2").find("not all"), std::string::npos) << Message("all/2");
  EXPECT_NE(Message("gpu,quantum").find("unknown device 'quantum'"), std::string::npos) << Message("gpu,quantum");
}

}  // namespace
}  // namespace rg::test
