// SPDX-License-Identifier: LGPL-3.0-or-later
// The one thread that calls the core: loads scenes and renders through the
// app's render session, one job at a time, so the window never waits on a
// BVH build, a kernel compile or a render.
#pragma once

#include <rendergirl/session.h>
#include <rendergirl/scene.h>
#include <rendergirl/settings.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace rg::wx {

/// Everything one render needs; the worker applies it to the scene first.
struct RenderRequest {
  /// A quick preview while the camera moves, or the render the user asked for.
  enum class Kind { Preview, Final };
  Kind kind = Kind::Final;
  uint64_t id = 0;
  Camera camera;
  Light light;
  bool autoIntensity = true;  ///< scale the light as the console does for a light without intensity
  Vec3 world{0.05f, 0.05f, 0.05f};
  RenderSettings settings;
  std::string device;  ///< spec for Session::Open ("" = first GPU, else CPU)
};

/// The outcome of a render job.
struct RenderResult {
  RenderRequest request;
  std::shared_ptr<const Frame> frame;  ///< null on error
  std::string error;                   ///< empty on success
  bool cancelled = false;
  double seconds = 0.0;   ///< wall time of the whole job (device, BVH, render)
  std::string deviceName;
};

/// The outcome of loading an OBJ.
struct LoadResult {
  std::string path;
  std::string error;  ///< empty on success
  SceneStats stats;
  Bounds bounds;
  uint32_t warnings = 0;
  double seconds = 0.0;
};

/// Runs jobs on one thread. Results and progress arrive through the callbacks,
/// called on the worker thread: the receiver hands them to the UI thread.
class RenderWorker {
 public:
  /// Called on the worker thread.
  struct Callbacks {
    std::function<void(LoadResult)> loaded;
    std::function<void(RenderResult)> rendered;
    std::function<void(uint64_t id, float fraction)> progress;
  };

  explicit RenderWorker(Callbacks callbacks);
  ~RenderWorker();
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  /// Queues an OBJ load (the previous scene stays if it fails).
  void Load(const std::string& path);
  /// Queues a render. A final render cancels a running preview and drops a
  /// queued one; a preview replaces the queued preview.
  void Render(const RenderRequest& request);
  /// Stops the final render in progress after its current launch.
  void CancelFinal();
  /// True when no job runs or waits. A job's callback is called after the
  /// worker went idle, so the receiver sees the state that follows it.
  bool Idle() const;
  /// Cancels what runs, drops what waits and joins the thread. Idempotent.
  void Stop();

 private:
  struct Job {
    std::optional<std::string> load;
    std::optional<RenderRequest> render;
    bool cancelled = false;  ///< cancelled while it waited
  };
  void Run();
  LoadResult DoLoad(const std::string& path);
  RenderResult DoRender(const RenderRequest& request);

  Callbacks m_callbacks;
  mutable std::mutex m_mutex;
  std::condition_variable m_wake;
  std::deque<Job> m_jobs;
  std::optional<RenderRequest> m_pendingPreview;
  bool m_running = false;  ///< a job is executing
  std::optional<RenderRequest::Kind> m_runningKind;
  bool m_stop = false;
  std::atomic<bool> m_cancel{false};  ///< the running job should stop
  Session m_session;  ///< used by the worker thread only (Cancel() from any)
  std::thread m_thread;
};

}  // namespace rg::wx
