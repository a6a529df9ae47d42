// SPDX-License-Identifier: LGPL-3.0-or-later
// The picture area: shows the last preview or render fitted to the panel and
// turns mouse drags into camera moves (orbit, pan, zoom).
#pragma once

#include <wx/bitmap.h>
#include <wx/image.h>
#include <wx/panel.h>

#include <functional>

namespace rg::wx {

/// A camera move asked for with the mouse.
struct CameraMove {
  enum class Kind { Orbit, Pan, Zoom };
  Kind kind = Kind::Orbit;
  float dx = 0.0f, dy = 0.0f;  ///< orbit: degrees; pan: pixels of the image; zoom: dy in wheel steps
  float imageHeight = 1.0f;    ///< displayed image height in pixels (pan scale)
};

/// Panel that draws one image at `displaySize` (shrunk to fit, centred).
class ImageView : public wxPanel {
 public:
  ImageView(wxWindow* parent, std::function<void(const CameraMove&)> onMove);

  /// Shows `image` drawn at `displaySize` pixels (before fitting), with a caption.
  void SetImage(const wxImage& image, wxSize displaySize, const wxString& caption);
  /// True once an image was set.
  bool HasImage() const { return m_image.IsOk(); }
  /// Where the image is drawn, in client coordinates.
  wxRect ImageRect() const;
  /// The move a drag of (dx, dy) pixels makes: a pan with `pan`, else an orbit.
  CameraMove DragMove(int dx, int dy, bool pan) const;
  /// The move of `notches` turns of the mouse wheel.
  static CameraMove WheelMove(float notches);

 private:
  void OnPaint(wxPaintEvent& event);
  void OnMouse(wxMouseEvent& event);

  std::function<void(const CameraMove&)> m_onMove;
  wxImage m_image;
  wxSize m_displaySize;
  wxString m_caption;
  wxBitmap m_scaled;  ///< m_image at the last drawn size
  wxPoint m_last;
  bool m_dragging = false;
};

}  // namespace rg::wx
