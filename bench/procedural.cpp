// SPDX-License-Identifier: LGPL-3.0-or-later
#include "procedural.h"

#include <fmt/format.h>
#include <rendergirl/error.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rg::bench {

namespace {

uint32_t Subdivision(uint64_t targetTriangles) {
  const double n = std::sqrt(static_cast<double>(targetTriangles) / 12.0);
  return static_cast<uint32_t>(std::max(1.0, std::round(n)));
}

// The cube's face f, point (s, t) in [-1, 1]^2, as a point on the cube.
Vec3 CubePoint(int f, double s, double t) {
  switch (f) {
    case 0:
      return {1.0f, static_cast<float>(t), static_cast<float>(-s)};
    case 1:
      return {-1.0f, static_cast<float>(t), static_cast<float>(s)};
    case 2:
      return {static_cast<float>(s), 1.0f, static_cast<float>(-t)};
    case 3:
      return {static_cast<float>(s), -1.0f, static_cast<float>(t)};
    case 4:
      return {static_cast<float>(s), static_cast<float>(t), 1.0f};
    default:
      return {static_cast<float>(-s), static_cast<float>(t), -1.0f};
  }
}

}  // namespace

uint64_t DisplacedSphereTriangles(uint64_t targetTriangles) {
  const uint64_t n = Subdivision(targetTriangles);
  return 12 * n * n;
}

uint32_t AddDisplacedSphere(Scene& scene, uint64_t targetTriangles, Vec3 centre, float radius) {
  const uint32_t n = Subdivision(targetTriangles);
  if (12ull * n * n > 0xFFFFFFFFull / 2)
    throw Error(fmt::format("a sphere of {} triangles is beyond what one mesh can index", 12ull * n * n));
  const uint32_t side = n + 1;
  std::vector<Vec3> vertices;
  vertices.reserve(6ull * side * side);
  for (int f = 0; f < 6; ++f)
    for (uint32_t j = 0; j < side; ++j)
      for (uint32_t i = 0; i < side; ++i) {
        // Integer grid coordinates make the points of a shared cube edge equal
        // on both faces, so the seams are exact.
        const double s = -1.0 + 2.0 * i / n, t = -1.0 + 2.0 * j / n;
        Vec3 p = Normalize(CubePoint(f, s, t));
        const double bump = 0.06 * std::sin(7.0 * p.x) * std::sin(7.0 * p.y) * std::sin(7.0 * p.z) +
                            0.02 * std::sin(23.0 * p.x + 1.0) * std::sin(19.0 * p.y + 2.0);
        vertices.push_back(centre + p * static_cast<float>(radius * (1.0 + bump)));
      }
  const uint32_t first = scene.AddVertices(vertices);
  std::vector<Triangle> triangles;
  triangles.reserve(12ull * n * n);
  for (uint32_t f = 0; f < 6; ++f)
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        const uint32_t a = first + f * side * side + j * side + i;
        const uint32_t b = a + 1, c = a + side, d = a + side + 1;
        Triangle t0, t1;
        t0.v[0] = a;
        t0.v[1] = b;
        t0.v[2] = d;
        t1.v[0] = a;
        t1.v[1] = d;
        t1.v[2] = c;
        triangles.push_back(t0);
        triangles.push_back(t1);
      }
  const uint32_t mesh = scene.AddMesh(fmt::format("displaced_sphere_{}", triangles.size()), triangles);
  scene.AddInstance(mesh, Mat4::Identity(), "displaced_sphere");
  return mesh;
}

uint32_t AddFloorGrid(Scene& scene, uint32_t cells, float cx, float cz, float y, float halfExtent) {
  if (cells == 0) throw Error("a floor needs at least one cell");
  const uint32_t side = cells + 1;
  std::vector<Vec3> vertices;
  vertices.reserve(static_cast<size_t>(side) * side);
  for (uint32_t j = 0; j < side; ++j)
    for (uint32_t i = 0; i < side; ++i) {
      const double s = -1.0 + 2.0 * i / cells, t = -1.0 + 2.0 * j / cells;
      vertices.push_back({cx + static_cast<float>(s * halfExtent), y, cz + static_cast<float>(t * halfExtent)});
    }
  const uint32_t first = scene.AddVertices(vertices);
  std::vector<Triangle> triangles;
  triangles.reserve(2ull * cells * cells);
  for (uint32_t j = 0; j < cells; ++j)
    for (uint32_t i = 0; i < cells; ++i) {
      const uint32_t a = first + j * side + i;
      const uint32_t b = a + 1, c = a + side, d = a + side + 1;
      // Wound so the geometric normal points up (+Y), toward the camera.
      Triangle t0, t1;
      t0.v[0] = a;
      t0.v[1] = c;
      t0.v[2] = d;
      t1.v[0] = a;
      t1.v[1] = d;
      t1.v[2] = b;
      triangles.push_back(t0);
      triangles.push_back(t1);
    }
  const uint32_t mesh = scene.AddMesh("floor", triangles);
  scene.AddInstance(mesh, Mat4::Identity(), "floor");
  return mesh;
}

}  // namespace rg::bench
