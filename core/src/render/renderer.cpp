// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/renderer.h>

#include "device/cl_handle.h"
#include "device/program.h"
#include "render/band_queue.h"
#include "render/program_options.h"
#include "shared/rg_probe.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

namespace rg {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Pixel launches come in tiles of RG_TILE x RG_TILE (kernels/shared/rg_types.h).
constexpr size_t kTile = RG_TILE;

size_t RoundUp(size_t v, size_t m) { return (v + m - 1) / m * m; }

template <typename T>
uint64_t HashVector(const std::vector<T>& v, uint64_t h) {
  // FNV-1a over 64-bit words: a cheap content key for the upload cache.
  const unsigned char* p = reinterpret_cast<const unsigned char*>(v.data());
  size_t n = v.size() * sizeof(T);
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * 1099511628211ull;
  }
  for (; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return (h ^ n) * 1099511628211ull;
}

// Content keys of the snapshot's upload groups. The large arrays are named
// by the builder's ids (hashing tens of megabytes on every render would cost
// more than some GPU renders take), or hashed for a snapshot made by hand;
// the small tables (meshes, instances, materials, lights) are hashed on
// every render, so an edit made to them in place still reaches the device.
struct GroupKeys {
  uint64_t geometry = 0, top = 0, materials = 0, lights = 0;
};

GroupKeys SnapshotKeys(const SceneSnapshot& s) {
  constexpr uint64_t kPrime = 1099511628211ull;
  const uint64_t mode = 1469598103934665603ull ^ static_cast<uint64_t>(s.KernelMode());
  GroupKeys k;
  uint64_t g = mode;
  if (s.geometryId != 0) {
    g = (g ^ s.geometryId) * kPrime;
  } else {
    g = HashVector(s.bottomNodes, g);
    g = HashVector(s.bottomPairs, g);
    g = HashVector(s.bottomQuads, g);
    g = HashVector(s.triangles, g);
    g = HashVector(s.faces, g);
    g = HashVector(s.normals, g);
  }
  k.geometry = HashVector(s.meshes, g) | 1;
  uint64_t t = (mode ^ 0x70) * kPrime;
  if (s.topId != 0) {
    t = (t ^ s.topId) * kPrime;
  } else {
    t = HashVector(s.topNodes, t);
    t = HashVector(s.topPairs, t);
  }
  t = HashVector(std::vector<float>{s.topCond, s.topExtent}, t);
  k.top = HashVector(s.instances, t) | 1;
  k.materials = HashVector(s.materials, 16) | 1;
  k.lights = HashVector(s.lights, 17) | 1;
  return k;
}

// Rays of a finished render: primary from the samples each row received (its
// width each), shadow and secondary from the device counters, which must agree.
void TallyRays(RenderStats& stats, const std::vector<uint32_t>& rowSamples, uint32_t width, const uint64_t* counted,
               bool countRays) {
  stats.primaryRays = 0;
  for (uint32_t n : rowSamples) stats.primaryRays += static_cast<uint64_t>(n) * width;
  if (countRays && counted[RG_COUNT_PRIMARY] != stats.primaryRays)
    throw Error(fmt::format("ray counters disagree with the launches ({} counted, {} launched)",
                            counted[RG_COUNT_PRIMARY], stats.primaryRays));
  stats.shadowRays = counted[RG_COUNT_SHADOW];
  stats.secondaryRays = counted[RG_COUNT_SECONDARY];
}

std::string MiB(uint64_t bytes) { return fmt::format("{:.1f} MiB", static_cast<double>(bytes) / (1024.0 * 1024.0)); }

// An OpenCL failure in the middle of work (a lost device, a kernel that
// faulted, an allocation the driver refused) may leave the context and queue
// unusable; everything is released so that the next Open() starts clean,
// and the error goes on to the caller. Errors of ours (bad settings, a
// refused size) leave the device open.
template <typename F>
auto ReleaseOnDeviceError(Renderer& renderer, F&& work) -> decltype(work()) {
  try {
    return work();
  } catch (const Error& e) {
    if (e.ClCode() != 0) {
      LogWarning("OpenCL failed during work ({}); the device is released and must be reopened", e.what());
      renderer.Shutdown();
    }
    throw;
  }
}

// One open device: its context, queue, kernels and uploaded scene. A render
// on several devices has one per device, each used by one thread at a time.
struct DeviceSlot {
  DeviceInfo info;
  cl::DeviceRef ref;
  cl::SubDevice subDevice;  // set when ref.device is a sub-device; outlives the context
  cl::Context context;
  cl::Queue queue;
  // The scene kernels of one program. Kernel modes whose build options differ
  // (a program per mode on GPUs, NVIDIA's register cap per mode:
  // program_options.h) get a program each, built the first time a scene of
  // that mode is traced.
  struct Kernels {
    std::string options;
    cl::Program program;
    cl::Kernel render, aov, traceCamera, traceRays;
  };
  std::vector<std::unique_ptr<Kernels>> programs;  // programs[0]: the one Open builds
  cl::Kernel probe;                                // from programs[0]

  bool fromCache = false;
  uint64_t memoryLimit = 0;  // SetMemoryLimit; 0 = as reported

  struct SceneBuffers {
    cl::Memory top, bottom, tris, meshes, instances, faces, normals, materials, lights;
    uint32_t hasNormals = 0;
    uint32_t mode = RG_BVH_SAH;  // the kernel mode of the uploaded geometry, which picks the program
    GroupKeys keys;  // of what the buffers hold (0: nothing uploaded)
    bool valid = false;
  } scene;

  static cl::Kernel MakeKernel(const cl::Program& program, const char* name) {
    cl_int err = CL_SUCCESS;
    cl::Kernel k(clCreateKernel(program.Get(), name, &err));
    cl::Check(err, "clCreateKernel");
    return k;
  }

  // Builds (or takes from the program cache) the program for `options`.
  Kernels& BuildKernels(const std::string& options) {
    auto built = cl::BuildProgram(context.Get(), ref.device, ref.platform, cl::LoadKernelSource("rg_render.cl"), options);
    auto k = std::make_unique<Kernels>();
    k->options = options;
    k->program = std::move(built.program);
    k->render = MakeKernel(k->program, "rg_render_pass");
    k->aov = MakeKernel(k->program, "rg_aov");
    k->traceCamera = MakeKernel(k->program, "rg_trace_camera");
    k->traceRays = MakeKernel(k->program, "rg_trace_rays");
    if (programs.empty()) fromCache = built.fromCache;
    LogInfo("device [{}] {} ({}), kernels {} in {:.0f} ms ({})", info.index, info.name, info.platform,
            built.fromCache ? "from cache" : "compiled", built.buildMs, options);
    programs.push_back(std::move(k));
    return *programs.back();
  }

  // The kernels for the uploaded scene's mode, with the path integrator when asked.
  Kernels& K(bool path = false) {
    std::string options = KernelBuildOptions(info, scene.mode);
    if (path) options = WithPathIntegrator(options);
    for (auto& k : programs)
      if (k->options == options) return *k;
    return BuildKernels(options);
  }

  static uint64_t Capped(uint64_t reported, uint64_t limit) {
    if (limit == 0) return reported;
    return reported == 0 ? limit : std::min(reported, limit);
  }
  uint64_t GlobalBytes() const { return Capped(info.globalMemoryBytes, memoryLimit); }
  uint64_t MaxAllocBytes() const { return Capped(info.maxAllocBytes, memoryLimit); }

  // Refuses a buffer larger than the device's largest allocation, naming both.
  void CheckAllocation(size_t bytes) const {
    if (bytes > MaxAllocBytes() && MaxAllocBytes() > 0)
      throw Error(fmt::format("a buffer of {} exceeds the largest allocation {} allows ({})", MiB(bytes), info.name,
                              MiB(MaxAllocBytes())));
  }

  cl::Memory CreateBuffer(cl_mem_flags flags, size_t bytes, const void* host = nullptr) {
    CheckAllocation(bytes);
    // Zero-length inputs still get a (16-byte, never read) buffer: OpenCL has no empty ones.
    const bool copy = host != nullptr && bytes > 0;
    cl_int err = CL_SUCCESS;
    cl::Memory m(clCreateBuffer(context.Get(), flags | (copy ? CL_MEM_COPY_HOST_PTR : 0), std::max<size_t>(bytes, 16),
                                copy ? const_cast<void*>(host) : nullptr, &err));
    cl::Check(err, "clCreateBuffer");
    return m;
  }

  template <typename T>
  cl::Memory Upload(const std::vector<T>& v) {
    return CreateBuffer(CL_MEM_READ_ONLY, v.size() * sizeof(T), v.data());
  }

  // Refuses, before anything is allocated, work whose buffers cannot fit:
  // the sum against the device's memory, the largest single buffer against
  // its largest allocation.
  void CheckFits(uint64_t sceneBytes, uint64_t frameBytes, uint64_t largestBuffer) const {
    uint64_t total = sceneBytes + frameBytes;
    // Leave headroom for the driver and the program itself.
    const uint64_t global = GlobalBytes();
    uint64_t usable = global / 10 * 9;
    if (global > 0 && total > usable)
      throw Error(fmt::format("scene ({}) and image buffers ({}) need {} but {} has {} of memory", MiB(sceneBytes),
                              MiB(frameBytes), MiB(total), info.name, MiB(global)));
    if (MaxAllocBytes() > 0 && largestBuffer > MaxAllocBytes())
      throw Error(fmt::format("a buffer of {} exceeds the largest allocation {} allows ({})", MiB(largestBuffer),
                              info.name, MiB(MaxAllocBytes())));
  }

  static uint64_t LargestArray(const SceneSnapshot& s) {
    uint64_t m = 0;
    auto take = [&m](const auto& v) { m = std::max<uint64_t>(m, v.size() * sizeof(v[0])); };
    take(s.topNodes);
    take(s.bottomNodes);
    take(s.topPairs);
    take(s.bottomPairs);
    take(s.bottomQuads);
    take(s.triangles);
    take(s.meshes);
    take(s.instances);
    take(s.faces);
    take(s.normals);
    take(s.materials);
    take(s.lights);
    return m;
  }

  // Uploads the groups of the snapshot whose contents the device does not
  // hold yet (geometry, top level, materials, lights), adding their bytes to
  // `sent`. Returns the upload's milliseconds (0 when nothing was sent).
  double UploadScene(const SceneSnapshot& s, uint64_t frameBytes, uint64_t largestFrameBuffer, UploadBytes& sent) {
    auto start = Clock::now();
    const GroupKeys keys = SnapshotKeys(s);
    const uint64_t bytes = s.SceneBytes() + s.BvhBytes();
    CheckFits(bytes, frameBytes, std::max(LargestArray(s), largestFrameBuffer));
    if (!scene.valid) scene = SceneBuffers{};
    // An upload that fails part way leaves the device's copy invalid, and the
    // next render sends every group again.
    scene.valid = false;
    UploadBytes now;
    auto bytesOf = [](const auto& v) { return static_cast<uint64_t>(v.size() * sizeof(v[0])); };
    if (scene.keys.geometry != keys.geometry) {
      // Every layout travels in the same kernel arguments as the escape arrays.
      const uint32_t layout = s.KernelMode();
      scene.bottom = layout == RG_BVH_WIDE
                         ? Upload(s.bottomQuads)
                         : (layout == RG_BVH_ORDERED ? Upload(s.bottomPairs) : Upload(s.bottomNodes));
      scene.tris = Upload(s.triangles);
      scene.meshes = Upload(s.meshes);
      scene.faces = Upload(s.faces);
      scene.normals = Upload(s.normals);
      now.geometry = bytesOf(s.bottomQuads) + bytesOf(s.bottomPairs) + bytesOf(s.bottomNodes) +
                     bytesOf(s.triangles) + bytesOf(s.meshes) + bytesOf(s.faces) + bytesOf(s.normals);
      scene.hasNormals = s.normals.empty() ? 0u : 1u;
      scene.mode = s.KernelMode();
      scene.keys.geometry = keys.geometry;
    }
    if (scene.keys.top != keys.top) {
      scene.top = s.topPairs.empty() ? Upload(s.topNodes) : Upload(s.topPairs);
      scene.instances = Upload(s.instances);
      now.top = bytesOf(s.topPairs) + bytesOf(s.topNodes) + bytesOf(s.instances);
      scene.keys.top = keys.top;
    }
    if (scene.keys.materials != keys.materials) {
      scene.materials = Upload(s.materials);
      now.materials = bytesOf(s.materials);
      scene.keys.materials = keys.materials;
    }
    if (scene.keys.lights != keys.lights) {
      scene.lights = Upload(s.lights);
      now.lights = bytesOf(s.lights);
      scene.keys.lights = keys.lights;
    }
    scene.valid = true;
    sent += now;
    if (now.Total() == 0) return 0.0;
    const double ms = MsSince(start);
    LogInfo("uploaded {} to {} in {:.1f} ms (geometry {}, top level {}, materials {}, lights {})", MiB(now.Total()),
            info.name, ms, MiB(now.geometry), MiB(now.top), MiB(now.materials), MiB(now.lights));
    return ms;
  }

  template <typename T>
  void SetArg(cl_kernel k, cl_uint index, const T& value) {
    cl::Check(clSetKernelArg(k, index, sizeof(T), &value), "clSetKernelArg");
  }

  // Arguments shared by every scene kernel: params, then the scene buffers.
  cl_uint SetSceneArgs(cl_kernel k, const RgRenderParams& p, bool withShading) {
    cl_uint i = 0;
    SetArg(k, i++, p);
    for (const cl::Memory* m : {&scene.top, &scene.bottom, &scene.tris, &scene.meshes, &scene.instances}) {
      cl_mem mem = m->Get();
      SetArg(k, i++, mem);
    }
    if (withShading) {
      for (const cl::Memory* m : {&scene.faces, &scene.normals, &scene.materials, &scene.lights}) {
        cl_mem mem = m->Get();
        SetArg(k, i++, mem);
      }
      SetArg(k, i++, scene.hasNormals);
    }
    return i;
  }

  // Enqueues a one-dimensional launch, waits, returns the profiled kernel ms.
  double Launch(cl_kernel k, size_t global, size_t local) {
    cl_event raw = nullptr;
    cl::Check(clEnqueueNDRangeKernel(queue.Get(), k, 1, nullptr, &global, &local, 0, nullptr, &raw),
              "clEnqueueNDRangeKernel");
    cl::Event ev(raw);
    cl::Check(clWaitForEvents(1, &raw), "clWaitForEvents");
    return EventMs(raw);
  }

  // width x rows pixels in 8 x 8 tiles (see rg_tile_pixel in kernels/rg_render.cl).
  double LaunchPixels(cl_kernel k, uint32_t width, uint32_t rows) {
    const size_t tiles = RoundUp(width, kTile) / kTile * (RoundUp(rows, kTile) / kTile);
    return Launch(k, tiles * kTile * kTile, kTile * kTile);
  }

  double Launch1D(cl_kernel k, size_t count) { return Launch(k, RoundUp(std::max<size_t>(count, 1), 64), 64); }

  static double EventMs(cl_event ev) {
    cl_ulong t0 = 0, t1 = 0;
    if (clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof t0, &t0, nullptr) != CL_SUCCESS ||
        clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof t1, &t1, nullptr) != CL_SUCCESS)
      return 0.0;
    return static_cast<double>(t1 - t0) * 1e-6;
  }

  // A buffer over the caller's memory (CL_MEM_USE_HOST_PTR): on a CPU device
  // the kernels read and write it in place, with no copy each way.
  cl::Memory WrapHost(cl_mem_flags flags, size_t bytes, const void* host) {
    CheckAllocation(bytes);
    cl_int err = CL_SUCCESS;
    cl::Memory m(clCreateBuffer(context.Get(), flags | CL_MEM_USE_HOST_PTR, bytes, const_cast<void*>(host), &err));
    cl::Check(err, "clCreateBuffer");
    return m;
  }

  // Makes the device's writes to a WrapHost buffer visible in the caller's
  // memory: a blocking map (whose pointer the standard derives from the
  // wrapped one), then the unmap.
  void SyncHost(cl_mem m, size_t bytes, void* host) {
    cl_int err = CL_SUCCESS;
    void* mapped = clEnqueueMapBuffer(queue.Get(), m, CL_TRUE, CL_MAP_READ, 0, bytes, 0, nullptr, nullptr, &err);
    cl::Check(err, "clEnqueueMapBuffer");
    if (mapped != host) std::memcpy(host, mapped, bytes);  // not expected; kept correct if it happens
    cl::Check(clEnqueueUnmapMemObject(queue.Get(), m, mapped, 0, nullptr, nullptr), "clEnqueueUnmapMemObject");
    cl::Check(clFinish(queue.Get()), "clFinish");
  }

  void Read(cl_mem m, size_t bytes, void* out, size_t offset = 0) {
    cl::Check(clEnqueueReadBuffer(queue.Get(), m, CL_TRUE, offset, bytes, out, 0, nullptr, nullptr),
              "clEnqueueReadBuffer");
  }

  void Fill(cl_mem m, size_t bytes) {
    float zero = 0.0f;
    cl::Check(clEnqueueFillBuffer(queue.Get(), m, &zero, sizeof zero, 0, bytes, 0, nullptr, nullptr),
              "clEnqueueFillBuffer");
  }

  // Context, queue and kernels on `ref` (a root device or a sub-device).
  void Open() {
    cl_int err = CL_SUCCESS;
    cl_context_properties props[] = {CL_CONTEXT_PLATFORM, reinterpret_cast<cl_context_properties>(ref.platform), 0};
    context = cl::Context(clCreateContext(props, 1, &ref.device, nullptr, nullptr, &err));
    cl::Check(err, "clCreateContext");
    queue = cl::Queue(clCreateCommandQueue(context.Get(), ref.device, CL_QUEUE_PROFILING_ENABLE, &err));
    cl::Check(err, "clCreateCommandQueue");
    // The program of the sah, ordered and paper modes; a mode built with other
    // options (the wide mode on NVIDIA) compiles its own on first use (K()).
    Kernels& first = BuildKernels(KernelBuildOptions(info, RG_BVH_SAH));
    probe = MakeKernel(first.program, "rg_probe");
  }
};

// Device `choice.part` of `choice.parts` equal sub-devices of `ref`.
void MakeSubDevice(DeviceSlot& slot, const DeviceChoice& choice) {
  cl_uint units = 0;
  cl::Check(clGetDeviceInfo(slot.ref.device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof units, &units, nullptr),
            "clGetDeviceInfo");
  if (choice.parts > units)
    throw Error(fmt::format("{} has {} compute units and cannot be split into {} sub-devices", slot.info.name, units,
                            choice.parts));
  const cl_device_partition_property props[] = {CL_DEVICE_PARTITION_EQUALLY,
                                                static_cast<cl_device_partition_property>(units / choice.parts), 0};
  cl_uint made = 0;
  cl_int err = clCreateSubDevices(slot.ref.device, props, 0, nullptr, &made);
  if (err != CL_SUCCESS || made < choice.parts)
    throw Error(fmt::format("{} cannot be split into {} equal sub-devices ({})", slot.info.name, choice.parts,
                            err != CL_SUCCESS ? cl::ErrorName(err) : "too few made"),
                err, "clCreateSubDevices");
  std::vector<cl_device_id> ids(made);
  cl::Check(clCreateSubDevices(slot.ref.device, props, made, ids.data(), nullptr), "clCreateSubDevices");
  for (cl_uint i = 0; i < made; ++i)
    if (i != choice.part) clReleaseDevice(ids[i]);
  slot.subDevice = cl::SubDevice(ids[choice.part]);
  slot.ref.device = ids[choice.part];
  slot.info.name += fmt::format(" ({}/{})", choice.part + 1, choice.parts);
  slot.info.computeUnits = units / choice.parts;
}

// A cancel is consumed by the render it stopped: the flag is cleared when
// the render ends, not when it begins, so a Cancel() that lands just before
// a render starts still stops it.
struct CancelScope {
  std::atomic<bool>& flag;
  ~CancelScope() { flag.store(false); }
};

// What one device's thread did during a render on several devices.
struct SlotResult {
  DeviceRenderStats stats;
  UploadBytes uploaded;
  uint64_t counted[3] = {0, 0, 0};
  double readbackMs = 0.0;
  uint32_t launches = 0;
  std::exception_ptr error;
  bool clError = false;
};

}  // namespace

struct Renderer::Impl {
  std::vector<std::unique_ptr<DeviceSlot>> slots;
  std::atomic<bool> cancel{false};
  uint64_t memoryLimit = 0;  // SetMemoryLimit; 0 = as reported
  DeviceSplit split;
  RenderStats stats;

  DeviceSlot& First() {
    if (slots.empty()) throw Error("no OpenCL device is open");
    return *slots.front();
  }
};

Renderer::Renderer() : m_impl(std::make_unique<Impl>()) {}

// Handles still held are released here, which is safe for an ordinary object;
// the facades leak theirs instead at static destruction (see facades.cpp).
Renderer::~Renderer() = default;

bool Renderer::IsOpen() const { return !m_impl->slots.empty(); }

const DeviceInfo& Renderer::Device() const {
  if (!IsOpen()) throw Error("no OpenCL device is open");
  return m_impl->slots.front()->info;
}

std::vector<DeviceInfo> Renderer::Devices() const {
  std::vector<DeviceInfo> out;
  for (const auto& s : m_impl->slots) out.push_back(s->info);
  return out;
}

void Renderer::SetDeviceSplit(DeviceSplit split) { m_impl->split = std::move(split); }

void Renderer::Shutdown() {
  // Each slot releases its scene, kernels, program, queue, context, then its sub-device.
  m_impl->slots.clear();
}

void Renderer::Open(const std::string& spec) {
  auto devices = ListDevices();
  const std::vector<DeviceChoice> choices = SelectDevices(devices, spec);
  Shutdown();
  auto refs = cl::EnumerateDevices();
  auto openOne = [&](const DeviceChoice& choice) {
    auto slot = std::make_unique<DeviceSlot>();
    slot->info = devices.at(choice.index);
    slot->ref = refs.at(choice.index);
    slot->memoryLimit = m_impl->memoryLimit;
    if (choice.parts > 1) MakeSubDevice(*slot, choice);
    slot->Open();
    m_impl->slots.push_back(std::move(slot));
  };
  if (choices.size() == 1 && choices[0].parts == 1) {
    try {
      openOne(choices[0]);
    } catch (...) {
      Shutdown();  // never leave a half-open device behind
      throw;
    }
    return;
  }
  // Several devices: one that cannot be opened (a broken driver, a failed
  // build) is left out, so "all" still renders on the others.
  std::exception_ptr first;
  for (const DeviceChoice& choice : choices) {
    try {
      openOne(choice);
    } catch (const Error& e) {
      if (!first) first = std::current_exception();
      LogWarning("device [{}] {} left out: {}", choice.index, devices.at(choice.index).name, e.what());
    }
  }
  if (m_impl->slots.empty()) std::rethrow_exception(first);
  std::string names;
  for (const auto& s : m_impl->slots) names += (names.empty() ? "" : ", ") + s->info.name;
  LogInfo("{} devices open: {}", m_impl->slots.size(), names);
}

bool Renderer::KernelsFromCache() const {
  const auto& slots = m_impl->slots;
  return !slots.empty() && std::all_of(slots.begin(), slots.end(), [](const auto& s) { return s->fromCache; });
}

void Renderer::SetMemoryLimit(uint64_t bytes) {
  m_impl->memoryLimit = bytes;
  for (auto& s : m_impl->slots) s->memoryLimit = bytes;
}

void Renderer::Cancel() { m_impl->cancel.store(true); }

void Renderer::ResetCancel() { m_impl->cancel.store(false); }

bool Renderer::CancelRequested() const { return m_impl->cancel.load(); }

const RenderStats& Renderer::LastStats() const { return m_impl->stats; }

Frame Renderer::Render(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings,
                       const ProgressFn& progress) {
  Frame frame;
  Render(snapshot, camera, settings, frame, progress);
  return frame;
}

void Renderer::Render(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings,
                      Frame& frame, const ProgressFn& progress) {
  try {
    RenderBands(snapshot, camera, settings, frame, progress);
  } catch (...) {
    frame = Frame{};
    throw;
  }
}

// The one render loop, over one device or several: one thread per device
// takes bands of rows from a shared queue and renders every sample of a band
// before the next, so each pixel's samples add up in the same order whatever
// the split and the image does not depend on it. Each device accumulates into
// its own full-frame buffer (the kernels index the frame) and reads back only
// the rows of its bands. One device is the case N = 1.
void Renderer::RenderBands(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings,
                           Frame& frame, const ProgressFn& progress) {
  ValidateSettings(settings);
  RgCamera cam = MakeDeviceCamera(camera, settings.width, settings.height);
  Impl& impl = *m_impl;
  if (impl.slots.empty()) throw Error("no OpenCL device is open");
  const CancelScope cancelScope{impl.cancel};
  auto start = Clock::now();
  impl.stats = RenderStats{};

  const uint32_t w = settings.width, h = settings.height, spp = settings.spp;
  const size_t pixels = static_cast<size_t>(w) * h;
  const bool wantAov = settings.aovs != kAovNone;
  const uint64_t frameBytes = pixels * 16 + (wantAov ? pixels * (4 + 16 + 4 + 4) : 0);
  const uint64_t sceneBytes = snapshot.SceneBytes() + snapshot.BvhBytes();
  const uint64_t largest = std::max<uint64_t>(DeviceSlot::LargestArray(snapshot), pixels * 16);

  // A device too small for the work sits this frame out; with none left the
  // first refusal is the error, before anything is allocated.
  std::vector<size_t> active;
  std::vector<std::pair<size_t, std::exception_ptr>> refused;
  for (size_t i = 0; i < impl.slots.size(); ++i) {
    try {
      impl.slots[i]->CheckFits(sceneBytes, frameBytes, largest);
      active.push_back(i);
    } catch (const Error&) {
      refused.emplace_back(i, std::current_exception());
    }
  }
  if (active.empty()) std::rethrow_exception(refused.front().second);
  for (const auto& [i, error] : refused) {
    try {
      std::rethrow_exception(error);
    } catch (const Error& e) {
      LogWarning("device [{}] {} sits this frame out: {}", i, impl.slots[i]->info.name, e.what());
    }
  }
  DeviceSplit split = impl.split;
  if (active.size() != impl.slots.size()) {
    if (!split.bandRows.empty() || !split.rowShares.empty())
      LogWarning("the device split is ignored for a frame that not every device renders");
    split = DeviceSplit{};
  }

  // The caller's buffers are reused (resize keeps their pages when the size is
  // unchanged); rows no band reached are cleared at the end.
  Frame out;
  out.rgba = std::move(frame.rgba);
  if (settings.aovs & kAovDepth) out.depth = std::move(frame.depth);
  if (settings.aovs & kAovNormal) out.normal = std::move(frame.normal);
  if (settings.aovs & kAovObject) out.object = std::move(frame.object);
  if (settings.aovs & kAovTriangle) out.triangle = std::move(frame.triangle);
  frame = Frame{};
  out.width = w;
  out.height = h;
  out.rgba.resize(pixels * 4);
  if (settings.aovs & kAovDepth) out.depth.resize(pixels);
  if (settings.aovs & kAovNormal) out.normal.resize(pixels * 3);
  if (settings.aovs & kAovObject) out.object.resize(pixels);
  if (settings.aovs & kAovTriangle) out.triangle.resize(pixels);
  std::vector<uint32_t> rowSamples(h, 0);
  std::vector<char> rowAov(h, 0);

  BandQueue queue(w, h, spp, static_cast<uint32_t>(active.size()), split.bandRows, split.rowShares, impl.cancel);
  std::vector<SlotResult> results(active.size());
  const bool several = active.size() > 1;

  // Bands hold disjoint rows, so the threads write disjoint parts of the frame.
  auto work = [&](size_t q) {
    DeviceSlot& d = *impl.slots[active[q]];
    SlotResult& res = results[q];
    res.stats.name = d.info.name;
    cl::SetThreadTag(static_cast<int>(active[q]));
    std::optional<Band> band;
    try {
      res.stats.uploadMs = d.UploadScene(snapshot, frameBytes, pixels * 16, res.uploaded);
      DeviceSlot::Kernels& kern = d.K(settings.integrator == Integrator::Path);  // after the upload: its mode picks the program
      cl::Memory accum = d.CreateBuffer(CL_MEM_READ_WRITE, pixels * 16);
      d.Fill(accum.Get(), pixels * 16);
      cl::Memory counters = d.CreateBuffer(CL_MEM_READ_WRITE, 16);
      d.Fill(counters.Get(), 16);
      cl::Memory depth, normal, object, triangle;
      RgRenderParams params = MakeRenderParams(snapshot, cam, settings);
      if (wantAov) {
        depth = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 4);
        normal = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 16);
        object = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 4);
        triangle = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 4);
        cl_uint arg = d.SetSceneArgs(kern.aov.Get(), params, true);
        for (cl_mem m : {depth.Get(), normal.Get(), object.Get(), triangle.Get()}) d.SetArg(kern.aov.Get(), arg++, m);
      }
      cl_uint arg = d.SetSceneArgs(kern.render.Get(), params, true);
      cl_mem accumMem = accum.Get(), counterMem = counters.Get();
      d.SetArg(kern.render.Get(), arg++, accumMem);
      d.SetArg(kern.render.Get(), arg, counterMem);
      std::vector<float> n4;
      while ((band = queue.Take(static_cast<int>(q)))) {
        const Band b = *band;
        const auto t0 = Clock::now();
        const size_t first = static_cast<size_t>(b.y0) * w, count = static_cast<size_t>(b.rows) * w;
        params.y0 = b.y0;
        params.rows = b.rows;
        auto launch = [&](cl_kernel k) {
          d.SetArg(k, 0, params);
          res.stats.kernelMs += d.LaunchPixels(k, w, b.rows);
          res.launches++;
          queue.AddWork(static_cast<int>(q), count);
        };
        if (wantAov) {
          launch(kern.aov.Get());
          auto readStart = Clock::now();
          if (settings.aovs & kAovDepth) d.Read(depth.Get(), count * 4, out.depth.data() + first, first * 4);
          if (settings.aovs & kAovNormal) {
            n4.resize(count * 4);
            d.Read(normal.Get(), count * 16, n4.data(), first * 16);
            for (size_t i = 0; i < count; ++i)
              for (int c = 0; c < 3; ++c) out.normal[(first + i) * 3 + c] = n4[i * 4 + c];
          }
          if (settings.aovs & kAovObject) d.Read(object.Get(), count * 4, out.object.data() + first, first * 4);
          if (settings.aovs & kAovTriangle)
            d.Read(triangle.Get(), count * 4, out.triangle.data() + first, first * 4);
          for (uint32_t y = b.y0; y < b.y0 + b.rows; ++y) rowAov[y] = 1;
          res.readbackMs += MsSince(readStart);
        }
        uint64_t counted[3] = {0, 0, 0};
        uint32_t samples = 0;
        while (samples < spp) {
          params.sample = samples;
          launch(kern.render.Get());
          ++samples;
          res.stats.samples += count;
          if (settings.countRays) {  // per launch, so 32-bit device counters never wrap
            uint32_t c[4] = {0, 0, 0, 0};
            d.Read(counterMem, 16, c);
            for (int k = 0; k < 3; ++k) counted[k] += c[k];
            d.Fill(counterMem, 16);
          }
          if (impl.cancel.load()) break;
        }
        auto readStart = Clock::now();
        float* rows = out.rgba.data() + first * 4;
        d.Read(accumMem, count * 16, rows, first * 16);
        const float inv = 1.0f / static_cast<float>(samples);
        for (size_t i = 0; i < count * 4; ++i) rows[i] *= inv;
        res.readbackMs += MsSince(readStart);
        for (uint32_t y = b.y0; y < b.y0 + b.rows; ++y) rowSamples[y] = samples;
        for (int k = 0; k < 3; ++k) res.counted[k] += counted[k];
        if (samples == spp) res.stats.rows += b.rows;
        res.stats.bands++;
        const double ms = MsSince(t0);
        res.stats.busyMs += ms;
        queue.Complete(static_cast<int>(q), b, ms);
        band.reset();
      }
    } catch (...) {
      res.error = std::current_exception();
      std::string what = "unknown error";
      try {
        throw;
      } catch (const Error& e) {
        res.clError = e.ClCode() != 0;
        what = e.what();
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      res.stats.failed = true;
      if (several)
        LogWarning("device [{}] {} failed mid-frame ({}); its rows go to the other devices", active[q], d.info.name,
                   what);
      queue.Fail(static_cast<int>(q), band);
    }
    queue.Leave(static_cast<int>(q));
  };

  const auto bandStart = Clock::now();
  std::exception_ptr progressError;
  {
    std::vector<std::jthread> threads;
    try {
      for (size_t q = 0; q < active.size(); ++q) threads.emplace_back(work, q);
    } catch (...) {
      impl.cancel.store(true);  // the threads started so far stop and are joined below
      queue.Wake();
      throw;
    }
    // Progress is reported here, on the caller's thread.
    const double totalWork = static_cast<double>(pixels) * spp + (wantAov ? static_cast<double>(pixels) : 0.0);
    uint64_t seen = 0;
    float reported = -1.0f;
    for (bool last = false; !last;) {
      last = queue.AllLeft();
      if (!last) queue.WaitForChange(seen, 100.0);
      seen = queue.DoneWork();
      const float f = static_cast<float>(std::min(1.0, static_cast<double>(seen) / totalWork));
      // A cancelled render reports no more progress: the callback that asked
      // to stop is not asked again.
      if (progress && !progressError && !impl.cancel.load() && f > reported) {
        reported = f;
        try {
          progress(f);
        } catch (...) {
          progressError = std::current_exception();
          impl.cancel.store(true);
          queue.Wake();
        }
      }
    }
  }  // joins
  if (progressError) std::rethrow_exception(progressError);

  RenderStats& stats = impl.stats;
  stats.launchMs = MsSince(bandStart);
  uint64_t counted[3] = {0, 0, 0};
  size_t failed = 0;
  std::exception_ptr firstError;
  std::vector<size_t> lost;  // slots released after an OpenCL failure
  stats.devices.resize(impl.slots.size());
  for (size_t i = 0; i < impl.slots.size(); ++i) stats.devices[i].name = impl.slots[i]->info.name;
  for (size_t q = 0; q < active.size(); ++q) {
    const SlotResult& res = results[q];
    stats.devices[active[q]] = res.stats;
    stats.kernelMs += res.stats.kernelMs;
    stats.launches += res.launches;
    stats.uploadMs = std::max(stats.uploadMs, res.stats.uploadMs);
    stats.uploaded += res.uploaded;
    stats.readbackMs += res.readbackMs;
    for (int k = 0; k < 3; ++k) counted[k] += res.counted[k];
    if (res.error) {
      ++failed;
      if (!firstError) firstError = res.error;
      if (res.clError) lost.push_back(active[q]);
    }
  }
  // Released now, so the next Open() or render starts without them. A
  // failure of OpenCL may leave a context unusable: the next Open() starts clean.
  for (auto it = lost.rbegin(); it != lost.rend(); ++it) {
    LogWarning("device [{}] {} is released after an OpenCL failure", *it, impl.slots[*it]->info.name);
    impl.slots.erase(impl.slots.begin() + static_cast<std::ptrdiff_t>(*it));
  }
  if (failed == active.size()) std::rethrow_exception(firstError);

  TallyRays(stats, rowSamples, w, counted, settings.countRays);
  const bool cancelled = impl.cancel.load();
  // Rows that no band reached (a cancel) hold no samples and no AOVs.
  for (uint32_t y = 0; y < h; ++y) {
    const size_t first = static_cast<size_t>(y) * w;
    if (rowSamples[y] == 0) std::fill_n(out.rgba.begin() + first * 4, static_cast<size_t>(w) * 4, 0.0f);
    if (rowAov[y] || !wantAov) continue;
    if (!out.depth.empty()) std::fill_n(out.depth.begin() + first, w, 0.0f);
    if (!out.normal.empty()) std::fill_n(out.normal.begin() + first * 3, static_cast<size_t>(w) * 3, 0.0f);
    if (!out.object.empty()) std::fill_n(out.object.begin() + first, w, RG_INVALID_ID);
    if (!out.triangle.empty()) std::fill_n(out.triangle.begin() + first, w, RG_INVALID_ID);
  }
  out.complete = std::all_of(rowSamples.begin(), rowSamples.end(), [&](uint32_t n) { return n == spp; });
  stats.totalMs = MsSince(start);
  if (cancelled) LogInfo("render cancelled after {} of {} samples", stats.primaryRays, pixels * spp);
  frame = std::move(out);
}

std::vector<RgHit> Renderer::Trace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, bool anyHit) {
  std::vector<RgHit> hits;
  Trace(snapshot, rays, hits, anyHit);
  return hits;
}

void Renderer::Trace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, std::vector<RgHit>& hits,
                     bool anyHit) {
  try {
    ReleaseOnDeviceError(*this, [&]() { TraceOnFirst(snapshot, rays, hits, anyHit); });
  } catch (...) {
    hits.clear();
    throw;
  }
}

void Renderer::TraceOnFirst(const SceneSnapshot& snapshot, std::span<const RgRay> rays, std::vector<RgHit>& hits,
                            bool anyHit) {
  DeviceSlot& d = m_impl->First();
  hits.resize(rays.size());
  if (rays.empty()) return;
  UploadBytes sent;
  d.UploadScene(snapshot, rays.size() * (sizeof(RgRay) + sizeof(RgHit)), rays.size() * sizeof(RgHit), sent);
  DeviceSlot::Kernels& kern = d.K();  // after the upload: its mode picks the program
  // A CPU device traces the caller's rays into the hits in place: copying
  // both would cost a good part of a trace there.
  const bool inPlace = d.info.type == "cpu";
  const size_t hitBytes = hits.size() * sizeof(RgHit);
  cl::Memory rayBuf = inPlace ? d.WrapHost(CL_MEM_READ_ONLY, rays.size_bytes(), rays.data())
                              : d.CreateBuffer(CL_MEM_READ_ONLY, rays.size_bytes(), rays.data());
  cl::Memory hitBuf = inPlace ? d.WrapHost(CL_MEM_WRITE_ONLY, hitBytes, hits.data())
                              : d.CreateBuffer(CL_MEM_WRITE_ONLY, hitBytes);
  const RgRenderParams p = MakeRenderParams(snapshot, RgCamera{}, RenderSettings{});
  cl_kernel k = kern.traceRays.Get();
  cl_uint arg = d.SetSceneArgs(k, p, false);
  cl_mem rb = rayBuf.Get(), hb = hitBuf.Get();
  cl_uint count = static_cast<cl_uint>(rays.size()), any = anyHit ? 1u : 0u;
  d.SetArg(k, arg++, rb);
  d.SetArg(k, arg++, count);
  d.SetArg(k, arg++, any);
  d.SetArg(k, arg++, hb);
  d.Launch1D(k, rays.size());
  if (inPlace)
    d.SyncHost(hb, hitBytes, hits.data());
  else
    d.Read(hb, hitBytes, hits.data());
}

std::vector<double> Renderer::TimeTraceOnly(const SceneSnapshot& snapshot, const Camera& camera,
                                            const RenderSettings& settings, uint32_t repeat) {
  return ReleaseOnDeviceError(*this, [&]() -> std::vector<double> {
    ValidateSettings(settings);
    RgCamera cam = MakeDeviceCamera(camera, settings.width, settings.height);
    DeviceSlot& d = m_impl->First();
    const size_t pixels = static_cast<size_t>(settings.width) * settings.height;
    UploadBytes sent;
    d.UploadScene(snapshot, pixels * sizeof(RgHit), pixels * sizeof(RgHit), sent);
    DeviceSlot::Kernels& kern = d.K();  // after the upload: its mode picks the program
    cl::Memory hitBuf = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * sizeof(RgHit));
    RgRenderParams p = MakeRenderParams(snapshot, cam, settings);
    cl_kernel k = kern.traceCamera.Get();
    cl_uint arg = d.SetSceneArgs(k, p, false);
    cl_mem hb = hitBuf.Get();
    d.SetArg(k, arg, hb);
    std::vector<double> ms;
    d.LaunchPixels(k, settings.width, settings.height);  // warm-up
    for (uint32_t i = 0; i < repeat; ++i) ms.push_back(d.LaunchPixels(k, settings.width, settings.height));
    return ms;
  });
}

std::vector<uint32_t> Renderer::ProbeLayout() {
  DeviceSlot& d = m_impl->First();
  cl::Memory out = d.CreateBuffer(CL_MEM_WRITE_ONLY, RG_LAYOUT_PROBE_SIZE * sizeof(uint32_t));
  cl_mem m = out.Get();
  d.SetArg(d.probe.Get(), 0, m);
  d.Launch1D(d.probe.Get(), 1);
  std::vector<uint32_t> values(RG_LAYOUT_PROBE_SIZE);
  d.Read(m, values.size() * sizeof(uint32_t), values.data());
  return values;
}

}  // namespace rg
