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
#include <rendergirl/renderer.h>
#include <rendergirl/scene.h>
#include <rendergirl/settings.h>
#include <rendergirl/snapshot.h>

#include <fmt/format.h>

#include <atomic>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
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

// One scene, its BVH cache and one renderer: what a Blender render engine
// needs. Every method but Cancel() belongs to one thread at a time.
class Session {
 public:
  Session() = default;
  ~Session() { Shutdown(); }

  void Open(const std::string& spec) {
    if (m_renderer && m_renderer->IsOpen() && spec == m_spec) return;
    std::lock_guard lock(m_cancelMutex);
    if (!m_renderer) m_renderer = std::make_unique<Renderer>();
    m_renderer->Shutdown();
    m_renderer->Open(spec);
    m_spec = spec;
  }
  bool IsOpen() const { return m_renderer && m_renderer->IsOpen(); }
  DeviceInfo Device() const {
    if (!IsOpen()) throw Error("no device is open (call open() first)");
    return m_renderer->Device();
  }
  void Shutdown() {
    std::lock_guard lock(m_cancelMutex);
    if (m_renderer) m_renderer->Shutdown();
    m_renderer.reset();
    m_builder.ClearCache();
    m_scene.Clear();
  }

  void Clear() { m_scene.Clear(); }

  uint32_t AddMaterial(const Material& m) { return m_scene.AddMaterial(m); }

  uint32_t AddMesh(const std::string& name, const py::buffer& positions, const py::buffer& triangles,
                   const py::object& materials, const py::object& cornerNormals) {
    View pos = GetView(positions, "positions", true, 3);
    View tri = GetView(triangles, "triangles", false, 3);
    std::vector<Vec3> verts(pos.rows);
    std::memcpy(verts.data(), pos.Data(), pos.rows * sizeof(Vec3));
    const uint32_t* idx = static_cast<const uint32_t*>(tri.Data());
    for (size_t i = 0; i < tri.rows * 3; ++i)
      if (idx[i] >= pos.rows)
        throw Error(fmt::format("mesh '{}': triangle {} uses vertex {} of {}", name, i / 3,
                                static_cast<int32_t>(idx[i]), pos.rows));
    const uint32_t* mats = nullptr;
    View matView;
    if (!materials.is_none()) {
      matView = GetView(materials.cast<py::buffer>(), "materials", false, 1);
      if (matView.rows != tri.rows)
        throw Error(fmt::format("mesh '{}': {} material indices for {} triangles", name, matView.rows, tri.rows));
      mats = static_cast<const uint32_t*>(matView.Data());
      const uint32_t count = static_cast<uint32_t>(m_scene.Materials().size());
      for (size_t i = 0; i < matView.rows; ++i)
        if (mats[i] >= count)
          throw Error(fmt::format("mesh '{}': triangle {} uses material {} of {}", name, i, mats[i], count));
    }
    int32_t normalBase = -1;
    if (!cornerNormals.is_none()) {
      View nrm = GetView(cornerNormals.cast<py::buffer>(), "corner_normals", true, 3);
      if (nrm.rows != tri.rows * 3)
        throw Error(fmt::format("mesh '{}': {} corner normals for {} triangles (need 3 per triangle)", name,
                                nrm.rows, tri.rows));
      std::vector<Vec3> normals(nrm.rows);
      std::memcpy(normals.data(), nrm.Data(), nrm.rows * sizeof(Vec3));
      normalBase = static_cast<int32_t>(m_scene.AddNormals(normals));
    }
    const uint32_t base = m_scene.AddVertices(verts);
    std::vector<Triangle> out(tri.rows);
    for (size_t i = 0; i < tri.rows; ++i) {
      Triangle& t = out[i];
      for (int k = 0; k < 3; ++k) {
        t.v[k] = base + idx[i * 3 + k];
        t.n[k] = normalBase >= 0 ? normalBase + static_cast<int32_t>(i * 3 + k) : -1;
      }
      t.material = mats ? mats[i] : 0u;
    }
    return m_scene.AddMesh(name, out);
  }

  uint32_t AddInstance(uint32_t mesh, const py::buffer& matrix, const std::string& name) {
    View m = GetView(matrix, "matrix", true, 4);
    if (m.rows != 4) throw Error(fmt::format("instance '{}': matrix must be 4x4 (got {} rows)", name, m.rows));
    Mat4 t;
    std::memcpy(t.m.data(), m.Data(), sizeof(float) * 16);
    return m_scene.AddInstance(mesh, t, name);
  }

  void AddLight(const Light& l) { m_scene.AddLight(l); }
  void SetWorld(const std::vector<float>& c) { m_scene.SetWorldColor(ToVec3(c, "world colour")); }
  const Scene& GetScene() const { return m_scene; }

  RenderResult Render(const Camera& camera, const RenderSettings& settings, const py::object& progress) {
    if (!IsOpen()) throw Error("no device is open (call open() first)");
    ValidateSettings(settings);
    (void)MakeDeviceCamera(camera, settings.width, settings.height);
    Frame frame;
    std::unique_ptr<py::error_already_set> pending;
    {
      py::gil_scoped_release release;
      SceneSnapshot snapshot = m_builder.Build(m_scene, settings.bvh, settings.spatialSplits);
      ProgressFn fn;
      if (!progress.is_none()) {
        // Called on this thread between launches: take the GIL, ask Python,
        // and stop the render when the callback returns True or raises.
        fn = [&](float fraction) {
          if (pending) return;
          py::gil_scoped_acquire acquire;
          try {
            if (progress(fraction).cast<bool>()) m_renderer->Cancel();
          } catch (py::error_already_set& e) {
            pending = std::make_unique<py::error_already_set>(std::move(e));
            m_renderer->Cancel();
          }
        };
      }
      frame = m_renderer->Render(snapshot, camera, settings, fn);
    }
    if (pending) throw std::move(*pending);
    RenderResult r;
    r.width = frame.width;
    r.height = frame.height;
    r.complete = frame.complete;
    r.stats = m_renderer->LastStats();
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

  void Cancel() {
    std::lock_guard lock(m_cancelMutex);
    if (m_renderer) m_renderer->Cancel();
  }

 private:
  Scene m_scene;
  SnapshotBuilder m_builder;
  std::unique_ptr<Renderer> m_renderer;
  std::string m_spec;
  std::mutex m_cancelMutex;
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

  py::class_<Session>(m, "Session", "One scene, its BVH cache and one OpenCL renderer.")
      .def(py::init<>())
      .def("open", &Session::Open, py::arg("device") = std::string(),
           "Opens a device: '' (first GPU, else CPU), an index, 'gpu', 'cpu' or part of its name. "
           "Reopens only when the spec changes.")
      .def_property_readonly("is_open", &Session::IsOpen)
      .def_property_readonly("device", [](const Session& s) { return DeviceDict(s.Device()); })
      .def("shutdown", &Session::Shutdown, "Releases every OpenCL object and the scene. Idempotent.")
      .def("clear", &Session::Clear, "Empties the scene (the device stays open).")
      .def("add_material", &Session::AddMaterial, py::arg("material"), "Returns the material's index.")
      .def("add_mesh", &Session::AddMesh, py::arg("name"), py::arg("positions"), py::arg("triangles"),
           py::arg("materials") = py::none(), py::arg("corner_normals") = py::none(),
           "positions: float32 (n, 3); triangles: 32-bit ints (m, 3) indexing positions; materials: one "
           "material index per triangle; corner_normals: float32 (3m, 3). Returns the mesh index.")
      .def("add_instance", &Session::AddInstance, py::arg("mesh"), py::arg("matrix"), py::arg("name") = std::string(),
           "matrix: float32 4x4 object-to-world, row-major. Returns the instance (object) index.")
      .def("add_light", &Session::AddLight, py::arg("light"))
      .def("set_world", &Session::SetWorld, py::arg("color"))
      .def_property_readonly("counts",
                             [](const Session& s) {
                               SceneStats st = s.GetScene().Stats();
                               py::dict d;
                               d["vertices"] = st.vertices;
                               d["normals"] = st.normals;
                               d["triangles"] = st.triangles;
                               d["meshes"] = st.meshes;
                               d["instances"] = st.instances;
                               d["materials"] = st.materials;
                               d["lights"] = st.lights;
                               return d;
                             })
      .def("render", &Session::Render, py::arg("camera"), py::arg("settings"), py::arg("progress") = py::none(),
           "Renders with the GIL released. progress(fraction) is called between launches; returning True "
           "(or raising) stops the render, which then returns what it finished with complete == False.")
      .def("cancel", &Session::Cancel, "Asks a render in progress (on another thread) to stop.");
}
