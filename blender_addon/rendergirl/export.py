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
import math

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


def _mesh_arrays(mesh):
    """Positions, triangles, per-triangle material slots and, when the mesh is
    smooth or has custom normals, per-corner normals, all via foreach_get."""
    if hasattr(mesh, "calc_normals_split"):  # Blender < 4.1 fills split normals on request
        mesh.calc_normals_split()
    mesh.calc_loop_triangles()
    nv, nt = len(mesh.vertices), len(mesh.loop_triangles)
    pos = np.empty(nv * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", pos)
    tris = np.empty(nt * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    mats = np.empty(nt, dtype=np.int32)
    mesh.loop_triangles.foreach_get("material_index", mats)
    normals = None
    if nt:
        smooth = np.empty(nt, dtype=bool)
        mesh.loop_triangles.foreach_get("use_smooth", smooth)
        if mesh.has_custom_normals or smooth.any():
            normals = np.empty(nt * 9, dtype=np.float32)
            mesh.loop_triangles.foreach_get("split_normals", normals)
    return pos.reshape(-1, 3), tris.reshape(-1, 3), mats, normals


class Exporter:
    """Fills a session from a depsgraph. Meshes are keyed by their evaluated
    data, so every instance of one mesh shares a single core mesh."""

    def __init__(self, rg, session):
        self.rg = rg
        self.session = session
        self.meshes = {}
        self.materials = {}
        self.skipped_lights = []

    def material_index(self, material):
        key = material.name if material is not None else None
        if key not in self.materials:
            self.materials[key] = 0 if material is None else self.session.add_material(
                convert_material(self.rg, material))
        return self.materials[key]

    def mesh_for(self, ob):
        """Core mesh index for an evaluated object (None when it has no triangles)."""
        key = ob.data.as_pointer() if ob.type == "MESH" and ob.data is not None else ("object", ob.name)
        if key in self.meshes:
            return self.meshes[key]
        mesh = ob.to_mesh()
        try:
            if mesh is None or len(mesh.polygons) == 0:
                self.meshes[key] = None
                return None
            pos, tris, slots, normals = _mesh_arrays(mesh)
            table = [self.material_index(s.material) for s in ob.material_slots] or [0]
            table = np.array(table, dtype=np.int32)
            mats = table[np.clip(slots, 0, len(table) - 1)]
            index = self.session.add_mesh(ob.name, pos, tris, mats, normals)
        finally:
            ob.to_mesh_clear()
        self.meshes[key] = index
        return index

    def export(self, depsgraph, test_break=None):
        """Adds every visible mesh instance and light; returns the instance count."""
        instances = 0
        for inst in depsgraph.object_instances:
            if test_break is not None and test_break():
                break
            ob = inst.object
            if ob.type == "LIGHT":
                light = convert_light(self.rg, ob)
                if light is None:
                    self.skipped_lights.append(ob.name)
                else:
                    self.session.add_light(light)
                continue
            if ob.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT", "CURVES"}:
                continue
            mesh = self.mesh_for(ob)
            if mesh is None:
                continue
            matrix = np.array(inst.matrix_world, dtype=np.float32)
            name = ob.name if not inst.is_instance else "%s (instance)" % ob.name
            self.session.add_instance(mesh, matrix, name)
            instances += 1
        return instances
