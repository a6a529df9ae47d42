// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/renderer.h>

#include "device/cl_handle.h"
#include "device/program.h"
#include "shared/rg_probe.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace rg {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Launches are sized to take about this long, so progress is smooth, a cancel
// lands within ~100 ms and no launch comes near a GPU watchdog.
constexpr double kTargetLaunchMs = 40.0;
constexpr size_t kTile = 8;  // RG_TILE of kernels/rg_render.cl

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

uint64_t SnapshotKey(const SceneSnapshot& s) {
  uint64_t h = 1469598103934665603ull ^ static_cast<uint64_t>(s.mode);
  // Built snapshots name their geometry; hashing tens of megabytes on every
  // render would cost more than some GPU renders take.
  if (s.geometryId != 0) {
    h = (h ^ s.geometryId) * 1099511628211ull;
  } else {
    h = HashVector(s.topNodes, h);
    h = HashVector(s.bottomNodes, h);
    h = HashVector(s.topPairs, h);
    h = HashVector(s.bottomPairs, h);
    h = HashVector(s.triangles, h);
    h = HashVector(s.faces, h);
    h = HashVector(s.normals, h);
  }
  h = HashVector(s.meshes, h);
  h = HashVector(s.instances, h);
  h = HashVector(s.materials, h);
  h = HashVector(s.lights, h);
  h = HashVector(std::vector<float>{s.world.x, s.world.y, s.world.z}, h);
  return h;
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

}  // namespace

struct Renderer::Impl {
  DeviceInfo info;
  cl::DeviceRef ref;
  cl::Context context;
  cl::Queue queue;
  cl::Program program;
  cl::Kernel render, aov, traceCamera, traceRays, probe;
  std::atomic<bool> cancel{false};
  bool fromCache = false;
  uint64_t memoryLimit = 0;  // SetMemoryLimit; 0 = as reported
  RenderStats stats;

  struct SceneBuffers {
    cl::Memory top, bottom, tris, meshes, instances, faces, normals, materials, lights;
    uint32_t topCount = 0, lightCount = 0, instanceCount = 0, hasNormals = 0;
    uint32_t mode = RG_BVH_SAH;
    Vec3 world;
    uint64_t key = 0;
    uint64_t bytes = 0;
    bool valid = false;
  } scene;

  cl::Kernel MakeKernel(const char* name) {
    cl_int err = CL_SUCCESS;
    cl::Kernel k(clCreateKernel(program.Get(), name, &err));
    cl::Check(err, "clCreateKernel");
    return k;
  }

  static uint64_t Capped(uint64_t reported, uint64_t limit) {
    if (limit == 0) return reported;
    return reported == 0 ? limit : std::min(reported, limit);
  }
  uint64_t GlobalBytes() const { return Capped(info.globalMemoryBytes, memoryLimit); }
  uint64_t MaxAllocBytes() const { return Capped(info.maxAllocBytes, memoryLimit); }

  cl::Memory CreateBuffer(cl_mem_flags flags, size_t bytes, const void* host = nullptr) {
    if (bytes > MaxAllocBytes() && MaxAllocBytes() > 0)
      throw Error(fmt::format("a buffer of {} exceeds the largest allocation {} allows ({})", MiB(bytes), info.name,
                              MiB(MaxAllocBytes())));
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
    take(s.triangles);
    take(s.meshes);
    take(s.instances);
    take(s.faces);
    take(s.normals);
    take(s.materials);
    take(s.lights);
    return m;
  }

  void UploadScene(const SceneSnapshot& s, uint64_t frameBytes, uint64_t largestFrameBuffer) {
    auto start = Clock::now();
    uint64_t key = SnapshotKey(s);
    uint64_t bytes = s.SceneBytes() + s.BvhBytes();
    CheckFits(bytes, frameBytes, std::max(LargestArray(s), largestFrameBuffer));
    if (scene.valid && scene.key == key) {
      stats.uploadMs = 0.0;
      return;
    }
    scene = SceneBuffers{};
    SceneBuffers b;
    const bool ordered = s.mode == BvhMode::Ordered;
    // The ordered layout travels in the same kernel arguments as the escape arrays.
    b.top = ordered ? Upload(s.topPairs) : Upload(s.topNodes);
    b.bottom = ordered ? Upload(s.bottomPairs) : Upload(s.bottomNodes);
    b.tris = Upload(s.triangles);
    b.meshes = Upload(s.meshes);
    b.instances = Upload(s.instances);
    b.faces = Upload(s.faces);
    b.normals = Upload(s.normals);
    b.materials = Upload(s.materials);
    b.lights = Upload(s.lights);
    b.topCount = static_cast<uint32_t>(ordered ? s.topPairs.size() : s.topNodes.size());
    b.lightCount = static_cast<uint32_t>(s.lights.size());
    b.instanceCount = static_cast<uint32_t>(s.instances.size());
    b.hasNormals = s.normals.empty() ? 0u : 1u;
    b.mode = s.mode == BvhMode::Paper ? RG_BVH_PAPER : (ordered ? RG_BVH_ORDERED : RG_BVH_SAH);
    b.world = s.world;
    b.key = key;
    b.bytes = bytes;
    b.valid = true;
    scene = std::move(b);
    stats.uploadMs = MsSince(start);
    LogInfo("uploaded {} of scene and BVH to {} in {:.1f} ms", MiB(bytes), info.name, stats.uploadMs);
  }

  RgRenderParams BaseParams(const RgCamera& camera, const RenderSettings& settings) const {
    RgRenderParams p{};
    p.camera = camera;
    p.y0 = 0;
    p.rows = camera.height;
    p.sample = 0;
    p.spp = settings.spp;
    p.max_depth = settings.maxDepth;
    p.light_count = scene.lightCount;
    p.bvh_mode = scene.mode;
    p.aov_flags = settings.aovs;
    p.top_node_count = scene.topCount;
    p.instance_count = scene.instanceCount;
    p.seed = 0x5EEDu;
    p.world_r = scene.world.x;
    p.world_g = scene.world.y;
    p.world_b = scene.world.z;
    return p;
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

  void Read(cl_mem m, size_t bytes, void* out) {
    cl::Check(clEnqueueReadBuffer(queue.Get(), m, CL_TRUE, 0, bytes, out, 0, nullptr, nullptr),
              "clEnqueueReadBuffer");
  }

  void Fill(cl_mem m, size_t bytes) {
    float zero = 0.0f;
    cl::Check(clEnqueueFillBuffer(queue.Get(), m, &zero, sizeof zero, 0, bytes, 0, nullptr, nullptr),
              "clEnqueueFillBuffer");
  }
};

Renderer::Renderer() : m_impl(std::make_unique<Impl>()) {}

// Handles still held are released here, which is safe for an ordinary object;
// the facades leak theirs instead at static destruction (see facades.cpp).
Renderer::~Renderer() = default;

bool Renderer::IsOpen() const { return static_cast<bool>(m_impl->context); }

const DeviceInfo& Renderer::Device() const {
  if (!IsOpen()) throw Error("no OpenCL device is open");
  return m_impl->info;
}

void Renderer::Shutdown() {
  Impl& d = *m_impl;
  d.scene = Impl::SceneBuffers{};
  d.render.Reset();
  d.aov.Reset();
  d.traceCamera.Reset();
  d.traceRays.Reset();
  d.probe.Reset();
  d.program.Reset();
  d.queue.Reset();
  d.context.Reset();
}

void Renderer::Open(const std::string& spec) {
  auto devices = ListDevices();
  uint32_t index = SelectDevice(devices, spec);
  Shutdown();
  try {
    OpenDevice(index, devices[index]);
  } catch (...) {
    Shutdown();  // never leave a half-open device behind
    throw;
  }
}

void Renderer::OpenDevice(uint32_t index, const DeviceInfo& info) {
  Impl& d = *m_impl;
  d.info = info;
  d.ref = cl::EnumerateDevices().at(index);
  cl_int err = CL_SUCCESS;
  cl_context_properties props[] = {CL_CONTEXT_PLATFORM, reinterpret_cast<cl_context_properties>(d.ref.platform), 0};
  d.context = cl::Context(clCreateContext(props, 1, &d.ref.device, nullptr, nullptr, &err));
  cl::Check(err, "clCreateContext");
  d.queue = cl::Queue(clCreateCommandQueue(d.context.Get(), d.ref.device, CL_QUEUE_PROFILING_ENABLE, &err));
  cl::Check(err, "clCreateCommandQueue");
  std::string source = cl::LoadKernelSource("rg_render.cl");
  // GPUs read nodes and triangles in 16-byte loads; PoCL's work-item
  // vectoriser measured faster with one load per field (kernels/shared/rg_traverse.h).
  std::string options = "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt";
  bool vectorLoads = info.type == "gpu";
  if (const char* e = std::getenv("RENDERGIRL_VECTOR_LOADS"); e && *e) vectorLoads = std::string(e) != "0";
  if (vectorLoads) options += " -DRG_VECTOR_LOADS=1";
  auto built = cl::BuildProgram(d.context.Get(), d.ref.device, d.ref.platform, source, options);
  d.program = std::move(built.program);
  d.fromCache = built.fromCache;
  d.render = d.MakeKernel("rg_render_pass");
  d.aov = d.MakeKernel("rg_aov");
  d.traceCamera = d.MakeKernel("rg_trace_camera");
  d.traceRays = d.MakeKernel("rg_trace_rays");
  d.probe = d.MakeKernel("rg_probe");
  LogInfo("device [{}] {} ({}), kernels {} in {:.0f} ms", d.info.index, d.info.name, d.info.platform,
          built.fromCache ? "from cache" : "compiled", built.buildMs);
}

bool Renderer::KernelsFromCache() const { return m_impl->fromCache; }

void Renderer::SetMemoryLimit(uint64_t bytes) { m_impl->memoryLimit = bytes; }

void Renderer::Cancel() { m_impl->cancel.store(true); }

const RenderStats& Renderer::LastStats() const { return m_impl->stats; }

Frame Renderer::Render(const SceneSnapshot& snapshot, const Camera& camera, const RenderSettings& settings,
                       const ProgressFn& progress) {
  return ReleaseOnDeviceError(*this, [&]() -> Frame {
    ValidateSettings(settings);
    RgCamera cam = MakeDeviceCamera(camera, settings.width, settings.height);
    Impl& d = *m_impl;
    if (!IsOpen()) throw Error("no OpenCL device is open");
    d.cancel.store(false);
    auto start = Clock::now();
    d.stats = RenderStats{};

    const uint32_t w = settings.width, h = settings.height;
    const size_t pixels = static_cast<size_t>(w) * h;
    const bool wantAov = settings.aovs != kAovNone;
    uint64_t frameBytes = pixels * 16 + (wantAov ? pixels * (4 + 16 + 4 + 4) : 0);
    d.UploadScene(snapshot, frameBytes, pixels * 16);

    cl::Memory accum = d.CreateBuffer(CL_MEM_READ_WRITE, pixels * 16);
    d.Fill(accum.Get(), pixels * 16);
    cl::Memory counters = d.CreateBuffer(CL_MEM_READ_WRITE, 16);
    d.Fill(counters.Get(), 16);
    RgRenderParams params = d.BaseParams(cam, settings);
    params.count_rays = settings.countRays ? 1u : 0u;
    uint64_t counted[3] = {0, 0, 0};

    Frame frame;
    frame.width = w;
    frame.height = h;
    std::vector<uint32_t> rowSamples(h, 0);
    const double totalWork = static_cast<double>(pixels) * settings.spp + (wantAov ? static_cast<double>(pixels) : 0.0);
    double doneWork = 0.0;
    auto report = [&] {
      if (progress) progress(static_cast<float>(std::min(1.0, doneWork / totalWork)));
    };

    // Rows per launch adapt to the measured speed; start with ~16k pixels.
    double rows = std::clamp(16384.0 / w, 1.0, static_cast<double>(h));
    auto nextRows = [&](double ms, uint32_t launched) {
      if (ms > 0.05) rows = std::clamp(launched * kTargetLaunchMs / ms, std::max(1.0, rows / 4), rows * 4);
      else rows = rows * 4;
      rows = std::clamp(rows, 1.0, static_cast<double>(h));
    };
    auto runBand = [&](cl_kernel k, uint32_t y0, uint32_t n) {
      params.y0 = y0;
      params.rows = n;
      d.SetArg(k, 0, params);
      auto t0 = Clock::now();
      double kms = d.LaunchPixels(k, w, n);
      d.stats.kernelMs += kms;
      d.stats.launches++;
      double wall = MsSince(t0);
      d.stats.launchMs += wall;
      nextRows(wall, n);
    };

    bool cancelled = false;
    if (wantAov) {
      cl::Memory depth = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 4);
      cl::Memory normal = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 16);
      cl::Memory object = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 4);
      cl::Memory triangle = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * 4);
      cl_uint arg = d.SetSceneArgs(d.aov.Get(), params, true);
      for (cl_mem m : {depth.Get(), normal.Get(), object.Get(), triangle.Get()}) d.SetArg(d.aov.Get(), arg++, m);
      for (uint32_t y0 = 0; y0 < h && !cancelled;) {
        uint32_t n = std::min<uint32_t>(h - y0, static_cast<uint32_t>(rows));
        runBand(d.aov.Get(), y0, n);
        y0 += n;
        doneWork += static_cast<double>(n) * w;
        report();
        cancelled = d.cancel.load();
      }
      std::vector<float> n4(pixels * 4);
      frame.depth.resize(pixels);
      frame.object.resize(pixels);
      frame.triangle.resize(pixels);
      d.Read(depth.Get(), pixels * 4, frame.depth.data());
      d.Read(normal.Get(), pixels * 16, n4.data());
      d.Read(object.Get(), pixels * 4, frame.object.data());
      d.Read(triangle.Get(), pixels * 4, frame.triangle.data());
      if (settings.aovs & kAovNormal) {
        frame.normal.resize(pixels * 3);
        for (size_t i = 0; i < pixels; ++i)
          for (int c = 0; c < 3; ++c) frame.normal[i * 3 + c] = n4[i * 4 + c];
      }
      if (!(settings.aovs & kAovDepth)) frame.depth.clear();
      if (!(settings.aovs & kAovObject)) frame.object.clear();
      if (!(settings.aovs & kAovTriangle)) frame.triangle.clear();
    }

    cl_uint arg = d.SetSceneArgs(d.render.Get(), params, true);
    cl_mem accumMem = accum.Get(), counterMem = counters.Get();
    d.SetArg(d.render.Get(), arg++, accumMem);
    d.SetArg(d.render.Get(), arg, counterMem);
    for (uint32_t s = 0; s < settings.spp && !cancelled; ++s) {
      params.sample = s;
      for (uint32_t y0 = 0; y0 < h && !cancelled;) {
        uint32_t n = std::min<uint32_t>(h - y0, static_cast<uint32_t>(rows));
        runBand(d.render.Get(), y0, n);
        if (settings.countRays) {  // per launch, so 32-bit device counters never wrap
          uint32_t c[4] = {0, 0, 0, 0};
          d.Read(counterMem, 16, c);
          for (int k = 0; k < 3; ++k) counted[k] += c[k];
          d.Fill(counterMem, 16);
        }
        for (uint32_t y = y0; y < y0 + n; ++y) rowSamples[y]++;
        y0 += n;
        doneWork += static_cast<double>(n) * w;
        report();
        cancelled = d.cancel.load();
      }
    }
    d.stats.primaryRays = 0;
    for (uint32_t y = 0; y < h; ++y) d.stats.primaryRays += static_cast<uint64_t>(rowSamples[y]) * w;
    if (settings.countRays && counted[RG_COUNT_PRIMARY] != d.stats.primaryRays)
      throw Error(fmt::format("ray counters disagree with the launches ({} counted, {} launched)",
                              counted[RG_COUNT_PRIMARY], d.stats.primaryRays));
    d.stats.shadowRays = counted[RG_COUNT_SHADOW];
    d.stats.secondaryRays = counted[RG_COUNT_SECONDARY];

    auto readStart = Clock::now();
    frame.rgba.resize(pixels * 4);
    d.Read(accumMem, pixels * 16, frame.rgba.data());
    for (uint32_t y = 0; y < h; ++y) {
      float inv = rowSamples[y] ? 1.0f / static_cast<float>(rowSamples[y]) : 0.0f;
      float* row = frame.rgba.data() + static_cast<size_t>(y) * w * 4;
      for (size_t i = 0; i < static_cast<size_t>(w) * 4; ++i) row[i] *= inv;
    }
    d.stats.readbackMs = MsSince(readStart);
    frame.complete = !cancelled;
    d.stats.totalMs = MsSince(start);
    if (cancelled) LogInfo("render cancelled after {} of {} samples", d.stats.primaryRays, pixels * settings.spp);
    return frame;
  });
}

std::vector<RgHit> Renderer::Trace(const SceneSnapshot& snapshot, std::span<const RgRay> rays, bool anyHit) {
  return ReleaseOnDeviceError(*this, [&]() -> std::vector<RgHit> {
    Impl& d = *m_impl;
    if (!IsOpen()) throw Error("no OpenCL device is open");
    std::vector<RgHit> hits(rays.size());
    if (rays.empty()) return hits;
    d.UploadScene(snapshot, rays.size() * (sizeof(RgRay) + sizeof(RgHit)), rays.size() * sizeof(RgHit));
    cl::Memory rayBuf = d.CreateBuffer(CL_MEM_READ_ONLY, rays.size_bytes(), rays.data());
    cl::Memory hitBuf = d.CreateBuffer(CL_MEM_WRITE_ONLY, hits.size() * sizeof(RgHit));
    RgRenderParams p{};
    p.top_node_count = d.scene.topCount;
    p.bvh_mode = d.scene.mode;
    p.instance_count = d.scene.instanceCount;
    cl_kernel k = d.traceRays.Get();
    cl_uint arg = d.SetSceneArgs(k, p, false);
    cl_mem rb = rayBuf.Get(), hb = hitBuf.Get();
    cl_uint count = static_cast<cl_uint>(rays.size()), any = anyHit ? 1u : 0u;
    d.SetArg(k, arg++, rb);
    d.SetArg(k, arg++, count);
    d.SetArg(k, arg++, any);
    d.SetArg(k, arg++, hb);
    d.Launch1D(k, rays.size());
    d.Read(hb, hits.size() * sizeof(RgHit), hits.data());
    return hits;
  });
}

std::vector<double> Renderer::TimeTraceOnly(const SceneSnapshot& snapshot, const Camera& camera,
                                            const RenderSettings& settings, uint32_t repeat) {
  return ReleaseOnDeviceError(*this, [&]() -> std::vector<double> {
    ValidateSettings(settings);
    RgCamera cam = MakeDeviceCamera(camera, settings.width, settings.height);
    Impl& d = *m_impl;
    if (!IsOpen()) throw Error("no OpenCL device is open");
    const size_t pixels = static_cast<size_t>(settings.width) * settings.height;
    d.UploadScene(snapshot, pixels * sizeof(RgHit), pixels * sizeof(RgHit));
    cl::Memory hitBuf = d.CreateBuffer(CL_MEM_WRITE_ONLY, pixels * sizeof(RgHit));
    RgRenderParams p = d.BaseParams(cam, settings);
    cl_kernel k = d.traceCamera.Get();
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
  Impl& d = *m_impl;
  if (!IsOpen()) throw Error("no OpenCL device is open");
  cl::Memory out = d.CreateBuffer(CL_MEM_WRITE_ONLY, RG_LAYOUT_PROBE_SIZE * sizeof(uint32_t));
  cl_mem m = out.Get();
  d.SetArg(d.probe.Get(), 0, m);
  d.Launch1D(d.probe.Get(), 1);
  std::vector<uint32_t> values(RG_LAYOUT_PROBE_SIZE);
  d.Read(m, values.size() * sizeof(uint32_t), values.data());
  return values;
}

}  // namespace rg
