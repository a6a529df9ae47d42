// SPDX-License-Identifier: LGPL-3.0-or-later
#pragma once

#include <rendergirl/math.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace rg {

/// A material in MTL terms. Defaults are those of a plain white diffuse
/// surface, used when a face has no material or the MTL file is absent.
struct Material {
  std::string name = "default";
  Vec3 kd{0.8f, 0.8f, 0.8f};  ///< diffuse colour (Kd)
  Vec3 ks{0.0f, 0.0f, 0.0f};  ///< specular colour (Ks); also the mirror weight when illum asks for reflection
  Vec3 ke{0.0f, 0.0f, 0.0f};  ///< emission (Ke)
  float ns = 32.0f;           ///< Blinn-Phong exponent (Ns)
  float d = 1.0f;             ///< dissolve (d): 1 opaque; 1 - d is transmitted when illum allows it
  float ni = 1.5f;            ///< index of refraction (Ni)
  int illum = 2;              ///< MTL illumination model 0..10
  float roughness = -1.0f;    ///< Pr (MTL's PBR extension), 0..1; < 0: absent (the path tracer derives it from Ns)
  float metallic = 0.0f;      ///< Pm (MTL's PBR extension), 0..1
};

/// A light source. Intensity scales colour: point and spot lights fall off
/// with the inverse square of distance, the sun does not.
struct Light {
  /// Kind of light.
  enum class Type { Point, Sun, Spot };
  Type type = Type::Point;
  Vec3 position{0.0f, 0.0f, 0.0f};    ///< point, spot
  Vec3 direction{0.0f, -1.0f, 0.0f};  ///< direction light travels (sun, spot)
  Vec3 color{1.0f, 1.0f, 1.0f};
  float intensity = 1.0f;
  float innerConeDeg = 30.0f;  ///< spot: full intensity inside this half-angle
  float outerConeDeg = 45.0f;  ///< spot: zero outside this half-angle
};

/// Pinhole camera per the camera contract (see docs/ARCHITECTURE.md).
struct Camera {
  Vec3 position{0.0f, 0.0f, 1.0f};
  Vec3 target{0.0f, 0.0f, 0.0f};
  Vec3 up{0.0f, 1.0f, 0.0f};
  float fovYDeg = 45.0f;  ///< vertical field of view in degrees
  /// Lens shift (off-centre projection, as a shift lens or Blender's camera
  /// shift): the image centre moves right by this fraction of the image width.
  float shiftX = 0.0f;
  /// Lens shift: the image centre moves up by this fraction of the image height.
  float shiftY = 0.0f;
};

/// One triangle of the global triangle buffer (OBJ-shaped: indices into the
/// scene's global vertex and normal buffers).
struct Triangle {
  uint32_t v[3] = {0, 0, 0};
  int32_t n[3] = {-1, -1, -1};  ///< -1: no normal (flat shading)
  uint32_t material = 0;
};

/// A mesh: a contiguous range of the global triangle buffer.
struct Mesh {
  std::string name;
  uint32_t firstTriangle = 0;
  uint32_t triangleCount = 0;
  uint64_t version = 0;  ///< bumped whenever the mesh's geometry changes
};

/// One placement of a mesh in the world.
struct Instance {
  std::string name;
  uint32_t mesh = 0;
  Mat4 transform;  ///< object to world
};

/// What a scene's contents are, by category: each field is a process-unique
/// id renewed whenever that category changes, so equal versions mean equal
/// contents (the way Cycles' managers tag updates). The render session
/// rebuilds and uploads only the categories whose version moved.
struct SceneVersions {
  uint64_t geometry = 0;   ///< vertices, normals, meshes and their triangles
  uint64_t instances = 0;  ///< which meshes are placed, and their transforms
  uint64_t materials = 0;  ///< the material table
  uint64_t lights = 0;     ///< the light list
  uint64_t camera = 0;     ///< the camera (0 while the scene has none)
  uint64_t world = 0;      ///< the world colour
};

/// Counts of what a scene holds.
struct SceneStats {
  uint64_t vertices = 0, normals = 0, triangles = 0, meshes = 0, instances = 0, materials = 0, lights = 0;
  uint64_t instancedTriangles = 0;  ///< triangles summed over instances
};

/// The scene: global buffers in the OBJ's shape plus meshes, instances,
/// materials, lights, camera and world colour. Knows nothing of OpenCL.
class Scene {
 public:
  /// An empty scene with the default material at index 0.
  Scene();

  /// Removes everything and restores the default material.
  void Clear();

  /// Appends vertices to the global buffer; returns the index of the first.
  uint32_t AddVertices(std::span<const Vec3> positions);
  /// Appends normals to the global buffer; returns the index of the first.
  uint32_t AddNormals(std::span<const Vec3> normals);
  /// Appends a material; returns its index.
  uint32_t AddMaterial(const Material& material);
  /// Appends a mesh made of triangles that index the global buffers. Throws
  /// rg::Error naming the value when an index is out of range.
  uint32_t AddMesh(const std::string& name, std::span<const Triangle> triangles);
  /// Replaces a mesh's triangles in place (same count) and bumps its version.
  void SetMeshTriangles(uint32_t mesh, std::span<const Triangle> triangles);
  /// Overwrites global normals [first, first + n) (shading only: no BVH is rebuilt).
  void SetNormals(uint32_t first, std::span<const Vec3> normals);
  /// Overwrites global vertices [first, first + n) and bumps the version of
  /// every mesh that uses one of them.
  void SetVertices(uint32_t first, std::span<const Vec3> positions);
  /// Places a mesh in the world; returns the instance index (the object id).
  /// Throws rg::Error when the mesh is unknown or the transform is singular or not finite.
  uint32_t AddInstance(uint32_t mesh, const Mat4& objectToWorld, const std::string& name = {});
  /// Moves an instance (checked as AddInstance checks); a render after it
  /// rebuilds the top level only.
  void SetInstanceTransform(uint32_t instance, const Mat4& objectToWorld);
  /// Replaces a material in place; a render after it uploads the material table only.
  void SetMaterial(uint32_t index, const Material& material);
  /// Adds a light. Throws rg::Error naming the value when a field is not
  /// finite, the intensity is negative or a direction is zero.
  void AddLight(const Light& light);
  /// Replaces the whole light list (each light checked as AddLight checks).
  void SetLights(std::span<const Light> lights);
  /// Removes all lights.
  void ClearLights();
  /// Sets the camera (HasCamera() becomes true).
  void SetCamera(const Camera& camera);
  /// Forgets the camera: renders frame the scene again.
  void ClearCamera();
  /// True once SetCamera was called.
  bool HasCamera() const { return m_hasCamera; }
  /// Background and ambient colour (linear RGB). Throws rg::Error for a
  /// component that is negative or not finite.
  void SetWorldColor(Vec3 color);

  const std::vector<Vec3>& Vertices() const { return m_vertices; }        ///< global vertex buffer
  const std::vector<Vec3>& Normals() const { return m_normals; }          ///< global normal buffer
  const std::vector<Triangle>& Triangles() const { return m_triangles; }  ///< global triangle buffer
  const std::vector<Mesh>& Meshes() const { return m_meshes; }            ///< meshes
  const std::vector<Instance>& Instances() const { return m_instances; }  ///< instances (object ids)
  const std::vector<Material>& Materials() const { return m_materials; }  ///< materials, 0 = default
  const std::vector<Light>& Lights() const { return m_lights; }           ///< lights
  const rg::Camera& GetCamera() const { return m_camera; }                ///< camera (valid if HasCamera())
  Vec3 WorldColor() const { return m_world; }                             ///< background colour

  /// Bounds of one mesh in object space over its finite vertices.
  Bounds MeshBounds(uint32_t mesh) const;
  /// Bounds of every instance in world space (finite vertices only).
  Bounds WorldBounds() const;
  /// Counts.
  SceneStats Stats() const;
  /// A process-unique id of this scene's contents, renewed by Clear(); with
  /// Mesh::version it keys cached bottom-level BVHs.
  uint64_t Uid() const { return m_uid; }
  /// The version of each category of contents (see SceneVersions).
  const SceneVersions& Versions() const { return m_versions; }
  /// Meshes added or given new geometry since the scene was constructed
  /// (AddMesh, SetMeshTriangles, SetVertices; kept across Clear()): what a
  /// front end exported.
  uint64_t MeshWrites() const { return m_meshWrites; }

 private:
  std::vector<Vec3> m_vertices;
  std::vector<Vec3> m_normals;
  std::vector<Triangle> m_triangles;
  std::vector<Mesh> m_meshes;
  std::vector<Instance> m_instances;
  std::vector<Material> m_materials;
  std::vector<Light> m_lights;
  rg::Camera m_camera;
  bool m_hasCamera = false;
  Vec3 m_world{0.05f, 0.05f, 0.05f};
  uint64_t m_uid = 0;
  SceneVersions m_versions;
  uint64_t m_meshWrites = 0;
};

/// Throws rg::Error naming the reason when `camera` cannot make rays for an
/// image of that size (position == target, up parallel to the view, fov out
/// of (0, 180), a lens shift that is not finite).
void ValidateCamera(const Camera& camera, uint32_t width, uint32_t height);

/// A camera that frames `bounds` from the +Z side, looking at its centre, so
/// the bounding sphere fits both fields of view.
Camera FrameBounds(const Bounds& bounds, float fovYDeg, float aspect);

}  // namespace rg
