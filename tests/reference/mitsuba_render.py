#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""Renders the scenes of scenes.py with Mitsuba 3 (the independent reference; docs/REFERENCE.md).

  mitsuba_render.py SCENE [--spp N] [--seed S] [--out FILE.exr] [--threads T]
  mitsuba_render.py --check-orientation
  mitsuba_render.py --make-references [SCENE ...] [--threads T]   # rewrites cached/

Run it with the Python of the virtual environment scripts/install_mitsuba.sh makes; run with
any other Python, it re-executes itself under $RG_MITSUBA_VENV (default
~/.cache/rendergirl/mitsuba-venv) when mitsuba cannot be imported.

Mapping (scenes.py's conventions to Mitsuba plugins):
  diffuse    -> twosided(diffuse(reflectance = base_color))
  metal      -> twosided(principled(base_color, metallic = 1, roughness)): GGX with
                alpha = roughness^2, Smith G1(wi) G1(wo), Schlick Fresnel with F0 = base_color
  dielectric -> dielectric(int_ior = ior, ext_ior = 1)   (smooth, two-sided by itself)
  emission   -> area(radiance = emission) on the mesh (one-sided, front = normal side); the
                emitter's own surface is black (twosided diffuse 0)
  environment-> constant(radiance)
  meshes     -> obj files of v/f lines only, face_normals = true (flat, geometric normals)
  camera     -> perspective(fov_axis = 'y', fov, to_world = look_at(position, target, up)),
                verified by --check-orientation: Mitsuba's image row 0 is the top row and
                image x grows along forward x up, as in RenderGirl, with no flip needed
  film       -> hdrfilm(rgb, float32, rfilter = box): radius 0.5 pixel, a sample counts only
                for its own pixel
  sampler    -> independent(sample_count = spp, seed)
  integrator -> path(max_depth = max_bounces + 1, rr_depth = 5, hide_emitters = false)
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

try:
    import mitsuba as mi  # noqa: E402
except ImportError:
    venv = Path(os.environ.get("RG_MITSUBA_VENV", Path.home() / ".cache/rendergirl/mitsuba-venv"))
    py = venv / "bin" / "python"
    if py.exists() and Path(sys.executable).resolve() != py.resolve() and not os.environ.get("RG_MITSUBA_REEXEC"):
        os.environ["RG_MITSUBA_REEXEC"] = "1"
        os.execv(str(py), [str(py), __file__, *sys.argv[1:]])
    sys.exit(f"mitsuba is not importable; run scripts/install_mitsuba.sh (looked for {py})")

import drjit as dr  # noqa: E402
import numpy as np  # noqa: E402

import scenes  # noqa: E402


def _threads_from_argv(argv: list[str]) -> int:
    for i, a in enumerate(argv):
        if a == "--threads" and i + 1 < len(argv):
            return max(1, int(argv[i + 1]))
        if a.startswith("--threads="):
            return max(1, int(a.split("=", 1)[1]))
    return 1


# Dr.Jit's pool must be sized before the variant does any work: resized later, the process
# hangs (Dr.Jit 1.5). One thread by default: the machines this runs on are shared.
dr.set_thread_count(_threads_from_argv(sys.argv))
mi.set_variant("scalar_rgb")

LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 / sRGB primaries, linear


def _rgb(c):
    return {"type": "rgb", "value": [float(c[0]), float(c[1]), float(c[2])]}


def bsdf_dict(m: scenes.Material) -> dict:
    if m.kind == "dielectric":
        return {"type": "dielectric", "int_ior": float(m.ior), "ext_ior": 1.0}
    if m.kind == "metal":
        return {"type": "twosided", "bsdf": {
            "type": "principled", "base_color": _rgb(m.base_color), "metallic": 1.0,
            "roughness": float(m.roughness), "anisotropic": 0.0, "spec_tint": 0.0,
            "sheen": 0.0, "clearcoat": 0.0, "spec_trans": 0.0}}
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": _rgb(m.base_color)}}


def look_at(position, target, up):
    return mi.ScalarTransform4f().look_at(origin=list(map(float, position)),
                                          target=list(map(float, target)),
                                          up=list(map(float, up)))


def scene_dict(sc: scenes.Scene, spp: int, tmpdir: Path) -> dict:
    d: dict = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": sc.max_bounces + 1, "rr_depth": 5,
                       "hide_emitters": False},
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": float(sc.camera.fov_y_deg),
            "near_clip": 1e-3,
            "to_world": look_at(sc.camera.position, sc.camera.target, sc.camera.up),
            "sampler": {"type": "independent", "sample_count": spp},
            "film": {"type": "hdrfilm", "width": sc.width, "height": sc.height,
                     "pixel_format": "rgb", "component_format": "float32",
                     "rfilter": {"type": sc.pixel_filter}},
        },
    }
    assert sc.pixel_filter == "box"
    if sc.environment is not None:
        d["environment"] = {"type": "constant", "radiance": _rgb(sc.environment)}
    for i, mesh in enumerate(sc.meshes):
        m = sc.materials[mesh.material]
        path = tmpdir / f"{i:03d}_{mesh.name}.obj"
        with open(path, "w") as f:
            for p in mesh.positions:
                f.write(f"v {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}\n")
            for t in mesh.triangles:
                f.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")
        shape = {"type": "obj", "filename": str(path), "face_normals": True, "bsdf": bsdf_dict(m)}
        if m.emissive:
            shape["emitter"] = {"type": "area", "radiance": _rgb(m.emission)}
        d[f"shape_{i:03d}_{mesh.name}"] = shape
    return d


def render(sc: scenes.Scene, spp: int, seed: int = 0) -> np.ndarray:
    """Linear RGB, float32, shape (height, width, 3), row 0 the top row."""
    with tempfile.TemporaryDirectory(prefix="rg_mitsuba_") as tmp:
        scene = mi.load_dict(scene_dict(sc, spp, Path(tmp)), parallel=False)
        img = mi.render(scene, spp=spp, seed=seed)
    return np.array(img, dtype=np.float32)[:, :, :3]


class _IoThreads:
    """Bitmap reads and writes hang when Dr.Jit's pool has one thread (Mitsuba 3.9.1): give
    them two for the duration (milliseconds), then go back."""

    def __enter__(self):
        self.threads = dr.thread_count()
        dr.set_thread_count(max(2, self.threads))

    def __exit__(self, *exc):
        dr.set_thread_count(self.threads)


def write_exr(path: Path, rgb: np.ndarray, half: bool = True) -> None:
    with _IoThreads():
        bmp = mi.Bitmap(np.ascontiguousarray(rgb, dtype=np.float32), mi.Bitmap.PixelFormat.RGB)
        if half:
            bmp = bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float16, srgb_gamma=False)
        bmp.write(str(path))


def read_exr(path: Path) -> np.ndarray:
    with _IoThreads():
        bmp = mi.Bitmap(str(path)).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32,
                                           srgb_gamma=False)
        return np.array(bmp, dtype=np.float32)


def write_png(path: Path, rgb: np.ndarray, exposure: float = 1.0) -> None:
    x = np.clip(rgb * exposure, 0.0, 1.0)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    u8 = np.ascontiguousarray(np.round(x * 255.0).astype(np.uint8))
    with _IoThreads():
        mi.Bitmap(u8, mi.Bitmap.PixelFormat.RGB).write(str(path))


def rel_rmse(a: np.ndarray, b: np.ndarray) -> float:
    """sqrt(mean((a - b)^2) / mean(b^2)) over all pixels and channels."""
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b ** 2)))


def rel_rmse_pixel(a: np.ndarray, b: np.ndarray, eps: float = 1e-2) -> float:
    """sqrt(mean over pixels of mean_c (a - b)^2 / (mean_c b^2 + eps)): every pixel weighs
    alike, however bright (a directly seen light does not swamp the rest)."""
    num = np.mean((a - b) ** 2, axis=2)
    den = np.mean(b ** 2, axis=2) + eps
    return float(np.sqrt(np.mean(num / den)))


def mean_luminance(a: np.ndarray) -> float:
    return float(np.mean(a @ LUMA))


def check_orientation() -> bool:
    sc = scenes.orientation_check()
    img = render(sc, spp=sc.reference_spp)
    lum = img @ LUMA
    y, x = np.unravel_index(np.argmax(lum), lum.shape)
    expected = tuple(int(v) for v in sc.notes[0].split("=")[1].split(","))
    lit = int(np.count_nonzero(lum > 0))
    ok = (int(x), int(y)) == expected and img[y, x, 0] > 0 and img[y, x, 1] == 0 and lit == 1
    print(f"orientation: brightest pixel (x={x}, y={y}), expected {expected}; lit pixels {lit}; "
          f"{'OK' if ok else 'FAILED'}")
    return ok


def make_references(names: list[str], out_dir: Path) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    stats_path = out_dir / "references.json"
    stats = json.loads(stats_path.read_text()) if stats_path.exists() else {}
    for name in names:
        sc = scenes.get(name)
        spp = sc.reference_spp
        t0 = time.time()
        a = render(sc, spp, seed=1)
        t1 = time.time()
        b = render(sc, spp, seed=2)
        t2 = time.time()
        ref = 0.5 * (a + b)
        write_exr(out_dir / f"{name}.exr", ref, half=True)
        stored = read_exr(out_dir / f"{name}.exr")
        write_png(out_dir / f"{name}.png", ref)
        pair = rel_rmse(a, b) / np.sqrt(2.0)  # noise of one run (the pair's difference has 2x the variance)
        pair_px = rel_rmse_pixel(a, b) / np.sqrt(2.0)
        stats[name] = {
            "width": sc.width, "height": sc.height, "triangles": sc.triangle_count(),
            "max_bounces": sc.max_bounces, "spp_per_run": spp, "runs": 2,
            "stored_spp": 2 * spp, "seeds": [1, 2],
            "seconds_per_run": round(0.5 * (t2 - t0), 1), "threads": dr.thread_count(),
            "rel_rmse_between_runs": round(rel_rmse(a, b), 5),
            "rel_rmse_one_run": round(float(pair), 5),
            "rel_rmse_stored_estimate": round(float(pair / np.sqrt(2.0)), 5),
            "rel_rmse_pixel_eps0.01_one_run": round(float(pair_px), 5),
            "rel_rmse_pixel_eps0.01_stored_estimate": round(float(pair_px / np.sqrt(2.0)), 5),
            "half_float_rel_rmse": round(rel_rmse(stored, ref), 7),
            "mean_luminance": round(mean_luminance(ref), 6),
            "mean_rgb": [round(float(v), 6) for v in ref.reshape(-1, 3).mean(axis=0)],
            "max_value": round(float(ref.max()), 3),
            "mitsuba": mi.__version__, "variant": mi.variant(),
        }
        print(name, json.dumps(stats[name]), flush=True)
        stats_path.write_text(json.dumps(stats, indent=2, sort_keys=True) + "\n")
        del t1
    return stats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenes", nargs="*", help=f"scene names: {', '.join(scenes.SCENES)}")
    ap.add_argument("--spp", type=int, default=None, help="samples per pixel (default: the scene's reference_spp)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="output EXR (float32); default SCENE.exr here")
    ap.add_argument("--threads", type=int, default=1, help="render threads (default 1)")
    ap.add_argument("--check-orientation", action="store_true")
    ap.add_argument("--make-references", action="store_true",
                    help="render each scene twice (seeds 1, 2), store the mean in cached/ as half EXR + PNG")
    ap.add_argument("--cache-dir", type=Path, default=HERE / "cached")
    args = ap.parse_args()
    if args.check_orientation:
        return 0 if check_orientation() else 1
    if args.make_references:
        make_references(args.scenes or list(scenes.SCENES), args.cache_dir)
        return 0
    if not args.scenes:
        ap.error("name a scene, or --check-orientation, or --make-references")
    for name in args.scenes:
        sc = scenes.get(name)
        spp = args.spp or sc.reference_spp
        t0 = time.time()
        img = render(sc, spp, args.seed)
        out = args.out or Path(f"{name}.exr")
        write_exr(out, img, half=False)
        print(f"{name}: {sc.width}x{sc.height} {spp} spp seed {args.seed} in {time.time() - t0:.1f} s, "
              f"mean luminance {mean_luminance(img):.5f} -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
