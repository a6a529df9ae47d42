#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""Multi-device scaling: `rendergirl bench` on each device spec of a list, one
JSON row per spec (tagged with the spec and a host label), and a chart of rays
per second against the single-device runs beside the share of work each device
took.

  multi_scaling.py run --rendergirl BIN --scene OBJ --specs 'gpu;cpu;gpu,cpu' \
      --out rows.jsonl [--host LABEL] [-- extra bench options]
  multi_scaling.py plot rows.jsonl chart.png [--csv rows.csv]
"""
import argparse
import csv
import json
import subprocess
import sys


def run(args, extra):
    rows = []
    for spec in [s for s in args.specs.split(";") if s]:
        cmd = [args.rendergirl, "bench", args.scene, "--device", spec, "--repeat", str(args.repeat)] + extra
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            print(f"{spec}: failed: {p.stderr.strip()}", file=sys.stderr)
            continue
        row = json.loads(p.stdout.strip().splitlines()[-1])
        row["spec"] = spec
        row["host"] = args.host
        row.setdefault("device_count", 1)
        rows.append(row)
        share = " ".join(f"{d['sample_share']:.2f}" for d in row.get("devices", []))
        print(f"{spec:24s} {row['device_count']} device(s) {row['rays_per_s'] / 1e6:10.2f} M rays/s "
              f"total {row['total_ms_median']:9.2f} ms balance {row.get('balance', 1.0):.3f} shares {share}")
    with open(args.out, "a") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


def label(r):
    return f"{r['spec']}\n({r['device_count']} dev)"


def plot(args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [json.loads(l) for l in open(args.rows) if l.strip()]
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["host", "spec", "device_count", "width", "height", "spp", "rays_per_s", "total_ms_median",
                        "speedup_vs_fastest_single", "sum_of_singles_rays_per_s", "efficiency", "balance", "shares"])
            for host in sorted({r["host"] for r in rows}):
                hr = [r for r in rows if r["host"] == host]
                singles = [r for r in hr if r["device_count"] == 1]
                best = max((r["rays_per_s"] for r in singles), default=0.0)
                for r in hr:
                    # What the devices of this row reach one at a time: the
                    # ceiling for perfect scaling (same-named devices counted once each).
                    ceiling = 0.0
                    for d in r.get("devices", []) or [{"name": r["device"]}]:
                        alone = [s["rays_per_s"] for s in singles if s["device"] == d["name"].rsplit(" (", 1)[0]
                                 or s["device"] == d["name"]]
                        ceiling += max(alone) if alone else 0.0
                    shares = " ".join(f"{d['sample_share']:.3f}" for d in r.get("devices", []))
                    w.writerow([host, r["spec"], r["device_count"], r["width"], r["height"], r["spp"],
                                f"{r['rays_per_s']:.1f}", f"{r['total_ms_median']:.3f}",
                                f"{r['rays_per_s'] / best:.3f}" if best else "",
                                f"{ceiling:.1f}" if ceiling else "",
                                f"{r['rays_per_s'] / ceiling:.3f}" if ceiling else "",
                                f"{r.get('balance', 1.0):.4f}", shares])
    hosts = sorted({r["host"] for r in rows})
    fig, axes = plt.subplots(len(hosts), 2, figsize=(11, 3.6 * len(hosts)), squeeze=False)
    for ax, host in zip(axes, hosts):
        hr = [r for r in rows if r["host"] == host]
        names = [label(r) for r in hr]
        ax[0].bar(names, [r["rays_per_s"] / 1e6 for r in hr], color=["#888" if r["device_count"] == 1 else "#2a7"
                                                                        for r in hr])
        ax[0].set_ylabel("M rays / s (all rays, shaded)")
        ax[0].set_title(f"{host}: {hr[0]['width']}x{hr[0]['height']}, {hr[0]['spp']} spp")
        ax[0].tick_params(axis="x", labelsize=8)
        multi = [r for r in hr if r.get("devices")]
        bottom = [0.0] * len(multi)
        most = max((len(r["devices"]) for r in multi), default=0)
        for k in range(most):
            vals = [r["devices"][k]["sample_share"] if k < len(r["devices"]) else 0.0 for r in multi]
            ax[1].bar([label(r) for r in multi], vals, bottom=bottom, label=f"device {k}")
            bottom = [b + v for b, v in zip(bottom, vals)]
        for i, r in enumerate(multi):
            ax[1].text(i, 1.02, f"balance {r.get('balance', 1.0):.2f}", ha="center", fontsize=8)
        ax[1].set_ylim(0, 1.12)
        ax[1].set_ylabel("share of pixel samples")
        ax[1].set_title("work each device took (balance: least / most busy time)")
        ax[1].tick_params(axis="x", labelsize=8)
        if most:
            ax[1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(args.chart, dpi=110)


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--rendergirl", required=True)
    r.add_argument("--scene", required=True)
    r.add_argument("--specs", required=True, help="device specs separated by ';'")
    r.add_argument("--repeat", type=int, default=5)
    r.add_argument("--host", default="host")
    r.add_argument("--out", required=True)
    p = sub.add_parser("plot")
    p.add_argument("rows")
    p.add_argument("chart")
    p.add_argument("--csv")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        run(args, extra)
    else:
        plot(args)


if __name__ == "__main__":
    main()
