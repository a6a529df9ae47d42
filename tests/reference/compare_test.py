#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""The path integrator against Mitsuba 3's converged images (tests/reference/cached/).

  compare_test.py CONSOLE WORK_DIR

Each scene of scenes.py is exported (export.py), rendered by the `rendergirl` console
with `--integrator path` at several sample counts, and compared with the cached reference
(8192 spp, docs/REFERENCE.md). It runs in the Mitsuba virtual environment, whose
mitsuba.Bitmap reads both EXR files.

Budgets, and why:
- Mean luminance within 1% of the reference: the reference's own mean is known far better
  than that, and the only bias we expect is the 8-bounce limit (Mitsuba follows 32), worth
  under 0.5% in the Cornell box (albedos at most 0.73).
- The per-pixel relative RMSE (docs/REFERENCE.md's formula, epsilon 0.01) at the highest
  count under a stated budget, about 1.5 times what was measured here (Cornell box 0.134,
  metal spheres 0.053, glass sphere 0.141 at 1024 spp). Emitters are only reached by BSDF sampling today, so
  the Cornell box is noisy.
- The fitted slope of log error against log spp between -0.75 and -0.3: about 1/sqrt(N),
  which an integrator with a bias, or one whose noise does not fall, fails.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mitsuba as mi
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import export  # noqa: E402
import scenes  # noqa: E402

mi.set_variant("scalar_rgb")

# scene: (sample counts, relative RMSE budget at the highest count)
CASES = {
    "furnace_diffuse": ([16, 64], 0.05),
    "cornell_emissive": ([64, 256, 1024], 0.20),
    "metal_spheres": ([64, 256, 1024], 0.08),
    "glass_sphere": ([64, 256, 1024], 0.21),
}
# Not compared yet: veach_mis needs sampling of emitters to converge in a test's time.
EPSILON = 0.01
failures: list[str] = []


def check(cond: bool, message: str) -> None:
    print(("ok   " if cond else "FAIL ") + message)
    if not cond:
        failures.append(message)


def read_rgb(path: Path) -> np.ndarray:
    return np.array(mi.Bitmap(str(path)), dtype=np.float64)[..., :3]


def luminance(rgb: np.ndarray) -> float:
    return float(np.mean(rgb @ np.array([0.2126, 0.7152, 0.0722])))


def relative_rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.mean((a - b) ** 2, axis=-1) / (np.mean(b**2, axis=-1) + EPSILON))))


def render(console: str, work: Path, side: dict, spp: int) -> Path:
    out = work / f"{side['name']}_{spp}.exr"
    args = [console, "render", str(work / side["obj"]), "-o", str(out), *side["console_args"],
            "--integrator", "path", "--max-depth", "8", "--spp", str(spp), "--no-default-light"]
    if "--world" not in side["console_args"]:
        args += ["--world", "0,0,0"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise SystemExit(f"CaseFailure: {' '.join(args)}\n{done.stderr}")
    return out


def main(argv: list[str]) -> int:
    console, work = argv[1], Path(argv[2])
    work.mkdir(parents=True, exist_ok=True)
    for name, (counts, budget) in CASES.items():
        scene = scenes.SCENES[name]()
        export.export(scene, work)
        side = json.loads((work / f"{name}.json").read_text())
        reference = read_rgb(HERE / "cached" / f"{name}.exr")
        errors = []
        for spp in counts:
            ours = read_rgb(render(console, work, side, spp))
            check(ours.shape == reference.shape, f"{name}: image size {ours.shape} against {reference.shape}")
            ratio = luminance(ours) / luminance(reference)
            error = relative_rmse(ours, reference)
            errors.append(error)
            print(f"     {name} at {spp} spp: mean luminance {ratio:.4f} of the reference, relative RMSE {error:.4f}")
            if spp == counts[-1]:
                check(abs(ratio - 1.0) < 0.01, f"{name}: mean luminance within 1% at {spp} spp ({ratio:.4f})")
                check(error < budget, f"{name}: relative RMSE {error:.4f} under {budget} at {spp} spp")
        if len(counts) >= 3:
            xs = [math.log(n) for n in counts]
            ys = [math.log(e) for e in errors]
            mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
            slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
            check(-0.75 < slope < -0.3, f"{name}: error falls as N^{slope:.3f} (about N^-0.5)")
    if failures:
        print("CaseFailure: " + "; ".join(failures))
        return 1
    print("PASS reference")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
