// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/scene.h>

#include <string>
#include <string_view>
#include <vector>

namespace rg {

/// What an OBJ load produced.
struct ObjLoadReport {
  uint32_t meshes = 0;      ///< shapes ("o"/"g") loaded, one instance each
  uint32_t triangles = 0;   ///< triangles after fan triangulation
  uint32_t materials = 0;   ///< materials read from MTL files
  uint32_t nonFiniteVertices = 0;  ///< vertices with NaN/inf coordinates (kept; their triangles are skipped by the BVH)
  std::vector<std::string> warnings;  ///< "file:line: ..." lines, also sent to the log; repeats of one kind
                                      ///< are listed a few times, then summarised ("... and N more like this")
};

/// How an OBJ is read.
struct ObjLoadOptions {
  /// Files a scene names (mtllib, and texture maps when they are read) must lie
  /// in the OBJ's directory tree: no absolute path elsewhere, no ".." above it,
  /// no symbolic link pointing out. A refused library is a warning and is not
  /// opened. True lifts that (the console's --allow-outside-paths); files must
  /// still be regular files.
  bool allowOutsidePaths = false;
};

/// Loads an OBJ (and the MTL files it names) into `scene`, appending one mesh
/// and one identity instance per shape, in file order. Polygons of any size are
/// fan-triangulated, (0, k, k + 1) for k = 1 .. n - 2, so triangle ids follow
/// load order whatever the polygon's shape.
/// Throws rg::Error "file:line: reason" for a missing or unreadable file, one
/// that is not a regular file (FIFO, device, directory), an empty (0-byte) or
/// compressed/binary file, a file with no geometry and lines that are not OBJ,
/// malformed or truncated lines, NUL bytes, and out-of-range face indices
/// (named as written). Messages quote at most a short, escaped excerpt of a
/// scene line. A missing or refused MTL file is a warning, as are vertices
/// without faces and a file of only comments or grouping statements (an empty
/// scene). On a throw `scene` is left as it was.
ObjLoadReport LoadObj(const std::string& path, Scene& scene, const ObjLoadOptions& options = {});

/// The outcome of resolving a file name written in a scene file.
struct ScenePathResolution {
  enum class Status {
    Ok,        ///< `path` is the file's canonical path
    Invalid,   ///< empty, too long or holding a NUL byte
    Outside,   ///< lies outside the scene's directory tree (not allowed)
    NotFound,  ///< does not exist (or a directory on the way cannot be read)
  };
  Status status = Status::Invalid;
  std::string path;    ///< canonical path (symbolic links resolved) when Ok
  std::string reason;  ///< why not, for messages (names are escaped) when not Ok
};

/// Resolves `name` (as written after mtllib or a map_* statement) against
/// `sceneDir`, the directory of the scene file as given ("" for the current
/// directory). Unless `allowOutside`, the result lies inside the canonical
/// `sceneDir`, checked both on the written name (".." and absolute paths) and
/// after symbolic links are resolved. Touches the file system only through
/// realpath(); opens nothing. Never throws.
ScenePathResolution ResolveScenePath(const std::string& sceneDir, std::string_view name, bool allowOutside);

/// `text` with control characters, NUL and invalid UTF-8 written as \0, \t,
/// \xNN, cut to at most `maxChars` input bytes ("..." marks a cut): what a
/// message may quote of a file's contents.
std::string EscapeExcerpt(std::string_view text, size_t maxChars = 60);

}  // namespace rg
