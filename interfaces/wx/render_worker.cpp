// SPDX-License-Identifier: LGPL-3.0-or-later
#include "render_worker.h"

#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/log.h>

#include <chrono>
#include <cmath>
#include <new>

namespace rg::wx {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

RenderWorker::RenderWorker(Callbacks callbacks) : m_callbacks(std::move(callbacks)) {
  m_thread = std::thread([this] { Run(); });
}

RenderWorker::~RenderWorker() { Stop(); }

void RenderWorker::Load(const std::string& path) {
  std::lock_guard lock(m_mutex);
  m_jobs.push_back(Job{path, std::nullopt, false});
  m_wake.notify_one();
}

void RenderWorker::Render(const RenderRequest& request) {
  std::lock_guard lock(m_mutex);
  if (request.kind == RenderRequest::Kind::Preview) {
    m_pendingPreview = request;
  } else {
    m_pendingPreview.reset();
    if (m_running && m_runningKind == RenderRequest::Kind::Preview) m_cancel.store(true);
    m_jobs.push_back(Job{std::nullopt, request, false});
  }
  m_wake.notify_one();
}

void RenderWorker::CancelFinal() {
  std::lock_guard lock(m_mutex);
  if (m_running && m_runningKind == RenderRequest::Kind::Final) m_cancel.store(true);
  for (Job& job : m_jobs)
    if (job.render) job.cancelled = true;
}

bool RenderWorker::Idle() const {
  std::lock_guard lock(m_mutex);
  return !m_running && m_jobs.empty() && !m_pendingPreview;
}

void RenderWorker::Stop() {
  {
    std::lock_guard lock(m_mutex);
    m_stop = true;
    m_jobs.clear();
    m_pendingPreview.reset();
    m_cancel.store(true);
    m_wake.notify_one();
  }
  if (m_thread.joinable()) m_thread.join();
}

void RenderWorker::Run() {
  // The devices are released on this thread, before the window goes.
  struct Release {
    Session& session;
    ~Release() { session.Shutdown(); }
  } release{m_session};
  for (;;) {
    Job job;
    {
      std::unique_lock lock(m_mutex);
      m_wake.wait(lock, [&] { return m_stop || !m_jobs.empty() || m_pendingPreview; });
      if (m_stop) return;
      // Loads and final renders keep their order; a preview waits behind them.
      if (!m_jobs.empty()) {
        job = std::move(m_jobs.front());
        m_jobs.pop_front();
      } else {
        job.render = std::move(m_pendingPreview);
        m_pendingPreview.reset();
      }
      m_running = true;
      m_runningKind.reset();
      if (job.render) m_runningKind = job.render->kind;
      m_cancel.store(job.cancelled);
    }
    std::optional<LoadResult> loaded;
    std::optional<RenderResult> rendered;
    if (job.load) loaded = DoLoad(*job.load);
    else rendered = DoRender(*job.render);
    {
      std::lock_guard lock(m_mutex);
      m_running = false;
      m_runningKind.reset();
      if (m_stop) return;
    }
    if (loaded && m_callbacks.loaded) m_callbacks.loaded(std::move(*loaded));
    if (rendered && m_callbacks.rendered) m_callbacks.rendered(std::move(*rendered));
  }
}

LoadResult RenderWorker::DoLoad(const std::string& path) {
  LoadResult r;
  r.path = path;
  const auto start = Clock::now();
  try {
    ObjLoadReport report = m_session.LoadObj(path);
    const Scene& scene = m_session.GetScene();
    r.stats = scene.Stats();
    r.bounds = scene.WorldBounds();
    r.warnings = static_cast<uint32_t>(report.warnings.size());
  } catch (const std::bad_alloc&) {
    r.error = "out of memory while loading '" + path + "'";
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.seconds = SecondsSince(start);
  return r;
}

RenderResult RenderWorker::DoRender(const RenderRequest& request) {
  RenderResult r;
  r.request = request;
  const auto start = Clock::now();
  try {
    if (m_cancel.load()) {
      r.cancelled = true;
      r.seconds = SecondsSince(start);
      return r;
    }
    // Only what changed reaches the device: a camera or light edit uploads
    // no geometry (the session's change tracking).
    Scene& scene = m_session.EditScene();
    scene.SetCamera(request.camera);
    Light light = request.light;
    if (request.autoIntensity) light.intensity = AutoPointIntensity(light.position, scene.WorldBounds());
    scene.SetLights(std::span(&light, 1));
    scene.SetWorldColor(request.world);
    m_session.Open(request.device);
    for (const DeviceInfo& d : m_session.Devices()) r.deviceName += (r.deviceName.empty() ? "" : " + ") + d.name;
    if (m_cancel.load()) {
      r.cancelled = true;
    } else {
      // The worker's own flag is passed on after each launch, so a cancel of
      // a job that is about to start stops it too.
      Frame frame = m_session.Render(request.settings, [&](float fraction) {
        if (m_cancel.load()) m_session.Cancel();
        if (m_callbacks.progress) m_callbacks.progress(request.id, fraction);
      });
      r.cancelled = !frame.complete;
      if (!r.cancelled) r.frame = std::make_shared<const Frame>(std::move(frame));
    }
  } catch (const std::bad_alloc&) {
    r.error = "out of memory for a " + std::to_string(request.settings.width) + " x " +
              std::to_string(request.settings.height) + " render";
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.seconds = SecondsSince(start);
  return r;
}

}  // namespace rg::wx
