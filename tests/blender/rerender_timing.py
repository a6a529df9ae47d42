# SPDX-License-Identifier: LGPL-3.0-or-later
"""Per-frame render time of an animation through the add-on, with the old
export (clear the session and export every mesh on every frame) and the
incremental one (only what changed). Not run by ctest; docs/BLENDER.md
("Re-renders and animation") has its figures.

  blender -b --factory-startup -noaudio --python tests/blender/rerender_timing.py -- [options]
  ~/.cache/rendergirl/bpy-venv/bin/python tests/blender/rerender_timing.py -- [options]

options: --modes full,incremental (or --addon PARENT_DIR --modes old: another copy of the add-on, e.g.
             the one before incremental exports, which always clears and exports everything)
         --subdivisions N (ico sphere, 20 * 4^(N-1) triangles; default 9: 1.31 M)
         --frames N (timed frames after one warm-up; default 5) --width W --height H --spp N
         --json OUT.json
"""
import argparse
import json
import os
import statistics
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness as h  # noqa: E402


def build(subdivisions):
    """A big static ico sphere (flat shaded) and the default cube, keyed to move along x."""
    sc = h.reset_scene()
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=1.5, location=(0, 2.5, 0))
    cube = bpy.data.objects["Cube"]
    cube.scale = (0.5, 0.5, 0.5)
    for f in range(1, 40):
        cube.location = (-3.0 + 0.15 * f, -1.0, 0.0)
        cube.keyframe_insert("location", frame=f)
    return sc


def run(sc, mode, frames, spp):
    from rendergirl import engine, native
    engine.FULL_EXPORT_EVERY_RENDER = mode == "full"
    session = native.get_session()
    rows = []
    for f in range(1, frames + 2):  # frame 1: warm-up (a full export either way)
        sc.frame_set(f)
        before = session.counters if native.session is not None else None
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=False)
        ms = (time.perf_counter() - t0) * 1000.0
        after = native.get_session().counters
        last = getattr(engine, "last_export", {})  # an add-on from before incremental exports has none
        d = {k: after[k] - before[k] for k in after} if before else after
        rows.append(dict(frame=f, ms=ms, export_ms=last.get("export_ms", float("nan")),
                         render_ms=last.get("render_ms", float("nan")),
                         full=last.get("full", True),
                         meshes_exported=d["meshes_exported"], bottom_builds=d["bottom_builds"],
                         top_builds=d["top_builds"], uploaded_geometry_bytes=d["uploaded_geometry_bytes"]))
        print("  %s frame %d: %.0f ms (export %.0f ms, session.render %.0f ms, full %s, meshes %d, bottom builds %d, "
              "geometry %d bytes)" % (mode, f, ms, rows[-1]["export_ms"], rows[-1]["render_ms"], rows[-1]["full"],
                                      d["meshes_exported"], d["bottom_builds"], d["uploaded_geometry_bytes"]))
    timed = rows[1:]
    return dict(median_ms=statistics.median(r["ms"] for r in timed),
                median_export_ms=statistics.median(r["export_ms"] for r in timed),
                median_render_ms=statistics.median(r["render_ms"] for r in timed), frames=rows)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--subdivisions", type=int, default=9)
    p.add_argument("--frames", type=int, default=5)
    p.add_argument("--width", type=int, default=160)
    p.add_argument("--height", type=int, default=120)
    p.add_argument("--spp", type=int, default=1)
    p.add_argument("--modes", default="full,incremental",
                   help="full: clear and export everything every frame (engine.FULL_EXPORT_EVERY_RENDER); "
                        "incremental: the engine's default")
    p.add_argument("--addon", help="parent folder of another copy of the add-on package to load (e.g. the one "
                                   "before incremental exports, see docs/BLENDER.md); name its mode 'old'")
    p.add_argument("--json")
    args = p.parse_args(argv)
    if args.addon:
        h.ADDON_PARENT = os.path.abspath(args.addon)
    sc = build(args.subdivisions)
    h.load_addon()
    sc.render.engine = "RENDERGIRL"
    sc.rendergirl.device = "CPU"
    sc.rendergirl.samples = args.spp
    sc.render.resolution_x, sc.render.resolution_y = args.width, args.height
    bpy.context.view_layer.use_pass_z = False
    from rendergirl import native
    result = dict(blender=bpy.app.version_string, width=args.width, height=args.height, spp=args.spp,
                  triangles=None, device=None)
    for mode in args.modes.split(","):
        result[mode] = run(sc, mode, args.frames, args.spp)
    s = native.get_session()
    result["triangles"] = s.counts["triangles"]
    result["device"] = s.device["name"]
    print("RESULT Blender %s, %s, %d triangles, %dx%d, %d spp, median of %d frames: %s" % (
        result["blender"], result["device"], result["triangles"], args.width, args.height, args.spp, args.frames,
        "; ".join("%s %.0f ms/frame (export %.0f, session.render %.0f)" % (
            m, result[m]["median_ms"], result[m]["median_export_ms"], result[m]["median_render_ms"])
            for m in args.modes.split(","))))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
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
