// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/renderer.h>
#include <rendergirl/session.h>
#include <rendergirl/snapshot.h>

#include <atomic>
#include <mutex>
#include <new>
#include <thread>

#include "device/cl_handle.h"

namespace rg {
namespace {

std::string MiB(uint64_t bytes) {
  return fmt::format("{} MiB", bytes >> 20);
}

// Host memory a render of `settings` allocates: the Frame's colour and AOV
// arrays, and for each CPU device (PoCL keeps its buffers in host memory)
// the accumulation buffer and, with AOVs, the four AOV buffers, as the
// renderer makes them. What the device itself can hold is the renderer's
// check (DeviceSlot::CheckFits).
struct HostNeed {
  uint64_t frame = 0, device = 0;
  uint64_t Total() const { return frame + device; }
};

HostNeed EstimateHostMemory(const RenderSettings& settings, const std::vector<DeviceInfo>& devices) {
  const uint64_t pixels = static_cast<uint64_t>(settings.width) * settings.height;
  HostNeed need;
  need.frame = pixels * 16;
  if (settings.aovs & kAovDepth) need.frame += pixels * 4;
  if (settings.aovs & kAovNormal) need.frame += pixels * 12;
  if (settings.aovs & kAovObject) need.frame += pixels * 4;
  if (settings.aovs & kAovTriangle) need.frame += pixels * 4;
  const uint64_t perDevice = pixels * 16 + (settings.aovs != kAovNone ? pixels * (4 + 16 + 4 + 4) : 0);
  for (const DeviceInfo& d : devices)
    if (d.type == "cpu") need.device += perDevice;
  return need;
}

// Refuses, before any work, a render whose host allocations cannot fit the
// address-space limit (ulimit -v) or the memory the system has available;
// PoCL aborted (pocl_create_migration_commands: Assertion) or the render
// ended in std::bad_alloc after all its work.
void CheckHostMemory(const RenderSettings& settings, const std::vector<DeviceInfo>& devices) {
  const HostNeed need = EstimateHostMemory(settings, devices);
  // What the driver, its threads and the image writer take beside the buffers.
  const uint64_t margin = need.Total() / 8 + (32ull << 20);
  const std::string what =
      fmt::format("a {}x{} render needs about {} of host memory (image {}{})", settings.width, settings.height,
                  MiB(need.Total()), MiB(need.frame),
                  need.device ? fmt::format(", device buffers the CPU driver keeps in host memory {}", MiB(need.device))
                              : std::string());
  const cl::AddressSpace as = cl::QueryAddressSpace();
  if (as.limit != 0 && need.Total() + margin > as.Left())
    throw Error(fmt::format("{} but {} of the {} address-space limit is left ({} in use; ulimit -v)", what,
                            MiB(as.Left()), MiB(as.limit), MiB(as.used)));
  const uint64_t available = cl::AvailableHostMemory();
  if (available != 0 && need.Total() > available)
    throw Error(fmt::format("{} but the system has {} available", what, MiB(available)));
}

// An allocation the estimate did not foresee (the scene upload, the BVH
// build, the read-back) as an rg::Error naming the limit, not "std::bad_alloc".
[[noreturn]] void ThrowOutOfHostMemory() {
  const cl::AddressSpace as = cl::QueryAddressSpace();
  throw Error(as.limit != 0 ? fmt::format("out of host memory during the render (address-space limit {}, {} in use; "
                                          "ulimit -v)",
                                          MiB(as.limit), MiB(as.used))
                            : std::string("out of host memory during the render"));
}

}  // namespace

struct Session::Impl {
  // Held by every method but Cancel() and Progress(), renders included.
  mutable std::mutex mutex;
  // The thread inside Render(), so a call from its progress callback is
  // refused instead of waiting for itself.
  std::atomic<std::thread::id> renderThread{};
  std::atomic<bool> rendering{false};
  std::atomic<float> progress{0.0f};

  std::unique_ptr<Scene> scene = std::make_unique<Scene>();
  SnapshotBuilder builder;
  SceneSnapshot snapshot;
  Renderer renderer;
  std::string spec;
  bool opened = false;  // Open() succeeded since the last Shutdown()
  bool defaultLight = true;
  RenderStats lastStats;
  SessionCounters counters;
  uint64_t meshWritesBefore = 0;  // MeshWrites of scenes this session replaced

  void CheckNotInRender(const char* what) const {
    if (renderThread.load() == std::this_thread::get_id())
      throw Error(fmt::format("Session::{} cannot be called from a render's progress callback", what));
  }

  // The lock, refused to the render's own thread (its progress callback),
  // which would otherwise wait for itself.
  std::unique_lock<std::mutex> Lock(const char* what) const {
    CheckNotInRender(what);
    return std::unique_lock<std::mutex>(mutex);
  }

  // Cancels a render running on another thread, so a caller about to take the
  // lock does not wait for all of it.
  void CancelRunning() {
    if (rendering.load()) renderer.Cancel();
  }

  void ReplaceScene(std::unique_ptr<Scene> fresh) {
    meshWritesBefore += scene->MeshWrites();
    scene = std::move(fresh);
  }

  Camera Frame(float fovYDeg, float aspect) const { return FrameBounds(scene->WorldBounds(), fovYDeg, aspect); }

  Camera RenderCamera(const RenderSettings& settings) const {
    if (scene->HasCamera()) return scene->GetCamera();
    return Frame(45.0f, static_cast<float>(settings.width) / static_cast<float>(settings.height));
  }

  // Brings the snapshot up to date: geometry, top level and materials from
  // the scene's versions, lights from the scene or the default light.
  void Update(const RenderSettings& settings, const Camera& camera) {
    builder.Update(*scene, settings.Bvh(), snapshot, false);
    std::vector<RgLight> now;
    if (scene->Lights().empty()) {
      if (defaultLight) now.push_back(ToDeviceLight(DefaultLight(camera, snapshot.bounds)));
    } else {
      now.reserve(scene->Lights().size());
      for (const Light& l : scene->Lights()) now.push_back(ToDeviceLight(l));
    }
    // The renderer compares the table by content, so an unchanged default
    // light is not sent again.
    snapshot.lights = std::move(now);
    counters.bottomBuilds += snapshot.stats.meshesRebuilt;
    counters.topBuilds += snapshot.stats.topRebuilt;
  }

  void EnsureOpen() {
    // The renderer releases the device when OpenCL fails mid-render (a lost
    // device); the next render opens it again.
    if (!opened) throw Error("no device is open (call Open() first)");
    if (!renderer.IsOpen()) renderer.Open(spec);
  }
};

Session::Session() : m_impl(std::make_unique<Impl>()) {}

Session::~Session() {
  m_impl->CancelRunning();
  std::lock_guard lock(m_impl->mutex);
  m_impl->renderer.Shutdown();
}

void Session::Open(const std::string& spec) {
  Impl& s = *m_impl;
  s.CheckNotInRender("Open");
  {
    const auto lock = s.Lock("Open");
    if (s.opened && s.renderer.IsOpen() && s.spec == spec) return;
  }
  s.CancelRunning();
  const auto lock = s.Lock("Open");
  s.renderer.ResetCancel();
  if (s.opened && s.renderer.IsOpen() && s.spec == spec) return;
  s.opened = false;
  s.renderer.Open(spec);
  s.spec = spec;
  s.opened = true;
}

bool Session::IsOpen() const {
  const auto lock = m_impl->Lock("IsOpen");
  return m_impl->opened && m_impl->renderer.IsOpen();
}

std::vector<DeviceInfo> Session::Devices() const {
  const auto lock = m_impl->Lock("Devices");
  return m_impl->renderer.Devices();
}

std::string Session::DeviceLabel() const {
  const std::vector<DeviceInfo> devices = Devices();
  if (devices.size() == 1) return devices[0].name;
  std::string names;
  for (const auto& d : devices) names += (names.empty() ? "" : " + ") + d.name;
  return fmt::format("{} devices ({})", devices.size(), names);
}

bool Session::KernelsFromCache() const {
  const auto lock = m_impl->Lock("KernelsFromCache");
  return m_impl->renderer.KernelsFromCache();
}

void Session::SetMemoryLimit(uint64_t bytes) {
  const auto lock = m_impl->Lock("SetMemoryLimit");
  m_impl->renderer.SetMemoryLimit(bytes);
}

void Session::SetDeviceSplit(DeviceSplit split) {
  const auto lock = m_impl->Lock("SetDeviceSplit");
  m_impl->renderer.SetDeviceSplit(std::move(split));
}

void Session::Shutdown() {
  Impl& s = *m_impl;
  s.CheckNotInRender("Shutdown");
  s.CancelRunning();
  const auto lock = s.Lock("Shutdown");
  s.renderer.ResetCancel();
  s.renderer.Shutdown();
  s.opened = false;
  s.spec.clear();
}

const Scene& Session::GetScene() const {
  const auto lock = m_impl->Lock("GetScene");
  return *m_impl->scene;
}

Scene& Session::EditScene() {
  const auto lock = m_impl->Lock("EditScene");
  return *m_impl->scene;
}

ObjLoadReport Session::LoadObj(const std::string& path, const ObjLoadOptions& options) {
  Impl& s = *m_impl;
  s.CheckNotInRender("LoadObj");
  // Loaded outside the lock into a fresh scene, so a failed load leaves the
  // previous one intact and a render in progress is not held up by the parse.
  auto fresh = std::make_unique<Scene>();
  ObjLoadReport report = rg::LoadObj(path, *fresh, options);
  s.CancelRunning();
  const auto lock = s.Lock("LoadObj");
  s.renderer.ResetCancel();
  s.ReplaceScene(std::move(fresh));
  return report;
}

void Session::Edit(const std::function<void(Scene&)>& edit) {
  const auto lock = m_impl->Lock("Edit");
  edit(*m_impl->scene);
}

void Session::SetDefaultLight(bool on) {
  const auto lock = m_impl->Lock("SetDefaultLight");
  m_impl->defaultLight = on;
}

void Session::ClearScene() {
  const auto lock = m_impl->Lock("ClearScene");
  m_impl->ReplaceScene(std::make_unique<Scene>());
}

Camera Session::FrameScene(float fovYDeg, float aspect) const {
  const auto lock = m_impl->Lock("FrameScene");
  return m_impl->Frame(fovYDeg, aspect);
}

Camera Session::RenderCamera(const RenderSettings& settings) const {
  const auto lock = m_impl->Lock("RenderCamera");
  return m_impl->RenderCamera(settings);
}

std::vector<Light> Session::RenderLights(const Camera& camera) const {
  const auto lock = m_impl->Lock("RenderLights");
  const Scene& scene = *m_impl->scene;
  if (!scene.Lights().empty()) return scene.Lights();
  if (!m_impl->defaultLight) return {};
  return {DefaultLight(camera, scene.WorldBounds())};
}

BvhStats Session::Prepare(const RenderSettings& settings) {
  Impl& s = *m_impl;
  const auto lock = s.Lock("Prepare");
  ValidateSettings(settings);
  s.Update(settings, s.RenderCamera(settings));
  return s.snapshot.stats;
}

Frame Session::Render(const RenderSettings& settings, const ProgressFn& progress) {
  Frame frame;
  Render(settings, frame, progress);
  return frame;
}

void Session::Render(const RenderSettings& settings, Frame& frame, const ProgressFn& progress) {
  Impl& s = *m_impl;
  const auto lock = s.Lock("Render");
  ValidateSettings(settings);
  const Camera camera = s.RenderCamera(settings);
  ValidateCamera(camera, settings.width, settings.height);
  s.EnsureOpen();
  s.progress.store(0.0f);
  // Rendering from here on, the BVH build included, so that Shutdown(),
  // Open() and LoadObj() on other threads cancel it.
  s.renderThread.store(std::this_thread::get_id());
  s.rendering.store(true);
  struct Leave {
    Impl& s;
    ~Leave() {
      s.rendering.store(false);
      s.renderThread.store(std::thread::id{});
    }
  } leave{s};
  CheckHostMemory(settings, s.renderer.Devices());
  try {
    s.Update(settings, camera);
    if (s.renderer.CancelRequested()) {
      // Cancelled during the build: no sample was rendered.
      s.renderer.ResetCancel();
      frame = Frame{};
      frame.width = settings.width;
      frame.height = settings.height;
      frame.rgba.assign(static_cast<size_t>(settings.width) * settings.height * 4, 0.0f);
      frame.complete = false;
      return;
    }
    s.renderer.Render(s.snapshot, camera, settings, frame, [&](float f) {
      s.progress.store(f);
      if (progress) progress(f);
    });
    s.lastStats = s.renderer.LastStats();
    ++s.counters.renders;
    s.counters.uploaded += s.lastStats.uploaded;
  } catch (const std::bad_alloc&) {
    ThrowOutOfHostMemory();
  }
}

std::vector<double> Session::TimeTraceOnly(const RenderSettings& settings, uint32_t repeat) {
  Impl& s = *m_impl;
  const auto lock = s.Lock("TimeTraceOnly");
  ValidateSettings(settings);
  const Camera camera = s.RenderCamera(settings);
  s.EnsureOpen();
  s.Update(settings, camera);
  return s.renderer.TimeTraceOnly(s.snapshot, camera, settings, repeat);
}

void Session::Cancel() {
  m_impl->renderer.Cancel();
}

void Session::ResetCancel() {
  m_impl->renderer.ResetCancel();
}

float Session::Progress() const {
  return m_impl->progress.load();
}

RenderStats Session::LastStats() const {
  const auto lock = m_impl->Lock("LastStats");
  return m_impl->lastStats;
}

BvhStats Session::LastBvhStats() const {
  const auto lock = m_impl->Lock("LastBvhStats");
  return m_impl->snapshot.stats;
}

SessionCounters Session::Counters() const {
  const auto lock = m_impl->Lock("Counters");
  SessionCounters c = m_impl->counters;
  c.meshesExported = m_impl->meshWritesBefore + m_impl->scene->MeshWrites();
  return c;
}

Renderer& Session::GetRenderer() {
  return m_impl->renderer;
}

}  // namespace rg
