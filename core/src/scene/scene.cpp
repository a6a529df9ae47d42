// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/scene.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace rg {
namespace {

// One counter serves scene uids and mesh versions, so both are unique across
// the whole process: two copies of a Scene that diverge after the copy still
// never hand a BVH cache the same (uid, mesh, version) for different geometry.
std::atomic<uint64_t> g_nextId{1};

uint64_t NextId() {
  return g_nextId.fetch_add(1, std::memory_order_relaxed);
}

uint32_t CheckedCount(size_t current, size_t added, const char* what) {
  if (added > std::numeric_limits<uint32_t>::max() - current)
    throw Error(fmt::format("too many {}: {} + {} exceeds the 32-bit index range", what, current, added));
  return static_cast<uint32_t>(current);
}

void ValidateTriangles(const std::string& meshName, std::span<const Triangle> triangles, size_t vertexCount,
                       size_t normalCount, size_t materialCount) {
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    for (int k = 0; k < 3; ++k) {
      if (t.v[k] >= vertexCount)
        throw Error(fmt::format("mesh '{}': triangle {} vertex index {} is out of range (the scene has {} vertices)",
                                meshName, i, t.v[k], vertexCount));
      if (t.n[k] < -1 || (t.n[k] >= 0 && static_cast<size_t>(t.n[k]) >= normalCount))
        throw Error(
            fmt::format("mesh '{}': triangle {} normal index {} is out of range (the scene has {} normals; "
                        "-1 means none)",
                        meshName, i, t.n[k], normalCount));
    }
    if (t.material >= materialCount)
      throw Error(fmt::format("mesh '{}': triangle {} material index {} is out of range (the scene has {} materials)",
                              meshName, i, t.material, materialCount));
  }
}

void CheckTransform(const std::string& name, const Mat4& objectToWorld) {
  if (!objectToWorld.IsFinite())
    throw Error(fmt::format("instance '{}': the transform has a non-finite element", name));
  if (objectToWorld(3, 0) != 0.0f || objectToWorld(3, 1) != 0.0f || objectToWorld(3, 2) != 0.0f ||
      objectToWorld(3, 3) != 1.0f)
    throw Error(fmt::format("instance '{}': the transform is not affine (last row {} {} {} {}, expected 0 0 0 1)", name,
                            objectToWorld(3, 0), objectToWorld(3, 1), objectToWorld(3, 2), objectToWorld(3, 3)));
  Mat4 inverse;
  if (!objectToWorld.InverseAffine(inverse))
    throw Error(fmt::format("instance '{}': the transform is singular (it flattens the mesh)", name));
}

void CheckVec3(Vec3 v, const char* what) {
  if (!IsFinite(v)) throw Error(fmt::format("{} ({}, {}, {}) is not finite", what, v.x, v.y, v.z));
}

void CheckColor(Vec3 c, const char* what) {
  CheckVec3(c, what);
  if (c.x < 0.0f || c.y < 0.0f || c.z < 0.0f)
    throw Error(fmt::format("{} ({}, {}, {}) has a negative component", what, c.x, c.y, c.z));
}

void CheckLight(const Light& l) {
  CheckVec3(l.position, "light position");
  CheckVec3(l.direction, "light direction");
  CheckColor(l.color, "light colour");
  if (!std::isfinite(l.intensity) || l.intensity < 0.0f)
    throw Error(fmt::format("light intensity {} must be a finite number of at least 0", l.intensity));
  if (l.type != Light::Type::Point && Length(l.direction) == 0.0f) throw Error("light direction is zero");
  if (l.type == Light::Type::Spot &&
      !(l.innerConeDeg >= 0.0f && l.outerConeDeg > 0.0f && l.outerConeDeg <= 90.0f && l.innerConeDeg <= l.outerConeDeg))
    throw Error(fmt::format("spot cone angles {} and {} degrees are out of range (0 <= inner <= outer <= 90)",
                            l.innerConeDeg, l.outerConeDeg));
}

}  // namespace

Scene::Scene() : m_uid(NextId()) {
  m_materials.push_back(Material{});
  m_versions = SceneVersions{NextId(), NextId(), NextId(), NextId(), 0, NextId()};
}

void Scene::Clear() {
  const uint64_t meshWrites = m_meshWrites;
  *this = Scene();
  m_meshWrites = meshWrites;
}

uint32_t Scene::AddVertices(std::span<const Vec3> positions) {
  uint32_t first = CheckedCount(m_vertices.size(), positions.size(), "vertices");
  m_vertices.insert(m_vertices.end(), positions.begin(), positions.end());
  m_versions.geometry = NextId();
  return first;
}

uint32_t Scene::AddNormals(std::span<const Vec3> normals) {
  uint32_t first = CheckedCount(m_normals.size(), normals.size(), "normals");
  m_normals.insert(m_normals.end(), normals.begin(), normals.end());
  m_versions.geometry = NextId();
  return first;
}

uint32_t Scene::AddMaterial(const Material& material) {
  uint32_t index = CheckedCount(m_materials.size(), 1, "materials");
  m_materials.push_back(material);
  m_versions.materials = NextId();
  return index;
}

uint32_t Scene::AddMesh(const std::string& name, std::span<const Triangle> triangles) {
  ValidateTriangles(name, triangles, m_vertices.size(), m_normals.size(), m_materials.size());
  Mesh mesh;
  mesh.name = name;
  mesh.firstTriangle = CheckedCount(m_triangles.size(), triangles.size(), "triangles");
  mesh.triangleCount = static_cast<uint32_t>(triangles.size());
  mesh.version = NextId();
  uint32_t index = CheckedCount(m_meshes.size(), 1, "meshes");
  m_triangles.insert(m_triangles.end(), triangles.begin(), triangles.end());
  m_meshes.push_back(std::move(mesh));
  m_versions.geometry = NextId();
  ++m_meshWrites;
  return index;
}

void Scene::SetMeshTriangles(uint32_t mesh, std::span<const Triangle> triangles) {
  if (mesh >= m_meshes.size())
    throw Error(fmt::format("unknown mesh {} (the scene has {} meshes)", mesh, m_meshes.size()));
  Mesh& m = m_meshes[mesh];
  if (triangles.size() != m.triangleCount)
    throw Error(fmt::format("mesh '{}' has {} triangles; cannot replace them with {}", m.name, m.triangleCount,
                            triangles.size()));
  ValidateTriangles(m.name, triangles, m_vertices.size(), m_normals.size(), m_materials.size());
  std::copy(triangles.begin(), triangles.end(), m_triangles.begin() + m.firstTriangle);
  m.version = NextId();
  m_versions.geometry = NextId();
  ++m_meshWrites;
}

void Scene::SetNormals(uint32_t first, std::span<const Vec3> normals) {
  if (first > m_normals.size() || normals.size() > m_normals.size() - first)
    throw Error(fmt::format("normals [{}, {}) are out of range (the scene has {} normals)", first,
                            static_cast<uint64_t>(first) + normals.size(), m_normals.size()));
  if (normals.empty()) return;
  std::copy(normals.begin(), normals.end(), m_normals.begin() + first);
  m_versions.geometry = NextId();
}

void Scene::SetVertices(uint32_t first, std::span<const Vec3> positions) {
  if (first > m_vertices.size() || positions.size() > m_vertices.size() - first)
    throw Error(fmt::format("vertices [{}, {}) are out of range (the scene has {} vertices)", first,
                            static_cast<uint64_t>(first) + positions.size(), m_vertices.size()));
  if (positions.empty()) return;
  std::copy(positions.begin(), positions.end(), m_vertices.begin() + first);
  m_versions.geometry = NextId();
  const uint64_t end = static_cast<uint64_t>(first) + positions.size();
  for (Mesh& mesh : m_meshes) {
    for (uint32_t i = 0; i < mesh.triangleCount; ++i) {
      const Triangle& t = m_triangles[mesh.firstTriangle + i];
      if ((t.v[0] >= first && t.v[0] < end) || (t.v[1] >= first && t.v[1] < end) || (t.v[2] >= first && t.v[2] < end)) {
        mesh.version = NextId();
        ++m_meshWrites;
        break;
      }
    }
  }
}

uint32_t Scene::AddInstance(uint32_t mesh, const Mat4& objectToWorld, const std::string& name) {
  if (mesh >= m_meshes.size())
    throw Error(fmt::format("instance '{}': unknown mesh {} (the scene has {} meshes)", name, mesh, m_meshes.size()));
  CheckTransform(name, objectToWorld);
  uint32_t index = CheckedCount(m_instances.size(), 1, "instances");
  m_instances.push_back(Instance{name, mesh, objectToWorld});
  m_versions.instances = NextId();
  return index;
}

void Scene::SetInstanceTransform(uint32_t instance, const Mat4& objectToWorld) {
  if (instance >= m_instances.size())
    throw Error(fmt::format("unknown instance {} (the scene has {} instances)", instance, m_instances.size()));
  Instance& inst = m_instances[instance];
  CheckTransform(inst.name, objectToWorld);
  if (inst.transform.m == objectToWorld.m) return;
  inst.transform = objectToWorld;
  m_versions.instances = NextId();
}

void Scene::SetMaterial(uint32_t index, const Material& material) {
  if (index >= m_materials.size())
    throw Error(fmt::format("unknown material {} (the scene has {} materials)", index, m_materials.size()));
  m_materials[index] = material;
  m_versions.materials = NextId();
}

void Scene::AddLight(const Light& light) {
  CheckLight(light);
  m_lights.push_back(light);
  m_versions.lights = NextId();
}

void Scene::SetLights(std::span<const Light> lights) {
  for (const Light& l : lights) CheckLight(l);
  m_lights.assign(lights.begin(), lights.end());
  m_versions.lights = NextId();
}

void Scene::ClearLights() {
  if (m_lights.empty()) return;
  m_lights.clear();
  m_versions.lights = NextId();
}

void Scene::SetCamera(const Camera& camera) {
  m_camera = camera;
  m_hasCamera = true;
  m_versions.camera = NextId();
}

void Scene::ClearCamera() {
  m_camera = Camera{};
  m_hasCamera = false;
  m_versions.camera = 0;
}

void Scene::SetWorldColor(Vec3 color) {
  CheckColor(color, "world colour");
  if (color == m_world) return;
  m_world = color;
  m_versions.world = NextId();
}

Bounds Scene::MeshBounds(uint32_t mesh) const {
  if (mesh >= m_meshes.size())
    throw Error(fmt::format("unknown mesh {} (the scene has {} meshes)", mesh, m_meshes.size()));
  const Mesh& m = m_meshes[mesh];
  Bounds b;
  for (uint32_t i = 0; i < m.triangleCount; ++i) {
    const Triangle& t = m_triangles[m.firstTriangle + i];
    for (uint32_t v : t.v) {
      const Vec3 p = m_vertices[v];
      if (IsFinite(p)) b.Extend(p);
    }
  }
  return b;
}

Bounds Scene::WorldBounds() const {
  std::vector<Bounds> meshBounds(m_meshes.size());
  std::vector<bool> known(m_meshes.size(), false);
  Bounds world;
  for (const Instance& inst : m_instances) {
    if (!known[inst.mesh]) {
      meshBounds[inst.mesh] = MeshBounds(inst.mesh);
      known[inst.mesh] = true;
    }
    const Bounds& b = meshBounds[inst.mesh];
    if (!b.Valid()) continue;
    if (inst.transform.IsIdentity()) {
      world.Extend(b);
      continue;
    }
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p{(corner & 1) ? b.hi.x : b.lo.x, (corner & 2) ? b.hi.y : b.lo.y, (corner & 4) ? b.hi.z : b.lo.z};
      world.Extend(inst.transform.TransformPoint(p));
    }
  }
  return world;
}

SceneStats Scene::Stats() const {
  SceneStats s;
  s.vertices = m_vertices.size();
  s.normals = m_normals.size();
  s.triangles = m_triangles.size();
  s.meshes = m_meshes.size();
  s.instances = m_instances.size();
  s.materials = m_materials.size();
  s.lights = m_lights.size();
  for (const Instance& inst : m_instances) s.instancedTriangles += m_meshes[inst.mesh].triangleCount;
  return s;
}

Camera FrameBounds(const Bounds& bounds, float fovYDeg, float aspect) {
  if (!(fovYDeg > 0.0f && fovYDeg < 180.0f))
    throw Error(fmt::format("field of view {} degrees is out of range (0, 180)", fovYDeg));
  if (!(aspect > 0.0f) || !std::isfinite(aspect))
    throw Error(fmt::format("aspect ratio {} is not a positive number", aspect));

  Camera camera;
  camera.fovYDeg = fovYDeg;
  const Vec3 centre = bounds.Centre();
  float radius = 0.5f * Length(bounds.Extent());
  if (!bounds.Valid() || !IsFinite(centre) || !std::isfinite(radius)) return camera;
  // A single point still needs a camera that is not at its target.
  if (!(radius > 0.0f)) radius = 1.0f;

  // The sphere touches a frustum side plane when d * sin(halfAngle) == radius,
  // so the narrower of the two half-angles decides the distance.
  const double halfY = 0.5 * static_cast<double>(fovYDeg) * 3.14159265358979323846 / 180.0;
  const double halfX = std::atan(std::tan(halfY) * static_cast<double>(aspect));
  const double distance = static_cast<double>(radius) / std::sin(std::min(halfX, halfY));

  camera.target = centre;
  camera.position = centre + Vec3{0.0f, 0.0f, static_cast<float>(distance)};
  camera.up = {0.0f, 1.0f, 0.0f};
  return camera;
}

}  // namespace rg
