// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rg {

/// One OpenCL device as the user sees it.
struct DeviceInfo {
  uint32_t index = 0;         ///< position in ListDevices(), stable for a given host
  std::string platform;       ///< platform name
  std::string name;           ///< device name
  std::string type;           ///< "gpu", "cpu", "accelerator" or "other"
  uint32_t computeUnits = 0;
  uint64_t globalMemoryBytes = 0;
  uint64_t maxAllocBytes = 0;
  std::string openclVersion;  ///< CL_DEVICE_VERSION
  std::string driverVersion;  ///< CL_DRIVER_VERSION
};

/// Every device of every platform, platforms in ICD order. Returns an empty
/// list when there is no OpenCL platform at all (never throws for that).
std::vector<DeviceInfo> ListDevices();

/// Picks a device: "" (first GPU, else first CPU, else first device), an
/// index, "gpu", "cpu", or a case-insensitive substring of the name or
/// platform. Throws rg::Error listing the devices when none matches.
uint32_t SelectDevice(const std::vector<DeviceInfo>& devices, const std::string& spec);

}  // namespace rg
