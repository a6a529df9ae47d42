// SPDX-License-Identifier: LGPL-3.0-or-later
#include "main_frame.h"

#include "camera_control.h"
#include "image_view.h"

#include <rendergirl/defaults.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>
#include <rendergirl/limits.h>
#include <rendergirl/parse.h>

#include <fmt/format.h>
#include <wx/button.h>
#include <wx/checkbox.h>
#include <wx/choice.h>
#include <wx/clrpicker.h>
#include <wx/dcmemory.h>
#include <wx/dcscreen.h>
#include <wx/filedlg.h>
#include <wx/filename.h>
#include <wx/fileconf.h>
#include <wx/gauge.h>
#include <wx/log.h>
#include <wx/menu.h>
#include <wx/msgdlg.h>
#include <wx/generic/msgdlgg.h>  // after wx/msgdlg.h, which it builds on
#include <wx/scrolwin.h>
#include <wx/sizer.h>
#include <wx/spinctrl.h>
#include <wx/statbox.h>
#include <wx/stattext.h>
#include <wx/statusbr.h>
#include <wx/textctrl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace rg::wx {
namespace {

constexpr int kPreviewMaxSide = 256;
constexpr int kGaugeRange = 1000;
const char* const kBvhNames[] = {"sah", "ordered", "wide", "paper"};
const char* const kSaveWildcard =
    "PNG image (*.png)|*.png|JPEG image (*.jpg)|*.jpg;*.jpeg|BMP image (*.bmp)|*.bmp|OpenEXR, linear float "
    "(*.exr)|*.exr";
constexpr ImageFormat kSaveFormats[] = {ImageFormat::Png, ImageFormat::Jpeg, ImageFormat::Bmp, ImageFormat::Exr};

std::string ToUtf8(const wxString& s) { return std::string(s.utf8_str()); }
wxString FromUtf8(const std::string& s) { return wxString::FromUTF8(s.c_str()); }

wxColour ToPicker(Vec3 linear) {
  auto byte = [](float v) { return static_cast<unsigned char>(std::lround(LinearToSrgb(v) * 255.0f)); };
  return {byte(linear.x), byte(linear.y), byte(linear.z)};
}

Vec3 FromPicker(const wxColour& c) {
  return {SrgbToLinear(c.Red() / 255.0f), SrgbToLinear(c.Green() / 255.0f), SrgbToLinear(c.Blue() / 255.0f)};
}

long ParseInteger(const std::string& option, const std::string& text, long lo, long hi) {
  size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw Error(fmt::format("--{}: '{}' is not a whole number", option, text));
  if (v < lo || v > hi) throw Error(fmt::format("--{}: {} is out of range [{}, {}]", option, v, lo, hi));
  return v;
}

double ParseNumber(const std::string& option, const std::string& text, double lo, double hi) {
  const double v = ParseFloat("--" + option, text);
  if (v < lo || v > hi) throw Error(fmt::format("--{}: {} is out of range [{}, {}]", option, v, lo, hi));
  return v;
}

// The spin controls hold ints; the core's limits fit.
constexpr int kMaxSide = static_cast<int>(kMaxImageSide);
constexpr int kMaxSpp = static_cast<int>(kMaxSamplesPerPixel);
constexpr int kMaxBounces = static_cast<int>(kMaxDepth);

// A titled box around a two-column grid of labels and controls.
wxStaticBoxSizer* Group(wxWindow* parent, const wxString& title, wxFlexGridSizer*& grid) {
  auto* box = new wxStaticBoxSizer(wxVERTICAL, parent, title);
  grid = new wxFlexGridSizer(2, wxSize(6, 4));
  grid->AddGrowableCol(1, 1);
  box->Add(grid, 1, wxEXPAND | wxALL, 4);
  return box;
}

// One label and its control in such a grid.
void Row(wxFlexGridSizer* grid, wxWindow* parent, const wxString& label, wxWindow* control) {
  grid->Add(new wxStaticText(parent, wxID_ANY, label), 0, wxALIGN_CENTER_VERTICAL);
  grid->Add(control, 1, wxEXPAND);
}

}  // namespace

MainFrame::MainFrame(const CommandLine& commandLine)
    : wxFrame(nullptr, wxID_ANY, "RenderGirl", wxDefaultPosition, wxSize(1180, 780)),
      m_commandLine(commandLine),
      m_elapsedTimer(this) {
  const std::string configPath = m_commandLine.configPath.empty() ? DefaultConfigPath() : m_commandLine.configPath;
  wxFileName::Mkdir(wxFileName(FromUtf8(configPath)).GetPath(), wxS_DIR_DEFAULT, wxPATH_MKDIR_FULL);
  m_config = std::make_unique<wxFileConfig>("rendergirl-wx", "RenderGirl", FromUtf8(configPath), wxEmptyString,
                                            wxCONFIG_USE_LOCAL_FILE);
  try {
    m_devices = ListDevices();
  } catch (const std::exception& e) {
    m_devices.clear();
    AppendLog(LogLevel::Warning, std::string("cannot list OpenCL devices: ") + e.what());
  }
  BuildMenus();
  BuildControls();
  CreateStatusBar(2);
  SetStatusText("Open an OBJ file to begin");
  LoadSettings();
  UpdateControls();

  Bind(wxEVT_CLOSE_WINDOW, &MainFrame::OnClose, this);
  Bind(wxEVT_TIMER, [this](wxTimerEvent&) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_renderStart).count();
    m_elapsed->SetLabel(wxString::Format("Elapsed %.1f s", s));
  }, m_elapsedTimer.GetId());

  // The worker's callbacks run on its thread: each hands its result to the UI
  // thread and touches nothing else.
  RenderWorker::Callbacks callbacks;
  callbacks.loaded = [this](LoadResult r) { CallAfter([this, r] { OnLoaded(r); }); };
  callbacks.rendered = [this](RenderResult r) { CallAfter([this, r] { OnRendered(r); }); };
  callbacks.progress = [this](uint64_t id, float f) { CallAfter([this, id, f] { OnProgress(id, f); }); };
  m_worker = std::make_unique<RenderWorker>(std::move(callbacks));
  AppendLog(LogLevel::Info, fmt::format("settings file: {}", configPath));
}

MainFrame::~MainFrame() {
  if (m_worker) m_worker->Stop();
}

void MainFrame::BuildMenus() {
  auto* file = new wxMenu;
  file->Append(wxID_OPEN, "&Open OBJ...\tCtrl+O");
  file->Append(wxID_SAVE, "&Save image...\tCtrl+S");
  const int screenshotId = wxWindow::NewControlId();
  file->Append(screenshotId, "Save window &screenshot...");
  file->AppendSeparator();
  file->Append(wxID_EXIT, "&Quit\tCtrl+Q");
  auto* render = new wxMenu;
  const int renderId = wxWindow::NewControlId(), cancelId = wxWindow::NewControlId(),
            frameId = wxWindow::NewControlId();
  render->Append(renderId, "&Render\tF5");
  render->Append(cancelId, "&Cancel\tEsc");
  render->Append(frameId, "&Frame scene\tCtrl+F");
  auto* help = new wxMenu;
  help->Append(wxID_ABOUT, "&About");
  auto* bar = new wxMenuBar;
  bar->Append(file, "&File");
  bar->Append(render, "&Render");
  bar->Append(help, "&Help");
  SetMenuBar(bar);

  Bind(wxEVT_MENU, [this](wxCommandEvent&) { OnOpenDialog(); }, wxID_OPEN);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) { OnSaveDialog(); }, wxID_SAVE);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) { OnScreenshotDialog(); }, screenshotId);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) { Close(); }, wxID_EXIT);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) { Try([this] { StartRender(); }); }, renderId);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) { CancelRender(); }, cancelId);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) { Try([this] { FrameScene(); }); }, frameId);
  Bind(wxEVT_MENU, [this](wxCommandEvent&) {
    wxMessageBox("RenderGirl: an OpenCL raytracer for final-frame rendering.\nLGPL-3.0-or-later.", "About RenderGirl",
                 wxOK | wxICON_INFORMATION, this);
  }, wxID_ABOUT);
}

void MainFrame::BuildControls() {
  auto* root = new wxPanel(this);
  auto* side = new wxScrolledWindow(root, wxID_ANY, wxDefaultPosition, wxSize(360, -1), wxVSCROLL);
  m_side = side;
  side->SetScrollRate(0, 12);
  auto* sideSizer = new wxBoxSizer(wxVERTICAL);
  wxFlexGridSizer* grid = nullptr;

  auto* scene = new wxStaticBoxSizer(wxVERTICAL, side, "Scene");
  auto* openButton = new wxButton(scene->GetStaticBox(), wxID_ANY, "Open OBJ...");
  m_sceneInfo = new wxStaticText(scene->GetStaticBox(), wxID_ANY, "No scene loaded");
  scene->Add(openButton, 0, wxALL, 4);
  scene->Add(m_sceneInfo, 0, wxEXPAND | wxALL, 4);
  sideSizer->Add(scene, 0, wxEXPAND | wxALL, 4);

  auto* camera = Group(side, "Camera", grid);
  wxWindow* p = camera->GetStaticBox();
  m_cameraPos = new wxTextCtrl(p, wxID_ANY, "0, 0, 1", wxDefaultPosition, wxDefaultSize, wxTE_PROCESS_ENTER);
  m_cameraTarget = new wxTextCtrl(p, wxID_ANY, "0, 0, 0", wxDefaultPosition, wxDefaultSize, wxTE_PROCESS_ENTER);
  m_cameraUp = new wxTextCtrl(p, wxID_ANY, "0, 1, 0", wxDefaultPosition, wxDefaultSize, wxTE_PROCESS_ENTER);
  m_fov = new wxSpinCtrlDouble(p, wxID_ANY, "", wxDefaultPosition, wxDefaultSize, wxSP_ARROW_KEYS, 1.0, 179.0, 45.0,
                               1.0);
  m_fov->SetDigits(2);
  Row(grid, p, "Position", m_cameraPos);
  Row(grid, p, "Target", m_cameraTarget);
  Row(grid, p, "Up", m_cameraUp);
  Row(grid, p, "Field of view", m_fov);
  m_frameButton = new wxButton(p, wxID_ANY, "Frame scene");
  camera->Add(m_frameButton, 0, wxALL, 4);
  auto* hint = new wxStaticText(p, wxID_ANY, "On the picture: drag to orbit, Shift+drag or right drag to pan, wheel "
                                              "or Ctrl+drag to zoom.");
  hint->Wrap(320);
  camera->Add(hint, 0, wxALL, 4);
  sideSizer->Add(camera, 0, wxEXPAND | wxALL, 4);

  auto* light = Group(side, "Light and world", grid);
  p = light->GetStaticBox();
  m_lightPos = new wxTextCtrl(p, wxID_ANY, "0, 1, 1", wxDefaultPosition, wxDefaultSize, wxTE_PROCESS_ENTER);
  m_lightColour = new wxColourPickerCtrl(p, wxID_ANY, *wxWHITE);
  m_intensity = new wxSpinCtrlDouble(p, wxID_ANY, "", wxDefaultPosition, wxDefaultSize, wxSP_ARROW_KEYS, 0.0, 1e12,
                                     3.14159, 1.0);
  m_intensity->SetDigits(3);
  m_autoIntensity = new wxCheckBox(p, wxID_ANY, "Automatic intensity");
  m_autoIntensity->SetValue(true);
  m_worldColour = new wxColourPickerCtrl(p, wxID_ANY, ToPicker(m_worldLinear));
  Row(grid, p, "Point light", m_lightPos);
  Row(grid, p, "Colour", m_lightColour);
  Row(grid, p, "Intensity", m_intensity);
  grid->AddSpacer(0);
  grid->Add(m_autoIntensity);
  Row(grid, p, "World colour", m_worldColour);
  sideSizer->Add(light, 0, wxEXPAND | wxALL, 4);

  auto* settings = Group(side, "Render settings", grid);
  p = settings->GetStaticBox();
  m_width = new wxSpinCtrl(p, wxID_ANY, "", wxDefaultPosition, wxDefaultSize, wxSP_ARROW_KEYS, 1, kMaxSide, 800);
  m_height = new wxSpinCtrl(p, wxID_ANY, "", wxDefaultPosition, wxDefaultSize, wxSP_ARROW_KEYS, 1, kMaxSide, 600);
  m_spp = new wxSpinCtrl(p, wxID_ANY, "", wxDefaultPosition, wxDefaultSize, wxSP_ARROW_KEYS, 1, kMaxSpp, 4);
  m_maxDepth = new wxSpinCtrl(p, wxID_ANY, "", wxDefaultPosition, wxDefaultSize, wxSP_ARROW_KEYS, 0, kMaxBounces, 4);
  m_bvh = new wxChoice(p, wxID_ANY);
  for (const char* name : kBvhNames) m_bvh->Append(name);
  m_bvh->SetSelection(0);
  m_spatialSplits = new wxCheckBox(p, wxID_ANY, "");
  m_spatialSplits->SetToolTip(
      "Cut triangles that straddle a split (SBVH): faster rays in scenes of large overlapping triangles, a slower "
      "build, the same image. Not used by the paper mode.");
  m_device = new wxChoice(p, wxID_ANY);
  m_device->Append("Default (first GPU, else CPU)");
  m_deviceSpecs.push_back("");
  for (const DeviceInfo& d : m_devices) {
    m_device->Append(FromUtf8(fmt::format("{}: {} ({})", d.index, d.name, d.type)));
    m_deviceSpecs.push_back(std::to_string(d.index));
  }
  // One frame split over every device (the core balances the rows among them).
  m_device->Append("All devices");
  m_deviceSpecs.push_back("all");
  m_device->SetSelection(0);
  Row(grid, p, "Width", m_width);
  Row(grid, p, "Height", m_height);
  Row(grid, p, "Samples per pixel", m_spp);
  Row(grid, p, "Max depth", m_maxDepth);
  Row(grid, p, "BVH", m_bvh);
  Row(grid, p, "Spatial splits", m_spatialSplits);
  Row(grid, p, "Device", m_device);
  sideSizer->Add(settings, 0, wxEXPAND | wxALL, 4);

  side->SetSizer(sideSizer);
  side->FitInside();

  // The actions stay in view below the scrolled settings.
  auto* actions = new wxBoxSizer(wxVERTICAL);
  auto* buttons = new wxBoxSizer(wxHORIZONTAL);
  m_renderButton = new wxButton(root, wxID_ANY, "Render");
  m_cancelButton = new wxButton(root, wxID_ANY, "Cancel");
  m_saveButton = new wxButton(root, wxID_ANY, "Save image...");
  buttons->Add(m_renderButton, 1, wxRIGHT, 4);
  buttons->Add(m_cancelButton, 1, wxRIGHT, 4);
  buttons->Add(m_saveButton, 1);
  actions->Add(buttons, 0, wxEXPAND | wxALL, 4);
  m_gauge = new wxGauge(root, wxID_ANY, kGaugeRange);
  m_elapsed = new wxStaticText(root, wxID_ANY, "Idle");
  actions->Add(m_gauge, 0, wxEXPAND | wxLEFT | wxRIGHT, 8);
  actions->Add(m_elapsed, 0, wxEXPAND | wxALL, 8);
  auto* left = new wxBoxSizer(wxVERTICAL);
  left->Add(side, 1, wxEXPAND);
  left->Add(actions, 0, wxEXPAND);

  auto* right = new wxBoxSizer(wxVERTICAL);
  m_view = new ImageView(root, [this](const CameraMove& move) { OnCameraMove(move); });
  m_log = new wxTextCtrl(root, wxID_ANY, "", wxDefaultPosition, wxSize(-1, 130),
                         wxTE_MULTILINE | wxTE_READONLY | wxTE_DONTWRAP);
  right->Add(m_view, 1, wxEXPAND);
  right->Add(m_log, 0, wxEXPAND | wxTOP, 4);
  auto* top = new wxBoxSizer(wxHORIZONTAL);
  top->Add(left, 0, wxEXPAND);
  top->Add(right, 1, wxEXPAND | wxALL, 4);
  root->SetSizer(top);

  openButton->Bind(wxEVT_BUTTON, [this](wxCommandEvent&) { OnOpenDialog(); });
  m_frameButton->Bind(wxEVT_BUTTON, [this](wxCommandEvent&) { Try([this] { FrameScene(); }); });
  m_renderButton->Bind(wxEVT_BUTTON, [this](wxCommandEvent&) { Try([this] { StartRender(); }); });
  m_cancelButton->Bind(wxEVT_BUTTON, [this](wxCommandEvent&) { CancelRender(); });
  m_saveButton->Bind(wxEVT_BUTTON, [this](wxCommandEvent&) { OnSaveDialog(); });

  // Edits of the view's inputs refresh the preview.
  auto preview = [this](wxEvent& e) {
    e.Skip();
    UpdateAutoIntensity();
    RequestPreview();
  };
  for (wxTextCtrl* t : {m_cameraPos, m_cameraTarget, m_cameraUp, m_lightPos}) {
    t->Bind(wxEVT_TEXT_ENTER, preview);
    t->Bind(wxEVT_KILL_FOCUS, preview);
  }
  m_fov->Bind(wxEVT_SPINCTRLDOUBLE, preview);
  m_intensity->Bind(wxEVT_SPINCTRLDOUBLE, preview);
  for (wxSpinCtrl* s : {m_width, m_height, m_maxDepth}) s->Bind(wxEVT_SPINCTRL, preview);
  m_bvh->Bind(wxEVT_CHOICE, [this, preview](wxCommandEvent& e) {
    UpdateControls();
    preview(e);
  });
  m_spatialSplits->Bind(wxEVT_CHECKBOX, preview);
  m_autoIntensity->Bind(wxEVT_CHECKBOX, [this](wxCommandEvent&) {
    UpdateControls();
    UpdateAutoIntensity();
    RequestPreview();
  });
  m_lightColour->Bind(wxEVT_COLOURPICKER_CHANGED, [this](wxColourPickerEvent& e) {
    m_lightColourLinear = FromPicker(e.GetColour());
    RequestPreview();
  });
  m_worldColour->Bind(wxEVT_COLOURPICKER_CHANGED, [this](wxColourPickerEvent& e) {
    m_worldLinear = FromPicker(e.GetColour());
    RequestPreview();
  });
}

void MainFrame::Try(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::exception& e) {
    ShowError(e.what());
  }
}

void MainFrame::UpdateControls() {
  const bool busy = m_rendering || m_loading;
  m_renderButton->Enable(m_sceneLoaded && !busy);
  m_cancelButton->Enable(m_rendering);
  m_saveButton->Enable(m_lastFrame != nullptr);
  m_frameButton->Enable(m_sceneLoaded);
  m_intensity->Enable(!m_autoIntensity->GetValue());
  m_spatialSplits->Enable(kBvhNames[std::max(0, m_bvh->GetSelection())] != std::string_view("paper"));
}

void MainFrame::UpdateAutoIntensity() {
  if (!m_autoIntensity->GetValue() || !m_sceneLoaded) return;
  try {
    const Vec3 pos = ParseVec3("Point light", ToUtf8(m_lightPos->GetValue()));
    m_intensity->SetValue(AutoPointIntensity(pos, m_bounds));
  } catch (const Error&) {
    // The field is checked again, with a message, when a render starts.
  }
}

void MainFrame::AppendLog(LogLevel level, const std::string& text) {
  const std::string line = fmt::format("{}: {}", LogLevelName(level), text);
  if (m_log) m_log->AppendText(FromUtf8(line + "\n"));
  if (m_commandLine.verbose || level >= LogLevel::Warning) std::fprintf(stderr, "%s\n", line.c_str());
}

void MainFrame::ShowError(const std::string& message) {
  ++m_errors;
  AppendLog(LogLevel::Error, message);
  SetStatusText(FromUtf8(message.substr(0, message.find('\n'))));
  if (m_commandLine.quitAfter) {
    // A scripted session shows the dialog too, and closes it itself so the
    // remaining steps run.
    wxGenericMessageDialog dialog(this, FromUtf8(message), "RenderGirl error", wxOK | wxICON_ERROR);
    wxTimer timer;
    timer.Bind(wxEVT_TIMER, [&dialog](wxTimerEvent&) { dialog.EndModal(wxID_OK); });
    timer.StartOnce(300);
    dialog.ShowModal();
    return;
  }
  wxMessageDialog dialog(this, FromUtf8(message), "RenderGirl error", wxOK | wxICON_ERROR);
  dialog.ShowModal();
}

Camera MainFrame::ReadCamera() const {
  Camera c;
  c.position = ParseVec3("Camera position", ToUtf8(m_cameraPos->GetValue()));
  c.target = ParseVec3("Camera target", ToUtf8(m_cameraTarget->GetValue()));
  c.up = ParseVec3("Camera up", ToUtf8(m_cameraUp->GetValue()));
  c.fovYDeg = static_cast<float>(m_fov->GetValue());
  return c;
}

void MainFrame::WriteCamera(const Camera& camera) {
  m_cameraPos->ChangeValue(FromUtf8(FormatVec3(camera.position)));
  m_cameraTarget->ChangeValue(FromUtf8(FormatVec3(camera.target)));
  m_cameraUp->ChangeValue(FromUtf8(FormatVec3(camera.up)));
  m_fov->SetValue(camera.fovYDeg);
}

RenderSettings MainFrame::ReadSettings() const {
  RenderSettings s;
  s.width = static_cast<uint32_t>(m_width->GetValue());
  s.height = static_cast<uint32_t>(m_height->GetValue());
  s.spp = static_cast<uint32_t>(m_spp->GetValue());
  s.maxDepth = static_cast<uint32_t>(m_maxDepth->GetValue());
  s.bvh = ParseBvhMode(kBvhNames[std::max(0, m_bvh->GetSelection())]);
  s.spatialSplits = m_spatialSplits->GetValue();
  return s;
}

RenderRequest MainFrame::BuildRequest(RenderRequest::Kind kind) {
  RenderRequest r;
  r.kind = kind;
  r.id = m_nextId++;
  r.camera = ReadCamera();
  r.settings = ReadSettings();
  ValidateSettings(r.settings);
  // A degenerate camera is refused here, with its reason, before any work.
  ValidateCamera(r.camera, r.settings.width, r.settings.height);
  r.light.type = Light::Type::Point;
  r.light.position = ParseVec3("Point light", ToUtf8(m_lightPos->GetValue()));
  r.light.color = m_lightColourLinear;
  r.light.intensity = static_cast<float>(m_intensity->GetValue());
  r.autoIntensity = m_autoIntensity->GetValue();
  r.world = m_worldLinear;
  const int device = m_device->GetSelection();
  r.device = device >= 0 && static_cast<size_t>(device) < m_deviceSpecs.size() ? m_deviceSpecs[device] : "";
  if (kind == RenderRequest::Kind::Preview) {
    const double scale = std::min(1.0, static_cast<double>(kPreviewMaxSide) / std::max(r.settings.width,
                                                                                        r.settings.height));
    r.settings.width = std::max<uint32_t>(1, static_cast<uint32_t>(std::lround(r.settings.width * scale)));
    r.settings.height = std::max<uint32_t>(1, static_cast<uint32_t>(std::lround(r.settings.height * scale)));
    r.settings.spp = 1;
    r.settings.maxDepth = std::min<uint32_t>(r.settings.maxDepth, 2);
  }
  return r;
}

void MainFrame::OpenScene(const std::string& path) {
  if (m_loading || m_rendering) throw Error("wait for the current load or render to finish (or cancel it) first");
  m_loading = true;
  SetStatusText(FromUtf8("Loading " + path + " ..."));
  AppendLog(LogLevel::Info, "loading " + path);
  m_openDir = ToUtf8(wxFileName(FromUtf8(path)).GetPath());
  UpdateControls();
  m_worker->Load(path);
}

void MainFrame::OnLoaded(const LoadResult& r) {
  m_loading = false;
  if (!r.error.empty()) {
    UpdateControls();
    ShowError("Cannot open the scene: " + r.error);
    ScriptEvent(Wait::Load);
    return;
  }
  m_sceneLoaded = true;
  m_scenePath = r.path;
  m_bounds = r.bounds;
  const SceneStats& s = r.stats;
  const Bounds& b = r.bounds;
  // An empty scene is a scene: it renders the world colour, as the console does.
  const std::string bounds = b.Valid() ? fmt::format("bounds ({:g}, {:g}, {:g}) to ({:g}, {:g}, {:g})", b.lo.x, b.lo.y,
                                                     b.lo.z, b.hi.x, b.hi.y, b.hi.z)
                                       : std::string("bounds: empty (no finite geometry)");
  if (!b.Valid()) AppendLog(LogLevel::Warning, r.path + " holds no geometry with finite vertices");
  m_sceneInfo->SetLabel(FromUtf8(fmt::format(
      "{}\n{} triangles, {} objects, {} meshes\n{} vertices, {} normals, {} materials\n{}\nloaded in {:.2f} s, {} "
      "warnings",
      ToUtf8(wxFileName(FromUtf8(r.path)).GetFullName()), s.triangles, s.instances, s.meshes, s.vertices, s.normals,
      s.materials, bounds, r.seconds, r.warnings)));
  // The taller label needs a taller scrolled area, not squeezed neighbours.
  m_side->FitInside();
  m_side->Layout();
  AppendLog(LogLevel::Info, fmt::format("loaded {}: {} triangles, {} objects in {:.2f} s", r.path, s.triangles,
                                        s.instances, r.seconds));
  SetStatusText(FromUtf8(fmt::format("{}: {} triangles", r.path, s.triangles)));
  SetTitle(FromUtf8("RenderGirl - " + ToUtf8(wxFileName(FromUtf8(r.path)).GetFullName())));
  // As the console does without options: frame the scene, light it from near the camera.
  FrameScene();
  Camera camera = ReadCamera();
  m_lightPos->ChangeValue(FromUtf8(FormatVec3(DefaultLight(camera, m_bounds).position)));
  UpdateAutoIntensity();
  UpdateControls();
  RequestPreview();
  ScriptEvent(Wait::Load);
}

void MainFrame::FrameScene() {
  if (!m_sceneLoaded) throw Error("open a scene before framing it");
  const RenderSettings s = ReadSettings();
  Camera camera = FrameBounds(m_bounds, static_cast<float>(m_fov->GetValue()),
                              static_cast<float>(s.width) / static_cast<float>(s.height));
  WriteCamera(camera);
  RequestPreview();
}

void MainFrame::RequestPreview() {
  if (!m_sceneLoaded || m_loading || m_rendering) return;
  try {
    RenderRequest r = BuildRequest(RenderRequest::Kind::Preview);
    m_previewId = r.id;
    m_worker->Render(r);
  } catch (const std::exception& e) {
    SetStatusText(FromUtf8(std::string("Preview: ") + e.what()));
  }
}

void MainFrame::OnCameraMove(const CameraMove& move) {
  if (!m_sceneLoaded) return;
  Camera camera;
  try {
    camera = ReadCamera();
  } catch (const std::exception& e) {
    SetStatusText(FromUtf8(e.what()));
    return;
  }
  switch (move.kind) {
    case CameraMove::Kind::Orbit: camera = Orbit(camera, move.dx, move.dy); break;
    case CameraMove::Kind::Pan: camera = Pan(camera, move.dx, move.dy, move.imageHeight); break;
    case CameraMove::Kind::Zoom: camera = Zoom(camera, move.dy); break;
  }
  WriteCamera(camera);
  RequestPreview();
}

void MainFrame::StartRender() {
  if (!m_sceneLoaded) throw Error("open a scene before rendering");
  if (m_rendering || m_loading) throw Error("a render or load is already running");
  RenderRequest r = BuildRequest(RenderRequest::Kind::Final);
  m_finalId = r.id;
  m_rendering = true;
  m_renderStart = std::chrono::steady_clock::now();
  m_elapsedTimer.Start(100);
  m_gauge->SetValue(0);
  m_elapsed->SetLabel("Starting...");
  AppendLog(LogLevel::Info, fmt::format("rendering {} x {}, {} spp, max depth {}, bvh {}{}, device '{}'",
                                        r.settings.width, r.settings.height, r.settings.spp, r.settings.maxDepth,
                                        BvhModeName(r.settings.bvh),
                                        r.settings.spatialSplits ? " with spatial splits" : "",
                                        r.device.empty() ? "default" : r.device));
  SetStatusText("Rendering...");
  UpdateControls();
  m_worker->Render(r);
}

void MainFrame::CancelRender() {
  if (!m_rendering) return;
  m_worker->CancelFinal();
  m_elapsed->SetLabel("Cancelling...");
}

void MainFrame::OnProgress(uint64_t id, float fraction) {
  if (id != m_finalId || !m_rendering) return;
  m_gauge->SetValue(static_cast<int>(std::lround(fraction * kGaugeRange)));
  if (fraction > 0.0f) ScriptEvent(Wait::Progress);
}

void MainFrame::OnRendered(const RenderResult& r) {
  if (r.request.kind == RenderRequest::Kind::Preview) {
    // A preview that lost the race against a final render or a newer preview is dropped.
    if (m_rendering || r.request.id != m_previewId) {
      ScriptEvent(Wait::Idle);
      return;
    }
    if (!r.error.empty()) {
      SetStatusText(FromUtf8("Preview failed: " + r.error.substr(0, r.error.find('\n'))));
      AppendLog(LogLevel::Warning, "preview failed: " + r.error);
    } else if (r.frame) {
      const RenderSettings s = ReadSettings();
      m_view->SetImage(FrameToImage(*r.frame), wxSize(static_cast<int>(s.width), static_cast<int>(s.height)),
                       FromUtf8(fmt::format("Preview {} x {}, 1 spp", r.frame->width, r.frame->height)));
    }
    ScriptEvent(Wait::Idle);
    return;
  }
  if (r.request.id != m_finalId) return;
  m_rendering = false;
  m_elapsedTimer.Stop();
  UpdateControls();
  if (!r.error.empty()) {
    m_gauge->SetValue(0);
    m_elapsed->SetLabel(wxString::Format("Failed after %.2f s", r.seconds));
    ShowError("Render failed: " + r.error);
  } else if (r.cancelled || !r.frame) {
    m_gauge->SetValue(0);
    m_elapsed->SetLabel(wxString::Format("Cancelled after %.2f s", r.seconds));
    AppendLog(LogLevel::Info, "render cancelled; the previous image is kept");
    SetStatusText("Render cancelled");
  } else {
    m_lastFrame = r.frame;
    const Frame& f = *r.frame;
    m_gauge->SetValue(kGaugeRange);
    m_elapsed->SetLabel(wxString::Format("Done in %.2f s", r.seconds));
    m_view->SetImage(FrameToImage(f), wxSize(static_cast<int>(f.width), static_cast<int>(f.height)),
                     FromUtf8(fmt::format("Render {} x {}, {} spp, {:.2f} s", f.width, f.height,
                                          r.request.settings.spp, r.seconds)));
    AppendLog(LogLevel::Info, fmt::format("rendered {} x {} at {} spp on {} in {:.2f} s", f.width, f.height,
                                          r.request.settings.spp, r.deviceName, r.seconds));
    SetStatusText(FromUtf8(fmt::format("Rendered in {:.2f} s on {}", r.seconds, r.deviceName)));
    UpdateControls();
  }
  ScriptEvent(Wait::Render);
}

void MainFrame::SaveImage(const std::string& requested, std::optional<ImageFormat> chosen) {
  if (!m_lastFrame) throw Error("nothing has been rendered yet: render before saving");
  std::string path = requested;
  std::optional<ImageFormat> format = FormatFromPath(path);
  if (!format) {
    if (!chosen)
      throw Error(fmt::format("cannot save '{}': unknown image extension (use .png, .jpg, .bmp or .exr)", path));
    format = chosen;
    path += FormatExtension(*format);
  }
  SaveFrame(path, *m_lastFrame, *format);
  m_saveDir = ToUtf8(wxFileName(FromUtf8(path)).GetPath());
  for (size_t i = 0; i < std::size(kSaveFormats); ++i)
    if (kSaveFormats[i] == *format) m_saveFormat = static_cast<int>(i);
  AppendLog(LogLevel::Info, "saved " + path);
  SetStatusText(FromUtf8("Saved " + path));
  SaveSettings();
}

void MainFrame::OnOpenDialog() {
  wxFileDialog dialog(this, "Open OBJ scene", FromUtf8(m_openDir), "", "OBJ scenes (*.obj)|*.obj;*.OBJ|All files|*",
                      wxFD_OPEN | wxFD_FILE_MUST_EXIST);
  if (dialog.ShowModal() != wxID_OK) return;
  try {
    OpenScene(ToUtf8(dialog.GetPath()));
  } catch (const std::exception& e) {
    ShowError(e.what());
  }
}

void MainFrame::OnSaveDialog() {
  if (!m_lastFrame) return;
  wxFileDialog dialog(this, "Save image", FromUtf8(m_saveDir), "render" + wxString(FormatExtension(kSaveFormats[m_saveFormat])),
                      kSaveWildcard, wxFD_SAVE | wxFD_OVERWRITE_PROMPT);
  dialog.SetFilterIndex(m_saveFormat);
  if (dialog.ShowModal() != wxID_OK) return;
  try {
    const int filter = dialog.GetFilterIndex();
    SaveImage(ToUtf8(dialog.GetPath()), filter >= 0 && filter < static_cast<int>(std::size(kSaveFormats))
                                            ? std::optional<ImageFormat>(kSaveFormats[filter])
                                            : std::nullopt);
  } catch (const std::exception& e) {
    ShowError(e.what());
  }
}

void MainFrame::OnScreenshotDialog() {
  wxFileDialog dialog(this, "Save window screenshot", FromUtf8(m_saveDir), "rendergirl-window.png",
                      "PNG image (*.png)|*.png", wxFD_SAVE | wxFD_OVERWRITE_PROMPT);
  if (dialog.ShowModal() != wxID_OK) return;
  // Let the dialog disappear before the window is captured.
  const std::string path = ToUtf8(dialog.GetPath());
  CallAfter([this, path] { TakeScreenshot(path); });
}

bool MainFrame::CaptureWindow(const std::string& path) {
  const wxRect rect = GetScreenRect();
  wxScreenDC screen;
  wxBitmap bitmap(rect.width, rect.height, 24);
  {
    wxMemoryDC memory(bitmap);
    if (!memory.Blit(0, 0, rect.width, rect.height, &screen, rect.x, rect.y)) return false;
  }
  wxLogNull quiet;
  return bitmap.ConvertToImage().SaveFile(FromUtf8(path), wxBITMAP_TYPE_PNG);
}

void MainFrame::TakeScreenshot(const std::string& path) {
  Raise();
  Refresh();
  Update();
  // Give the X server a moment to show the last paint before it is read back.
  m_screenshotTimer = std::make_unique<wxTimer>();
  m_screenshotTimer->Bind(wxEVT_TIMER, [this, path](wxTimerEvent&) {
    if (CaptureWindow(path)) {
      AppendLog(LogLevel::Info, "window screenshot saved to " + path);
    } else {
      ShowError(fmt::format("cannot save a screenshot of the window to '{}'", path));
    }
    ScriptEvent(Wait::Screenshot);
  });
  m_screenshotTimer->StartOnce(300);
}

void MainFrame::SelectDevice(const std::string& spec) {
  std::string lower = spec;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (spec.empty() || lower == "default") {
    m_device->SetSelection(0);
    return;
  }
  if (lower == "all") {
    m_device->SetSelection(static_cast<int>(m_devices.size() + 1));
    return;
  }
  for (size_t i = 0; i < m_devices.size(); ++i) {
    const DeviceInfo& d = m_devices[i];
    std::string name = d.name + " " + d.platform;
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    if (spec == std::to_string(d.index) || lower == d.type || name.find(lower) != std::string::npos) {
      m_device->SetSelection(static_cast<int>(i + 1));
      return;
    }
  }
  // Unknown here: kept as typed, so the core's message (which lists the devices) explains it.
  // A device list ("0,1", "cpu/2") is passed on as typed too.
  m_device->Append(FromUtf8(spec + (IsMultiDeviceSpec(spec) ? " (device list)" : " (not found)")));
  m_deviceSpecs.push_back(spec);
  m_device->SetSelection(static_cast<int>(m_deviceSpecs.size() - 1));
}

void MainFrame::LoadSettings() {
  wxFileConfig& c = *m_config;
  m_width->SetValue(c.ReadLong("/Render/Width", 800));
  m_height->SetValue(c.ReadLong("/Render/Height", 600));
  m_spp->SetValue(c.ReadLong("/Render/Samples", 4));
  m_maxDepth->SetValue(c.ReadLong("/Render/MaxDepth", 4));
  const wxString bvh = c.Read("/Render/Bvh", "sah");
  for (size_t i = 0; i < std::size(kBvhNames); ++i)
    if (bvh == kBvhNames[i]) m_bvh->SetSelection(static_cast<int>(i));
  m_spatialSplits->SetValue(c.ReadBool("/Render/SpatialSplits", false));
  // Devices are remembered by name: indices change when drivers come and go.
  const std::string device = ToUtf8(c.Read("/Render/Device", ""));
  m_device->SetSelection(0);
  for (size_t i = 0; i < m_devices.size(); ++i)
    if (m_devices[i].name == device) m_device->SetSelection(static_cast<int>(i + 1));
  if (device == "all") m_device->SetSelection(static_cast<int>(m_devices.size() + 1));
  try {
    m_lightColourLinear = ParseVec3("light colour", ToUtf8(c.Read("/Light/Colour", "1, 1, 1")));
    m_worldLinear = ParseVec3("world colour", ToUtf8(c.Read("/World/Colour", FromUtf8(FormatVec3(m_worldLinear)))));
  } catch (const Error& e) {
    AppendLog(LogLevel::Warning, std::string("settings file: ") + e.what());
  }
  m_lightColour->SetColour(ToPicker(m_lightColourLinear));
  m_worldColour->SetColour(ToPicker(m_worldLinear));
  m_autoIntensity->SetValue(c.ReadBool("/Light/AutoIntensity", true));
  m_intensity->SetValue(c.ReadDouble("/Light/Intensity", 3.14159));
  m_openDir = ToUtf8(c.Read("/Paths/OpenDir", ""));
  m_saveDir = ToUtf8(c.Read("/Paths/SaveDir", ""));
  m_saveFormat = std::clamp<int>(c.ReadLong("/Paths/SaveFormat", 0), 0, static_cast<int>(std::size(kSaveFormats)) - 1);
  const int w = c.ReadLong("/Window/Width", 1180), h = c.ReadLong("/Window/Height", 780);
  SetSize(std::clamp(w, 640, 4096), std::clamp(h, 480, 4096));
}

void MainFrame::SaveSettings() {
  wxFileConfig& c = *m_config;
  c.Write("/Render/Width", static_cast<long>(m_width->GetValue()));
  c.Write("/Render/Height", static_cast<long>(m_height->GetValue()));
  c.Write("/Render/Samples", static_cast<long>(m_spp->GetValue()));
  c.Write("/Render/MaxDepth", static_cast<long>(m_maxDepth->GetValue()));
  c.Write("/Render/Bvh", wxString(kBvhNames[std::max(0, m_bvh->GetSelection())]));
  c.Write("/Render/SpatialSplits", m_spatialSplits->GetValue());
  const int device = m_device->GetSelection();
  c.Write("/Render/Device",
          device >= 1 && static_cast<size_t>(device) <= m_devices.size() ? FromUtf8(m_devices[device - 1].name)
          : static_cast<size_t>(device) == m_devices.size() + 1           ? wxString("all")
                                                                          : wxString());
  c.Write("/Light/Colour", FromUtf8(FormatVec3(m_lightColourLinear)));
  c.Write("/Light/AutoIntensity", m_autoIntensity->GetValue());
  c.Write("/Light/Intensity", m_intensity->GetValue());
  c.Write("/World/Colour", FromUtf8(FormatVec3(m_worldLinear)));
  c.Write("/Paths/OpenDir", FromUtf8(m_openDir));
  c.Write("/Paths/SaveDir", FromUtf8(m_saveDir));
  c.Write("/Paths/SaveFormat", static_cast<long>(m_saveFormat));
  if (!IsMaximized() && !IsIconized()) {
    c.Write("/Window/Width", static_cast<long>(GetSize().x));
    c.Write("/Window/Height", static_cast<long>(GetSize().y));
  }
  if (!c.Flush()) AppendLog(LogLevel::Warning, "cannot write the settings file");
}

void MainFrame::OnClose(wxCloseEvent&) {
  m_elapsedTimer.Stop();
  if (m_screenshotTimer) m_screenshotTimer->Stop();
  m_worker->Stop();
  SaveSettings();
  Destroy();
}

void MainFrame::StartScript() {
  m_scriptActive = true;
  RunScript();
}

void MainFrame::ScriptEvent(Wait what) {
  if (!m_scriptActive || m_wait == Wait::None) return;
  // Loads and renders finish the step that waits for them; any event may be
  // the last one before the worker goes idle.
  if (m_wait == Wait::Progress && what == Wait::Progress) {
    // --cancel presses Cancel once the render has made progress, then waits for it to stop.
    CancelRender();
    m_wait = Wait::Render;
    return;
  }
  const bool idle = m_worker->Idle() && !m_rendering && !m_loading;
  const bool done = m_wait == Wait::Idle ? idle
                                         : m_wait == what || (m_wait == Wait::Progress && what == Wait::Render);
  if (!done) return;
  m_wait = Wait::None;
  CallAfter([this] { RunScript(); });
}

void MainFrame::RunScript() {
  // An error dialog runs its own event loop; steps keep their order.
  if (!m_scriptActive || m_inScript) return;
  m_inScript = true;
  const auto& steps = m_commandLine.steps;
  while (m_wait == Wait::None && m_nextStep < steps.size()) {
    const ScriptStep& step = steps[m_nextStep++];
    try {
      ApplyStep(step);
    } catch (const std::exception& e) {
      m_wait = Wait::None;
      ShowError(e.what());
    }
  }
  m_inScript = false;
  if (m_wait == Wait::None && m_nextStep >= steps.size()) FinishScript();
}

void MainFrame::FinishScript() {
  if (!m_commandLine.quitAfter) {
    m_scriptActive = false;
    return;
  }
  if (!m_worker->Idle() || m_rendering || m_loading) {
    m_wait = Wait::Idle;
    return;
  }
  m_scriptActive = false;
  Close(true);
}

void MainFrame::ApplyStep(const ScriptStep& step) {
  const std::string& o = step.option;
  const std::string& v = step.value;
  if (o == "open") {
    OpenScene(v);
    m_wait = Wait::Load;
  } else if (o == "render" || o == "start-render") {
    StartRender();
    if (o == "render") m_wait = Wait::Render;
  } else if (o == "cancel") {
    if (!m_rendering) throw Error("--cancel: no render is running (use --start-render before it)");
    m_wait = Wait::Progress;
  } else if (o == "save") {
    SaveImage(v, std::nullopt);
  } else if (o == "screenshot") {
    if (!m_worker->Idle()) {
      // Finish what is queued first, so the window shows its final state; then retry this step.
      --m_nextStep;
      m_wait = Wait::Idle;
      return;
    }
    TakeScreenshot(v);
    m_wait = Wait::Screenshot;
  } else if (o == "frame") {
    FrameScene();
  } else if (o == "orbit" || o == "pan") {
    // The mouse handler's own path: a drag of (dx, dy) pixels on the picture.
    const size_t comma = v.find(',');
    if (comma == std::string::npos) throw Error(fmt::format("--{}: expected DX,DY but got '{}'", o, v));
    const long dx = ParseInteger(o, v.substr(0, comma), -100000, 100000);
    const long dy = ParseInteger(o, v.substr(comma + 1), -100000, 100000);
    if (!m_sceneLoaded) throw Error("--" + o + ": open a scene first");
    OnCameraMove(m_view->DragMove(static_cast<int>(dx), static_cast<int>(dy), o == "pan"));
  } else if (o == "zoom") {
    if (!m_sceneLoaded) throw Error("--zoom: open a scene first");
    OnCameraMove(ImageView::WheelMove(static_cast<float>(ParseNumber(o, v, -100.0, 100.0))));
  } else if (o == "width") {
    m_width->SetValue(ParseInteger(o, v, 1, kMaxSide));
    RequestPreview();
  } else if (o == "height") {
    m_height->SetValue(ParseInteger(o, v, 1, kMaxSide));
    RequestPreview();
  } else if (o == "spp") {
    m_spp->SetValue(ParseInteger(o, v, 1, kMaxSpp));
  } else if (o == "max-depth") {
    m_maxDepth->SetValue(ParseInteger(o, v, 0, kMaxBounces));
    RequestPreview();
  } else if (o == "bvh") {
    const int index = m_bvh->FindString(FromUtf8(v));
    if (index == wxNOT_FOUND) throw Error(fmt::format("--bvh: unknown mode '{}' (expected {})", v, BvhModeList()));
    m_bvh->SetSelection(index);
    UpdateControls();
    RequestPreview();
  } else if (o == "spatial-splits") {
    if (v != "on" && v != "off") throw Error(fmt::format("--spatial-splits: expected on or off but got '{}'", v));
    m_spatialSplits->SetValue(v == "on");
  } else if (o == "device") {
    SelectDevice(v);
  } else if (o == "camera-pos" || o == "camera-target" || o == "camera-up" || o == "light-pos") {
    (void)ParseVec3("--" + o, v);
    wxTextCtrl* field = o == "camera-pos" ? m_cameraPos
                        : o == "camera-target" ? m_cameraTarget
                        : o == "camera-up" ? m_cameraUp
                                           : m_lightPos;
    field->ChangeValue(FromUtf8(v));
    UpdateAutoIntensity();
    RequestPreview();
  } else if (o == "fov") {
    m_fov->SetValue(ParseNumber(o, v, 1.0, 179.0));
    RequestPreview();
  } else if (o == "light-color") {
    m_lightColourLinear = ParseVec3("--light-color", v);
    m_lightColour->SetColour(ToPicker(m_lightColourLinear));
    RequestPreview();
  } else if (o == "light-intensity") {
    m_intensity->SetValue(ParseNumber(o, v, 0.0, 1e12));
    m_autoIntensity->SetValue(false);
    UpdateControls();
    RequestPreview();
  } else if (o == "auto-intensity") {
    m_autoIntensity->SetValue(true);
    UpdateControls();
    UpdateAutoIntensity();
    RequestPreview();
  } else if (o == "world") {
    m_worldLinear = ParseVec3("--world", v);
    m_worldColour->SetColour(ToPicker(m_worldLinear));
    RequestPreview();
  } else {
    throw Error("unknown step --" + o);
  }
}

}  // namespace rg::wx
