# SPDX-License-Identifier: LGPL-3.0-or-later
"""What the Blender test cases share: loading the add-on, rendering with
RenderGirl and with Cycles into EXR files, the console renderer on an OBJ
export of the same scene, and the image comparisons with their thresholds."""
import os
import subprocess
import sys

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ADDON_PARENT = os.path.join(os.path.dirname(os.path.dirname(HERE)), "blender_addon")
sys.path.insert(0, HERE)
import exr  # noqa: E402

WIDTH, HEIGHT = 160, 120
BACKGROUND = 1e9  # Blender's Depth pass holds 1e10 (Cycles: its clip end or more) where nothing was hit

# Thresholds (docs/BLENDER.md explains them).
# Framing against Cycles: Cycles jitters its samples inside the pixel, so only
# pixels on a silhouette edge may disagree.
CYCLES_EDGE_FRACTION = 0.03  # at most 3 % of the image may differ, and only on edges
CYCLES_DEPTH_REL = 0.002     # median relative depth difference over interior pixels
# Against the console on the OBJ export: the same core and rays; the OBJ holds
# 6 decimals, so a grazing pixel may flip.
CONSOLE_MISMATCH_FRACTION = 0.002
CONSOLE_DEPTH_REL = 1e-3


class CaseFailure(AssertionError):
    pass


def check(cond, message):
    if not cond:
        raise CaseFailure(message)
    print("  ok: %s" % message)


def load_addon():
    if ADDON_PARENT not in sys.path:
        sys.path.insert(0, ADDON_PARENT)
    import rendergirl
    rendergirl.register()
    return rendergirl


def reset_scene():
    """Blender's default scene (cube, camera, light) at the test size."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    sc = bpy.context.scene
    sc.render.resolution_x, sc.render.resolution_y = WIDTH, HEIGHT
    sc.render.resolution_percentage = 100
    sc.view_settings.view_transform = "Standard"
    return sc


def _exr_settings(sc, path):
    s = sc.render.image_settings
    s.file_format = "OPEN_EXR_MULTILAYER"
    s.color_depth = "32"
    s.exr_codec = "NONE"
    sc.render.filepath = path
    sc.render.use_file_extension = False


def _passes(path):
    """Combined RGBA (h, w, 4), Depth and Normal (when present) of a multilayer EXR, top row first (as the file stores it)."""
    ch = exr.read(path)
    def find(suffix):
        names = [n for n in ch if n.endswith(suffix)]
        return ch[names[0]] if names else None
    out = {"rgba": np.stack([find(".Combined." + c) for c in "RGBA"], axis=-1)}
    out["depth"] = find(".Depth.Z")
    normal = [find(".Normal." + c) for c in "XYZ"]
    out["normal"] = np.stack(normal, axis=-1) if normal[0] is not None else None
    return out


def _render_passes(sc, work, name, normal):
    """Renders with the scene's engine to an EXR with the Depth (and Normal) pass; returns the passes."""
    vl = bpy.context.view_layer
    vl.use_pass_z = True
    vl.use_pass_normal = normal
    path = os.path.join(work, name + ".exr")
    _exr_settings(sc, path)
    bpy.ops.render.render(write_still=True)
    check(os.path.exists(path), "%s wrote %s" % (sc.render.engine, os.path.basename(path)))
    return _passes(path)


def render_rendergirl(sc, work, name, samples=1, normal=False):
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.samples = samples
    sc.rendergirl.device = "CPU"
    return _render_passes(sc, work, name + "_rg", normal)


def render_cycles(sc, work, name, samples=4, normal=False):
    sc.render.engine = "CYCLES"
    sc.cycles.samples = samples
    sc.cycles.use_denoising = False
    sc.cycles.device = "CPU"
    sc.render.filter_size = 0.01  # a point filter: each pixel sees only its own samples
    return _render_passes(sc, work, name + "_cycles", normal)


def edges(mask):
    """Pixels whose 3x3 neighbourhood is not all equal in `mask`."""
    p = np.pad(mask, 1, mode="edge")
    e = np.zeros_like(mask)
    h, w = mask.shape
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            e |= p[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] != mask
    return e


def compare_framing(ours, cycles, what):
    """Silhouettes may differ only on edges; depth inside agrees."""
    a = ours["depth"] < BACKGROUND
    b = cycles["depth"] < BACKGROUND
    check(a.any() and (~a).any(), "%s: RenderGirl's silhouette is neither empty nor full (%d px)" % (what, a.sum()))
    diff = a != b
    edge = edges(a) | edges(b)
    frac = diff.mean()
    print("  framing vs Cycles: %d of %d pixels differ (%.2f %%), %d off an edge"
          % (diff.sum(), diff.size, 100 * frac, (diff & ~edge).sum()))
    check(not (diff & ~edge).any(), "%s: every silhouette difference from Cycles lies on an edge" % what)
    check(frac <= CYCLES_EDGE_FRACTION, "%s: %.2f %% of pixels differ from Cycles (limit %.1f %%)"
          % (what, 100 * frac, 100 * CYCLES_EDGE_FRACTION))
    inner = a & b & ~edge
    rel = np.abs(ours["depth"][inner] - cycles["depth"][inner]) / cycles["depth"][inner]
    med = float(np.median(rel)) if rel.size else 1.0
    print("  depth vs Cycles: median relative difference %.2e over %d interior pixels" % (med, rel.size))
    check(med <= CYCLES_DEPTH_REL, "%s: depth matches Cycles (median rel. %.1e <= %.0e)"
          % (what, med, CYCLES_DEPTH_REL))


def camera_args(sc):
    """The console's camera options for the scene camera (no lens shift: the console has none)."""
    cam = sc.camera
    mw = cam.matrix_world
    pos = np.array(mw.translation)
    fwd = -np.array(mw.col[2][:3])
    up = np.array(mw.col[1][:3])
    sys.path.insert(0, ADDON_PARENT)
    from rendergirl import export, native
    frame = export.CameraFrame(native.load(), sc, cam, WIDTH, HEIGHT)
    fmt = lambda v: ",".join("%.9g" % x for x in v)
    return frame, ["--camera-pos", fmt(pos), "--camera-target", fmt(pos + fwd), "--camera-up", fmt(up),
                   "--fov", "%.9g" % frame.camera.fov_y_deg]


def export_obj(path):
    kw = dict(filepath=path, export_selected_objects=False, export_materials=False,
              forward_axis="Y", up_axis="Z", apply_modifiers=True)
    bpy.ops.wm.obj_export(**kw)


def render_console(sc, work, name, console):
    """Exports the scene to OBJ in Blender's axes and renders it with the console front end."""
    obj = os.path.join(work, name + ".obj")
    export_obj(obj)
    frame, cam = camera_args(sc)
    out = os.path.join(work, name + "_console.exr")
    cmd = [console, "render", obj, "-o", out, "--width", str(WIDTH), "--height", str(HEIGHT),
           "--aov", "depth", "--device", "cpu"] + cam
    proc = subprocess.run(cmd, capture_output=True, text=True)
    check(proc.returncode == 0, "console renders the OBJ export (%s)" % proc.stderr.strip()[-200:])
    ch = exr.read(out)
    t = ch["depth"]
    z = np.where(np.isfinite(t), t * frame.z_over_t(), 1e10)
    return {"depth": z}


def compare_console(ours, console, what):
    a = ours["depth"] < BACKGROUND
    b = console["depth"] < BACKGROUND
    diff = a != b
    print("  silhouette vs console: %d pixels differ" % diff.sum())
    check(diff.mean() <= CONSOLE_MISMATCH_FRACTION,
          "%s: silhouette matches the console's on the OBJ export (%d px differ)" % (what, diff.sum()))
    both = a & b
    rel = np.abs(ours["depth"][both] - console["depth"][both]) / console["depth"][both]
    worst = float(np.percentile(rel, 99)) if rel.size else 1.0
    print("  depth vs console: 99th percentile relative difference %.2e" % worst)
    check(worst <= CONSOLE_DEPTH_REL, "%s: depth matches the console's (p99 rel. %.1e)" % (what, worst))


def lit_mean(rgba, mask):
    return float(rgba[..., :3][mask].mean())
