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

/// One device a multi-device spec names: a device of ListDevices(), whole
/// (parts 1) or one of `parts` equal sub-devices (clCreateSubDevices).
struct DeviceChoice {
  uint32_t index = 0;  ///< position in ListDevices()
  uint32_t parts = 1;  ///< sub-devices the device is split into
  uint32_t part = 0;   ///< which of them (0 .. parts - 1)
};

/// True when `spec` names more than one device or a sub-device: "all", a
/// comma-separated list, or an entry ending in "/N".
bool IsMultiDeviceSpec(const std::string& spec);

/// Resolves a spec that may name several devices: "all" (every device), or a
/// comma-separated list of SelectDevice specs ("0,2", "gpu,cpu"), each
/// optionally followed by "/N" to split that device into N equal sub-devices
/// ("cpu/2"). The same device may be named twice (two contexts on it). A
/// single SelectDevice spec gives one entry. Throws rg::Error naming the
/// offending entry.
std::vector<DeviceChoice> SelectDevices(const std::vector<DeviceInfo>& devices, const std::string& spec);

}  // namespace rg
