// SPDX-License-Identifier: LGPL-3.0-or-later
// Rendered frames to the screen and to files: PNG and EXR through the core's
// writers, JPEG and BMP through wxImage.
#pragma once

#include <rendergirl/frame.h>

#include <wx/image.h>

#include <optional>
#include <string>

namespace rg::wx {

/// File formats the app saves.
enum class ImageFormat { Png, Jpeg, Bmp, Exr };

/// The format named by the extension of `path` (case-insensitive), if any.
std::optional<ImageFormat> FormatFromPath(const std::string& path);
/// ".png", ".jpg", ".bmp" or ".exr".
const char* FormatExtension(ImageFormat format);

/// The frame as an 8-bit RGB image, sRGB-encoded exactly as rg::WritePng encodes it.
wxImage FrameToImage(const Frame& frame);

/// Writes `frame` to `path` in `format`. Throws rg::Error naming the path on failure.
void SaveFrame(const std::string& path, const Frame& frame, ImageFormat format);

}  // namespace rg::wx
