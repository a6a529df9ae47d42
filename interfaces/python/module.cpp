// SPDX-License-Identifier: LGPL-3.0-or-later
// _rendergirl: the core's public API for Python (the Blender add-on). Geometry
// comes in as buffers (NumPy arrays or anything with the buffer protocol) and
// images go out as buffers, so no Python loop touches a vertex or a pixel.
// Only the buffer protocol is used, never NumPy's C API, so one build works
// with whichever NumPy the host Python carries.
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <rendergirl/device.h>
#include <rendergirl/error.h>
#include <rendergirl/limits.h>
#include <rendergirl/scene.h>
#include <rendergirl/session.h>
#include <rendergirl/settings.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace py = pybind11;

namespace rg::python {
namespace {

// A read-only view of a caller's buffer as `rows` x `cols` elements of 4 bytes.
struct View {
  py::buffer_info info;
  size_t rows = 0;
  const void* Data() const { return info.ptr; }
};

bool IsFloat32(const py::buffer_info& b) { return b.itemsize == 4 && b.format == "f"; }
bool IsInt32(const py::buffer_info& b) {
  return b.itemsize == 4 && b.format.size() == 1 && std::strchr("iIlL", b.format[0]) != nullptr;
}

// Accepts a C-contiguous (n, cols) or flat (n * cols,) buffer of float32 or
// 32-bit integers; throws rg::Error naming the argument otherwise.
View GetView(const py::buffer& obj, const char* what, bool floats, size_t cols) {
  View v{obj.request(), 0};
  const py::buffer_info& b = v.info;
  if (floats ? !IsFloat32(b) : !IsInt32(b))
    throw Error(fmt::format("{} must hold {} (got format '{}', {} bytes per item)", what,
                            floats ? "float32" : "32-bit integers", b.format, b.itemsize));
  ssize_t expect = b.itemsize;
  for (ssize_t d = b.ndim - 1; d >= 0; --d) {
    if (b.shape[d] > 1 && b.strides[d] != expect)
      throw Error(fmt::format("{} must be C-contiguous", what));
    expect *= b.shape[d];
  }
  const size_t total = static_cast<size_t>(b.size);
  if (b.ndim == 2 && static_cast<size_t>(b.shape[1]) != cols)
    throw Error(fmt::format("{} must have {} columns (got shape ({}, {}))", what, cols, b.shape[0], b.shape[1]));
  if (b.ndim > 2 || total % cols != 0)
    throw Error(fmt::format("{} must be ({}, {}) or flat with a multiple of {} items (got {} items in {} dimensions)",
                            what, "n", cols, cols, total, b.ndim));
  v.rows = total / cols;
  return v;
}

Vec3 ToVec3(const std::vector<float>& v, const char* what) {
  if (v.size() != 3) throw Error(fmt::format("{} needs 3 components (got {})", what, v.size()));
  return {v[0], v[1], v[2]};
}

// Pixel data handed to Python: owns its floats and exposes them as a buffer
// of the given shape (rows first), so np.asarray() and Blender's foreach_set
// read it without a copy.
class FloatImage {
 public:
  FloatImage(std::vector<float> data, std::vector<ssize_t> shape) : m_data(std::move(data)), m_shape(std::move(shape)) {}
  py::buffer_info Info() {
    std::vector<ssize_t> strides(m_shape.size());
    ssize_t s = sizeof(float);
    for (size_t i = m_shape.size(); i-- > 0;) {
      strides[i] = s;
      s *= m_shape[i];
    }
    return py::buffer_info(m_data.data(), sizeof(float), py::format_descriptor<float>::format(),
                           static_cast<ssize_t>(m_shape.size()), m_shape, strides, true);
  }
  size_t Size() const { return m_data.size(); }

 private:
  std::vector<float> m_data;
  std::vector<ssize_t> m_shape;
};

// Same for 32-bit ids (object and triangle AOVs).
class UIntImage {
 public:
  UIntImage(std::vector<uint32_t> data, std::vector<ssize_t> shape) : m_data(std::move(data)), m_shape(std::move(shape)) {}
  py::buffer_info Info() {
    std::vector<ssize_t> strides(m_shape.size());
    ssize_t s = sizeof(uint32_t);
    for (size_t i = m_shape.size(); i-- > 0;) {
      strides[i] = s;
      s *= m_shape[i];
    }
    return py::buffer_info(m_data.data(), sizeof(uint32_t), py::format_descriptor<uint32_t>::format(),
                           static_cast<ssize_t>(m_shape.size()), m_shape, strides, true);
  }

 private:
  std::vector<uint32_t> m_data;
  std::vector<ssize_t> m_shape;
};

// What one render returns: images (top row first, as the core gives them) and figures.
struct RenderResult {
  uint32_t width = 0, height = 0;
  bool complete = true;
  std::shared_ptr<FloatImage> rgba, depth, normal;
  std::shared_ptr<UIntImage> object, triangle;
  RenderStats stats;
};

// The core's limits, as ValidateSettings enforces them.

Mat4 ToMat4(const py::buffer& matrix, const char* what, const std::string& name) {
  View m = GetView(matrix, "matrix", true, 4);
  if (m.rows != 4) throw Error(fmt::format("{} '{}': matrix must be 4x4 (got {} rows)", what, name, m.rows));
  Mat4 t;
  std::memcpy(t.m.data(), m.Data(), sizeof(float) * 16);
  return t;
}

// One mesh's geometry as the caller passed it, checked, before it reaches the scene.
struct MeshInput {
  View pos, tri, mat;
  bool hasMaterials = false;
  std::vector<Vec3> normals;  // empty: flat shading
  bool hasNormals = false;
};

MeshInput ReadMesh(const std::string& name, const py::buffer& positions, const py::buffer& triangles,
                   const py::object& materials, const py::object& cornerNormals, uint32_t materialCount) {
  MeshInput in;
  in.pos = GetView(positions, "positions", true, 3);
  in.tri = GetView(triangles, "triangles", false, 3);
  const uint32_t* idx = static_cast<const uint32_t*>(in.tri.Data());
  for (size_t i = 0; i < in.tri.rows * 3; ++i)
    if (idx[i] >= in.pos.rows)
      throw Error(fmt::format("mesh '{}': triangle {} uses vertex {} of {}", name, i / 3,
                              static_cast<int32_t>(idx[i]), in.pos.rows));
  if (!materials.is_none()) {
    in.mat = GetView(materials.cast<py::buffer>(), "materials", false, 1);
    if (in.mat.rows != in.tri.rows)
      throw Error(fmt::format("mesh '{}': {} material indices for {} triangles", name, in.mat.rows, in.tri.rows));
    const uint32_t* mats = static_cast<const uint32_t*>(in.mat.Data());
    for (size_t i = 0; i < in.mat.rows; ++i)
      if (mats[i] >= materialCount)
        throw Error(fmt::format("mesh '{}': triangle {} uses material {} of {}", name, i, mats[i], materialCount));
    in.hasMaterials = true;
  }
  if (!cornerNormals.is_none()) {
    View nrm = GetView(cornerNormals.cast<py::buffer>(), "corner_normals", true, 3);
    if (nrm.rows != in.tri.rows * 3)
      throw Error(fmt::format("mesh '{}': {} corner normals for {} triangles (need 3 per triangle)", name, nrm.rows,
                              in.tri.rows));
    in.normals.resize(nrm.rows);
    std::memcpy(in.normals.data(), nrm.Data(), nrm.rows * sizeof(Vec3));
    in.hasNormals = true;
  }
  return in;
}

std::span<const Vec3> Positions(const MeshInput& in) {
  return {static_cast<const Vec3*>(in.pos.Data()), in.pos.rows};
}

// The scene's triangles for `in` with its vertices at `vertexBase` and its
// corner normals (if any) at `normalBase`.
std::vector<Triangle> MakeTriangles(const MeshInput& in, uint32_t vertexBase, int32_t normalBase) {
  const uint32_t* idx = static_cast<const uint32_t*>(in.tri.Data());
  const uint32_t* mats = in.hasMaterials ? static_cast<const uint32_t*>(in.mat.Data()) : nullptr;
  std::vector<Triangle> out(in.tri.rows);
  for (size_t i = 0; i < in.tri.rows; ++i) {
    Triangle& t = out[i];
    for (int k = 0; k < 3; ++k) {
      t.v[k] = vertexBase + idx[i * 3 + k];
      t.n[k] = normalBase >= 0 ? normalBase + static_cast<int32_t>(i * 3 + k) : -1;
    }
    t.material = mats ? mats[i] : 0u;
  }
  return out;
}

bool SameTriangles(std::span<const Triangle> a, std::span<const Triangle> b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](const Triangle& x, const Triangle& y) {
           return std::memcmp(&x, &y, sizeof(Triangle)) == 0;
         });
}

bool SameVec3(std::span<const Vec3> a, std::span<const Vec3> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0);
}

// A thin layer over rg::Session, which owns the scene, its snapshot and the
// renderer. The layer adds what Python needs: buffers in and out, the GIL
// released while rendering, and a lock of its own taken with the GIL
// released, so a thread waiting for a render never holds the GIL the
// render's progress callback needs (rg::Session's lock is then never waited
// on), and the scene is only edited while no render runs.
//
// The thread contract (the class docstring and docs/BLENDER.md say it to
// Python): every method may be called from any thread, and calls are
// serialised by the layer's lock, held for the whole of a render (its BVH
// build included). A call made while a render runs on another thread waits
// for it, except
//  - cancel(), which takes no wait: it stops the render in progress, or a
//    render() already called on another thread that has not started yet;
//    with no render() in flight it does nothing (no stale cancel reaches a
//    later render);
//  - shutdown(), clear() and open() with another device, which cancel the
//    render in progress and every render() waiting to start (they return
//    complete == False) and then wait for the lock, so they return within a
//    launch or a BVH build, not after the whole render;
//  - open() with the device already open, which changes nothing and returns
//    at once.
// Every call but cancel() from inside a render's progress callback raises
// rendergirl.Error before doing anything (it would wait for itself); the
// render carries on unless the callback lets the error out.
class PySession {
 public:
  // As Blender's engines do, a scene without lights is lit by its world
  // alone; default_light turns on the console's default light.
  PySession() { m_core.SetDefaultLight(false); }
  bool DefaultLight() const { return m_defaultLight; }
  void SetDefaultLight(bool on) {
    auto lock = Lock("default_light");
    m_core.SetDefaultLight(on);
    m_defaultLight = on;
  }
  ~PySession() {
    try {
      Shutdown();
    } catch (...) {
    }
  }

  void Open(const std::string& spec) {
    CheckNotInCallback("open");
    {
      // The device already open: nothing changes, so no wait for a render.
      std::lock_guard state(m_stateMutex);
      if (m_opened && m_spec == spec) return;
    }
    // As rg::Session::Open: a render in progress is cancelled when the device changes.
    const Preempt preempt(*this);
    auto lock = Lock("open");
    {
      std::lock_guard state(m_stateMutex);
      m_opened = false;
    }
    m_core.Open(spec);
    std::lock_guard state(m_stateMutex);
    m_spec = spec;
    m_opened = true;
  }
  bool IsOpen() {
    auto lock = Lock("is_open");
    return m_core.IsOpen();
  }
  DeviceInfo Device() {
    auto lock = Lock("device");
    const std::vector<DeviceInfo> devices = m_core.Devices();
    if (devices.empty()) throw Error("no device is open (call open() first)");
    return devices.front();
  }
  // Releases the devices and empties the scene (the Python API's promise).
  void Shutdown() {
    CheckNotInCallback("shutdown");
    {
      // Closed from here on: an open() made meanwhile opens again after this.
      std::lock_guard state(m_stateMutex);
      m_opened = false;
    }
    const Preempt preempt(*this);
    auto lock = Lock("shutdown");
    m_core.Shutdown();
    m_core.ClearScene();
    m_ranges.clear();
    std::lock_guard state(m_stateMutex);
    m_opened = false;
    m_spec.clear();
  }

  // The scene is about to go: a render of it in progress is cancelled first.
  void Clear() {
    CheckNotInCallback("clear");
    const Preempt preempt(*this);
    auto lock = Lock("clear");
    m_core.ClearScene();
    m_ranges.clear();
  }

  uint32_t AddMaterial(const Material& m) {
    auto lock = Lock("add_material");
    return m_core.EditScene().AddMaterial(m);
  }
  void SetMaterial(uint32_t index, const Material& m) {
    auto lock = Lock("set_material");
    m_core.EditScene().SetMaterial(index, m);
  }

  uint32_t AddMesh(const std::string& name, const py::buffer& positions, const py::buffer& triangles,
                   const py::object& materials, const py::object& cornerNormals) {
    auto lock = Lock("add_mesh");
    Scene& scene = m_core.EditScene();
    const MeshInput in = ReadMesh(name, positions, triangles, materials, cornerNormals,
                                  static_cast<uint32_t>(scene.Materials().size()));
    const int32_t normalBase = in.hasNormals ? static_cast<int32_t>(scene.AddNormals(in.normals)) : -1;
    const uint32_t base = scene.AddVertices(Positions(in));
    const uint32_t mesh = scene.AddMesh(name, MakeTriangles(in, base, normalBase));
    m_ranges.resize(mesh + 1);
    m_ranges[mesh] = Range{base, static_cast<uint32_t>(in.pos.rows), normalBase,
                           static_cast<uint32_t>(in.normals.size())};
    return mesh;
  }

  // New geometry for a mesh with the same triangle count (Scene::SetMeshTriangles
  // cannot change it). Vertices and corner normals are overwritten in place
  // when their count is unchanged; otherwise the new ones are appended and the
  // old ones stay unused in the global buffers until clear() (counts'
  // unused_vertices and unused_normals). Unchanged data is not written at all.
  void ReplaceMesh(uint32_t mesh, const py::buffer& positions, const py::buffer& triangles,
                   const py::object& materials, const py::object& cornerNormals) {
    auto lock = Lock("replace_mesh");
    Scene& scene = m_core.EditScene();
    if (mesh >= scene.Meshes().size() || mesh >= m_ranges.size())
      throw Error(fmt::format("unknown mesh {} (the scene has {} meshes)", mesh, scene.Meshes().size()));
    const Mesh& m = scene.Meshes()[mesh];
    const MeshInput in = ReadMesh(m.name, positions, triangles, materials, cornerNormals,
                                  static_cast<uint32_t>(scene.Materials().size()));
    if (in.tri.rows != m.triangleCount)
      throw Error(fmt::format("replace_mesh: mesh '{}' has {} triangles, the new geometry {}: the core replaces "
                              "triangles in place, so a different count needs clear() and the scene added again",
                              m.name, m.triangleCount, in.tri.rows));
    Range& r = m_ranges[mesh];
    // Normals first: their base goes into the triangles.
    int32_t normalBase = -1;
    if (in.hasNormals) {
      const bool same = r.firstNormal >= 0 && r.normalCount == in.normals.size() &&
                        SameVec3(std::span(scene.Normals()).subspan(r.firstNormal, r.normalCount), in.normals);
      if (same) {
        normalBase = r.firstNormal;
      } else if (r.firstNormal >= 0 && r.normalCount == in.normals.size()) {
        scene.SetNormals(static_cast<uint32_t>(r.firstNormal), in.normals);
        normalBase = r.firstNormal;
      } else {
        normalBase = static_cast<int32_t>(scene.AddNormals(in.normals));
        m_unusedNormals += r.normalCount;
      }
    } else {
      m_unusedNormals += r.normalCount;
    }
    if (normalBase != r.firstNormal) {
      r.firstNormal = normalBase;
      r.normalCount = static_cast<uint32_t>(in.normals.size());
    }
    const std::span<const Vec3> pos = Positions(in);
    uint32_t base = r.firstVertex;
    bool writeVertices = false;
    if (pos.size() == r.vertexCount) {
      writeVertices = !SameVec3(std::span(scene.Vertices()).subspan(r.firstVertex, r.vertexCount), pos);
    } else {
      m_unusedVertices += r.vertexCount;
      base = scene.AddVertices(pos);
      r.firstVertex = base;
      r.vertexCount = static_cast<uint32_t>(pos.size());
    }
    const std::vector<Triangle> tris = MakeTriangles(in, base, normalBase);
    const bool writeTriangles =
        !SameTriangles(std::span(scene.Triangles()).subspan(m.firstTriangle, m.triangleCount), tris);
    // The ranges are this mesh's alone (add_mesh appends them), so writing
    // vertices in place changes no other mesh.
    if (writeVertices) scene.SetVertices(base, pos);
    if (writeTriangles) scene.SetMeshTriangles(mesh, tris);
  }

  uint32_t AddInstance(uint32_t mesh, const py::buffer& matrix, const std::string& name) {
    const Mat4 t = ToMat4(matrix, "instance", name);
    auto lock = Lock("add_instance");
    return m_core.EditScene().AddInstance(mesh, t, name);
  }
  void SetInstanceTransform(uint32_t instance, const py::buffer& matrix) {
    const Mat4 t = ToMat4(matrix, "instance", std::to_string(instance));
    auto lock = Lock("set_instance_transform");
    m_core.EditScene().SetInstanceTransform(instance, t);
  }

  void AddLight(const Light& l) {
    auto lock = Lock("add_light");
    m_core.EditScene().AddLight(l);
  }
  void SetLights(const std::vector<Light>& lights) {
    auto lock = Lock("set_lights");
    m_core.EditScene().SetLights(lights);
  }
  void ClearLights() {
    auto lock = Lock("clear_lights");
    m_core.EditScene().ClearLights();
  }
  void SetWorld(const std::vector<float>& c) {
    const Vec3 color = ToVec3(c, "world colour");
    auto lock = Lock("set_world");
    m_core.EditScene().SetWorldColor(color);
  }

  py::dict Counts() {
    auto lock = Lock("counts");
    const SceneStats st = m_core.GetScene().Stats();
    py::dict d;
    d["vertices"] = st.vertices;
    d["normals"] = st.normals;
    d["triangles"] = st.triangles;
    d["meshes"] = st.meshes;
    d["instances"] = st.instances;
    d["materials"] = st.materials;
    d["lights"] = st.lights;
    d["unused_vertices"] = m_unusedVertices;
    d["unused_normals"] = m_unusedNormals;
    return d;
  }

  py::dict Counters() {
    auto lock = Lock("counters");
    const SessionCounters c = m_core.Counters();
    py::dict d;
    d["renders"] = c.renders;
    d["bottom_builds"] = c.bottomBuilds;
    d["top_builds"] = c.topBuilds;
    d["uploaded_geometry_bytes"] = c.uploaded.geometry;
    d["uploaded_top_bytes"] = c.uploaded.top;
    d["uploaded_material_bytes"] = c.uploaded.materials;
    d["uploaded_light_bytes"] = c.uploaded.lights;
    d["uploaded_bytes"] = c.uploaded.Total();
    d["meshes_exported"] = c.meshesExported;
    return d;
  }

  RenderResult Render(const Camera& camera, const RenderSettings& settings, const py::object& progress) {
    CheckNotInCallback("render");
    // In flight from here: cancel() aims at this call even while it waits.
    {
      std::lock_guard state(m_stateMutex);
      ++m_renderCalls;
    }
    struct InFlight {
      PySession& s;
      bool counted = true;
      ~InFlight() {
        if (!counted) return;
        std::lock_guard state(s.m_stateMutex);
        --s.m_renderCalls;
      }
    } inFlight{*this};
    auto lock = Lock("render");
    // Declared after the lock, so it runs while the lock is still held: the
    // call leaves the flight, the cancel aimed at it is consumed, and a
    // Cancel() that reached the core after its render stopped looking is
    // forgotten, so none of them can stop a later render.
    struct Consume {
      PySession& s;
      InFlight& flight;
      ~Consume() {
        std::lock_guard state(s.m_stateMutex);
        --s.m_renderCalls;
        flight.counted = false;
        s.m_inCore = false;
        s.m_cancelRequested = false;
        s.m_core.ResetCancel();
      }
    } consume{*this, inFlight};
    {
      std::lock_guard state(m_stateMutex);
      if (m_cancelRequested || m_preempting > 0) {
        // Cancelled before it started (cancel(), or a shutdown(), open() or
        // clear() waiting for the lock): nothing was rendered.
        RenderResult r;
        r.width = settings.width;
        r.height = settings.height;
        r.complete = false;
        r.rgba = std::make_shared<FloatImage>(std::vector<float>(static_cast<size_t>(settings.width) *
                                                                  settings.height * 4, 0.0f),
                                              std::vector<ssize_t>{settings.height, settings.width, 4});
        return r;
      }
      m_inCore = true;
    }
    m_core.EditScene().SetCamera(camera);
    Frame frame;
    std::unique_ptr<py::error_already_set> pending;
    bool stopped = false;
    ProgressFn fn;
    if (!progress.is_none()) {
      // Called on this thread between launches: take the GIL, ask Python,
      // and stop the render when the callback returns True or raises. Once it
      // has, it is not called again (the core may report the launches that
      // were already under way).
      fn = [&](float fraction) {
        if (pending || stopped) return;
        py::gil_scoped_acquire acquire;
        try {
          if (progress(fraction).cast<bool>()) {
            stopped = true;
            m_core.Cancel();
          }
        } catch (py::error_already_set& e) {
          pending = std::make_unique<py::error_already_set>(std::move(e));
          m_core.Cancel();
        }
      };
    }
    {
      py::gil_scoped_release release;
      m_renderThread.store(std::this_thread::get_id());
      struct Leave {
        PySession& s;
        ~Leave() { s.m_renderThread.store(std::thread::id{}); }
      } leave{*this};
      m_core.Render(settings, frame, fn);
    }
    if (pending) throw std::move(*pending);
    RenderResult r;
    r.width = frame.width;
    r.height = frame.height;
    r.complete = frame.complete;
    r.stats = m_core.LastStats();
    const ssize_t h = frame.height, w = frame.width;
    r.rgba = std::make_shared<FloatImage>(std::move(frame.rgba), std::vector<ssize_t>{h, w, 4});
    if (!frame.depth.empty()) r.depth = std::make_shared<FloatImage>(std::move(frame.depth), std::vector<ssize_t>{h, w});
    if (!frame.normal.empty())
      r.normal = std::make_shared<FloatImage>(std::move(frame.normal), std::vector<ssize_t>{h, w, 3});
    if (!frame.object.empty()) r.object = std::make_shared<UIntImage>(std::move(frame.object), std::vector<ssize_t>{h, w});
    if (!frame.triangle.empty())
      r.triangle = std::make_shared<UIntImage>(std::move(frame.triangle), std::vector<ssize_t>{h, w});
    return r;
  }

  // Any thread, any time, the progress callback included: never waits for
  // the layer's lock (only for the state mutex, held for a few stores).
  void Cancel() {
    std::lock_guard state(m_stateMutex);
    if (m_renderCalls == 0) return;
    m_cancelRequested = true;
    if (m_inCore) m_core.Cancel();
  }

 private:
  // Where add_mesh put a mesh's vertices and corner normals (-1: none).
  struct Range {
    uint32_t firstVertex = 0, vertexCount = 0;
    int32_t firstNormal = -1;
    uint32_t normalCount = 0;
  };

  // The layer's lock, held by every method but cancel(), renders included.
  // It is waited for with the GIL released; a call from inside a render's
  // progress callback is refused (as rg::Session refuses it) instead of
  // waiting for itself.
  void CheckNotInCallback(const char* what) const {
    if (m_renderThread.load() == std::this_thread::get_id())
      throw Error(fmt::format("Session.{} cannot be called from a render's progress callback (only cancel() can)",
                              what));
  }
  std::unique_lock<std::mutex> Lock(const char* what) {
    CheckNotInCallback(what);
    std::unique_lock<std::mutex> lock(m_mutex, std::try_to_lock);
    if (!lock.owns_lock()) {
      py::gil_scoped_release release;
      lock.lock();
    }
    return lock;
  }

  // Held by shutdown(), clear() and open() from before they wait for the
  // lock until they have it: cancels the render in progress, and renders
  // that get the lock meanwhile return at once, complete == False.
  struct Preempt {
    PySession& s;
    explicit Preempt(PySession& session) : s(session) {
      std::lock_guard state(s.m_stateMutex);
      ++s.m_preempting;
      if (s.m_inCore) s.m_core.Cancel();
    }
    ~Preempt() {
      std::lock_guard state(s.m_stateMutex);
      --s.m_preempting;
    }
  };

  rg::Session m_core;
  std::mutex m_mutex;
  std::atomic<bool> m_defaultLight{false};
  // The render's own thread while it is inside the core, so a call from its
  // progress callback is refused instead of waiting for itself.
  std::atomic<std::thread::id> m_renderThread{};
  // Guards what cancel(), open() and shutdown() read without the lock; held
  // only for a few loads and stores, never while waiting for anything else.
  std::mutex m_stateMutex;
  uint32_t m_renderCalls = 0;      // render() calls in flight, waiting or rendering
  uint32_t m_preempting = 0;       // shutdown(), clear(), open() calls waiting for the lock
  bool m_inCore = false;           // a render holds the lock and is inside (or entering) m_core.Render
  bool m_cancelRequested = false;  // cancel() aimed at the render in flight
  bool m_opened = false;           // open() succeeded with m_spec since the last shutdown()
  std::string m_spec;
  std::vector<Range> m_ranges;  // per mesh, since the last clear
  uint64_t m_unusedVertices = 0, m_unusedNormals = 0;
};

py::dict DeviceDict(const DeviceInfo& d) {
  py::dict r;
  r["index"] = d.index;
  r["platform"] = d.platform;
  r["name"] = d.name;
  r["type"] = d.type;
  r["compute_units"] = d.computeUnits;
  r["global_memory_bytes"] = d.globalMemoryBytes;
  r["opencl_version"] = d.openclVersion;
  r["driver_version"] = d.driverVersion;
  return r;
}

}  // namespace
}  // namespace rg::python

PYBIND11_MODULE(_rendergirl, m) {
  using namespace rg;
  using namespace rg::python;
  m.doc() = "RenderGirl's core: scene building and OpenCL rendering (used by the Blender add-on)";
  m.attr("__version__") = RG_PY_VERSION;

  // rg::Error (and anything else the core throws) arrives as RuntimeError
  // subclass rendergirl.Error carrying the core's message unchanged.
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(e.what());
    }
  });

  m.def(
      "list_devices",
      [] {
        py::list out;
        for (const auto& d : ListDevices()) out.append(DeviceDict(d));
        return out;
      },
      "Every OpenCL device as a dict (index, platform, name, type, compute_units, ...); empty without OpenCL.");
  m.def("bvh_modes",
        [] {
          std::vector<std::string> names;
          for (BvhMode mode : kBvhModes) names.push_back(BvhModeName(mode));
          return names;
        },
        "Names accepted by RenderSettings.bvh.");

  py::class_<Material>(m, "Material", "A material in MTL terms (see rg::Material).")
      .def(py::init<>())
      .def_readwrite("name", &Material::name)
      .def_property(
          "kd", [](const Material& x) { return std::vector<float>{x.kd.x, x.kd.y, x.kd.z}; },
          [](Material& x, const std::vector<float>& v) { x.kd = ToVec3(v, "kd"); })
      .def_property(
          "ks", [](const Material& x) { return std::vector<float>{x.ks.x, x.ks.y, x.ks.z}; },
          [](Material& x, const std::vector<float>& v) { x.ks = ToVec3(v, "ks"); })
      .def_property(
          "ke", [](const Material& x) { return std::vector<float>{x.ke.x, x.ke.y, x.ke.z}; },
          [](Material& x, const std::vector<float>& v) { x.ke = ToVec3(v, "ke"); })
      .def_readwrite("ns", &Material::ns)
      .def_readwrite("d", &Material::d)
      .def_readwrite("ni", &Material::ni)
      .def_readwrite("illum", &Material::illum);

  py::class_<Light> light(m, "Light", "A point, sun or spot light (see rg::Light).");
  py::enum_<Light::Type>(light, "Type")
      .value("POINT", Light::Type::Point)
      .value("SUN", Light::Type::Sun)
      .value("SPOT", Light::Type::Spot);
  light.def(py::init<>())
      .def_readwrite("type", &Light::type)
      .def_property(
          "position", [](const Light& x) { return std::vector<float>{x.position.x, x.position.y, x.position.z}; },
          [](Light& x, const std::vector<float>& v) { x.position = ToVec3(v, "light position"); })
      .def_property(
          "direction", [](const Light& x) { return std::vector<float>{x.direction.x, x.direction.y, x.direction.z}; },
          [](Light& x, const std::vector<float>& v) { x.direction = ToVec3(v, "light direction"); })
      .def_property(
          "color", [](const Light& x) { return std::vector<float>{x.color.x, x.color.y, x.color.z}; },
          [](Light& x, const std::vector<float>& v) { x.color = ToVec3(v, "light colour"); })
      .def_readwrite("intensity", &Light::intensity)
      .def_readwrite("inner_cone_deg", &Light::innerConeDeg)
      .def_readwrite("outer_cone_deg", &Light::outerConeDeg);

  py::class_<Camera>(m, "Camera", "Pinhole camera per the camera contract, with optional lens shift.")
      .def(py::init<>())
      .def_property(
          "position", [](const Camera& x) { return std::vector<float>{x.position.x, x.position.y, x.position.z}; },
          [](Camera& x, const std::vector<float>& v) { x.position = ToVec3(v, "camera position"); })
      .def_property(
          "target", [](const Camera& x) { return std::vector<float>{x.target.x, x.target.y, x.target.z}; },
          [](Camera& x, const std::vector<float>& v) { x.target = ToVec3(v, "camera target"); })
      .def_property(
          "up", [](const Camera& x) { return std::vector<float>{x.up.x, x.up.y, x.up.z}; },
          [](Camera& x, const std::vector<float>& v) { x.up = ToVec3(v, "camera up"); })
      .def_readwrite("fov_y_deg", &Camera::fovYDeg)
      .def_readwrite("shift_x", &Camera::shiftX)
      .def_readwrite("shift_y", &Camera::shiftY);

  py::class_<RenderSettings>(m, "RenderSettings", "Per-render options (see rg::RenderSettings).")
      .def(py::init<>())
      .def_readwrite("width", &RenderSettings::width)
      .def_readwrite("height", &RenderSettings::height)
      .def_readwrite("spp", &RenderSettings::spp)
      .def_readwrite("max_depth", &RenderSettings::maxDepth)
      .def_property(
          "bvh", [](const RenderSettings& s) { return std::string(BvhModeName(s.bvh)); },
          [](RenderSettings& s, const std::string& v) { s.bvh = ParseBvhMode(v); })
      .def_property(
          "bvh_layout",
          [](const RenderSettings& s) { return s.bvhLayout ? py::object(py::str(BvhLayoutName(*s.bvhLayout))) : py::none(); },
          [](RenderSettings& s, const py::object& v) {
            s.bvhLayout = v.is_none() ? std::nullopt : std::optional(ParseBvhLayout(v.cast<std::string>()));
          },
          "'stackless', 'ordered' or 'wide' (None: the preset's layout)")
      .def_property(
          "merge_meshes", [](const RenderSettings& s) { return s.mergeSingleUse ? py::cast(*s.mergeSingleUse) : py::none(); },
          [](RenderSettings& s, const py::object& v) {
            s.mergeSingleUse = v.is_none() ? std::nullopt : std::optional(v.cast<bool>());
          },
          "untransformed single-use meshes share one bottom level (None: the preset's choice)")
      .def_property(
          "integrator", [](const RenderSettings& s) { return std::string(IntegratorName(s.integrator)); },
          [](RenderSettings& s, const std::string& v) { s.integrator = ParseIntegrator(v); },
          "'whitted' (the fast preview) or 'path' (path tracing)")
      .def_readwrite("spatial_splits", &RenderSettings::spatialSplits,
                     "bottom levels with spatial splits (SBVH): faster rays, slower build, the same hits")
      .def_property(
          "depth", [](const RenderSettings& s) { return (s.aovs & kAovDepth) != 0; },
          [](RenderSettings& s, bool on) { s.aovs = on ? (s.aovs | kAovDepth) : (s.aovs & ~kAovDepth); })
      .def_property(
          "normal", [](const RenderSettings& s) { return (s.aovs & kAovNormal) != 0; },
          [](RenderSettings& s, bool on) { s.aovs = on ? (s.aovs | kAovNormal) : (s.aovs & ~kAovNormal); })
      .def_property(
          "object", [](const RenderSettings& s) { return (s.aovs & kAovObject) != 0; },
          [](RenderSettings& s, bool on) { s.aovs = on ? (s.aovs | kAovObject) : (s.aovs & ~kAovObject); })
      .def_property(
          "triangle", [](const RenderSettings& s) { return (s.aovs & kAovTriangle) != 0; },
          [](RenderSettings& s, bool on) { s.aovs = on ? (s.aovs | kAovTriangle) : (s.aovs & ~kAovTriangle); });

  py::class_<FloatImage, std::shared_ptr<FloatImage>>(m, "FloatImage", py::buffer_protocol(),
                                                       "float32 pixels, top row first (use numpy.asarray).")
      .def_buffer(&FloatImage::Info)
      .def("__len__", &FloatImage::Size);
  py::class_<UIntImage, std::shared_ptr<UIntImage>>(m, "UIntImage", py::buffer_protocol(),
                                                     "uint32 ids, top row first, 0xFFFFFFFF on a miss.")
      .def_buffer(&UIntImage::Info);

  py::class_<RenderResult>(m, "RenderResult", "Images and figures of one render.")
      .def_readonly("width", &RenderResult::width)
      .def_readonly("height", &RenderResult::height)
      .def_readonly("complete", &RenderResult::complete, "False when the render was cancelled part way")
      .def_readonly("rgba", &RenderResult::rgba, "linear float RGBA, shape (height, width, 4), top row first")
      .def_readonly("depth", &RenderResult::depth, "ray distance, +inf on a miss, or None")
      .def_readonly("normal", &RenderResult::normal, "world-space shading normal (height, width, 3), or None")
      .def_readonly("object", &RenderResult::object, "instance index, or None")
      .def_readonly("triangle", &RenderResult::triangle, "load-order triangle id, or None")
      .def_property_readonly("total_ms", [](const RenderResult& r) { return r.stats.totalMs; })
      .def_property_readonly("kernel_ms", [](const RenderResult& r) { return r.stats.kernelMs; })
      .def_property_readonly("primary_rays", [](const RenderResult& r) { return r.stats.primaryRays; });

  m.attr("MAX_DIMENSION") = RenderSettings::kMaxDimension;
  m.attr("MAX_PIXELS") = RenderSettings::kMaxPixels;
  m.attr("MAX_SPP") = RenderSettings::kMaxSpp;
  m.attr("MAX_DEPTH") = kMaxDepth;

  py::class_<PySession>(m, "Session",
                      "One render session (rg::Session): the scene, its change-tracked snapshot and the renderer. "
                      "A render rebuilds and uploads only what changed since the last one (see counters).\n\n"
                      "Threads: every method may be called from any thread; calls are serialised. A call made "
                      "while a render (its BVH build included) runs on another thread waits for it, except: "
                      "cancel(), which never waits; shutdown(), clear() and open() of another device, which "
                      "cancel the render first (it returns complete == False, as does a render that gets the "
                      "session while they wait) and then wait for it to stop; and open() of the device already "
                      "open, which returns at once. So two threads rendering one session render one after the "
                      "other, and an edit (add_mesh, set_lights, ...) made during a render applies to the next "
                      "one. Any call but cancel() from inside the progress callback raises rendergirl.Error "
                      "without doing anything.")
      .def(py::init<>())
      .def("open", &PySession::Open, py::arg("device") = std::string(),
           "Opens a device: '' (first GPU, else CPU), an index, 'gpu', 'cpu' or part of its name. "
           "Reopens only when the spec changes, cancelling a render in progress first; with that device already "
           "open it returns at once.")
      .def_property_readonly("is_open", &PySession::IsOpen)
      .def_property_readonly("device", [](PySession& s) { return DeviceDict(s.Device()); })
      .def("shutdown", &PySession::Shutdown, "Releases every OpenCL object and the scene. Idempotent. "
           "Cancels a render in progress on another thread first, then waits for it to stop.")
      .def("clear", &PySession::Clear, "Empties the scene (the device stays open). Cancels a render in progress on another thread first, then "
           "waits for it to stop.")
      .def("add_material", &PySession::AddMaterial, py::arg("material"), "Returns the material's index.")
      .def("set_material", &PySession::SetMaterial, py::arg("index"), py::arg("material"),
           "Replaces a material in place; the next render uploads the material table only.")
      .def("add_mesh", &PySession::AddMesh, py::arg("name"), py::arg("positions"), py::arg("triangles"),
           py::arg("materials") = py::none(), py::arg("corner_normals") = py::none(),
           "positions: float32 (n, 3); triangles: 32-bit ints (m, 3) indexing positions; materials: one "
           "material index per triangle; corner_normals: float32 (3m, 3). Returns the mesh index.")
      .def("replace_mesh", &PySession::ReplaceMesh, py::arg("mesh"), py::arg("positions"), py::arg("triangles"),
           py::arg("materials") = py::none(), py::arg("corner_normals") = py::none(),
           "New geometry for a mesh, arguments as add_mesh's; the triangle count must stay the same (to change "
           "it, clear() and add the scene again). Vertices of an unchanged count are overwritten in place; "
           "others, and changed corner normals, are appended and the old ones left unused until clear() "
           "(counts: unused_vertices, unused_normals). Unchanged data is not written.")
      .def("add_instance", &PySession::AddInstance, py::arg("mesh"), py::arg("matrix"), py::arg("name") = std::string(),
           "matrix: float32 4x4 object-to-world, row-major. Returns the instance (object) index.")
      .def("set_instance_transform", &PySession::SetInstanceTransform, py::arg("instance"), py::arg("matrix"),
           "Moves an instance (matrix as add_instance's); the next render rebuilds the top level only.")
      .def("add_light", &PySession::AddLight, py::arg("light"))
      .def("set_lights", &PySession::SetLights, py::arg("lights"),
           "Replaces the whole light list (each light checked as add_light checks).")
      .def("clear_lights", &PySession::ClearLights,
           "Removes every light (renders are then lit by the world alone, or by the default light when "
           "default_light is on).")
      .def_property(
          "default_light", [](const PySession& s) { return s.DefaultLight(); },
          [](PySession& s, bool on) { s.SetDefaultLight(on); },
          "Whether a scene without lights gets the console's default light (off: lit by the world alone, as in "
          "Blender).")
      .def("set_world", &PySession::SetWorld, py::arg("color"))
      .def_property_readonly("counts", &PySession::Counts,
                             "What the scene holds: vertices, normals, triangles, meshes, instances, materials, "
                             "lights, and the unused_vertices and unused_normals replace_mesh left behind.")
      .def_property_readonly("counters", &PySession::Counters,
                             "What renders did since the session was made: renders, bottom_builds, top_builds, "
                             "uploaded_geometry_bytes, uploaded_top_bytes, uploaded_material_bytes, "
                             "uploaded_light_bytes, uploaded_bytes (their sum), meshes_exported.")
      .def("render", &PySession::Render, py::arg("camera"), py::arg("settings"), py::arg("progress") = py::none(),
           "Sets the scene's camera and renders with the GIL released. progress(fraction) is called between "
           "launches; returning True (or raising) stops the render, which then returns what it finished with "
           "complete == False, or raises the callback's exception. Renders from several threads run one after "
           "the other (see the class's thread contract); a session call from inside progress, but cancel(), "
           "raises Error.")
      .def("cancel", &PySession::Cancel, "Asks the render in progress (or a render() called on another thread that has not started yet) to "
           "stop; it returns complete == False. Never waits; callable from any thread and from progress. With "
           "no render() in flight it does nothing.");
}
