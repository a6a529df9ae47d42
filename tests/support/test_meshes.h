// SPDX-License-Identifier: LGPL-3.0-or-later
// Small procedural meshes with shared (bit-identical) vertices, for the
// watertightness tests on the host and on the device.
#pragma once

#include <rendergirl/math.h>
#include <rendergirl/scene.h>

#include <cstdint>
#include <functional>
#include <vector>

namespace rg::test {

/// An indexed triangle mesh.
struct MeshData {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;

  /// Appends a triangle of existing vertex indices.
  void Add(uint32_t a, uint32_t b, uint32_t c);
  /// Undirected edges, each once, as vertex index pairs (lower index first).
  std::vector<std::pair<uint32_t, uint32_t>> Edges() const;
};

/// A closed icosphere: an icosahedron with every face split `subdivisions`
/// times, midpoints shared between neighbours, projected to the sphere.
MeshData Icosphere(int subdivisions, float radius = 1.0f, Vec3 centre = {});

/// An n x n grid of cells spanning origin + [0, n * step] in x and y, two
/// triangles per cell with alternating diagonals, z = origin.z + height(i, j).
MeshData Grid(int n, float step, Vec3 origin, const std::function<float(int, int)>& height = {});

/// `count` small triangles at exponentially growing distances along x (2^0 to
/// 2^59 times a slowly growing factor): a mesh that defeats SAH balance, so the
/// builder's depth guard decides the tree's depth.
MeshData ExponentialSpread(int count);

/// Adds the mesh to `scene` (its own vertices, one instance); returns the instance index.
uint32_t AddToScene(Scene& scene, const MeshData& mesh, const Mat4& objectToWorld = Mat4::Identity(),
                    const char* name = "mesh");

}  // namespace rg::test
