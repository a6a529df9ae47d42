// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/device.h>
#include <rendergirl/frame.h>
#include <rendergirl/obj_loader.h>
#include <rendergirl/render_types.h>
#include <rendergirl/scene.h>
#include <rendergirl/settings.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace rg {

class Renderer;

/// What a session's caches saved, counted since the session was made: tests
/// assert on these that a re-render redoes only what changed.
struct SessionCounters {
  uint64_t renders = 0;          ///< renders that reached a device
  uint64_t bottomBuilds = 0;     ///< bottom-level BVHs built (a mesh's, or the merged level)
  uint64_t topBuilds = 0;        ///< top levels built
  UploadBytes uploaded;          ///< scene bytes sent to devices, by group
  uint64_t meshesExported = 0;   ///< meshes added or given new geometry (Scene::MeshWrites)
};

/// One render session: the scene, its snapshot with change tracking, the
/// renderer on the open devices, and the defaults a render falls back on (a
/// camera framing the scene, a light when the scene has none). Every front
/// end renders through one: the console, the desktop app, the Python module
/// and the seed's singletons (RenderGirlShared, SceneManager).
///
/// Edits go through Scene's methods (EditScene()), whose per-category
/// versions let the next render rebuild and upload only what changed: an
/// unchanged re-render builds nothing and uploads nothing; a camera change
/// uploads no geometry; a moved instance rebuilds the top level only; a
/// material edit uploads the material table only.
///
/// Threads: Cancel() and Progress() may be called from any thread at any
/// time. Every other method takes the session's lock, so a method called
/// while a render runs on another thread waits for it (Shutdown(), Open() and
/// LoadObj() cancel it first). Any of them called from inside a render's
/// progress callback, on the render's own thread, throws rg::Error instead of
/// waiting for itself.
class Session {
 public:
  Session();
  /// Releases every OpenCL object (see Shutdown()).
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Opens the device(s) `spec` names (see Renderer::Open); reopens only when
  /// the spec differs or the device was lost. Cancels and waits for a render
  /// in progress first.
  void Open(const std::string& spec = {});
  /// True while a device is open.
  bool IsOpen() const;
  /// The open devices, in render order (empty when closed).
  std::vector<DeviceInfo> Devices() const;
  /// "NAME" on one device, "N devices (A + B)" on several.
  std::string DeviceLabel() const;
  /// True when the open devices' programs came from the on-disk cache.
  bool KernelsFromCache() const;
  /// Treats each device as having at most `bytes` of memory (0: as reported).
  void SetMemoryLimit(uint64_t bytes);
  /// How frames are shared among several devices (see Renderer::SetDeviceSplit).
  void SetDeviceSplit(DeviceSplit split);
  /// Releases every OpenCL object; the scene stays. Idempotent.
  void Shutdown();

  /// The scene, for reading.
  const Scene& GetScene() const;
  /// The scene, for edits; its versions tell the next render what changed.
  /// Do not keep the reference across LoadObj() or ClearScene(), and do not
  /// use it while another thread may render: Edit() is for that.
  Scene& EditScene();
  /// Runs `edit` on the scene under the session's lock, so it waits for a
  /// render running on another thread instead of racing it.
  void Edit(const std::function<void(Scene&)>& edit);
  /// Replaces the scene with an OBJ file's contents (see rg::LoadObj for
  /// `options`); a load that throws leaves the previous scene as it was.
  ObjLoadReport LoadObj(const std::string& path, const ObjLoadOptions& options = {});
  /// Empties the scene (the devices stay open).
  void ClearScene();

  /// A camera framing the scene's bounds from +Z (the camera contract's default).
  Camera FrameScene(float fovYDeg, float aspect) const;
  /// The camera a render with `settings` uses: the scene's, else FrameScene(45, aspect).
  Camera RenderCamera(const RenderSettings& settings) const;
  /// The lights a render from `camera` uses: the scene's, else one
  /// DefaultLight (none when SetDefaultLight(false)).
  std::vector<Light> RenderLights(const Camera& camera) const;
  /// Whether a scene without lights gets the default light (the default: yes,
  /// as the console and the desktop app want). Blender's scenes turn it off:
  /// a Blender scene without lights is lit by its world only, as in Cycles.
  void SetDefaultLight(bool on);

  /// Brings the snapshot up to date for `settings` (building what changed)
  /// without rendering; returns the BVH figures (stats of this call's work).
  BvhStats Prepare(const RenderSettings& settings);
  /// Renders the scene with RenderCamera() and RenderLights(). Validates the
  /// settings before any work; on Cancel() returns the samples finished so
  /// far with Frame::complete false. Reopens a device lost by an earlier render.
  Frame Render(const RenderSettings& settings, const ProgressFn& progress = {});
  /// The same render into `frame`, reusing its buffers (animation, benchmarks).
  void Render(const RenderSettings& settings, Frame& frame, const ProgressFn& progress = {});
  /// Times `repeat` launches of closest-hit primary rays without shading (after
  /// one warm-up); returns per-launch kernel milliseconds.
  std::vector<double> TimeTraceOnly(const RenderSettings& settings, uint32_t repeat);
  /// Asks the render in progress to stop after its current launch, or the next
  /// render to stop at once when none is in progress.
  void Cancel();
  /// Forgets a Cancel() that no render has consumed yet (any thread).
  void ResetCancel();
  /// Fraction done of the render in progress (0 when idle).
  float Progress() const;
  /// Figures of the last render.
  RenderStats LastStats() const;
  /// Figures of the last snapshot update (Prepare() or Render()).
  BvhStats LastBvhStats() const;
  /// What the caches saved so far (see SessionCounters).
  SessionCounters Counters() const;
  /// The renderer itself, for tests and tools that trace rays directly; front
  /// ends render through Render().
  Renderer& GetRenderer();

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace rg
