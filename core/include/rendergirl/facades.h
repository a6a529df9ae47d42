// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/obj_loader.h>
#include <rendergirl/renderer.h>
#include <rendergirl/scene.h>
#include <rendergirl/snapshot.h>

#include <memory>
#include <mutex>

namespace rg {

/// Singleton facade over one rg::Scene and its SnapshotBuilder, as the 2016
/// design has it. Front ends use it; tests use Scene directly.
class SceneManager {
 public:
  /// The process-wide instance.
  static SceneManager& Get();
  /// Creates the scene. Idempotent.
  void Initialize();
  /// Drops the scene and cached BVHs. Idempotent.
  void Shutdown();
  /// True between Initialize() and Shutdown().
  bool IsInitialized() const;
  /// The scene; throws rg::Error when not initialized.
  Scene& GetScene();
  /// Clears the scene and loads an OBJ into it.
  ObjLoadReport LoadObj(const std::string& path);
  /// Builds or reuses the acceleration structures for `mode` (spatial splits:
  /// SnapshotBuilder::Build).
  SceneSnapshot Snapshot(BvhMode mode, bool spatialSplits = false);

 private:
  SceneManager() = default;
  mutable std::mutex m_mutex;
  std::unique_ptr<Scene> m_scene;
  std::unique_ptr<SnapshotBuilder> m_builder;
};

/// Singleton facade over one rg::Renderer. Render() may run on a worker thread
/// while another thread calls Cancel() or reads Progress(); Shutdown() and
/// Initialize() from another thread cancel that render and wait for it. After
/// an OpenCL failure (e.g. a lost device) the next Render() reopens the device.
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
  /// The renderer; throws rg::Error when not initialized.
  Renderer& GetRenderer();
  /// Renders SceneManager's scene with its camera (or one framing the scene)
  /// and its lights (or rg::DefaultLight when it has none).
  Frame Render(const RenderSettings& settings, const ProgressFn& progress = {});
  /// Asks the render in progress to stop.
  void Cancel();
  /// Fraction done of the render in progress (0 when idle).
  float Progress() const;

 private:
  RenderGirlShared() = default;
  mutable std::mutex m_mutex;
  std::mutex m_renderMutex;  ///< held by Render(); taken before m_mutex, never after
  std::unique_ptr<Renderer> m_renderer;
  std::string m_deviceSpec;
  std::atomic<float> m_progress{0.0f};
};

}  // namespace rg
