// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/device.h>
#include <rendergirl/error.h>

#include "device/cl_handle.h"

#include <fmt/format.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>

namespace rg {
namespace cl {

const char* ErrorName(cl_int code) {
  switch (code) {
#define RG_CL_CASE(c) \
  case c: return #c;
    RG_CL_CASE(CL_SUCCESS)
    RG_CL_CASE(CL_DEVICE_NOT_FOUND)
    RG_CL_CASE(CL_DEVICE_NOT_AVAILABLE)
    RG_CL_CASE(CL_COMPILER_NOT_AVAILABLE)
    RG_CL_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    RG_CL_CASE(CL_OUT_OF_RESOURCES)
    RG_CL_CASE(CL_OUT_OF_HOST_MEMORY)
    RG_CL_CASE(CL_PROFILING_INFO_NOT_AVAILABLE)
    RG_CL_CASE(CL_MEM_COPY_OVERLAP)
    RG_CL_CASE(CL_BUILD_PROGRAM_FAILURE)
    RG_CL_CASE(CL_MAP_FAILURE)
    RG_CL_CASE(CL_INVALID_VALUE)
    RG_CL_CASE(CL_INVALID_DEVICE_TYPE)
    RG_CL_CASE(CL_INVALID_PLATFORM)
    RG_CL_CASE(CL_INVALID_DEVICE)
    RG_CL_CASE(CL_INVALID_CONTEXT)
    RG_CL_CASE(CL_INVALID_QUEUE_PROPERTIES)
    RG_CL_CASE(CL_INVALID_COMMAND_QUEUE)
    RG_CL_CASE(CL_INVALID_HOST_PTR)
    RG_CL_CASE(CL_INVALID_MEM_OBJECT)
    RG_CL_CASE(CL_INVALID_BINARY)
    RG_CL_CASE(CL_INVALID_BUILD_OPTIONS)
    RG_CL_CASE(CL_INVALID_PROGRAM)
    RG_CL_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
    RG_CL_CASE(CL_INVALID_KERNEL_NAME)
    RG_CL_CASE(CL_INVALID_KERNEL)
    RG_CL_CASE(CL_INVALID_ARG_INDEX)
    RG_CL_CASE(CL_INVALID_ARG_VALUE)
    RG_CL_CASE(CL_INVALID_ARG_SIZE)
    RG_CL_CASE(CL_INVALID_KERNEL_ARGS)
    RG_CL_CASE(CL_INVALID_WORK_DIMENSION)
    RG_CL_CASE(CL_INVALID_WORK_GROUP_SIZE)
    RG_CL_CASE(CL_INVALID_WORK_ITEM_SIZE)
    RG_CL_CASE(CL_INVALID_GLOBAL_OFFSET)
    RG_CL_CASE(CL_INVALID_EVENT)
    RG_CL_CASE(CL_INVALID_OPERATION)
    RG_CL_CASE(CL_INVALID_BUFFER_SIZE)
    RG_CL_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
#undef RG_CL_CASE
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "CL_UNKNOWN_ERROR";
  }
}

namespace {

struct Injection {
  std::mutex mutex;
  std::string call;
  cl_int code = CL_SUCCESS;
  int remaining = 0;
  int tag = -1;   // InjectFailureOn: only this thread tag; -1 any thread
  int skip = 0;   // matching calls still to pass
  std::atomic<bool> armed{false};
};

thread_local int t_threadTag = -1;

Injection& Injected() {
  static Injection injection;
  return injection;
}

}  // namespace

void InjectFailure(const char* call, cl_int code, int count) {
  Injection& i = Injected();
  std::lock_guard lock(i.mutex);
  i.call = call ? call : "";
  i.code = code;
  i.remaining = count;
  i.tag = -1;
  i.skip = 0;
  i.armed.store(count > 0);
}

void InjectFailureOn(int tag, const char* call, cl_int code, int skip, int count) {
  Injection& i = Injected();
  std::lock_guard lock(i.mutex);
  i.call = call ? call : "";
  i.code = code;
  i.remaining = count;
  i.tag = tag;
  i.skip = std::max(skip, 0);
  i.armed.store(count > 0);
}

void SetThreadTag(int tag) { t_threadTag = tag; }

void Check(cl_int code, const char* call) {
  if (Injected().armed.load(std::memory_order_relaxed)) {
    Injection& i = Injected();
    std::lock_guard lock(i.mutex);
    if (i.remaining > 0 && i.call == call && (i.tag < 0 || i.tag == t_threadTag)) {
      if (i.skip > 0) {
        --i.skip;
      } else {
        code = i.code;
        i.armed.store(--i.remaining > 0);
      }
    }
  }
  if (code == CL_SUCCESS) return;
  throw Error(fmt::format("OpenCL call failed: {} ({}) in {}", ErrorName(code), code, call), code, call);
}

std::string DeviceString(cl_device_id device, cl_device_info what) {
  size_t size = 0;
  if (clGetDeviceInfo(device, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  if (clGetDeviceInfo(device, what, size, s.data(), nullptr) != CL_SUCCESS) return {};
  while (!s.empty() && (s.back() == '\0' || std::isspace(static_cast<unsigned char>(s.back())))) s.pop_back();
  return s;
}

std::string PlatformString(cl_platform_id platform, cl_platform_info what) {
  size_t size = 0;
  if (clGetPlatformInfo(platform, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  if (clGetPlatformInfo(platform, what, size, s.data(), nullptr) != CL_SUCCESS) return {};
  while (!s.empty() && (s.back() == '\0' || std::isspace(static_cast<unsigned char>(s.back())))) s.pop_back();
  return s;
}

AddressSpace QueryAddressSpace() {
  AddressSpace as;
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) as.limit = limit.rlim_cur;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    unsigned long long pages = 0;
    if (std::fscanf(f, "%llu", &pages) == 1) as.used = pages * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
    std::fclose(f);
  }
  return as;
}

uint64_t AvailableHostMemory() {
  std::FILE* f = std::fopen("/proc/meminfo", "r");
  if (!f) return 0;
  uint64_t available = 0, swap = 0;
  bool haveAvailable = false;
  char line[256];
  while (std::fgets(line, sizeof line, f)) {
    unsigned long long kb = 0;
    if (std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1) {
      available = kb << 10;
      haveAvailable = true;
    } else if (std::sscanf(line, "SwapFree: %llu kB", &kb) == 1) {
      swap = kb << 10;
    }
  }
  std::fclose(f);
  return haveAvailable ? available + swap : 0;
}

std::vector<DeviceRef> EnumerateDevices() {
  std::vector<DeviceRef> out;
  cl_uint platformCount = 0;
  // No ICD, or an ICD loader with no vendor: "no platform" is a state, not an error.
  if (clGetPlatformIDs(0, nullptr, &platformCount) != CL_SUCCESS || platformCount == 0) return out;
  std::vector<cl_platform_id> platforms(platformCount);
  if (clGetPlatformIDs(platformCount, platforms.data(), nullptr) != CL_SUCCESS) return out;
  for (cl_platform_id p : platforms) {
    cl_uint deviceCount = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &deviceCount) != CL_SUCCESS || deviceCount == 0) continue;
    std::vector<cl_device_id> devices(deviceCount);
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, deviceCount, devices.data(), nullptr) != CL_SUCCESS) continue;
    for (cl_device_id d : devices) out.push_back({p, d});
  }
  return out;
}

}  // namespace cl

std::vector<DeviceInfo> ListDevices() {
  std::vector<DeviceInfo> out;
  auto refs = cl::EnumerateDevices();
  for (size_t i = 0; i < refs.size(); ++i) {
    DeviceInfo info;
    info.index = static_cast<uint32_t>(i);
    info.platform = cl::PlatformString(refs[i].platform, CL_PLATFORM_NAME);
    info.name = cl::DeviceString(refs[i].device, CL_DEVICE_NAME);
    info.openclVersion = cl::DeviceString(refs[i].device, CL_DEVICE_VERSION);
    info.driverVersion = cl::DeviceString(refs[i].device, CL_DRIVER_VERSION);
    cl_device_type type = 0;
    clGetDeviceInfo(refs[i].device, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
    info.type = (type & CL_DEVICE_TYPE_GPU)           ? "gpu"
                : (type & CL_DEVICE_TYPE_CPU)         ? "cpu"
                : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                      : "other";
    cl_uint units = 0;
    clGetDeviceInfo(refs[i].device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof units, &units, nullptr);
    info.computeUnits = units;
    cl_ulong mem = 0, alloc = 0;
    clGetDeviceInfo(refs[i].device, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof mem, &mem, nullptr);
    clGetDeviceInfo(refs[i].device, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof alloc, &alloc, nullptr);
    info.globalMemoryBytes = mem;
    info.maxAllocBytes = alloc;
    out.push_back(std::move(info));
  }
  return out;
}

namespace {

// No platform at all. Under an address-space limit that is often not a
// missing driver: the ICD loader could not map the driver and its LLVM.
std::string NoDeviceMessage() {
  std::string s = "no OpenCL platform or device found (install an OpenCL driver, e.g. Debian's pocl-opencl-icd)";
  const cl::AddressSpace as = cl::QueryAddressSpace();
  if (as.limit != 0)
    s += fmt::format("; or the driver could not be loaded within the address-space limit of {} MiB ({} MiB in use; "
                     "ulimit -v): the process is out of memory",
                     as.limit >> 20, as.used >> 20);
  return s;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string DescribeDevices(const std::vector<DeviceInfo>& devices) {
  if (devices.empty()) return "no OpenCL device is available";
  std::string s = "available devices:";
  for (const auto& d : devices) s += fmt::format(" [{}] {} ({}, {})", d.index, d.name, d.platform, d.type);
  return s;
}

}  // namespace

uint32_t SelectDevice(const std::vector<DeviceInfo>& devices, const std::string& spec) {
  if (devices.empty())
    throw Error(NoDeviceMessage());
  const std::string want = Lower(spec);
  auto firstOfType = [&](const char* type) -> int {
    for (const auto& d : devices)
      if (d.type == type) return static_cast<int>(d.index);
    return -1;
  };
  if (want.empty()) {
    int i = firstOfType("gpu");
    if (i < 0) i = firstOfType("cpu");
    return i < 0 ? 0u : static_cast<uint32_t>(i);
  }
  if (want == "gpu" || want == "cpu") {
    int i = firstOfType(want.c_str());
    if (i < 0) throw Error(fmt::format("no {} device found; {}", want, DescribeDevices(devices)));
    return static_cast<uint32_t>(i);
  }
  if (std::all_of(want.begin(), want.end(), [](unsigned char c) { return std::isdigit(c); })) {
    unsigned long index = want.size() > 9 ? devices.size() : std::stoul(want);
    if (index >= devices.size())
      throw Error(fmt::format("device index {} out of range; {}", spec, DescribeDevices(devices)));
    return static_cast<uint32_t>(index);
  }
  for (const auto& d : devices)
    if (Lower(d.name).find(want) != std::string::npos || Lower(d.platform).find(want) != std::string::npos)
      return d.index;
  throw Error(fmt::format("unknown device '{}'; {}", spec, DescribeDevices(devices)));
}

namespace {

std::string Trim(const std::string& s) {
  size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// "NAME/N" with N a small count: the sub-device form. Device names with a
// slash followed by a large number ("RX 6800/6800") stay names.
bool SplitParts(const std::string& entry, std::string* base, uint32_t* parts) {
  size_t slash = entry.rfind('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 >= entry.size() || entry.size() - slash > 4) return false;
  const std::string count = entry.substr(slash + 1);
  if (!std::all_of(count.begin(), count.end(), [](unsigned char c) { return std::isdigit(c); })) return false;
  *base = Trim(entry.substr(0, slash));
  *parts = static_cast<uint32_t>(std::stoul(count));
  return true;
}

}  // namespace

bool IsMultiDeviceSpec(const std::string& spec) {
  std::string base;
  uint32_t parts = 0;
  return Lower(Trim(spec)) == "all" || spec.find(',') != std::string::npos || SplitParts(Trim(spec), &base, &parts);
}

std::vector<DeviceChoice> SelectDevices(const std::vector<DeviceInfo>& devices, const std::string& spec) {
  if (!IsMultiDeviceSpec(spec)) return {DeviceChoice{SelectDevice(devices, spec), 1, 0}};
  if (devices.empty())
    throw Error(NoDeviceMessage());
  std::vector<DeviceChoice> out;
  for (size_t start = 0; start <= spec.size();) {
    size_t comma = spec.find(',', start);
    if (comma == std::string::npos) comma = spec.size();
    const std::string entry = Trim(spec.substr(start, comma - start));
    start = comma + 1;
    if (entry.empty()) throw Error(fmt::format("empty entry in device list '{}'", spec));
    if (Lower(entry) == "all") {
      for (const auto& d : devices) out.push_back({d.index, 1, 0});
      continue;
    }
    std::string base = entry;
    uint32_t parts = 1;
    if (SplitParts(entry, &base, &parts)) {
      if (parts == 0 || base.empty())
        throw Error(fmt::format("device list entry '{}': expected DEVICE/N with N at least 1", entry));
      if (Lower(base) == "all")
        throw Error(fmt::format("device list entry '{}': split one device (e.g. cpu/{}), not all", entry, parts));
    }
    const uint32_t index = SelectDevice(devices, base);
    for (uint32_t p = 0; p < parts; ++p) out.push_back({index, parts, p});
  }
  return out;
}

}  // namespace rg
