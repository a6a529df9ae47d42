// SPDX-License-Identifier: LGPL-3.0-or-later
#include <rendergirl/error.h>
#include <rendergirl/facades.h>
#include <rendergirl/renderer.h>

namespace rg {

Session& SharedSession() {
  static Session* session = new Session();
  return *session;
}

SceneManager& SceneManager::Get() {
  static SceneManager instance;
  return instance;
}

void SceneManager::Initialize() {
  std::lock_guard lock(m_mutex);
  m_initialized = true;
}

void SceneManager::Shutdown() {
  std::lock_guard lock(m_mutex);
  if (!m_initialized) return;
  SharedSession().ClearScene();
  m_initialized = false;
}

bool SceneManager::IsInitialized() const {
  std::lock_guard lock(m_mutex);
  return m_initialized;
}

Scene& SceneManager::GetScene() {
  std::lock_guard lock(m_mutex);
  if (!m_initialized) throw Error("SceneManager is not initialized (call Initialize() first)");
  return SharedSession().EditScene();
}

ObjLoadReport SceneManager::LoadObj(const std::string& path) {
  {
    std::lock_guard lock(m_mutex);
    if (!m_initialized) throw Error("SceneManager is not initialized (call Initialize() first)");
  }
  return SharedSession().LoadObj(path);
}

RenderGirlShared& RenderGirlShared::Get() {
  static RenderGirlShared* instance = new RenderGirlShared();
  return *instance;
}

void RenderGirlShared::Initialize(const std::string& deviceSpec) {
  SharedSession().Open(deviceSpec);
  std::lock_guard lock(m_mutex);
  m_initialized = true;
}

void RenderGirlShared::Shutdown() {
  SharedSession().Shutdown();
  std::lock_guard lock(m_mutex);
  m_initialized = false;
}

bool RenderGirlShared::IsInitialized() const {
  std::lock_guard lock(m_mutex);
  return m_initialized;
}

Renderer& RenderGirlShared::GetRenderer() {
  std::lock_guard lock(m_mutex);
  if (!m_initialized) throw Error("RenderGirlShared is not initialized (call Initialize() first)");
  return SharedSession().GetRenderer();
}

Frame RenderGirlShared::Render(const RenderSettings& settings, const ProgressFn& progress) {
  {
    std::lock_guard lock(m_mutex);
    if (!m_initialized) throw Error("RenderGirlShared is not initialized (call Initialize() first)");
  }
  return SharedSession().Render(settings, progress);
}

void RenderGirlShared::Cancel() {
  SharedSession().Cancel();
}

float RenderGirlShared::Progress() const {
  return SharedSession().Progress();
}

}  // namespace rg
