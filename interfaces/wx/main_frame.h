// SPDX-License-Identifier: LGPL-3.0-or-later
// The RenderGirl window: scene, camera, light and render settings on the
// left, the picture and the log on the right. Every action is a method that
// the menus, buttons and the scripted command line call alike.
#pragma once

#include "command_line.h"
#include "image_export.h"
#include "render_worker.h"

#include <rendergirl/device.h>
#include <rendergirl/log.h>

#include <wx/frame.h>
#include <wx/scrolwin.h>  // wxScrolledWindow is a typedef: no forward declaration
#include <wx/timer.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

class wxButton;
class wxCheckBox;
class wxChoice;
class wxColourPickerCtrl;
class wxFileConfig;
class wxGauge;
class wxSpinCtrl;
class wxSpinCtrlDouble;
class wxStaticText;
class wxTextCtrl;

namespace rg::wx {

class ImageView;
struct CameraMove;

/// The main window.
class MainFrame : public wxFrame {
 public:
  /// Builds the window and reads the settings file named by `commandLine`.
  explicit MainFrame(const CommandLine& commandLine);
  ~MainFrame() override;

  /// Runs the command line's steps, one after the other (call once the window is shown).
  void StartScript();
  /// Adds a line to the log pane (UI thread only).
  void AppendLog(LogLevel level, const std::string& text);
  /// 1 when the scripted session had an error, else 0.
  int ExitCode() const { return m_errors > 0 ? 1 : 0; }

 private:
  enum class Wait { None, Load, Render, Progress, Idle, Screenshot };

  // Actions.
  void OpenScene(const std::string& path);
  void StartRender();
  void CancelRender();
  void SaveImage(const std::string& path, std::optional<ImageFormat> chosen);
  void FrameScene();
  void TakeScreenshot(const std::string& path);
  void RequestPreview();

  // Dialogs behind the menus and buttons.
  void OnOpenDialog();
  void OnSaveDialog();
  void OnScreenshotDialog();

  // Worker results, on the UI thread.
  void OnLoaded(const LoadResult& result);
  void OnRendered(const RenderResult& result);
  void OnProgress(uint64_t id, float fraction);
  void OnCameraMove(const CameraMove& move);
  void OnClose(wxCloseEvent& event);

  void BuildControls();
  void BuildMenus();
  RenderRequest BuildRequest(RenderRequest::Kind kind);
  Camera ReadCamera() const;
  void WriteCamera(const Camera& camera);
  RenderSettings ReadSettings() const;
  void ShowError(const std::string& message);
  /// Runs a user action, turning an exception into an error dialog.
  void Try(const std::function<void()>& action);
  void UpdateControls();
  void UpdateAutoIntensity();
  void SelectDevice(const std::string& spec);
  bool CaptureWindow(const std::string& path);
  void LoadSettings();
  void SaveSettings();

  // Scripted session.
  void RunScript();
  void ApplyStep(const ScriptStep& step);
  void ScriptEvent(Wait what);
  void FinishScript();

  CommandLine m_commandLine;
  std::unique_ptr<wxFileConfig> m_config;
  std::unique_ptr<RenderWorker> m_worker;

  // Controls.
  wxScrolledWindow* m_side = nullptr;
  wxStaticText* m_sceneInfo = nullptr;
  wxTextCtrl* m_cameraPos = nullptr;
  wxTextCtrl* m_cameraTarget = nullptr;
  wxTextCtrl* m_cameraUp = nullptr;
  wxSpinCtrlDouble* m_fov = nullptr;
  wxButton* m_frameButton = nullptr;
  wxTextCtrl* m_lightPos = nullptr;
  wxColourPickerCtrl* m_lightColour = nullptr;
  wxSpinCtrlDouble* m_intensity = nullptr;
  wxCheckBox* m_autoIntensity = nullptr;
  wxColourPickerCtrl* m_worldColour = nullptr;
  wxSpinCtrl* m_width = nullptr;
  wxSpinCtrl* m_height = nullptr;
  wxSpinCtrl* m_spp = nullptr;
  wxSpinCtrl* m_maxDepth = nullptr;
  wxChoice* m_bvh = nullptr;
  wxCheckBox* m_spatialSplits = nullptr;
  wxChoice* m_device = nullptr;
  wxButton* m_renderButton = nullptr;
  wxButton* m_cancelButton = nullptr;
  wxButton* m_saveButton = nullptr;
  wxGauge* m_gauge = nullptr;
  wxStaticText* m_elapsed = nullptr;
  ImageView* m_view = nullptr;
  wxTextCtrl* m_log = nullptr;
  wxTimer m_elapsedTimer;

  // Colours as exact linear values; the pickers show their nearest 8-bit sRGB.
  Vec3 m_lightColourLinear{1.0f, 1.0f, 1.0f};
  Vec3 m_worldLinear{0.05f, 0.05f, 0.05f};
  std::vector<DeviceInfo> m_devices;
  std::vector<std::string> m_deviceSpecs;  ///< one per m_device entry

  // State.
  bool m_sceneLoaded = false;
  bool m_loading = false;
  std::string m_scenePath;
  Bounds m_bounds;
  bool m_rendering = false;           ///< a final render is queued or running
  uint64_t m_nextId = 1;
  uint64_t m_finalId = 0;
  uint64_t m_previewId = 0;
  std::chrono::steady_clock::time_point m_renderStart;
  std::shared_ptr<const Frame> m_lastFrame;  ///< the last complete final render
  std::string m_openDir, m_saveDir;
  int m_saveFormat = 0;

  // Scripted session.
  size_t m_nextStep = 0;
  bool m_scriptActive = false;
  bool m_inScript = false;
  Wait m_wait = Wait::None;
  int m_errors = 0;
  std::unique_ptr<wxTimer> m_screenshotTimer;
};

}  // namespace rg::wx
