// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/frame.h>

#include <string>

namespace rg {

/// Writes `frame` by the extension of `path`: ".png" (sRGB-encoded 8-bit RGBA)
/// or ".exr" (linear float R, G, B, A plus the AOVs present in the frame as
/// channels depth, normal.X/.Y/.Z (FLOAT) and object, triangle (UINT)).
/// Throws rg::Error naming the path on an unknown extension or a write failure.
void WriteImage(const std::string& path, const Frame& frame);
/// Writes an sRGB-encoded 8-bit RGBA PNG.
void WritePng(const std::string& path, const Frame& frame);
/// Writes a linear float EXR with the AOVs present in the frame.
void WriteExr(const std::string& path, const Frame& frame);
/// Reads a PNG back as linear float RGBA (sRGB decoded). For tests and tools.
Frame ReadPng(const std::string& path);
/// Reads an EXR written by WriteExr (colour and any AOV channels present).
Frame ReadExr(const std::string& path);
/// sRGB transfer function, linear [0, 1] to encoded [0, 1].
float LinearToSrgb(float v);
/// Inverse of LinearToSrgb.
float SrgbToLinear(float v);

}  // namespace rg
