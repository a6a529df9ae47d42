// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/obj_loader.h>
#include <rendergirl/render_types.h>
#include <rendergirl/scene.h>
#include <rendergirl/session.h>

#include <mutex>

namespace rg {

/// The process-wide render session behind the two singletons of the 2016
/// design. Never destroyed: at process exit the ICD loader may already be
/// gone, so OpenCL objects not released by Shutdown() are left to the OS.
Session& SharedSession();

/// Singleton facade over the shared session's scene, as the 2016 design has
/// it. Front ends may use it or a Session of their own; tests use Scene directly.
class SceneManager {
 public:
  /// The process-wide instance.
  static SceneManager& Get();
  /// Makes the scene usable. Idempotent.
  void Initialize();
  /// Empties the scene and makes it unusable until Initialize(). Idempotent.
  void Shutdown();
  /// True between Initialize() and Shutdown().
  bool IsInitialized() const;
  /// The shared session's scene; throws rg::Error when not initialized.
  Scene& GetScene();
  /// Replaces the scene with an OBJ file's; a failed load keeps the previous scene.
  ObjLoadReport LoadObj(const std::string& path);

 private:
  SceneManager() = default;
  mutable std::mutex m_mutex;
  bool m_initialized = false;
};

/// Singleton facade over the shared session's devices and renders. Render()
/// may run on a worker thread while another thread calls Cancel() or reads
/// Progress(); Shutdown() and Initialize() from another thread cancel that
/// render and wait for it. After an OpenCL failure (e.g. a lost device) the
/// next Render() reopens the device.
class RenderGirlShared {
 public:
  /// The process-wide instance.
  static RenderGirlShared& Get();
  /// Opens the device chosen by `deviceSpec`; reopens when it differs. Idempotent.
  void Initialize(const std::string& deviceSpec = {});
  /// Releases every OpenCL object. Idempotent.
  void Shutdown();
  /// True between Initialize() and Shutdown().
  bool IsInitialized() const;
  /// The session's renderer, for tests and tools; throws rg::Error when not initialized.
  Renderer& GetRenderer();
  /// Renders SceneManager's scene through the shared session (its camera or
  /// one framing the scene, its lights or the default light).
  Frame Render(const RenderSettings& settings, const ProgressFn& progress = {});
  /// Asks the render in progress to stop.
  void Cancel();
  /// Fraction done of the render in progress (0 when idle).
  float Progress() const;

 private:
  RenderGirlShared() = default;
  mutable std::mutex m_mutex;
  bool m_initialized = false;
};

}  // namespace rg
