// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/facades.h>

namespace rg {

SceneManager& SceneManager::Get() {
  static SceneManager instance;
  return instance;
}

void SceneManager::Initialize() {
  std::lock_guard lock(m_mutex);
  if (!m_scene) m_scene = std::make_unique<Scene>();
  if (!m_builder) m_builder = std::make_unique<SnapshotBuilder>();
}

void SceneManager::Shutdown() {
  std::lock_guard lock(m_mutex);
  m_builder.reset();
  m_scene.reset();
}

bool SceneManager::IsInitialized() const {
  std::lock_guard lock(m_mutex);
  return m_scene != nullptr;
}

Scene& SceneManager::GetScene() {
  std::lock_guard lock(m_mutex);
  if (!m_scene) throw Error("SceneManager is not initialized (call Initialize() first)");
  return *m_scene;
}

ObjLoadReport SceneManager::LoadObj(const std::string& path) {
  std::lock_guard lock(m_mutex);
  if (!m_scene) throw Error("SceneManager is not initialized (call Initialize() first)");
  // Load into a fresh scene so a failed load leaves the previous one intact.
  auto fresh = std::make_unique<Scene>();
  ObjLoadReport report = rg::LoadObj(path, *fresh);
  m_scene = std::move(fresh);
  return report;
}

SceneSnapshot SceneManager::Snapshot(BvhMode mode, bool spatialSplits) {
  std::lock_guard lock(m_mutex);
  if (!m_scene) throw Error("SceneManager is not initialized (call Initialize() first)");
  return m_builder->Build(*m_scene, mode, spatialSplits);
}

RenderGirlShared& RenderGirlShared::Get() {
  // Never destroyed: at process exit the ICD loader may already be gone, so
  // OpenCL objects not released by Shutdown() are left to the OS.
  static RenderGirlShared* instance = new RenderGirlShared();
  return *instance;
}

void RenderGirlShared::Initialize(const std::string& deviceSpec) {
  {
    std::lock_guard lock(m_mutex);
    if (m_renderer && m_renderer->IsOpen() && m_deviceSpec == deviceSpec) return;
    if (m_renderer) m_renderer->Cancel();
  }
  // Waits for a render on another thread (cancelled above) to let go of the renderer.
  std::lock_guard renderLock(m_renderMutex);
  std::lock_guard lock(m_mutex);
  if (m_renderer && m_renderer->IsOpen() && m_deviceSpec == deviceSpec) return;
  auto renderer = std::make_unique<Renderer>();
  renderer->Open(deviceSpec);
  if (m_renderer) m_renderer->Shutdown();
  m_renderer = std::move(renderer);
  m_deviceSpec = deviceSpec;
}

void RenderGirlShared::Shutdown() {
  {
    std::lock_guard lock(m_mutex);
    if (m_renderer) m_renderer->Cancel();
  }
  std::lock_guard renderLock(m_renderMutex);
  std::lock_guard lock(m_mutex);
  if (m_renderer) m_renderer->Shutdown();
  m_renderer.reset();
  m_deviceSpec.clear();
}

bool RenderGirlShared::IsInitialized() const {
  std::lock_guard lock(m_mutex);
  return m_renderer != nullptr;
}

Renderer& RenderGirlShared::GetRenderer() {
  std::lock_guard lock(m_mutex);
  if (!m_renderer) throw Error("RenderGirlShared is not initialized (call Initialize() first)");
  return *m_renderer;
}

Frame RenderGirlShared::Render(const RenderSettings& settings, const ProgressFn& progress) {
  // One render at a time; Shutdown() and Initialize() wait for it, so the
  // renderer cannot be destroyed under a worker thread.
  std::lock_guard renderLock(m_renderMutex);
  Renderer& renderer = GetRenderer();
  // The renderer releases the device when OpenCL fails mid-render (a lost
  // device); the next render opens it again.
  if (!renderer.IsOpen()) {
    std::lock_guard lock(m_mutex);
    renderer.Open(m_deviceSpec);
  }
  SceneManager& sm = SceneManager::Get();
  ValidateSettings(settings);
  SceneSnapshot snapshot = sm.Snapshot(settings.bvh, settings.spatialSplits);
  Scene& scene = sm.GetScene();
  Camera camera = scene.HasCamera()
                      ? scene.GetCamera()
                      : FrameBounds(snapshot.bounds, 45.0f, static_cast<float>(settings.width) / settings.height);
  // As the console does: a scene without lights gets the default light.
  if (snapshot.lights.empty()) snapshot.lights.push_back(ToDeviceLight(DefaultLight(camera, snapshot.bounds)));
  m_progress.store(0.0f);
  Frame frame = renderer.Render(snapshot, camera, settings, [&](float f) {
    m_progress.store(f);
    if (progress) progress(f);
  });
  return frame;
}

void RenderGirlShared::Cancel() {
  std::lock_guard lock(m_mutex);
  if (m_renderer) m_renderer->Cancel();
}

float RenderGirlShared::Progress() const { return m_progress.load(); }

}  // namespace rg
