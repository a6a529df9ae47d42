# SPDX-License-Identifier: LGPL-3.0-or-later
"""One Blender test case, run inside real Blender (blender -b --python run.py -- CASE ...)
or the bpy module (python run.py -- CASE ...). Every case asserts on rendered
outputs; a failure raises, so `--python-exit-code 1` and plain Python exit non-zero.

usage: run.py -- CASE --work DIR [--console PATH] [--zip PATH]
"""
import argparse
import math
import os
import shutil
import subprocess
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness as h  # noqa: E402
from harness import check  # noqa: E402

CASES = {}


def case(fn):
    CASES[fn.__name__] = fn
    return fn


def framing_case(args, name, build, console=True):
    sc = h.reset_scene()
    build(sc)
    ours = h.render_rendergirl(sc, args.work, name)
    cyc = h.render_cycles(sc, args.work, name)
    h.compare_framing(ours, cyc, name)
    if console and args.console:
        h.compare_console(ours, h.render_console(sc, args.work, name, args.console), name)
    return sc, ours


@case
def default_cube(args):
    from rendergirl import devices
    check(devices.listed() is None, "registering the add-on enumerated no devices")
    sc, ours = framing_case(args, "default_cube", lambda sc: None)
    check(devices.listed() is not None, "the first render listed the devices")
    cube = ours["depth"] < h.BACKGROUND
    rgb = ours["rgba"][..., :3]
    world = np.array(bpy.context.scene.world.node_tree.nodes["Background"].inputs["Color"].default_value[:3])
    check(np.allclose(rgb[~cube].mean(axis=0), world, atol=1e-4), "background shows the world colour %s" % world)
    check(rgb[cube].mean() > 2 * world.mean(), "the cube is lit by the scene's point light")
    check(np.allclose(ours["rgba"][..., 3], 1.0), "alpha is 1 everywhere (opaque film)")


def _sphere_instances(sc):
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=0.8, location=(0, 0, 0))
    ball = bpy.context.object
    for x in (-2.0, 2.0):  # linked duplicates: same mesh data
        dup = ball.copy()
        dup.location = (x, 0.5 * x, 0.0)
        sc.collection.objects.link(dup)
    coll = bpy.data.collections.new("Balls")
    coll.objects.link(ball)
    for c in list(ball.users_collection):
        if c is not coll:
            c.objects.unlink(ball)
    sc.collection.children.link(coll)
    coll.hide_render = False
    for loc in ((0.0, -2.5, 1.0), (0.0, 2.5, -1.0)):  # collection instances: depsgraph instances
        empty = bpy.data.objects.new("Inst", None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = coll
        empty.location = loc
        sc.collection.objects.link(empty)


@case
def instances(args):
    framing_case(args, "instances", _sphere_instances)
    from rendergirl import native
    counts = native.get_session().counts
    print("  scene counts: %s" % counts)
    check(counts["instances"] == 5, "five placements of the ball reach the core (%d)" % counts["instances"])
    check(counts["meshes"] == 1, "all instances share one core mesh (%d)" % counts["meshes"])


def _roll_camera(sc):
    cam = sc.camera
    cam.location = (6.0, -5.0, 1.5)
    cam.rotation_euler = (math.radians(80), math.radians(25), math.radians(50))  # tilt and roll
    cam.data.lens = 35


@case
def camera_tilted_rolled(args):
    framing_case(args, "camera_tilted_rolled", _roll_camera)


def _shift_camera(sc):
    sc.render.resolution_x, sc.render.resolution_y = h.HEIGHT, h.WIDTH  # portrait: the sensor fits vertically
    cam = sc.camera.data
    cam.shift_x = 0.2
    cam.shift_y = -0.12
    cam.lens = 40


@case
def camera_shifted(args):
    # The console has no lens shift, so the reference is Cycles alone.
    framing_case(args, "camera_shifted", _shift_camera, console=False)


def _shift_camera_fixed_fit(sc):
    cam = sc.camera.data
    cam.sensor_fit = "VERTICAL"
    cam.sensor_height = 20.0
    cam.shift_x = -0.15
    cam.shift_y = 0.1


@case
def camera_sensor_fit(args):
    framing_case(args, "camera_sensor_fit", _shift_camera_fixed_fit, console=False)


def _light_scene(sc, kind):
    for name in ("Cube", "Light"):
        bpy.data.objects.remove(bpy.data.objects[name])
    bpy.ops.mesh.primitive_plane_add(size=8, location=(0, 0, 0))
    plane = bpy.context.object
    bpy.ops.mesh.primitive_cube_add(size=0.8, location=(0.6, 0.4, 0.6))
    box = bpy.context.object
    mat = bpy.data.materials.new("White")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    dif = nt.nodes.new("ShaderNodeBsdfDiffuse")
    dif.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    nt.links.new(dif.outputs[0], out.inputs["Surface"])
    for ob in (plane, box):
        ob.data.materials.append(mat)
    sc.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    data = bpy.data.lights.new(kind, kind)
    ob = bpy.data.objects.new(kind, data)
    sc.collection.objects.link(ob)
    ob.location = (-0.5, -0.3, 3.0)
    ob.rotation_euler = (math.radians(15), math.radians(-10), 0)
    if kind == "SUN":
        data.energy = 3.0
        data.angle = 0.0
    else:
        data.energy = 300.0
        if kind == "AREA":
            data.size = 0.05
        else:
            data.shadow_soft_size = 0.0
    if kind == "SPOT":
        data.spot_size = math.radians(70)
        data.spot_blend = 0.3
    cam = sc.camera
    cam.location = (0.0, -6.0, 5.0)
    cam.rotation_euler = (math.radians(50), 0.0, 0.0)


def light_case(args, kind, tolerance):
    sc = h.reset_scene()
    _light_scene(sc, kind)
    ours = h.render_rendergirl(sc, args.work, "light_" + kind.lower(), samples=1)
    cyc = h.render_cycles(sc, args.work, "light_" + kind.lower(), samples=16)
    a, b = ours["rgba"][..., :3].mean(axis=-1), cyc["rgba"][..., :3].mean(axis=-1)
    lit = (a > 0.02) & (b > 0.02)
    check(lit.mean() > 0.05, "%s light: a good part of the image is lit in both (%.0f %%)" % (kind, 100 * lit.mean()))
    ratio = a[lit].mean() / b[lit].mean()
    print("  %s: mean lit radiance RenderGirl %.4f, Cycles %.4f, ratio %.3f" % (kind, a[lit].mean(), b[lit].mean(), ratio))
    check(abs(ratio - 1.0) <= tolerance, "%s light: brightness matches Cycles within %.0f %% (ratio %.3f)"
          % (kind, 100 * tolerance, ratio))
    # Shadows and the lit area: pixels dark in one and bright in the other are edges only.
    # A quarter of the median separates direct light from shadow (Cycles adds bounced light there).
    bright_a, bright_b = a > 0.25 * np.median(a[lit]), b > 0.25 * np.median(b[lit])
    diff = (bright_a != bright_b) & ~(h.edges(bright_a) | h.edges(bright_b))
    check(diff.mean() <= 0.01, "%s light: lit and shadowed regions agree with Cycles off the edges (%.2f %%)"
          % (kind, 100 * diff.mean()))


@case
def light_point(args):
    light_case(args, "POINT", 0.05)


@case
def light_sun(args):
    light_case(args, "SUN", 0.05)


@case
def light_spot(args):
    # Cycles 3.4 also weights spots by the cosine to their axis; 4.x does not, nor does the core.
    light_case(args, "SPOT", 0.03 if bpy.app.version >= (4, 0, 0) else 0.10)


@case
def light_area(args):
    # Approximated as a 90-degree spot with the emitter's on-axis intensity
    # (docs/BLENDER.md): within 11 % of Cycles 4.5; Cycles 3.4 renders the
    # same area light about 30 % darker, hence its wider band.
    light_case(args, "AREA", 0.15 if bpy.app.version >= (4, 0, 0) else 0.45)


def _principled(name, **inputs):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    p = mat.node_tree.nodes["Principled BSDF"]
    for key, value in inputs.items():
        socket = next(p.inputs[n] for n in key.split("|") if n in p.inputs)
        socket.default_value = value
    return mat


@case
def materials(args):
    from rendergirl import export, native
    rg = native.load()
    glass = export.convert_material(rg, _principled("Glass", **{"Transmission Weight|Transmission": 1.0,
                                                                "IOR": 1.33, "Roughness": 0.0}))
    check(glass.illum == 7 and glass.d == 0.0 and abs(glass.ni - 1.33) < 1e-6 and max(glass.kd) == 0.0,
          "transmission 1 and IOR 1.33 become Fresnel glass (illum 7, d 0, Ni 1.33, no diffuse)")
    gold = (1.0, 0.77, 0.34, 1.0)
    metal = export.convert_material(rg, _principled("Gold", **{"Base Color": gold, "Metallic": 1.0, "Roughness": 0.1}))
    check(metal.illum == 3 and np.allclose(metal.ks, gold[:3]) and max(metal.kd) == 0.0,
          "a smooth metal mirrors in its base colour (illum 3, Ks = base, no diffuse)")
    rough = export.convert_material(rg, _principled("Rough", **{"Base Color": (0.5, 0.5, 0.5, 1), "Roughness": 0.5}))
    check(rough.illum == 2 and abs(rough.ns - 30.0) < 1e-3 and np.allclose(rough.ks, 0.04),
          "roughness 0.5 gives Blinn-Phong Ns 30 with a 4 % highlight and no mirror")

    # Rendered: an emissive plane and a node-less material (diffuse_color) side by side, against Cycles.
    sc = h.reset_scene()
    for name in ("Cube", "Light"):
        bpy.data.objects.remove(bpy.data.objects[name])
    sc.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    emit = (1.0, 0.5, 0.25, 1.0)
    lamp = _principled("Lamp", **{"Base Color": (0, 0, 0, 1), "Emission Color|Emission": emit,
                                  "Emission Strength": 2.0, "Roughness": 1.0})
    plain = bpy.data.materials.new("Plain")
    plain.use_nodes = False
    plain.diffuse_color = (0.2, 0.6, 0.3, 1.0)
    for x, mat in ((-1.2, lamp), (1.2, plain)):
        bpy.ops.mesh.primitive_plane_add(size=2, location=(x, 0, 0))
        bpy.context.object.data.materials.append(mat)
    cam = sc.camera
    cam.location, cam.rotation_euler = (0, 0, 6), (0, 0, 0)
    # No light: the emissive plane shows its emission alone.
    ours = h.render_rendergirl(sc, args.work, "materials_emission")["rgba"]
    print("  emissive plane %s" % ours[60, 40, :3])
    check(np.allclose(ours[60, 40, :3], [2.0, 1.0, 0.5], rtol=1e-4),
          "Principled emission colour x strength is the radiance")
    check(np.allclose(ours[60, 120, :3], 0.0), "an unlit diffuse plane under a black world is black")
    cyc = h.render_cycles(sc, args.work, "materials_emission", samples=4)["rgba"]
    print("  Cycles: emissive plane %s" % cyc[60, 40, :3])
    check(np.allclose(cyc[60, 40, :3], ours[60, 40, :3], rtol=0.01), "the emissive plane matches Cycles within 1 %")
    # A sun 60 degrees from the normal: the white highlight adds the same to every
    # channel, so channel differences are (diffuse_color difference) x E cos / pi.
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sc.collection.objects.link(sun)
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(60), 0, 0)
    ours = h.render_rendergirl(sc, args.work, "materials_sun")["rgba"]
    px = ours[60, 120, :3]
    scale = 3.0 * 0.5 / math.pi
    print("  diffuse_color plane %s: G-R %.5f (expect %.5f), B-R %.5f (expect %.5f)"
          % (px, px[1] - px[0], 0.4 * scale, px[2] - px[0], 0.1 * scale))
    check(abs((px[1] - px[0]) - 0.4 * scale) < 1e-3 and abs((px[2] - px[0]) - 0.1 * scale) < 1e-3,
          "a material without nodes is shaded with its diffuse_color")


@case
def smooth_normals(args):
    sc = h.reset_scene()
    bpy.data.objects.remove(bpy.data.objects["Cube"])
    bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1.5)
    bpy.ops.object.shade_smooth()
    ours = h.render_rendergirl(sc, args.work, "smooth", normal=True)
    cyc = h.render_cycles(sc, args.work, "smooth", normal=True)
    a, b = ours["depth"] < h.BACKGROUND, cyc["depth"] < h.BACKGROUND
    inner = a & b & ~(h.edges(a) | h.edges(b))
    na, nb = ours["normal"][inner], cyc["normal"][inner]
    cosang = np.clip((na * nb).sum(-1) / (np.linalg.norm(na, axis=-1) * np.linalg.norm(nb, axis=-1)), -1, 1)
    angle = np.degrees(np.arccos(cosang))
    print("  normal vs Cycles: median %.3f deg, 99th percentile %.3f deg" % (np.median(angle), np.percentile(angle, 99)))
    # Cycles averages its jittered samples' normals over the pixel, so a fraction
    # of a degree separates it from the pixel-centre normal; flat faces would
    # differ by up to half a facet (7.5 degrees) across each face.
    check(np.percentile(angle, 99) < 3.0, "smooth normals match Cycles' Normal pass (p99 < 3 degrees)")
    check(np.median(angle) < 1.0, "interpolated, not flat, normals (median %.3f deg < 1)" % np.median(angle))


@case
def animation(args):
    sc = h.reset_scene()
    cube = bpy.data.objects["Cube"]
    cube.location = (-1.5, 0, 0)
    cube.keyframe_insert("location", frame=1)
    cube.location = (1.5, 0, 0)
    cube.keyframe_insert("location", frame=2)
    sc.frame_start, sc.frame_end = 1, 2
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.device = "CPU"
    sc.render.image_settings.file_format = "PNG"
    sc.render.use_file_extension = True
    sc.render.filepath = os.path.join(args.work, "anim_")
    bpy.context.view_layer.use_pass_z = False
    bpy.ops.render.render(animation=True)
    frames = [os.path.join(args.work, "anim_%04d.png" % f) for f in (1, 2)]
    check(all(os.path.exists(f) for f in frames), "the animation wrote frames 1 and 2")
    xs = []
    for f in frames:
        img = bpy.data.images.load(f)
        px = np.array(img.pixels[:], dtype=np.float32).reshape(img.size[1], img.size[0], 4)
        lum = px[..., :3].mean(-1)
        mask = lum > lum.mean() + 0.1
        xs.append(np.nonzero(mask)[1].mean())
    print("  cube centroid x: frame 1 %.1f px, frame 2 %.1f px" % tuple(xs))
    check(xs[1] - xs[0] > 10, "the cube moves right between the frames, as keyed")


def _counters_delta(after, before):
    return {k: after[k] - before[k] for k in after}


def _red_centroid(rgba):
    rgb = rgba[..., :3]
    red = (rgb[..., 0] > 0.05) & (rgb[..., 0] > 3.0 * rgb[..., 1]) & (rgb[..., 0] > 3.0 * rgb[..., 2])
    ys, xs = np.nonzero(red)
    return (xs.mean() if xs.size else float("nan")), red


@case
def incremental_export(args):
    """Re-renders send only what changed: an unchanged F12 exports no mesh and
    builds nothing; an animation moving one object moves one instance and
    rebuilds the top level only; edits fall back as documented."""
    from rendergirl import engine, export, native
    sc = h.reset_scene()
    # The fast array reads (types as Blender stores them, 4.1+ attributes) against
    # the plain per-triangle ones, on quads and triangles with mixed materials and shading.
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6)
    probe = bpy.context.object
    for i, poly in enumerate(probe.data.polygons):
        poly.material_index = i % 3
        poly.use_smooth = i % 2 == 0
    probe.data.update()
    m = probe.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    m.calc_loop_triangles()
    pos, tris, mats, smooth = export._mesh_arrays(m)
    nt = len(m.loop_triangles)
    want = {k: np.empty(nt * n, dtype=t) for k, n, t in (("vertices", 3, np.int32), ("material_index", 1, np.int32),
                                                         ("use_smooth", 1, bool))}
    for k, a in want.items():
        m.loop_triangles.foreach_get(k, a)
    check(np.array_equal(tris.reshape(-1), want["vertices"]) and np.array_equal(mats, want["material_index"]) and
          np.array_equal(smooth, want["use_smooth"]) and 0 < smooth.sum() < nt and mats.max() == 2,
          "the export's array reads give the loop triangles' vertices, materials and smooth flags (%d triangles)" % nt)
    bpy.data.objects.remove(probe)
    # Built in Python: a floor from from_pydata, the default cube, a red ball that moves.
    floor_mesh = bpy.data.meshes.new("Floor")
    floor_mesh.from_pydata([(-6, -6, -1), (6, -6, -1), (6, 6, -1), (-6, 6, -1)], [], [(0, 1, 2, 3)])
    floor = bpy.data.objects.new("Floor", floor_mesh)
    sc.collection.objects.link(floor)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=0.6, location=(-2.0, -2.0, 1.0))
    ball = bpy.context.object
    red = bpy.data.materials.new("Red")
    red.use_nodes = False
    red.diffuse_color = (0.9, 0.0, 0.0, 1.0)
    red.roughness = 1.0
    ball.data.materials.append(red)
    for f, x in ((1, -2.0), (2, -0.5), (3, 1.0), (4, 2.5)):
        ball.location.x = x
        ball.keyframe_insert("location", frame=f)
    sc.frame_set(1)

    first = h.render_rendergirl(sc, args.work, "incremental_1")
    session = native.get_session()
    c1 = session.counters
    print("  first render: %s" % c1)
    check(engine.last_export["full"] and c1["meshes_exported"] >= 3 and c1["bottom_builds"] >= 3 and
          c1["uploaded_geometry_bytes"] > 0, "the first render exports every mesh and builds their levels")
    second = h.render_rendergirl(sc, args.work, "incremental_2")
    d = _counters_delta(session.counters, c1)
    print("  unchanged re-render: %s, export %s" % (d, engine.last_export))
    check(d["renders"] == 1 and d["meshes_exported"] == 0 and d["bottom_builds"] == 0 and d["top_builds"] == 0 and
          d["uploaded_geometry_bytes"] == 0 and d["uploaded_bytes"] == 0,
          "an unchanged re-render exports no mesh, builds nothing and uploads nothing")
    check(not engine.last_export["full"] and engine.last_export["meshes_sent"] == 0 and engine.last_export["moved"] == 0,
          "the engine's export sent nothing")
    check(np.array_equal(first["rgba"], second["rgba"]), "and the image is the same")

    xs = [_red_centroid(first["rgba"])[0]]
    previous = first
    for f in (2, 3, 4):
        sc.frame_set(f)
        before = session.counters
        img = h.render_rendergirl(sc, args.work, "incremental_frame%d" % f)
        d = _counters_delta(session.counters, before)
        print("  frame %d: %s, export %s" % (f, d, engine.last_export))
        check(d["meshes_exported"] == 0 and d["bottom_builds"] == 0 and d["top_builds"] == 1 and
              d["uploaded_geometry_bytes"] == 0 and d["uploaded_top_bytes"] > 0,
              "frame %d: no mesh exported, no bottom level built, the top level rebuilt" % f)
        check(not engine.last_export["full"] and engine.last_export["moved"] == 1, "frame %d: one instance moved" % f)
        x, mask = _red_centroid(img["rgba"])
        _, mask_before = _red_centroid(previous["rgba"])
        changed = np.abs(img["rgba"] - previous["rgba"]).max(axis=-1) > 1e-3
        swept = mask ^ mask_before  # where the ball left or arrived
        print("  frame %d: ball centroid x %.1f px; %d px changed, %d of the %d the ball left or arrived at"
              % (f, x, changed.sum(), (changed & swept).sum(), swept.sum()))
        check(x - xs[-1] > 8.0, "frame %d: the ball moved right in the image (%.1f -> %.1f px)" % (f, xs[-1], x))
        check(swept.sum() > 50 and (changed & swept).sum() >= 0.99 * swept.sum(),
              "frame %d: the image changed where the ball left and where it arrived" % f)
        xs.append(x)
        previous = img

    # A material edit: the material table only.
    before = session.counters
    red.diffuse_color = (0.0, 0.0, 0.9, 1.0)
    img = h.render_rendergirl(sc, args.work, "incremental_material")
    d = _counters_delta(session.counters, before)
    print("  material edit: %s" % d)
    check(d["uploaded_material_bytes"] > 0 and d["uploaded_geometry_bytes"] == 0 and d["uploaded_top_bytes"] == 0 and
          d["meshes_exported"] == 0 and d["bottom_builds"] == 0, "a material edit uploads the material table only")
    check(np.isnan(_red_centroid(img["rgba"])[0]), "and the ball is no longer red")

    # A mesh edit of the same triangle count: that mesh alone, replaced in place.
    before = session.counters
    floor_mesh.vertices[0].co.z = -1.5
    floor_mesh.update()
    h.render_rendergirl(sc, args.work, "incremental_mesh_edit")
    d = _counters_delta(session.counters, before)
    print("  mesh edit: %s, export %s" % (d, engine.last_export))
    check(d["meshes_exported"] == 1 and d["bottom_builds"] == 1 and not engine.last_export["full"],
          "a mesh edit that keeps its triangle count sends and rebuilds that mesh alone")

    # A structural change (an object added) falls back to a full export.
    counts = session.counts
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0, -3, 0))
    h.render_rendergirl(sc, args.work, "incremental_added")
    check(engine.last_export["full"] and session.counts["instances"] == counts["instances"] + 1,
          "an added object clears and exports everything (%d -> %d instances)"
          % (counts["instances"], session.counts["instances"]))


@case
def cancel(args):
    sc = h.reset_scene()
    from rendergirl import engine
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.device = "CPU"
    sc.rendergirl.samples = 1024
    sc.render.resolution_x, sc.render.resolution_y = 320, 240
    sc.render.filepath = os.path.join(args.work, "cancel.png")
    state = {"render_start": None, "break_at": None, "written": False, "returned": None}
    orig_write = engine.RenderGirlEngine.write_result
    orig_cancelled = engine.RenderGirlEngine.cancelled

    def fake_break(self):
        now = time.monotonic()
        if state["render_start"] is None:
            state["render_start"] = now
        # Let the render get under way (kernels compiled, launches running), then press Esc.
        if now - state["render_start"] > 1.0:
            if state["break_at"] is None:
                state["break_at"] = now
            return True
        return False

    def fake_write(self, *a):
        state["written"] = True

    engine.RenderGirlEngine.cancelled = fake_break
    engine.RenderGirlEngine.write_result = fake_write
    try:
        bpy.ops.render.render(write_still=False)
        state["returned"] = time.monotonic()
    finally:
        engine.RenderGirlEngine.cancelled = orig_cancelled
        engine.RenderGirlEngine.write_result = orig_write
    check(state["break_at"] is not None, "test_break was polled while rendering 1024 samples")
    check(not state["written"], "a cancelled render writes no result")
    print("  cancel latency: %.0f ms from test_break() returning True to render() returning"
          % ((state["returned"] - state["break_at"]) * 1000.0))


@case
def engine_errors(args):
    """A render the engine cannot do fails with its reason in Blender's report, not silently."""
    sc = h.reset_scene()
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.device = "CPU"
    sc.camera.data.type = "ORTHO"
    try:
        bpy.ops.render.render(write_still=False)
        message = ""
    except RuntimeError as e:
        message = str(e)
    print("  reported: %s" % message.strip())
    check("only perspective cameras" in message and "'Camera' is ortho" in message,
          "an orthographic camera is reported by name as unsupported")
    sc.camera.data.type = "PERSP"
    ours = h.render_rendergirl(sc, args.work, "after_error")
    check((ours["depth"] < h.BACKGROUND).any(), "the next render works")


def rss_mib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return 0.0


@case
def rerender_and_unregister(args):
    sc = h.reset_scene()
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.device = "CPU"
    sc.render.filepath = os.path.join(args.work, "rerender.png")
    sizes = []
    for i in range(12):
        bpy.data.objects["Cube"].location.x = 0.1 * i  # a change each time: a moved instance, a new top level
        bpy.ops.render.render(write_still=False)
        sizes.append(rss_mib())
    print("  RSS after renders 3, 6, 12: %.1f, %.1f, %.1f MiB" % (sizes[2], sizes[5], sizes[11]))
    check(sizes[11] - sizes[2] < 24.0, "nine more renders grow the process by under 24 MiB (%.1f)"
          % (sizes[11] - sizes[2]))
    import rendergirl
    from rendergirl import native
    check(native.session is not None and native.session.is_open, "the session stays open between renders")
    rendergirl.unregister()
    check(native.session is None, "unregister shuts the core down")
    from rendergirl import engine
    check(not engine.RenderGirlEngine.is_registered, "unregister removes the engine")
    rendergirl.register()


@case
def error_path(args):
    """The add-on without its native module, and with a broken one: preferences
    register and say why; the engine does not."""
    src = os.path.join(h.ADDON_PARENT, "rendergirl")
    results = {}
    for variant in ("missing", "broken", "other_python"):
        root = os.path.join(args.work, "addon_" + variant)
        shutil.rmtree(root, ignore_errors=True)
        pkg = os.path.join(root, "rendergirl_" + variant)
        shutil.copytree(src, pkg, ignore=shutil.ignore_patterns("_rendergirl*", "__pycache__"))
        if variant == "broken":
            with open(os.path.join(pkg, "_rendergirl.cpython-311-x86_64-linux-gnu.so"), "wb") as f:
                f.write(b"not an ELF file")
        elif variant == "other_python":
            so = [f for f in os.listdir(src) if f.startswith("_rendergirl")][0]
            shutil.copy(os.path.join(src, so), os.path.join(pkg, so.replace("cpython-311", "cpython-310")))
        sys.path.insert(0, root)
        mod = __import__("rendergirl_" + variant)
        mod.register()
        prefs = mod.ui.RenderGirlPreferences
        results[variant] = mod.native.error
        print("  %s: %s" % (variant, mod.native.error))
        check(prefs.is_registered, "%s module: the preferences still register" % variant)
        check(not hasattr(bpy.types.Scene, "rendergirl_" + variant) and mod._engine_registered is False,
              "%s module: no render engine is registered" % variant)
        mod.unregister()
        check(not prefs.is_registered, "%s module: unregister removes the preferences" % variant)
    check("missing" in results["missing"] and "Python 3.11" in results["missing"],
          "a missing module is reported as missing, with Blender's Python version")
    check("could not be loaded" in results["broken"] and "file too short" in results["broken"],
          "a broken module is reported with the loader's reason")
    check("built for another Python" in results["other_python"] and "cpython-310" in results["other_python"],
          "a module for another Python is reported as such")


@case
def install_zip(args):
    """Installs the built zip the way a user does and renders the default cube with it."""
    check(args.zip and os.path.exists(args.zip), "the add-on zip exists (%s)" % args.zip)
    import addon_utils
    h.reset_scene()
    if bpy.app.version >= (4, 2, 0):
        bpy.ops.extensions.package_install_files(filepath=args.zip, repo="user_default", enable_on_install=True)
        module = "bl_ext.user_default.rendergirl"
    else:
        bpy.ops.preferences.addon_install(filepath=args.zip, overwrite=True)
        module = "rendergirl"
        addon_utils.enable(module, default_set=True)
    check(module in bpy.context.preferences.addons, "Blender enabled %s from the zip" % module)
    sc = bpy.context.scene
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.device = "CPU"
    ours = h.render_rendergirl(sc, args.work, "install_zip")
    check((ours["depth"] < h.BACKGROUND).mean() > 0.05, "the installed add-on renders the cube")
    addon_utils.disable(module)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    p = argparse.ArgumentParser()
    p.add_argument("case", choices=sorted(CASES))
    p.add_argument("--work", required=True)
    p.add_argument("--console")
    p.add_argument("--zip")
    args = p.parse_args(argv)
    os.makedirs(args.work, exist_ok=True)
    print("Blender %s, case %s" % (bpy.app.version_string, args.case))
    if args.case not in ("error_path", "install_zip"):
        h.reset_scene()
        h.load_addon()
    CASES[args.case](args)
    print("PASS %s" % args.case)
    addon = sys.modules.get("rendergirl")
    if addon is not None and getattr(addon, "_engine_registered", False):
        addon.unregister()


if __name__ == "__main__":
    # The bpy module can hang in its own exit handlers after writing images
    # (a static's destructor waits on its file-closing thread), so the result
    # is the exit code here, given once everything is flushed.
    code = 0
    try:
        main()
    except BaseException:
        import traceback
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
