// SPDX-License-Identifier: LGPL-3.0-or-later
// Move-only owners of OpenCL objects, and error translation into rg::Error.
#pragma once

#include <rendergirl/error.h>

#include <CL/cl.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rg::cl {

/// Symbolic name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
const char* ErrorName(cl_int code);

/// Throws rg::Error "OpenCL call failed: NAME (code) in CALL" when code != CL_SUCCESS.
void Check(cl_int code, const char* call);

/// Fault injection for recovery tests: the next `count` Check() calls naming
/// `call` fail with `code` as if the device had returned it (a lost device
/// cannot be produced on demand). count 0 disarms.
void InjectFailure(const char* call, cl_int code, int count = 1);

/// Like InjectFailure, but only Check() calls made on a thread tagged `tag`
/// (SetThreadTag) count, and the first `skip` of them pass: one device of a
/// multi-device render fails, mid-frame. count 0 disarms.
void InjectFailureOn(int tag, const char* call, cl_int code, int skip = 0, int count = 1);

/// Tags this thread's Check() calls for InjectFailureOn (the renderer tags each
/// device's thread with the device's position in Renderer::Devices()); -1 none.
void SetThreadTag(int tag);

/// Owns one OpenCL object; releases it exactly once.
template <typename T, cl_int (*Release)(T)>
class Handle {
 public:
  Handle() = default;
  /// Takes ownership of an object created with refcount 1.
  explicit Handle(T object) : m_object(object) {
    if (m_object) Counter().fetch_add(1, std::memory_order_relaxed);
  }
  ~Handle() { Reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : m_object(std::exchange(other.m_object, nullptr)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      Reset();
      m_object = std::exchange(other.m_object, nullptr);
    }
    return *this;
  }
  /// Releases the object now.
  void Reset() {
    if (m_object) {
      Release(m_object);
      Counter().fetch_sub(1, std::memory_order_relaxed);
    }
    m_object = nullptr;
  }
  /// Gives up ownership without releasing: for an object whose release could
  /// block (PoCL can deadlock releasing a program whose build failed for lack
  /// of memory), leaking it is the lesser harm. Returns the object.
  T Abandon() {
    if (m_object) Counter().fetch_sub(1, std::memory_order_relaxed);
    return std::exchange(m_object, nullptr);
  }
  /// The raw handle (still owned).
  T Get() const { return m_object; }
  /// True when an object is held.
  explicit operator bool() const { return m_object != nullptr; }
  /// Objects of this type held by handles now, process-wide (leak checks).
  static int64_t Live() { return Counter().load(std::memory_order_relaxed); }

 private:
  static std::atomic<int64_t>& Counter() {
    static std::atomic<int64_t> count{0};
    return count;
  }
  T m_object = nullptr;
};

using Context = Handle<cl_context, clReleaseContext>;
using Queue = Handle<cl_command_queue, clReleaseCommandQueue>;
using Program = Handle<cl_program, clReleaseProgram>;
using Kernel = Handle<cl_kernel, clReleaseKernel>;
using Memory = Handle<cl_mem, clReleaseMemObject>;
using Event = Handle<cl_event, clReleaseEvent>;
/// A sub-device made by clCreateSubDevices (root devices need no release).
using SubDevice = Handle<cl_device_id, clReleaseDevice>;

/// A platform/device pair found by enumeration.
struct DeviceRef {
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
};

/// Every device of every platform in ListDevices() order (empty without a platform).
std::vector<DeviceRef> EnumerateDevices();

/// The process's address space: the soft RLIMIT_AS (`ulimit -v`; 0 when
/// unlimited) and the bytes mapped now (/proc/self/statm; 0 when unknown).
/// Drivers that run on the host (PoCL) allocate within the same limit.
struct AddressSpace {
  uint64_t limit = 0;
  uint64_t used = 0;
  /// Bytes that may still be mapped (UINT64_MAX without a limit).
  uint64_t Left() const { return limit == 0 ? UINT64_MAX : (used >= limit ? 0 : limit - used); }
};
AddressSpace QueryAddressSpace();

/// MemAvailable of /proc/meminfo plus free swap, in bytes; 0 when unknown.
uint64_t AvailableHostMemory();

/// String-valued device query.
std::string DeviceString(cl_device_id device, cl_device_info what);
/// String-valued platform query.
std::string PlatformString(cl_platform_id platform, cl_platform_info what);

}  // namespace rg::cl
