#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""Checks that benchmark rows (JSONL from rg_bench or run_matrix.py) are well formed.

Every required field of the row's experiment must be present with the right
type; numbers must be finite, and positive or non-negative where a zero or a
negative would mean a broken measurement; accuracy fields must sit next to
every speed figure; a matrix must have exactly one row per point. Exits 1 and
lists every problem otherwise. Only the standard library is used.

  check_rows.py ROWS.jsonl [--experiment NAME] [--expect-rows N] [--csv ROWS.csv]
                [--expect FIELD=VALUE ...]
"""

import argparse
import csv
import json
import math
import re
import sys

# Kinds: int/num with a bound (">0", ">=0"), "str", "bool", "vec3", and a
# trailing "?" for "may be null".
BENCH = {  # the JSON of `rendergirl bench` (docs/ARCHITECTURE.md's console contract and more)
    "device": "str", "platform": "str", "scene": "str", "bvh": "bvh", "width": "int>0", "height": "int>0",
    "spp": "int>0", "max_depth": "int>=0", "trace_only": "bool", "repeat": "int>0", "triangles": "int>0",
    "build_ms": "num>=0", "top_nodes": "int>0", "bottom_nodes": "int>=0", "top_sah_cost": "num>=0",
    "bottom_sah_cost": "num>=0", "bvh_bytes": "int>0", "scene_bytes": "int>0", "bytes_per_triangle": "num>0",
    "kernel_ms_median": "num>0", "total_ms_median": "num>0", "primary_rays": "int>0", "shadow_rays": "int>=0",
    "secondary_rays": "int>=0", "primary_rays_per_s": "num>0", "shadow_rays_per_s": "num>=0",
    "secondary_rays_per_s": "num>=0", "rays_per_s": "num>0",
}
HITS = {  # rg_bench's comparison with Embree, in `accuracy` and `embree` rows
    "rays": "int>0", "both_hit": "int>=0", "both_miss": "int>=0", "false_misses": "int>=0", "false_hits": "int>=0",
    "id_disagreements": "int>=0", "ties": "int>=0", "t_mismatches": "int>=0", "false_misses_per_million": "num>=0",
    "false_hits_per_million": "num>=0", "id_disagreements_per_million": "num>=0", "ties_per_million": "num>=0",
    "t_mismatches_per_million": "num>=0", "shadow_occluded_ours": "int>=0", "shadow_occluded_embree": "int>=0",
    "shadow_disagreements": "int>=0", "shadow_occluded_only_ours": "int>=0",
    "shadow_occluded_only_embree": "int>=0", "shadow_disagreements_per_million": "num>=0",
}
CAMERA = {"camera_pos": "vec3", "camera_target": "vec3", "camera_up": "vec3", "fov": "num>0"}
ACCURACY = {"experiment": "str", "device": "str", "platform": "str", "scene": "str", "bvh": "bvh", "width": "int>0",
            "height": "int>0", "triangles": "int>0", "embree_triangles": "int>0", "reference": "str",
            "light_pos": "vec3", "shadow_rays": "int>=0", **CAMERA, **HITS}


def timing(prefix, bound=">0"):
    return {f"{prefix}_median": "num" + bound, f"{prefix}_min": "num" + bound, f"{prefix}_max": "num" + bound,
            f"{prefix}_samples": "int>0"}


SCHEMAS = {
    "matrix": {"experiment": "str", "scene_name": "str", "run_index": "int>=0", "run_count": "int>0", **BENCH,
               **{k: v for k, v in ACCURACY.items() if k not in BENCH and k not in ("experiment", "shadow_rays")},
               "accuracy_shadow_rays": "int>=0"},
    "accuracy": ACCURACY,
    "embree": {"experiment": "str", "device": "str", "scene": "str", "bvh": "bvh", "width": "int>0",
               "height": "int>0", "repeat": "int>0", "triangles": "int>0", "primary_rays": "int>0",
               "shadow_rays_traced": "int>=0", "embree_version": "str", "embree_robust": "bool",
               **timing("embree_1t_primary_ms"), **timing("embree_2t_primary_ms"), **timing("embree_1t_shadow_ms"),
               **timing("embree_2t_shadow_ms"), **timing("ours_primary_ms"), **timing("ours_shadow_ms"),
               **timing("ours_primary_kernel_ms"), "embree_1t_primary_mrays_s": "num>0",
               "embree_2t_primary_mrays_s": "num>0", "ours_primary_mrays_s": "num>0",
               "ours_primary_kernel_mrays_s": "num>0", "ratio_ours_to_embree_2t_primary": "num>0",
               "ours_timing": "str", **CAMERA, **HITS, "shadow_rays": "int>=0"},
    "embree_build": {"experiment": "str", "device": "str", "scene": "str", "repeat": "int>0", "triangles": "int>0",
                     **timing("ours_build_ms"), **timing("ours_bvh_build_ms", ">=0"), "ours_top_sah_cost": "num>=0",
                     "ours_bottom_sah_cost": "num>=0", "ours_nodes": "int>0", **timing("embree_medium_build_ms"),
                     **timing("embree_high_build_ms"), **timing("embree_high_robust_build_ms"), "embree_sah_cost": "null", "embree_sah_cost_note": "str"},
    "paper": {"experiment": "str", "device": "str", "scene": "str", "scene_type": "str", "bvh": "bvh",
              "width": "int>0", "height": "int>0", "spp": "int>0", "repeat": "int>0", "triangles": "int>0",
              "instances": "int>0", "build_ms": "num>=0", "camera_rule": "str", "hit_sample_rays": "int>0",
              "hits_identical": "bool?", "hit_mismatches": "int>=0?", **CAMERA},
    "scale": {"experiment": "str", "device": "str", "scene": "str", "width": "int>0", "height": "int>0",
              "target_triangles": "int>0", "triangles": "int>0", **timing("build_ms"), "nodes": "int>0",
              "bytes_per_triangle": "num>0", "scene_bytes": "int>0", "bvh_bytes": "int>0"},
    "time": {"experiment": "str", "device": "str", "platform": "str", "scene": "str", "bvh": "bvh",
             "spatial_splits": "bool", "width": "int>0", "height": "int>0", "spp": "int>0", "max_depth": "int>=0",
             "trace_only": "bool", "repeat": "int>0", "triangles": "int>0", **CAMERA, **timing("kernel_ms"),
             **timing("total_ms"), "primary_rays": "int>0", "shadow_rays": "int>=0", "secondary_rays": "int>=0",
             "primary_rays_per_s": "num>0", "rays_per_s": "num>0"},
    "rmse": {"experiment": "str", "device": "null", "scene": "null", "a": "str", "b": "str", "width": "int>0",
             "height": "int>0", "rmse_linear": "num>=0", "rmse_srgb": "num>=0", "max_abs_diff_linear": "num>=0"},
    "spp": {"experiment": "str", "scene_name": "str", "run_index": "int>=0", "run_count": "int>0", **BENCH,
            "reference_spp": "int>0", "rmse_linear": "num>=0", "rmse_srgb": "num>=0"},
}
# Fields required only when the run was not skipped.
UNLESS_SKIPPED = {
    "paper": ({**timing("trace_ms"), "trace_mrays_s": "num>0"}, "skipped"),
    "scale": ({**timing("trace_ms"), "trace_mrays_s": "num>0"}, "skipped"),
}
UNLESS_RENDER_SKIPPED = {**timing("render_ms"), **timing("render_kernel_ms"), "render_primary_mrays_s": "num>0"}
MATRIX_KEY = ("scene", "bvh", "width", "height", "spp", "device", "trace_only")


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_value(kind, v):
    """None when v is a valid value of kind, else the reason."""
    if kind.endswith("?"):
        if v is None:
            return None
        kind = kind[:-1]
    if kind == "null":
        return None if v is None else f"must be null, is {v!r}"
    if kind == "str":
        return None if isinstance(v, str) and v else f"must be a non-empty string, is {v!r}"
    if kind == "bool":
        return None if isinstance(v, bool) else f"must be true/false, is {v!r}"
    if kind == "bvh":
        # Any mode name: modes are added (ordered was) without the harness changing.
        ok = isinstance(v, str) and re.fullmatch(r"[a-z][a-z0-9_]*", v)
        return None if ok else f"must be a BVH mode name (paper, sah, ordered, ...), is {v!r}"
    if kind == "vec3":
        ok = isinstance(v, list) and len(v) == 3 and all(is_number(x) and math.isfinite(x) for x in v)
        return None if ok else f"must be three finite numbers, is {v!r}"
    base, bound = (kind[:3], kind[3:])
    if base == "int" and not (isinstance(v, int) and not isinstance(v, bool)):
        return f"must be an integer, is {v!r}"
    if base == "num" and not is_number(v):
        return f"must be a number, is {v!r}"
    if not math.isfinite(v):
        return f"must be finite, is {v!r}"
    if bound == ">0" and not v > 0:
        return f"must be positive, is {v!r}"
    if bound == ">=0" and not v >= 0:
        return f"must not be negative, is {v!r}"
    return None


def check_row(i, row, problems):
    exp = row.get("experiment")
    where = f"row {i + 1} ({exp})"
    if "error" in row:
        problems.append(f"{where}: the run failed: {row['error']}")
        return
    schema = SCHEMAS.get(exp)
    if schema is None:
        problems.append(f"{where}: unknown experiment {exp!r}")
        return
    fields = dict(schema)
    if exp in UNLESS_SKIPPED:
        extra, flag = UNLESS_SKIPPED[exp]
        if flag in row:
            if check_value("str", row[flag]):
                problems.append(f"{where}: '{flag}' must say why")
        else:
            fields.update(extra)
            if exp == "paper" and "render_skipped" not in row:
                fields.update(UNLESS_RENDER_SKIPPED)
    for key, kind in fields.items():
        if key not in row:
            problems.append(f"{where}: missing '{key}'")
            continue
        reason = check_value(kind, row[key])
        if reason:
            problems.append(f"{where}: '{key}' {reason}")
    # rg_bench's kernel overrides, where a row ran under any, say which.
    if "kernel_overrides" in row and check_value("str", row["kernel_overrides"]):
        problems.append(f"{where}: 'kernel_overrides' must name the overrides")
    # Any number in any row, required or not, must be finite (JSON from our
    # tools never holds NaN; Python's json reads it, so check).
    for key, v in row.items():
        if is_number(v) and not math.isfinite(v):
            problems.append(f"{where}: '{key}' is not finite")
    if exp in ("accuracy", "matrix") and all(is_number(row.get(k)) for k in ("rays", "width", "height")):
        if row["rays"] != row["width"] * row["height"]:
            problems.append(f"{where}: rays {row['rays']} != width x height {row['width'] * row['height']}")
    if exp in ("matrix", "accuracy", "embree") and all(is_number(row.get(k)) for k in ("rays", "both_hit")):
        parts = sum(row.get(k, 0) for k in ("both_hit", "both_miss", "false_misses", "false_hits"))
        if parts != row["rays"]:
            problems.append(f"{where}: hit categories add up to {parts}, not rays {row['rays']}")


def check_points(rows, problems):
    """One row per point of a matrix (or spp sweep): run_index 0..run_count-1 once each, distinct parameters."""
    counts = {r.get("run_count") for r in rows}
    if len(counts) != 1:
        problems.append(f"rows disagree on run_count: {sorted(map(str, counts))}")
        return
    count = counts.pop()
    indices = sorted(r.get("run_index") for r in rows if is_number(r.get("run_index")))
    if indices != list(range(count if is_number(count) else 0)):
        problems.append(f"run_index values {indices} are not 0..{count - 1} once each")
    seen = {}
    for i, r in enumerate(rows):
        key = tuple(json.dumps(r.get(k)) for k in MATRIX_KEY)
        if key in seen:
            problems.append(f"rows {seen[key] + 1} and {i + 1} measure the same point {key}")
        seen[key] = i


def parse_expect(text):
    field, _, value = text.partition("=")
    if not field or not _:
        raise argparse.ArgumentTypeError(f"--expect '{text}' is not FIELD=VALUE")
    try:
        return field, json.loads(value)
    except json.JSONDecodeError:
        return field, value


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("jsonl")
    p.add_argument("--experiment", help="every row must be of this experiment")
    p.add_argument("--expect-rows", type=int, help="exact number of rows")
    p.add_argument("--csv", help="a CSV written alongside: same rows, a column for every field")
    p.add_argument("--expect", type=parse_expect, action="append", default=[],
                   help="FIELD=VALUE every row must have (VALUE read as JSON: 0, true, \"x\")")
    a = p.parse_args(argv)

    problems = []
    rows = []
    with open(a.jsonl) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as e:
                problems.append(f"line {n}: not JSON ({e})")
                continue
            if not isinstance(row, dict):
                problems.append(f"line {n}: not a JSON object")
                continue
            rows.append(row)
    if not rows:
        problems.append("no rows")
    if a.expect_rows is not None and len(rows) != a.expect_rows:
        problems.append(f"{len(rows)} rows, expected {a.expect_rows}")
    for i, row in enumerate(rows):
        if a.experiment and row.get("experiment") != a.experiment:
            problems.append(f"row {i + 1}: experiment {row.get('experiment')!r}, expected {a.experiment!r}")
        check_row(i, row, problems)
        for field, value in a.expect:
            got = row.get(field, "<missing>")
            same = (is_number(got) and is_number(value) and got == value) or got == value
            if not same:
                problems.append(f"row {i + 1}: '{field}' is {got!r}, expected {value!r}")
    for exp in ("matrix", "spp"):
        subset = [r for r in rows if r.get("experiment") == exp]
        if subset:
            check_points(subset, problems)
    if a.csv:
        with open(a.csv, newline="") as f:
            table = list(csv.reader(f))
        header = table[0] if table else []
        if len(table) - 1 != len(rows):
            problems.append(f"{a.csv}: {len(table) - 1} rows, the JSONL has {len(rows)}")
        missing = sorted({k for r in rows for k in r} - set(header))
        if missing:
            problems.append(f"{a.csv}: no column for {', '.join(missing)}")

    if problems:
        for line in problems:
            print(f"check_rows: {line}", file=sys.stderr)
        print(f"check_rows: {len(problems)} problem(s) in {len(rows)} rows of {a.jsonl}", file=sys.stderr)
        return 1
    print(f"check_rows: {len(rows)} rows of {a.jsonl} are well formed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
