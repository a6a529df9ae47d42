#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""Writes the scenes of scenes.py for RenderGirl: SCENE.obj + SCENE.mtl + SCENE.json.

  export.py OUT_DIR [SCENE ...]      # default: every scene

Plain Python 3 (no Mitsuba needed). The OBJ holds one `o` object per mesh with `v` and `f`
lines only (no `vn`: flat shading on geometric normals, as scenes.py states). The MTL writes
each material in the classic fields plus the PBR extension (Kd/Ks/Ke/Ni/d/Tf/illum and
Pr/Pm), which RenderGirl's loader reads only in part today (Kd Ks Ns Ke d Ni illum; Pr/Pm are
unknown keys to it until the path tracer's material lands):

  diffuse    Kd = base_color, Ks 0, Pm 0, Pr 1, illum 1
  metal      Kd = Ks = base_color, Pm 1, Pr = roughness (GGX alpha = Pr^2), illum 3
             (Ns = 2/alpha^2 - 2, the Phong exponent of the same lobe width, for old readers)
  dielectric Kd 0, Ks 1, Tf 1 1 1, Ni = ior, d 1, Pr 0, Pm 0, illum 7
  emission   Ke = emission (radiance, one-sided: the side the triangle normal points to)

Everything MTL cannot hold (camera, image size, environment, path depth, pixel filter) goes to
SCENE.json, with the console arguments that state the same camera and world.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenes  # noqa: E402


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v3(c) -> str:
    return " ".join(_f(float(v)) for v in c)


def mtl_text(sc: scenes.Scene) -> str:
    out = [f"# {sc.name}: written by tests/reference/export.py from scenes.py; do not edit.",
           "# PBR extension: Pr = roughness (GGX alpha = Pr^2), Pm = metallic; Ke = emitted radiance."]
    for m in sc.materials.values():
        out.append("")
        out.append(f"newmtl {m.name}")
        if m.kind == "dielectric":
            out += ["Kd 0 0 0", "Ks 1 1 1", f"Tf {_v3(m.base_color)}", f"Ni {_f(m.ior)}", "d 1",
                    "Pr 0", "Pm 0", "illum 7"]
        elif m.kind == "metal":
            alpha = max(m.roughness ** 2, 1e-4)
            ns = min(2.0 / (alpha * alpha) - 2.0, 1e6)
            out += [f"Kd {_v3(m.base_color)}", f"Ks {_v3(m.base_color)}", f"Ns {_f(ns)}",
                    f"Pr {_f(m.roughness)}", "Pm 1", "illum 3"]
        else:
            out += [f"Kd {_v3(m.base_color)}", "Ks 0 0 0", "Pr 1", "Pm 0", "illum 1"]
        if m.emissive:
            out.append(f"Ke {_v3(m.emission)}")
    return "\n".join(out) + "\n"


def obj_text(sc: scenes.Scene) -> str:
    out = [f"# {sc.name}: written by tests/reference/export.py from scenes.py; do not edit.",
           f"# {sc.description}", f"mtllib {sc.name}.mtl"]
    base = 1
    for mesh in sc.meshes:
        out.append(f"o {mesh.name}")
        if mesh.note:
            out.append(f"# {mesh.note}")
        out.append(f"usemtl {mesh.material}")
        out += [f"v {_f(p[0])} {_f(p[1])} {_f(p[2])}" for p in mesh.positions]
        out += [f"f {t[0] + base} {t[1] + base} {t[2] + base}" for t in mesh.triangles]
        base += len(mesh.positions)
    return "\n".join(out) + "\n"


def side_json(sc: scenes.Scene) -> dict:
    c = sc.camera
    args = ["--width", str(sc.width), "--height", str(sc.height),
            "--camera-pos", ",".join(_f(v) for v in c.position),
            "--camera-target", ",".join(_f(v) for v in c.target),
            "--camera-up", ",".join(_f(v) for v in c.up),
            "--fov", _f(c.fov_y_deg)]
    if sc.environment is not None:
        args += ["--world", ",".join(_f(v) for v in sc.environment)]
    return {
        "name": sc.name,
        "description": sc.description,
        "obj": f"{sc.name}.obj",
        "width": sc.width, "height": sc.height,
        "camera": {"position": c.position, "target": c.target, "up": c.up, "fov_y_deg": c.fov_y_deg},
        "environment": sc.environment,
        "max_bounces": sc.max_bounces,
        "pixel_filter": sc.pixel_filter,
        "reference": f"tests/reference/cached/{sc.name}.exr",
        "reference_spp": 2 * sc.reference_spp,
        "emitters": [m.name for m in sc.meshes if sc.materials[m.material].emissive],
        "console_args": args,
    }


def export(sc: scenes.Scene, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{sc.name}.obj", out_dir / f"{sc.name}.mtl", out_dir / f"{sc.name}.json"]
    paths[0].write_text(obj_text(sc))
    paths[1].write_text(mtl_text(sc))
    paths[2].write_text(json.dumps(side_json(sc), indent=2) + "\n")
    return paths


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    out = Path(argv[0])
    for name in argv[1:] or list(scenes.SCENES):
        for p in export(scenes.get(name), out):
            print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
