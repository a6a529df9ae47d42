// SPDX-License-Identifier: LGPL-3.0-or-later
#include "support/test_meshes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <utility>

namespace rg::test {

void MeshData::Add(uint32_t a, uint32_t b, uint32_t c) {
  Triangle t;
  t.v[0] = a;
  t.v[1] = b;
  t.v[2] = c;
  triangles.push_back(t);
}

std::vector<std::pair<uint32_t, uint32_t>> MeshData::Edges() const {
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (const Triangle& t : triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = t.v[k], b = t.v[(k + 1) % 3];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  return {edges.begin(), edges.end()};
}

MeshData Icosphere(int subdivisions, float radius, Vec3 centre) {
  // Unit directions kept in double until the end, so each shared midpoint is
  // computed once and stored once: neighbours see the very same floats.
  struct D3 {
    double x, y, z;
  };
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<D3> dirs = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                          {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  auto unit = [](D3 d) {
    double l = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    return D3{d.x / l, d.y / l, d.z / l};
  };
  for (D3& d : dirs) d = unit(d);
  std::vector<std::array<uint32_t, 3>> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                                {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                                {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                                {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;
    auto mid = [&](uint32_t a, uint32_t b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      const D3 p = unit({dirs[a].x + dirs[b].x, dirs[a].y + dirs[b].y, dirs[a].z + dirs[b].z});
      dirs.push_back(p);
      const auto index = static_cast<uint32_t>(dirs.size() - 1);
      midpoints.emplace(key, index);
      return index;
    };
    std::vector<std::array<uint32_t, 3>> next;
    next.reserve(faces.size() * 4);
    for (const auto& f : faces) {
      const uint32_t ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    faces = std::move(next);
  }
  MeshData m;
  m.vertices.reserve(dirs.size());
  for (const D3& d : dirs)
    m.vertices.push_back({static_cast<float>(centre.x + radius * d.x), static_cast<float>(centre.y + radius * d.y),
                          static_cast<float>(centre.z + radius * d.z)});
  for (const auto& f : faces) m.Add(f[0], f[1], f[2]);
  return m;
}

MeshData ExponentialSpread(int count) {
  MeshData mesh;
  for (int i = 0; i < count; ++i) {
    const float x = std::ldexp(1.0f, i % 60) * (1.0f + 0.001f * static_cast<float>(i));
    const uint32_t b = static_cast<uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back({x, 0, 0});
    mesh.vertices.push_back({x, 1, 0});
    mesh.vertices.push_back({x, 0, 1});
    mesh.Add(b, b + 1, b + 2);
  }
  return mesh;
}

MeshData Grid(int n, float step, Vec3 origin, const std::function<float(int, int)>& height) {
  MeshData m;
  const int side = n + 1;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.vertices.push_back({origin.x + static_cast<float>(i) * step, origin.y + static_cast<float>(j) * step,
                            origin.z + (height ? height(i, j) : 0.0f)});
  auto at = [side](int i, int j) { return static_cast<uint32_t>(j * side + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if ((i + j) % 2 == 0) {
        m.Add(at(i, j), at(i + 1, j), at(i + 1, j + 1));
        m.Add(at(i, j), at(i + 1, j + 1), at(i, j + 1));
      } else {
        m.Add(at(i, j), at(i + 1, j), at(i, j + 1));
        m.Add(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
      }
    }
  return m;
}

uint32_t AddToScene(Scene& scene, const MeshData& mesh, const Mat4& objectToWorld, const char* name) {
  const uint32_t first = scene.AddVertices(mesh.vertices);
  std::vector<Triangle> tris = mesh.triangles;
  for (Triangle& t : tris)
    for (uint32_t& v : t.v) v += first;
  const uint32_t meshIndex = scene.AddMesh(name, tris);
  return scene.AddInstance(meshIndex, objectToWorld, name);
}

}  // namespace rg::test
