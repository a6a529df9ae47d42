// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/scene.h>

#include <string>
#include <vector>

namespace rg {

/// What an OBJ load produced.
struct ObjLoadReport {
  uint32_t meshes = 0;      ///< shapes ("o"/"g") loaded, one instance each
  uint32_t triangles = 0;   ///< triangles after fan triangulation
  uint32_t materials = 0;   ///< materials read from MTL files
  uint32_t nonFiniteVertices = 0;  ///< vertices with NaN/inf coordinates (kept; their triangles are skipped by the BVH)
  std::vector<std::string> warnings;  ///< "file:line: ..." lines, also sent to the log
};

/// Loads an OBJ (and the MTL files it names) into `scene`, appending one mesh
/// and one identity instance per shape, in file order. Polygons are
/// fan-triangulated, (0, k, k + 1) for k = 1 .. n - 2, so triangle ids follow
/// load order whatever the polygon's shape.
/// Throws rg::Error "file:line: reason" for a missing file, malformed or
/// truncated lines and out-of-range face indices. A missing MTL file is a warning.
ObjLoadReport LoadObj(const std::string& path, Scene& scene);

}  // namespace rg
