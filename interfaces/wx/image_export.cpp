// SPDX-License-Identifier: LGPL-3.0-or-later
#include "image_export.h"

#include <rendergirl/error.h>
#include <rendergirl/image_io.h>

#include <fmt/format.h>
#include <wx/log.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace rg::wx {

std::optional<ImageFormat> FormatFromPath(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return std::nullopt;
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".png") return ImageFormat::Png;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::Jpeg;
  if (ext == ".bmp") return ImageFormat::Bmp;
  if (ext == ".exr") return ImageFormat::Exr;
  return std::nullopt;
}

const char* FormatExtension(ImageFormat format) {
  switch (format) {
    case ImageFormat::Png: return ".png";
    case ImageFormat::Jpeg: return ".jpg";
    case ImageFormat::Bmp: return ".bmp";
    case ImageFormat::Exr: return ".exr";
  }
  return "";
}

wxImage FrameToImage(const Frame& frame) {
  wxImage image(static_cast<int>(frame.width), static_cast<int>(frame.height), false);
  unsigned char* out = image.GetData();
  const size_t pixels = static_cast<size_t>(frame.width) * frame.height;
  for (size_t i = 0; i < pixels; ++i)
    for (int c = 0; c < 3; ++c) {
      const float encoded = LinearToSrgb(frame.rgba[4 * i + static_cast<size_t>(c)]);
      out[3 * i + static_cast<size_t>(c)] =
          static_cast<unsigned char>(std::lround(std::clamp(encoded, 0.0f, 1.0f) * 255.0f));
    }
  return image;
}

void SaveFrame(const std::string& path, const Frame& frame, ImageFormat format) {
  if (format == ImageFormat::Png) return WritePng(path, frame);
  if (format == ImageFormat::Exr) return WriteExr(path, frame);
  wxImage image = FrameToImage(frame);
  image.SetOption(wxIMAGE_OPTION_QUALITY, 95);
  // wx would report a failure in a popup of its own; the caller shows one dialog.
  wxLogNull quiet;
  const wxBitmapType type = format == ImageFormat::Jpeg ? wxBITMAP_TYPE_JPEG : wxBITMAP_TYPE_BMP;
  if (!image.SaveFile(wxString::FromUTF8(path), type))
    throw Error(fmt::format("cannot write '{}' (check that the folder exists and is writable)", path));
}

}  // namespace rg::wx
