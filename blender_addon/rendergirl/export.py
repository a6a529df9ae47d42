# SPDX-License-Identifier: LGPL-3.0-or-later
"""Blender scene -> RenderGirl session: meshes, instances, materials, lights,
camera and world, read through public bpy from the evaluated depsgraph.

Units: Blender's light powers are radiometric and the core's intensities are
radiant intensity (W/sr, point and spot) or irradiance (W/m^2, sun), so
  point, spot: intensity = power / (4 pi)     (Cycles: same on the spot's axis)
  sun:         intensity = strength
  area:        a spot of half-angle 90 degrees with intensity = power / pi on
               its axis (the on-axis intensity of a one-sided Lambertian
               emitter); the core has no area lights, so shadows stay hard.
These match Cycles for a white diffuse plane to within its noise (docs/BLENDER.md).
"""
import hashlib
import math

import bpy
import numpy as np

# Blinn-Phong exponent range the roughness mapping produces.
_NS_MIN, _NS_MAX = 1.0, 10000.0
# Below this Principled roughness a surface mirrors its surroundings.
MIRROR_ROUGHNESS = 0.25


def _socket(node, *names):
    """The first input of `node` called one of `names` (names differ between Blender versions)."""
    for n in names:
        s = node.inputs.get(n)
        if s is not None:
            return s
    return None


def _value(node, default, *names):
    s = _socket(node, *names)
    if s is None:
        return default
    v = s.default_value
    try:
        return tuple(v)
    except TypeError:
        return float(v)


def _surface_node(material):
    """The shader node linked to the active Material Output's Surface, or None."""
    if not material.use_nodes or material.node_tree is None:
        return None
    outputs = [n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    if not outputs:
        return None
    out = next((n for n in outputs if n.is_active_output), outputs[0])
    surface = out.inputs.get("Surface")
    if surface is None or not surface.is_linked:
        return None
    return surface.links[0].from_node


def roughness_to_ns(roughness):
    """Blinn-Phong exponent for a GGX roughness: alpha = roughness^2, ns = 2 / alpha^2 - 2."""
    alpha = max(roughness, 1e-3) ** 2
    return min(max(2.0 / (alpha * alpha) - 2.0, _NS_MIN), _NS_MAX)


def convert_material(rg, material):
    """An rg.Material for a Blender material (None gives the core's default)."""
    m = rg.Material()
    if material is None:
        return m
    m.name = material.name
    node = _surface_node(material)
    base = tuple(material.diffuse_color)[:3]
    metallic = float(material.metallic)
    roughness = float(material.roughness)
    transmission, ior, emission = 0.0, 1.45, (0.0, 0.0, 0.0)
    if node is not None and node.bl_idname == "ShaderNodeBsdfPrincipled":
        base = _value(node, base, "Base Color")[:3]
        metallic = _value(node, metallic, "Metallic")
        roughness = _value(node, roughness, "Roughness")
        transmission = _value(node, 0.0, "Transmission Weight", "Transmission")
        ior = _value(node, ior, "IOR")
        color = _value(node, (0.0, 0.0, 0.0, 1.0), "Emission Color", "Emission")[:3]
        strength = _value(node, 1.0, "Emission Strength")
        emission = tuple(c * strength for c in color)
    elif node is not None and node.bl_idname == "ShaderNodeEmission":
        color = _value(node, (1.0, 1.0, 1.0, 1.0), "Color")[:3]
        strength = _value(node, 1.0, "Strength")
        emission = tuple(c * strength for c in color)
        base = (0.0, 0.0, 0.0)
    elif node is not None and node.bl_idname == "ShaderNodeBsdfDiffuse":
        base = _value(node, base, "Color")[:3]
        metallic, roughness = 0.0, 1.0
    metallic = min(max(metallic, 0.0), 1.0)
    transmission = min(max(transmission, 0.0), 1.0)
    mirror = roughness < MIRROR_ROUGHNESS
    # Dielectrics reflect 4 % at normal incidence; metals their base colour.
    f0 = tuple(0.04 * (1.0 - metallic) + b * metallic for b in base)
    # A rough metal has no mirror to show its colour, so it goes to the diffuse term.
    diffuse_weight = (1.0 - metallic) * (1.0 - transmission) + (0.0 if mirror else metallic)
    m.kd = [b * diffuse_weight for b in base]
    m.ks = list(f0)
    m.ke = list(emission)
    m.ns = roughness_to_ns(roughness)
    m.ni = ior if ior > 0.0 else 1.0
    if transmission > 0.0:
        m.illum = 7  # Fresnel reflection and refraction
        m.d = 1.0 - transmission
    else:
        m.illum = 3 if mirror else 2
    return m


def world_color(scene):
    """Background colour: the World's Background node (colour x strength) or its plain colour."""
    w = scene.world
    if w is None:
        return (0.0, 0.0, 0.0)
    if w.use_nodes and w.node_tree is not None:
        for n in w.node_tree.nodes:
            if n.bl_idname == "ShaderNodeBackground":
                c = _value(n, (0.05, 0.05, 0.05, 1.0), "Color")[:3]
                s = _value(n, 1.0, "Strength")
                return tuple(x * s for x in c)
    return tuple(w.color)[:3]


def _axis(matrix, column):
    v = np.array([matrix[0][column], matrix[1][column], matrix[2][column]], dtype=np.float64)
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def convert_light(rg, ob):
    """An rg.Light for a light object, or None for a type the core cannot show."""
    data = ob.data
    mw = ob.matrix_world
    pos = [mw[0][3], mw[1][3], mw[2][3]]
    down = list(-_axis(mw, 2))  # lights shine along their local -Z
    l = rg.Light()
    l.color = list(data.color)
    l.position = pos
    l.direction = down
    if data.type == "POINT":
        l.type = rg.Light.Type.POINT
        l.intensity = data.energy / (4.0 * math.pi)
    elif data.type == "SUN":
        l.type = rg.Light.Type.SUN
        l.intensity = data.energy
    elif data.type == "SPOT":
        l.type = rg.Light.Type.SPOT
        l.intensity = data.energy / (4.0 * math.pi)
        half = data.spot_size * 0.5
        cos_outer = math.cos(half)
        # Cycles fades over t = cos - cos_outer in [0, (1 - cos_outer) * blend].
        cos_inner = min(cos_outer + (1.0 - cos_outer) * data.spot_blend, 1.0)
        l.outer_cone_deg = math.degrees(half)
        l.inner_cone_deg = math.degrees(math.acos(cos_inner))
    elif data.type == "AREA":
        l.type = rg.Light.Type.SPOT
        l.intensity = data.energy / math.pi
        l.outer_cone_deg = 90.0
        l.inner_cone_deg = 0.0
    else:
        return None
    return l


class CameraFrame:
    """Blender's projection for one image size, as the core's camera plus the
    tangents the Depth pass needs (camera-space z from ray distance)."""

    def __init__(self, rg, scene, cam_ob, width, height):
        cam = cam_ob.data
        if cam.type != "PERSP":
            raise ValueError("only perspective cameras can be rendered (camera '%s' is %s)"
                             % (cam_ob.name, cam.type.lower()))
        r = scene.render
        aspx, aspy = float(r.pixel_aspect_x), float(r.pixel_aspect_y)
        # As BKE_camera_params_compute_viewplane: the fitted axis spans the sensor.
        fit = cam.sensor_fit
        if fit == "AUTO":
            fit = "HORIZONTAL" if aspx * width >= aspy * height else "VERTICAL"
        sensor = cam.sensor_height if cam.sensor_fit == "VERTICAL" else cam.sensor_width
        ycor = aspy / aspx
        viewfac = width if fit == "HORIZONTAL" else ycor * height
        tan_per_pixel = sensor / (cam.lens * viewfac)
        self.tan_y = 0.5 * ycor * height * tan_per_pixel
        self.tan_x = self.tan_y * width / height  # the core's pixels are square
        self.shift_x = cam.shift_x * viewfac / width
        self.shift_y = cam.shift_y * viewfac / (ycor * height)
        self.width, self.height = width, height

        mw = cam_ob.matrix_world
        pos = np.array([mw[0][3], mw[1][3], mw[2][3]])
        forward = -_axis(mw, 2)
        up = _axis(mw, 1)
        c = rg.Camera()
        c.position = list(pos)
        c.target = list(pos + forward)
        c.up = list(up)
        c.fov_y_deg = math.degrees(2.0 * math.atan(self.tan_y))
        c.shift_x = self.shift_x
        c.shift_y = self.shift_y
        self.camera = c

    def z_over_t(self):
        """Per pixel (top row first), camera-space depth divided by ray distance."""
        xs = (np.arange(self.width) + 0.5) * (2.0 / self.width) - 1.0 + 2.0 * self.shift_x
        ys = 1.0 - (np.arange(self.height) + 0.5) * (2.0 / self.height) + 2.0 * self.shift_y
        dx = xs[None, :] * self.tan_x
        dy = ys[:, None] * self.tan_y
        return (1.0 / np.sqrt(dx * dx + dy * dy + 1.0)).astype(np.float32)


def _prepare(mesh):
    """Fills the mesh's loop triangles."""
    mesh.calc_loop_triangles()


def _face_attribute(mesh, name, data_type, dtype):
    a = mesh.attributes.get(name)
    if a is None or a.domain != "FACE" or a.data_type != data_type:
        return None
    out = np.empty(len(mesh.polygons), dtype=dtype)
    a.data.foreach_get("value", out)
    return out


def _mesh_arrays(mesh):
    """Positions, triangles, per-triangle material slots and smooth flags, via
    foreach_get. Arrays are read in the types Blender stores (unsigned for
    indices in 3.x), so foreach_get copies them whole instead of item by item;
    from Blender 4.1, face data comes from the attributes and
    loop_triangle_polygons, which are plain arrays too."""
    nv, nt = len(mesh.vertices), len(mesh.loop_triangles)
    pos = np.empty(nv * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", pos)
    polys = getattr(mesh, "loop_triangle_polygons", None)
    corner_vert = mesh.attributes.get(".corner_vert") if hasattr(mesh, "attributes") else None
    if nt and polys is not None and bpy.app.version >= (4, 1, 0):
        tri_poly = np.empty(nt, dtype=np.int32)
        polys.foreach_get("value", tri_poly)
        if corner_vert is not None and corner_vert.domain == "CORNER" and corner_vert.data_type == "INT":
            loops = np.empty(nt * 3, dtype=np.uint32)
            mesh.loop_triangles.foreach_get("loops", loops)
            cv = np.empty(len(mesh.loops), dtype=np.int32)
            corner_vert.data.foreach_get("value", cv)
            tris = cv[loops]
        else:
            tris = np.empty(nt * 3, dtype=np.uint32)
            mesh.loop_triangles.foreach_get("vertices", tris)
        face_mats = _face_attribute(mesh, "material_index", "INT", np.int32)
        mats = face_mats[tri_poly] if face_mats is not None else np.zeros(nt, dtype=np.int32)
        sharp = _face_attribute(mesh, "sharp_face", "BOOLEAN", bool)
        smooth = ~sharp[tri_poly] if sharp is not None else np.ones(nt, dtype=bool)
    else:
        tris = np.empty(nt * 3, dtype=np.uint32)
        mesh.loop_triangles.foreach_get("vertices", tris)
        mats = np.empty(nt, dtype=np.uint32)
        mesh.loop_triangles.foreach_get("material_index", mats)
        smooth = np.empty(nt, dtype=bool)
        if nt:
            mesh.loop_triangles.foreach_get("use_smooth", smooth)
    return pos.reshape(-1, 3), np.ascontiguousarray(tris, dtype=np.uint32).reshape(-1, 3), mats, smooth


def _corner_normals(mesh, smooth):
    """Per-corner normals when the mesh is smooth or has custom normals, else None."""
    if len(smooth) == 0 or not (mesh.has_custom_normals or smooth.any()):
        return None
    if hasattr(mesh, "calc_normals_split"):  # Blender < 4.1 fills split normals on request
        mesh.calc_normals_split()
    normals = np.empty(len(smooth) * 9, dtype=np.float32)
    mesh.loop_triangles.foreach_get("split_normals", normals)
    return normals


def _digest(*arrays):
    """A fast hash of arrays' bytes (SHA-1 runs at about 1.5 GB/s, far below the
    cost of exporting and building what it lets us skip)."""
    h = hashlib.sha1()
    for a in arrays:
        if a is not None:
            h.update(memoryview(np.ascontiguousarray(a)).cast("B"))
        h.update(b"|")
    return h.hexdigest()


class MeshData:
    """One evaluated mesh read for export: arrays, material table and fingerprint."""

    def __init__(self, name, pos, tris, mats, normals, fingerprint):
        self.name, self.pos, self.tris, self.mats, self.normals = name, pos, tris, mats, normals
        self.fingerprint = fingerprint
        self.triangles = len(tris)


class SceneRecord:
    """What the session holds after a successful export, kept across renders of one
    Blender session so the next export sends only what changed. Instances are
    matched by position in depsgraph.object_instances (with their names and the
    mesh each uses), meshes by first use, materials by name."""

    def __init__(self):
        self.signature = None  # per core instance: (name, mesh ordinal)
        self.meshes = []       # per mesh ordinal: (core mesh index or None, fingerprint, triangles)
        self.matrices = []     # per core instance: float32 4x4 object to world
        self.materials = {}    # Blender material name (None: none) -> (core index, converted values)
        self.lights = None     # converted light values, in order
        self.world = None
        self.counts = None     # (meshes, instances) the session held afterwards


class NeedFullExport(Exception):
    """The change cannot be expressed incrementally: clear and export everything."""


def _material_values(m):
    return (m.name, tuple(m.kd), tuple(m.ks), tuple(m.ke), m.ns, m.d, m.ni, m.illum)


def _light_values(l):
    return (int(l.type), tuple(l.position), tuple(l.direction), tuple(l.color), l.intensity,
            l.inner_cone_deg, l.outer_cone_deg)


_OBJECT_TYPES = {"MESH", "CURVE", "SURFACE", "META", "FONT", "CURVES"}


class Exporter:
    """Fills a session from a depsgraph. Meshes are keyed by their evaluated data,
    so every instance of one mesh shares a single core mesh.

    With a SceneRecord of an earlier export into the same session, export() sends
    only what changed: moved instances (set_instance_transform), edited materials
    (set_material, add_material), meshes with new data and the same triangle
    count (replace_mesh), lights and world when they differ; an unchanged scene
    sends nothing. Anything else (objects added or removed, a triangle count
    changed) clears the session and exports everything, as a first render does."""

    def __init__(self, rg, session, record=None, full=False):
        self.rg = rg
        self.session = session
        self.record = record if record is not None else SceneRecord()
        self.force_full = full
        self.skipped_lights = []
        self.full = False          # set by export(): True when everything was sent again
        self.meshes_sent = 0       # meshes added or replaced by export()
        self.moved = 0             # instances moved by export()

    # Materials: core index by Blender name, converted once per export.
    def material_index(self, material):
        key = material.name if material is not None else None
        if key is None:
            return 0
        if key in self._seen_materials:
            return self._seen_materials[key]
        m = convert_material(self.rg, material)
        values = _material_values(m)
        known = self._materials.get(key)
        if known is None:
            index = self.session.add_material(m)
        else:
            index = known[0]
            if known[1] != values:
                self.session.set_material(index, m)
        self._materials[key] = (index, values)
        self._seen_materials[key] = index
        return index

    def read_mesh(self, ob):
        """The evaluated object's mesh as MeshData (None when it has no triangles)."""
        # A mesh object's evaluated data is its final mesh (modifiers applied):
        # read in place, without the copy to_mesh() makes before Blender 4.
        own = ob.type != "MESH" or ob.data is None
        mesh = ob.to_mesh() if own else ob.data
        try:
            if mesh is None or len(mesh.polygons) == 0:
                return None
            _prepare(mesh)
            pos, tris, slots, smooth = _mesh_arrays(mesh)
            table = [self.material_index(s.material) for s in ob.material_slots] or [0]
            table = np.array(table, dtype=np.int32)
            mats = table[np.clip(slots, 0, len(table) - 1)]
            # Split normals depend on more than positions and triangles (auto
            # smooth, sharp edges, custom normals), so they are read and hashed too.
            normals = _corner_normals(mesh, smooth)
            # A forced full export keeps no record to compare with, so it hashes nothing.
            fingerprint = None if self.force_full else (len(pos), len(tris), _digest(pos, tris, mats, normals))
            return MeshData(ob.name, pos, tris, mats, normals, fingerprint)
        finally:
            if own:
                ob.to_mesh_clear()

    def export(self, depsgraph, test_break=None):
        """Brings the session up to date with the depsgraph; returns the instance count
        (None when test_break stopped it, leaving the record invalid)."""
        rec = self.record
        incremental = (not self.force_full and rec.signature is not None and
                       rec.counts == self._session_counts() and not self._wasteful())
        if incremental:
            try:
                result = self._export(depsgraph, test_break, incremental=True)
            except NeedFullExport:
                result = self._export(depsgraph, test_break, incremental=False)
        else:
            result = self._export(depsgraph, test_break, incremental=False)
        return result

    def _wasteful(self):
        """True when replace_mesh has left more unused vertices or normals in the
        session than it uses (and over a million): a full export compacts them."""
        c = self.session.counts
        return any(c["unused_" + k] > max(c[k] - c["unused_" + k], 1 << 20) for k in ("vertices", "normals"))

    def _session_counts(self):
        c = self.session.counts
        return (c["meshes"], c["instances"])

    def _export(self, depsgraph, test_break, incremental):
        rec = self.record
        old = (rec.signature, rec.meshes, rec.matrices)
        # Until this export ends well, the record describes nothing.
        rec.signature = None
        self.full = not incremental
        self.meshes_sent = self.moved = 0
        self.skipped_lights = []
        if not incremental:
            self.session.clear()
            rec.materials, rec.lights, rec.world = {}, None, None
        self._materials = rec.materials
        self._seen_materials = {}
        old_signature, old_meshes, old_matrices = old if incremental else (None, [], [])

        signature, meshes, matrices, lights = [], [], [], []
        keys = {}  # evaluated data -> mesh ordinal
        for inst in depsgraph.object_instances:
            if test_break is not None and test_break():
                return None
            ob = inst.object
            if ob.type == "LIGHT":
                light = convert_light(self.rg, ob)
                if light is None:
                    self.skipped_lights.append(ob.name)
                else:
                    lights.append(light)
                continue
            if ob.type not in _OBJECT_TYPES:
                continue
            key = ob.data.as_pointer() if ob.type == "MESH" and ob.data is not None else ("object", ob.name)
            ordinal = keys.get(key)
            if ordinal is None:  # first use: read (and send) the mesh now, while `ob` is valid
                ordinal = keys[key] = len(meshes)
                meshes.append(self._mesh(ob, ordinal, old_meshes, incremental))
            if meshes[ordinal][0] is None:
                continue
            matrix = np.array(inst.matrix_world, dtype=np.float32)
            name = ob.name if not inst.is_instance else "%s (instance)" % ob.name
            i = len(signature)
            signature.append((name, ordinal))
            matrices.append(matrix)
            if incremental:
                if i >= len(old_signature) or old_signature[i] != signature[i]:
                    raise NeedFullExport()
                if not np.array_equal(old_matrices[i], matrix):
                    self.session.set_instance_transform(i, matrix)
                    self.moved += 1
            else:
                self.session.add_instance(meshes[ordinal][0], matrix, name)
        if incremental and (len(signature) != len(old_signature) or len(meshes) != len(old_meshes)):
            raise NeedFullExport()

        light_values = [_light_values(l) for l in lights]
        if light_values != rec.lights:
            self.session.set_lights(lights)
            rec.lights = light_values
        world = tuple(float(c) for c in world_color(depsgraph.scene))
        if world != rec.world:
            self.session.set_world(list(world))
            rec.world = world
        rec.signature, rec.meshes, rec.matrices = signature, meshes, matrices
        rec.counts = self._session_counts()
        if self.force_full:
            rec.signature = None  # no fingerprints were taken: the next export is a full one too
        return len(signature)

    def _mesh(self, ob, ordinal, old_meshes, incremental):
        """(core mesh index or None, fingerprint, triangles) for a mesh met for the first time."""
        data = self.read_mesh(ob)
        if data is None:
            if incremental and (ordinal >= len(old_meshes) or old_meshes[ordinal][0] is not None):
                raise NeedFullExport()
            return (None, None, 0)
        if not incremental:
            index = self.session.add_mesh(data.name, data.pos, data.tris, data.mats, data.normals)
            self.meshes_sent += 1
            return (index, data.fingerprint, data.triangles)
        if ordinal >= len(old_meshes) or old_meshes[ordinal][0] is None:
            raise NeedFullExport()
        index, fingerprint, triangles = old_meshes[ordinal]
        if fingerprint == data.fingerprint:
            return old_meshes[ordinal]
        if triangles != data.triangles:
            raise NeedFullExport()  # the core replaces triangles in place only
        self.session.replace_mesh(index, data.pos, data.tris, data.mats, data.normals)
        self.meshes_sent += 1
        return (index, data.fingerprint, data.triangles)
