#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""The benchmark matrix around `rendergirl bench` and `rg_bench`.

Every experiment writes rows (one JSON object per run) to --out-jsonl and the
same rows to --out-csv (one column per field seen). Experiments:

  matrix  scene x bvh x size x spp x device: `rendergirl bench` merged with
          `rg_bench accuracy` of the same scene, mode, size, device and camera,
          so every speed figure has its accuracy in the same row
  paper   `rg_bench paper` for each scene type
  embree  `rg_bench embree` for each scene x size x device
  scale   `rg_bench scale`
  spp     a high-spp reference EXR, then spp 1, 2, 4, ... renders: RMSE against
          the reference (`rg_bench rmse`) and time (`rendergirl bench`) per spp

--smoke runs a tiny matrix (Cornell box and teapot, 64x48, repeat 2, paper and
sah, render and trace-only, device cpu) for CI. Only the standard library is used.
"""

import argparse
import csv
import datetime
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENES_DIR = ROOT.parent / "shared" / "scenes"
ALL_SCENES = ["cornell_box", "teapot", "fish_blub", "armadillo", "stanford_bunny", "hyperion", "crytek_sponza",
              "conference"]
# Fields of an accuracy row that describe the run, not the hits: they must
# equal the bench row's, which is checked rather than trusted.
SHARED_FIELDS = ["device", "platform", "scene", "bvh", "width", "height", "triangles"]


class RunError(RuntimeError):
    """A command of the matrix failed."""


def log(message):
    print(message, file=sys.stderr, flush=True)


def git_commit():
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, check=True, timeout=10)
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None


def find_scene(name, scenes_dirs):
    """A path as given, or a scene folder name looked up in scenes_dirs."""
    p = Path(name)
    if p.suffix == ".obj" and p.exists():
        return p.resolve()
    for d in scenes_dirs:
        objs = sorted((Path(d) / name).glob("*.obj"))
        if objs:
            return objs[0].resolve()
    raise RunError(f"scene '{name}' not found in {', '.join(str(d) for d in scenes_dirs)}")


def parse_size(text):
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"size '{text}' is not WIDTHxHEIGHT")


def split(text):
    return [t for t in text.split(",") if t]


def run(cmd, timeout):
    """Runs a command; returns stdout. Raises RunError with its stderr on failure."""
    log("+ " + " ".join(str(c) for c in cmd))
    try:
        p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        raise RunError(f"timed out after {timeout} s: {' '.join(str(c) for c in cmd)}")
    if p.stderr.strip():
        log(p.stderr.rstrip())
    if p.returncode != 0:
        last = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit code {p.returncode}"
        raise RunError(f"{Path(str(cmd[0])).name} {cmd[1]} failed: {last}")
    return p.stdout


def json_rows(text):
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("{"):
            rows.append(json.loads(line))
    if not rows:
        raise RunError("the command printed no JSON row")
    return rows


class Output:
    """Collects rows; writes JSONL as they come and the CSV at the end."""

    def __init__(self, jsonl, csv_path, append):
        self.rows = []
        self.csv_path = csv_path
        self.jsonl = None
        if jsonl:
            Path(jsonl).parent.mkdir(parents=True, exist_ok=True)
            self.jsonl = open(jsonl, "a" if append else "w")
        if append and csv_path and Path(csv_path).exists():
            log(f"note: --append rewrites {csv_path} with this run's rows only")
        self.meta = {"timestamp": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                     "git": git_commit()}

    def add(self, row):
        full = dict(row)
        full.update({k: v for k, v in self.meta.items() if k not in full})
        self.rows.append(full)
        if self.jsonl:
            self.jsonl.write(json.dumps(full) + "\n")
            self.jsonl.flush()
        print(json.dumps(full), flush=True)

    def close(self):
        if self.jsonl:
            self.jsonl.close()
        if not self.csv_path:
            return
        Path(self.csv_path).parent.mkdir(parents=True, exist_ok=True)
        columns = []
        for r in self.rows:
            columns += [k for k in r if k not in columns]
        with open(self.csv_path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(columns)
            for r in self.rows:
                w.writerow([csv_cell(r.get(c)) for c in columns])


def csv_cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return v


def camera_args(a):
    out = []
    if a.camera_pos:
        out.append(f"--camera-pos={a.camera_pos}")
    if a.camera_target:
        out.append(f"--camera-target={a.camera_target}")
    if a.fov is not None:
        out += ["--fov", str(a.fov)]
    return out


def merge_accuracy(bench, acc):
    """bench row + accuracy fields; shared fields must agree, others are
    prefixed accuracy_ when bench already has the name (e.g. shadow_rays)."""
    row = dict(bench)
    for k in SHARED_FIELDS:
        if k in acc and k in bench and acc[k] != bench[k]:
            raise RunError(f"accuracy and bench disagree on {k}: {acc[k]!r} vs {bench[k]!r}")
    for k, v in acc.items():
        if k in SHARED_FIELDS or k == "experiment":
            continue
        row[("accuracy_" + k) if k in bench else k] = v
    return row


def experiment_matrix(a, out):
    scenes = [find_scene(s, a.scenes_dirs) for s in a.scenes]
    points = [(scene, bvh, size, spp, device, trace, spatial)
              for scene in scenes for bvh in split(a.bvh) for size in a.sizes for spp in a.spp
              for device in a.devices for trace in a.trace_modes for spatial in a.spatial_modes]
    accuracy = {}  # pixel-centre rays: one accuracy run serves every spp and timing mode
    for index, (scene, bvh, (w, h), spp, device, trace, spatial) in enumerate(points):
        common = ["--bvh", bvh, "--width", w, "--height", h] + (["--device", device] if device else []) + \
            camera_args(a) + (["--spatial-splits"] if spatial else [])
        cmd = [a.rendergirl, "bench", scene] + common + ["--spp", spp, "--repeat", a.repeat]
        if trace:
            cmd.append("--trace-only")
        try:
            bench = json_rows(run(cmd, a.timeout))[-1]
            key = (scene, bvh, w, h, device, spatial)
            if key not in accuracy:
                accuracy[key] = json_rows(run([a.rg_bench, "accuracy", scene] + common, a.timeout))[-1]
            row = merge_accuracy(bench, accuracy[key])
        except RunError as e:
            if not a.keep_going:
                raise
            row = {"device": device or None, "scene": str(scene), "bvh": bvh, "width": w, "height": h, "spp": spp,
                   "trace_only": trace, "error": str(e)}
        row = {"experiment": "matrix", "scene_name": scene.parent.name, "run_index": index,
               "run_count": len(points), **row}
        out.add(row)


def experiment_rg_bench(a, out, name, commands):
    for index, (cmd, extra) in enumerate(commands):
        try:
            rows = json_rows(run(cmd, a.timeout))
        except RunError as e:
            if not a.keep_going:
                raise
            rows = [{"experiment": name, "error": str(e), **extra}]
        for r in rows:
            out.add({**r, **extra, "run_index": index, "run_count": len(commands)})


def device_args(device):
    return ["--device", device] if device else []


def experiment_paper(a, out):
    cmds = []
    for device in a.devices:
        for t in split(a.types):
            cmd = [a.rg_bench, "paper", "--type", t, "--sizes", a.paper_sizes, "--bvh", a.bvh, "--repeat", a.repeat,
                   "--grid", a.grid, "--max-paper-work", a.max_paper_work] + device_args(device)
            if a.scenes_dir:
                cmd += ["--scenes-dir", a.scenes_dir]
            cmds.append((cmd, {}))
    experiment_rg_bench(a, out, "paper", cmds)


def experiment_embree(a, out):
    cmds = []
    for scene in [find_scene(s, a.scenes_dirs) for s in a.scenes]:
        for (w, h) in a.sizes:
            for device in a.devices:
                for bvh in split(a.bvh):
                    for spatial in a.spatial_modes:
                        cmd = [a.rg_bench, "embree", scene, "--width", w, "--height", h, "--bvh", bvh, "--repeat",
                               a.repeat] + device_args(device) + camera_args(a) + \
                            (["--spatial-splits"] if spatial else [])
                        cmds.append((cmd, {"scene_name": scene.parent.name}))
    experiment_rg_bench(a, out, "embree", cmds)


def experiment_scale(a, out):
    cmds = [([a.rg_bench, "scale", "--triangles", a.triangles, "--size", a.scale_size, "--bvh", a.bvh, "--repeat",
              a.repeat] +
             device_args(device), {}) for device in a.devices]
    experiment_rg_bench(a, out, "scale", cmds)


def experiment_spp(a, out):
    scene = find_scene(a.spp_scene, a.scenes_dirs)
    w, h = a.spp_size
    work = Path(a.work_dir or tempfile.mkdtemp(prefix="rg_spp_"))
    work.mkdir(parents=True, exist_ok=True)
    spps = []
    s = 1
    while s <= a.spp_max:
        spps.append(s)
        s *= 2
    points = [(device, spp) for device in a.devices for spp in spps]
    for device in a.devices:
        common = ["--width", w, "--height", h, "--bvh", split(a.bvh)[-1]] + device_args(device) + camera_args(a)
        tag = (device or "default").replace("/", "_").replace(" ", "_")
        reference = work / f"reference_{tag}_{a.reference_spp}spp.exr"
        run([a.rendergirl, "render", scene, "-o", reference, "--spp", a.reference_spp] + common, a.timeout)
        for spp in spps:
            image = work / f"{tag}_{spp}spp.exr"
            run([a.rendergirl, "render", scene, "-o", image, "--spp", spp] + common, a.timeout)
            rmse = json_rows(run([a.rg_bench, "rmse", reference, image], a.timeout))[-1]
            bench = json_rows(run([a.rendergirl, "bench", scene, "--spp", spp, "--repeat", a.repeat] + common,
                                  a.timeout))[-1]
            row = {"experiment": "spp", "scene_name": scene.parent.name,
                   "run_index": points.index((device, spp)), "run_count": len(points), **bench,
                   "reference_spp": a.reference_spp, "reference": str(reference), "image": str(image),
                   "rmse_linear": rmse["rmse_linear"], "rmse_srgb": rmse["rmse_srgb"],
                   "max_abs_diff_linear": rmse["max_abs_diff_linear"]}
            out.add(row)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--experiment", choices=["matrix", "paper", "embree", "scale", "spp"], default="matrix")
    p.add_argument("--smoke", action="store_true", help="tiny matrix for CI (implies --experiment matrix)")
    p.add_argument("--rendergirl", default=str(ROOT / "build" / "interfaces" / "console" / "rendergirl"))
    p.add_argument("--rg-bench", default=str(ROOT / "build" / "bench" / "rg_bench"))
    p.add_argument("--out-jsonl", help="rows as JSON lines (default docs/bench/EXPERIMENT.jsonl)")
    p.add_argument("--out-csv", help="rows as CSV (default docs/bench/EXPERIMENT.csv)")
    p.add_argument("--append", action="store_true", help="append to --out-jsonl instead of replacing it")
    p.add_argument("--keep-going", action="store_true", help="record a failed run as a row with 'error' and go on")
    p.add_argument("--timeout", type=float, default=None, help="seconds allowed per command")
    p.add_argument("--scenes", default=None, help="scene folder names or OBJ paths, comma-separated "
                   "(default: every bundled scene, and Sponza and the conference room when found)")
    p.add_argument("--scenes-dir", default=None, help=f"also look for scenes here (default {DEFAULT_SCENES_DIR})")
    p.add_argument("--bvh", default=None, help="BVH modes, comma-separated (default: paper,sah,ordered for "
                   "matrix and paper; sah,ordered for embree and scale; sah for spp)")
    p.add_argument("--sizes", default="640x480,1280x720,1920x1080", help="WIDTHxHEIGHT list (matrix, embree)")
    p.add_argument("--spp", default="1", help="samples per pixel list (matrix)")
    p.add_argument("--device", dest="devices", action="append", help="device spec, repeatable (default: the "
                   "default device; cpu with --smoke)")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--trace-only", nargs="?", const="on", default="off", choices=["off", "on", "both"],
                   help="matrix: time trace-only runs instead of (on) or as well as (both) shaded renders")
    p.add_argument("--spatial-splits", nargs="?", const="on", default="off", choices=["off", "on", "both"],
                   help="matrix, embree: bottom levels with spatial splits (on), without (off) or both")
    p.add_argument("--camera-pos")
    p.add_argument("--camera-target")
    p.add_argument("--fov", type=float)
    p.add_argument("--types", default="interior,grid,single,floor", help="paper: scene types")
    p.add_argument("--paper-sizes", default="256,512,1024,2048", help="paper: square sizes")
    p.add_argument("--grid", type=int, default=3, help="paper: N of the N x N grid")
    p.add_argument("--max-paper-work", default="2e10", help="paper: rays x triangle tests budget of a paper run")
    p.add_argument("--triangles", default="10000,100000,1000000", help="scale: triangle counts")
    p.add_argument("--scale-size", type=int, default=512, help="scale: square trace size")
    p.add_argument("--spp-scene", default="cornell_box", help="spp: scene")
    p.add_argument("--spp-size", type=parse_size, default=(160, 120), help="spp: WIDTHxHEIGHT")
    p.add_argument("--reference-spp", type=int, default=1024, help="spp: samples of the reference")
    p.add_argument("--spp-max", type=int, default=256, help="spp: largest spp (powers of two from 1)")
    p.add_argument("--work-dir", help="spp: folder for the EXR images (default: a new temporary folder)")
    a = p.parse_args(argv)

    if a.smoke:
        a.experiment = "matrix"
        a.scenes = a.scenes or "cornell_box,teapot"
        a.sizes = "64x48"
        a.repeat = 2
        a.bvh = "paper,sah"
        a.spp = "1"
        a.trace_only = "both"
        a.devices = a.devices or ["cpu"]
    if a.bvh is None:
        a.bvh = {"matrix": "paper,sah,ordered", "paper": "paper,sah,ordered", "embree": "sah,ordered",
                 "scale": "sah,ordered", "spp": "sah"}[a.experiment]
    a.devices = a.devices or [""]
    a.scenes_dirs = [ROOT / "scenes"] + ([Path(a.scenes_dir)] if a.scenes_dir else []) + [DEFAULT_SCENES_DIR]
    if a.scenes is None:
        a.scenes = ",".join(s for s in ALL_SCENES if any((Path(d) / s).is_dir() for d in a.scenes_dirs))
    a.scenes = split(a.scenes)
    a.sizes = [parse_size(s) for s in split(a.sizes)]
    a.spp = [int(s) for s in split(a.spp)]
    a.trace_modes = {"off": [False], "on": [True], "both": [False, True]}[a.trace_only]
    a.spatial_modes = {"off": [False], "on": [True], "both": [False, True]}[a.spatial_splits]
    for tool in (a.rendergirl, a.rg_bench):
        if not os.access(tool, os.X_OK):
            p.error(f"{tool} is not an executable (build it, or pass --rendergirl / --rg-bench)")
    jsonl = a.out_jsonl or str(ROOT / "docs" / "bench" / f"{a.experiment}.jsonl")
    csv_path = a.out_csv or str(ROOT / "docs" / "bench" / f"{a.experiment}.csv")

    out = Output(jsonl, csv_path, a.append)
    try:
        {"matrix": experiment_matrix, "paper": experiment_paper, "embree": experiment_embree,
         "scale": experiment_scale, "spp": experiment_spp}[a.experiment](a, out)
    except RunError as e:
        log(f"error: {e}")
        return 1
    finally:
        out.close()
    log(f"{len(out.rows)} rows -> {jsonl}, {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
