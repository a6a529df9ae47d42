// SPDX-License-Identifier: LGPL-3.0-or-later
// Parsing of the console's value syntax (light specs, AOV lists); numbers and
// X,Y,Z triples are rg::ParseFloat and rg::ParseVec3 (rendergirl/parse.h).
#pragma once

#include <rendergirl/math.h>
#include <rendergirl/scene.h>

#include <string>

namespace rg::console {

/// A light from --light, with intensity unset when the spec gives none.
struct LightSpec {
  Light light;
  bool hasIntensity = false;
};

/// Parses point:X,Y,Z[:R,G,B[:I]], sun:DX,DY,DZ[:R,G,B[:I]] or
/// spot:X,Y,Z:TX,TY,TZ[:R,G,B[:I[:CONE]]] (TX.. the point it aims at, CONE the
/// outer half-angle in degrees).
LightSpec ParseLight(const std::string& text);

/// Parses a comma-separated subset of depth,normal,object,triangle into AovFlags.
uint32_t ParseAovs(const std::string& text);

}  // namespace rg::console
