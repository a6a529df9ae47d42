#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""Charts of benchmark rows (JSONL from run_matrix.py or rg_bench) as PNG files.

  plot.py ROWS.jsonl [ROWS.jsonl ...] [--out-dir docs/bench]

One chart per experiment found and per device:
  paper_*.png         render and trace-only time vs image size, a line per mode per scene type (log y)
  embree_*.png        Mrays/s of Embree (1 and 2 threads) and ours, primary and shadow rays, with the
                      false misses and shadow disagreements of the same rays under each group
  embree_build_*.png  our SAH build against Embree's single-threaded builds
  scale_*.png         build and trace time vs triangles (log-log) with N log N and log N slopes
  spp_*.png           RMSE against the reference vs spp and vs render time (log-log)
  accuracy_speed_*.png  rays/s against false misses per million, per mode and scene
Every title names the device, scene, resolution and samples; every speed chart
carries the accuracy of the same runs. Needs matplotlib (Agg backend, no display).
"""

import argparse
import json
import math
import statistics
import re
import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import matplotlib.ticker  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
# Line style, marker and colour of each BVH mode in every chart.
MODE_STYLE = {"paper": "--", "sah": "-", "ordered": "-.", "wide": ":"}
MODE_MARKER = {"paper": "s", "sah": "o", "ordered": "^", "wide": "D"}
MODE_COLOUR = {"paper": "C1", "sah": "C0", "ordered": "C2", "wide": "C3"}


def load(paths):
    rows = []
    for p in paths:
        with open(p) as f:
            rows += [json.loads(line) for line in f if line.strip()]
    return [r for r in rows if "error" not in r]


def slug(text):
    return re.sub(r"[^A-Za-z0-9]+", "_", text or "none").strip("_")[:40]


def by_device(rows):
    groups = defaultdict(list)
    for r in rows:
        groups[r.get("device") or "host"].append(r)
    return groups


def out_name(out_dir, kind, device, several):
    return Path(out_dir) / (f"{kind}_{slug(device)}.png" if several else f"{kind}.png")


def scene_label(r):
    return r.get("scene_name") or r.get("scene_type") or Path(str(r.get("scene", "?"))).stem


def caption(fig, text):
    fig.text(0.01, 0.005, text, fontsize=7, va="bottom", ha="left", wrap=True)


def save(fig, path):
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"wrote {path}")


def plot_paper(rows, path, device):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    types = sorted({r["scene_type"] for r in rows})
    colours = dict(zip(types, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    skipped = []
    for ax, field, what in ((axes[0], "render_ms_median", "shaded render, 1 spp"),
                            (axes[1], "trace_ms_median", "trace only, primary rays")):
        for t in types:
            for mode in sorted({r["bvh"] for r in rows}):
                style = MODE_STYLE.get(mode, ":")
                pts = sorted((r["width"], r[field]) for r in rows
                             if r["scene_type"] == t and r["bvh"] == mode and field in r)
                if pts:
                    ax.plot(*zip(*pts), style, marker="o", color=colours[t], label=f"{t} {mode}")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("image size (square, pixels per side)")
        ax.set_ylabel("median time (ms)")
        ax.set_title(what)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    for r in rows:
        if "skipped" in r or "render_skipped" in r:
            skipped.append(f"{r['scene_type']} {r['bvh']} {r['width']}")
    mismatched = [f"{r['scene_type']} {r['width']}" for r in rows if r.get("hits_identical") is False]
    repeat = "/".join(str(n) for n in sorted({r.get("repeat") for r in rows}))
    fig.suptitle(f"2016 paper scene types by BVH mode: {device}, 1 spp, median of {repeat} runs")
    caption(fig, "Scenes: " + "; ".join(sorted({f"{r['scene_type']}: {r['triangles']} triangles, "
                                                 f"{r['instances']} instances" for r in rows})) +
            ". Not measured (paper-mode work over --max-paper-work): " + (", ".join(skipped) or "none") +
            ". Paper = sah hits on the sample: " + ("differ at " + ", ".join(mismatched) if mismatched
                                                      else "identical wherever checked") + ".")
    save(fig, path)


def median_runs(rows, key):
    """One row per key(r): the first row of each group with its numeric fields
    replaced by their median over the group, and 'runs' set to its size."""
    groups = {}
    for r in rows:
        groups.setdefault(key(r), []).append(r)
    out = []
    for sel in groups.values():
        m = dict(sel[0])
        for f, v in sel[0].items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                vals = [r[f] for r in sel if isinstance(r.get(f), (int, float))]
                m[f] = statistics.median(vals)
        m["runs"] = len(sel)
        out.append(m)
    return out


def plot_embree(rows, path, device):
    # Repeated runs of the same scene, size and mode: the median of each figure.
    rows = median_runs(rows, lambda r: (scene_label(r), r["width"], r["height"], r["bvh"],
                                        bool(r.get("spatial_splits"))))
    runs = sorted({r["runs"] for r in rows})
    rows = sorted(rows, key=lambda r: (scene_label(r), r["width"] * r["height"], bool(r.get("spatial_splits"))))
    labels = [f"{scene_label(r)}\n{r['width']}x{r['height']} {r['bvh']}" + ("\n+spatial" if r.get("spatial_splits")
                                                                            else "") for r in rows]
    series = [("embree 1 thread", "embree_1t_{}_mrays_s"), ("embree 2 threads", "embree_2t_{}_mrays_s"),
              ("ours, Trace (host clock)", "ours_{}_mrays_s")]
    fig, axes = plt.subplots(1, 2, figsize=(max(10, 2.2 * len(rows) + 4), 5.5))
    for ax, kind in ((axes[0], "primary"), (axes[1], "shadow")):
        s = list(series) + ([("ours, kernel time", "ours_{}_kernel_mrays_s")] if kind == "primary" else [])
        width = 0.8 / len(s)
        for k, (name, field) in enumerate(s):
            xs = [i + (k - (len(s) - 1) / 2) * width for i in range(len(rows))]
            ax.bar(xs, [r.get(field.format(kind)) or 0 for r in rows], width, label=name)
        acc = [f"fm {r['false_misses_per_million']:.0f}/M" if kind == "primary"
               else f"dis {r['shadow_disagreements_per_million']:.0f}/M" for r in rows]
        ax.set_xticks(range(len(rows)), [f"{lab}\n{a}" for lab, a in zip(labels, acc)], fontsize=7)
        ax.set_ylabel("Mrays/s (median)")
        ax.set_title(f"{kind} rays")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Embree {rows[0].get('embree_version', '')} (robust, one ray per call) vs ours on {device}, "
                 f"1 ray per pixel centre; medians of {'/'.join(map(str, runs))} runs")
    caption(fig, "Under each group: false misses per million primary rays (fm) or shadow disagreements per million "
                 "(dis) of our hits against Embree's on the same rays; +spatial: our bottom levels built with "
                 "spatial splits. " + rows[0].get("ours_timing", ""))
    save(fig, path)


def plot_embree_build(rows, path, device):
    # Every embree run builds each scene once per BVH mode: the median over all of them.
    # Builds with spatial splits (rows of runs with --spatial-splits), per scene and traced mode.
    spatial = {}
    for r in rows:
        if r.get("ours_spatial_bvh") and r.get("ours_spatial_bvh_build_ms_median") is not None:
            spatial.setdefault((scene_label(r), r["ours_spatial_bvh"]), []).append(r["ours_spatial_bvh_build_ms_median"])
    rows = sorted(median_runs(rows, scene_label), key=lambda r: r["triangles"])
    for r in rows:
        for mode in ("wide", "ordered", "sah"):
            if (scene_label(r), mode) in spatial:
                r["spatial_build_ms"] = statistics.median(spatial[(scene_label(r), mode)])
                r["spatial_mode"] = mode
                break
    labels = [f"{scene_label(r)}\n{int(r['triangles'])} tris\n{r['runs']} runs" for r in rows]
    series = [("ours sah", "ours_build_ms_median"), ("embree medium", "embree_medium_build_ms_median"),
              ("embree high", "embree_high_build_ms_median"),
              ("embree high, robust", "embree_high_robust_build_ms_median")]
    if any("spatial_build_ms" in r for r in rows):
        mode = next(r["spatial_mode"] for r in rows if "spatial_mode" in r)
        series.insert(1, (f"ours {mode}, spatial splits (BVH only)", "spatial_build_ms"))
    fig, ax = plt.subplots(figsize=(max(7, 1.6 * len(rows) + 3), 5))
    width = 0.8 / len(series)
    for k, (name, field) in enumerate(series):
        xs = [i + (k - (len(series) - 1) / 2) * width for i in range(len(rows))]
        ax.bar(xs, [r.get(field) or 0 for r in rows], width, label=name)
    ax.set_xticks(range(len(rows)), labels, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("build time, median (ms)")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"BVH build, one thread each: ours vs Embree\n(host of {device})", fontsize=10)
    caption(fig, "Ours: SnapshotBuilder::Build of a fresh builder; SAH cost (bottom) " +
            ", ".join(f"{scene_label(r)} {r['ours_bottom_sah_cost']:.1f}" for r in rows) +
            ". Embree: rtcCommitScene on rtcNewDevice(\"threads=1\"), robust only where named; Embree does not "
            "expose its SAH cost.")
    save(fig, path)


def plot_scale(rows, path, device):
    rows = sorted(rows, key=lambda r: r["triangles"])
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    modes = sorted({r["bvh"] for r in rows})
    for mode in modes:
        mine = [r for r in rows if r["bvh"] == mode]
        n = [r["triangles"] for r in mine]
        build = [r["build_ms_median"] for r in mine]
        axes[0].loglog(n, build, MODE_STYLE.get(mode, ":"), marker="o", color=MODE_COLOUR.get(mode, "k"),
                       label=f"{mode} build (BvhStats::buildMs)")
        traced = [(r["triangles"], r["trace_ms_median"]) for r in mine if "trace_ms_median" in r]
        if traced:
            axes[1].loglog(*zip(*traced), MODE_STYLE.get(mode, ":"), marker="o", color=MODE_COLOUR.get(mode, "k"),
                           label=f"{mode} trace only, primary rays")
    # Reference slopes through the first point of the first mode: build should
    # grow as N log N, a ray's walk as log N.
    first = [r for r in rows if r["bvh"] == modes[0]]
    n0, b0 = first[0]["triangles"], first[0]["build_ms_median"]
    ns = [r["triangles"] for r in first]
    axes[0].loglog(ns, [b0 * (x * math.log(x)) / (n0 * math.log(n0)) for x in ns], ":", color="grey",
                   label="N log N")
    traced = [(r["triangles"], r["trace_ms_median"]) for r in first if "trace_ms_median" in r]
    if traced:
        t0n, t0 = traced[0]
        axes[1].loglog([x for x, _ in traced], [t0 * math.log(x) / math.log(t0n) for x, _ in traced], ":",
                       color="grey", label="log N")
    axes[0].set_title("build time")
    axes[0].set_ylabel("median (ms)")
    axes[1].set_title(f"trace time, {rows[0]['width']}x{rows[0]['height']}, 1 ray per pixel")
    axes[1].set_ylabel("median kernel time (ms)")
    for ax in axes:
        ax.set_xlabel("triangles")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    skipped = [f"{r['bvh']} {r['triangles']}: {r['skipped']}" for r in rows if "skipped" in r]
    fig.suptitle(f"Scaling, procedural displaced sphere: {device}")
    caption(fig, "Bytes per triangle (scene + BVH): " +
            ", ".join(f"{r['bvh']} {r['triangles']}: {r['bytes_per_triangle']:.0f}" for r in rows) +
            (". Did not fit: " + "; ".join(skipped) if skipped else ""))
    save(fig, path)


def plot_spp(rows, path, device):
    # One line per scene and device (solid: sRGB-encoded RMSE; PoCL and the GPU in one chart, so
    # the time panel shows where each device reaches an error), so a user can pick a point.
    scenes = sorted({scene_label(r) for r in rows})
    devices = sorted({r["device"] for r in rows})
    styles = ["o-", "s--", "^:", "d-."]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for i, scene in enumerate(scenes):
        for j, dev in enumerate(devices):
            sel = sorted((r for r in rows if scene_label(r) == scene and r["device"] == dev), key=lambda r: r["spp"])
            if not sel:
                continue
            ys = [max(r["rmse_srgb"], 1e-9) for r in sel]
            label = f"{scene} {sel[0]['width']}x{sel[0]['height']}, {dev[:28]}"
            style = styles[j % len(styles)]
            axes[0].loglog([r["spp"] for r in sel], ys, style, color=f"C{i}", label=label, markersize=4)
            axes[1].loglog([r["total_ms_median"] for r in sel], ys, style, color=f"C{i}", label=label, markersize=4)
    axes[0].set_xlabel("samples per pixel")
    axes[1].set_xlabel("render time, median (ms)")
    r0 = rows[0]
    for ax in axes:
        ax.set_ylabel(f"RMSE (sRGB) against {r0['reference_spp']} spp")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle(f"Samples against error and time: {r0['bvh']} BVH, reference {r0['reference_spp']} spp "
                 f"rendered on the same device")
    caption(fig, "Stratified samples per pixel; RMSE over R, G, B of sRGB-encoded values; times: whole render "
                 "from `rendergirl bench` at the same spp (median of repeated renders).")
    save(fig, path)


def plot_accuracy_speed(rows, path, device):
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for r in rows:
        speed = r.get("primary_rays_per_s")
        if not speed:
            continue
        fm = r["false_misses_per_million"]
        colour = MODE_COLOUR.get(r["bvh"], "k")
        marker = MODE_MARKER.get(r["bvh"], "x")
        if r.get("trace_only"):
            ax.scatter([fm], [speed], marker=marker, facecolors="none", edgecolors=colour)
        else:
            ax.scatter([fm], [speed], marker=marker, color=colour)
        ax.annotate(f"{scene_label(r)} {r['width']}x{r['height']}", (fm, speed), fontsize=6,
                    xytext=(3, 2), textcoords="offset points")
    # symlog: zero false misses (the usual case) sits on the axis, not off a log scale.
    ax.set_xscale("symlog", linthresh=1)
    ax.set_yscale("log")
    worst = max([r["false_misses_per_million"] for r in rows] + [0])
    ax.set_xlim(-0.5, max(10.0, 2.0 * worst))
    ax.set_xticks([t for t in (0, 1, 10, 100, 1000, 10000, 100000) if t <= max(10.0, 2.0 * worst)])
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.set_xlabel("false misses per million primary rays (against Embree, robust)")
    ax.set_ylabel("primary rays/s (median)")
    for mode in sorted({r["bvh"] for r in rows}):
        ax.scatter([], [], marker=MODE_MARKER.get(mode, "x"), color=MODE_COLOUR.get(mode, "k"), label=mode)
    ax.scatter([], [], marker="o", facecolors="none", edgecolors="k", label="hollow: trace only")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    spps = "/".join(str(n) for n in sorted({r.get("spp") for r in rows}))
    sizes = ", ".join(sorted({f"{r['width']}x{r['height']}" for r in rows}))
    fig.suptitle(f"Speed beside accuracy: {device}\n{sizes}, spp {spps}", fontsize=10)
    caption(fig, "Each point is one run of the matrix: speed from `rendergirl bench`, accuracy from `rg_bench "
                 "accuracy` on the pixel-centre rays of the same scene, mode, size and camera. Worst false hits "
                 f"{max(r['false_hits_per_million'] for r in rows):.0f}/M, id disagreements "
                 f"{max(r['id_disagreements_per_million'] for r in rows):.0f}/M, shadow disagreements "
                 f"{max(r['shadow_disagreements_per_million'] for r in rows):.0f}/M.")
    save(fig, path)


PLOTS = [("paper", "paper", plot_paper), ("embree", "embree", plot_embree),
         ("embree_build", "embree_build", plot_embree_build), ("scale", "scale", plot_scale),
         ("spp", "spp", plot_spp), ("matrix", "accuracy_speed", plot_accuracy_speed)]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("jsonl", nargs="+")
    p.add_argument("--out-dir", default=str(ROOT / "docs" / "bench"))
    a = p.parse_args(argv)
    rows = load(a.jsonl)
    made = 0
    for experiment, kind, fn in PLOTS:
        subset = [r for r in rows if r.get("experiment") == experiment]
        devices = by_device(subset)
        if experiment == "spp" and subset:  # every device in one chart
            devices = {"all devices": subset}
        for device, group in devices.items():
            fn(group, out_name(a.out_dir, kind, device, len(devices) > 1), device)
            made += 1
    if not made:
        print("plot.py: no rows of a known experiment", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
