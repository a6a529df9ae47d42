// SPDX-License-Identifier: LGPL-3.0-or-later
#include "image_view.h"

#include <wx/dcbuffer.h>

#include <algorithm>

namespace rg::wx {
namespace {

constexpr float kOrbitDegreesPerPixel = 0.4f;

}  // namespace

ImageView::ImageView(wxWindow* parent, std::function<void(const CameraMove&)> onMove)
    : wxPanel(parent, wxID_ANY, wxDefaultPosition, wxDefaultSize, wxFULL_REPAINT_ON_RESIZE),
      m_onMove(std::move(onMove)) {
  SetBackgroundStyle(wxBG_STYLE_PAINT);
  SetMinSize(wxSize(320, 240));
  Bind(wxEVT_PAINT, &ImageView::OnPaint, this);
  for (auto type : {wxEVT_LEFT_DOWN, wxEVT_LEFT_UP, wxEVT_RIGHT_DOWN, wxEVT_RIGHT_UP, wxEVT_MIDDLE_DOWN,
                    wxEVT_MIDDLE_UP, wxEVT_MOTION, wxEVT_MOUSEWHEEL})
    Bind(type, &ImageView::OnMouse, this);
  Bind(wxEVT_MOUSE_CAPTURE_LOST, [this](wxMouseCaptureLostEvent&) { m_dragging = false; });
}

void ImageView::SetImage(const wxImage& image, wxSize displaySize, const wxString& caption) {
  m_image = image;
  m_displaySize = displaySize;
  m_caption = caption;
  m_scaled = wxBitmap();
  Refresh(false);
}

wxRect ImageView::ImageRect() const {
  const wxSize client = GetClientSize();
  if (!m_image.IsOk() || m_displaySize.x <= 0 || m_displaySize.y <= 0) return {};
  // Shrink to fit, never enlarge past the render's own size.
  const double scale = std::min({1.0, static_cast<double>(client.x) / m_displaySize.x,
                                 static_cast<double>(client.y) / m_displaySize.y});
  const int w = std::max(1, static_cast<int>(m_displaySize.x * scale + 0.5));
  const int h = std::max(1, static_cast<int>(m_displaySize.y * scale + 0.5));
  return {(client.x - w) / 2, (client.y - h) / 2, w, h};
}

void ImageView::OnPaint(wxPaintEvent&) {
  wxAutoBufferedPaintDC dc(this);
  dc.SetBackground(wxBrush(wxColour(48, 48, 52)));
  dc.Clear();
  if (!m_image.IsOk()) {
    dc.SetTextForeground(wxColour(200, 200, 200));
    const wxString hint = "Open an OBJ file (File > Open) to begin";
    const wxSize text = dc.GetTextExtent(hint);
    const wxSize client = GetClientSize();
    dc.DrawText(hint, (client.x - text.x) / 2, (client.y - text.y) / 2);
    return;
  }
  const wxRect rect = ImageRect();
  if (!m_scaled.IsOk() || m_scaled.GetWidth() != rect.width || m_scaled.GetHeight() != rect.height) {
    if (rect.width == m_image.GetWidth() && rect.height == m_image.GetHeight())
      m_scaled = wxBitmap(m_image);
    else
      m_scaled = wxBitmap(m_image.Scale(rect.width, rect.height, wxIMAGE_QUALITY_BILINEAR));
  }
  dc.DrawBitmap(m_scaled, rect.x, rect.y);
  if (!m_caption.empty()) {
    dc.SetTextForeground(wxColour(220, 220, 220));
    dc.DrawText(m_caption, 6, GetClientSize().y - dc.GetCharHeight() - 4);
  }
}

CameraMove ImageView::DragMove(int dx, int dy, bool pan) const {
  CameraMove move;
  if (pan) {
    move.kind = CameraMove::Kind::Pan;
    move.dx = static_cast<float>(dx);
    move.dy = static_cast<float>(dy);
    const wxRect rect = ImageRect();
    move.imageHeight = static_cast<float>(rect.height > 0 ? rect.height : std::max(1, GetClientSize().y));
  } else {
    move.kind = CameraMove::Kind::Orbit;
    move.dx = static_cast<float>(dx) * kOrbitDegreesPerPixel;
    move.dy = static_cast<float>(dy) * kOrbitDegreesPerPixel;
  }
  return move;
}

CameraMove ImageView::WheelMove(float notches) {
  CameraMove move;
  move.kind = CameraMove::Kind::Zoom;
  move.dy = notches;
  return move;
}

void ImageView::OnMouse(wxMouseEvent& event) {
  const wxPoint pos = event.GetPosition();
  if (event.GetEventType() == wxEVT_MOUSEWHEEL) {
    if (event.GetWheelDelta() > 0 && m_onMove)
      m_onMove(WheelMove(static_cast<float>(event.GetWheelRotation()) / static_cast<float>(event.GetWheelDelta())));
    return;
  }
  if (event.ButtonDown()) {
    m_last = pos;
    m_dragging = true;
    SetFocus();
    if (!HasCapture()) CaptureMouse();
    return;
  }
  if (event.ButtonUp()) {
    m_dragging = false;
    if (HasCapture()) ReleaseMouse();
    return;
  }
  if (!event.Dragging() || !m_dragging || !m_onMove) return;
  const wxPoint delta = pos - m_last;
  m_last = pos;
  if (delta.x == 0 && delta.y == 0) return;
  if (event.LeftIsDown() && event.ControlDown()) {
    m_onMove(WheelMove(-static_cast<float>(delta.y) / 20.0f));
    return;
  }
  const bool pan = event.MiddleIsDown() || event.RightIsDown() || (event.LeftIsDown() && event.ShiftDown());
  CameraMove move = DragMove(delta.x, delta.y, pan);
  m_onMove(move);
}

}  // namespace rg::wx
