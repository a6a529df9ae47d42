// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/frame.h>

#include <string>

namespace rg {

/// Writes `frame` by the extension of `path`: ".png" (sRGB-encoded 8-bit RGBA)
/// or ".exr" (linear float R, G, B, A plus the AOVs present in the frame as
/// channels depth, normal.X/.Y/.Z (FLOAT) and object, triangle (UINT)).
/// Throws rg::Error naming the path on an unknown extension or a write failure.
///
/// Every write replaces the file whole or not at all: the image goes to a
/// temporary file in the same directory, synced to the disk, then renamed over
/// the target (over a symbolic link's final target, so the link stays). On
/// failure the old file keeps its bytes and no temporary is left behind.
void WriteImage(const std::string& path, const Frame& frame);
/// Writes an sRGB-encoded 8-bit RGBA PNG, atomically as WriteImage does.
void WritePng(const std::string& path, const Frame& frame);
/// Writes a linear float EXR with the AOVs present in the frame, atomically as WriteImage does.
void WriteExr(const std::string& path, const Frame& frame);
/// Throws rg::Error naming the path unless a file can be written there: the
/// path is not a directory, and its directory exists and takes new files.
/// Front ends call it before any work, so a bad path fails in a second, not
/// after the render.
void CheckOutputFile(const std::string& path);
/// CheckOutputFile, and the extension is one WriteImage knows (.png or .exr, any case).
void CheckImageOutput(const std::string& path);
/// Reads a PNG back as linear float RGBA (sRGB decoded). For tests and tools.
Frame ReadPng(const std::string& path);
/// Reads an EXR written by WriteExr (colour and any AOV channels present).
Frame ReadExr(const std::string& path);
/// sRGB transfer function, linear [0, 1] to encoded [0, 1].
float LinearToSrgb(float v);
/// Inverse of LinearToSrgb.
float SrgbToLinear(float v);

}  // namespace rg
