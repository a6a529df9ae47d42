#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-3.0-or-later
"""Tests of bench/plot.py (ctest bench.PlotsFromRows): the medians it takes
over repeated runs, and one chart per experiment and device drawn from the
rows committed under docs/bench."""
import json
import pathlib
import sys
import tempfile
import unittest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import plot  # noqa: E402

DOCS = HERE.parent / "docs" / "bench"


class MedianRuns(unittest.TestCase):
    def test_numeric_fields_take_the_median_of_their_group(self):
        rows = [{"scene": "a", "bvh": "wide", "ms": 3.0, "n": 1, "ok": True},
                {"scene": "a", "bvh": "wide", "ms": 9.0, "n": 5, "ok": True},
                {"scene": "a", "bvh": "wide", "ms": 4.0, "n": 2, "ok": True},
                {"scene": "b", "bvh": "wide", "ms": 7.0, "n": 7, "ok": False}]
        out = {r["scene"]: r for r in plot.median_runs(rows, lambda r: r["scene"])}
        self.assertEqual(out["a"]["ms"], 4.0)
        self.assertEqual(out["a"]["n"], 2)
        self.assertEqual(out["a"]["runs"], 3)
        self.assertIs(out["a"]["ok"], True)  # not a number to take the median of
        self.assertEqual(out["b"]["ms"], 7.0)
        self.assertEqual(out["b"]["runs"], 1)


class Charts(unittest.TestCase):
    def test_every_experiment_of_the_committed_rows_is_drawn(self):
        inputs = sorted(DOCS.glob("*.jsonl")) + [DOCS / "gpu" / "h100_paper.jsonl", DOCS / "gpu" / "h100_scale.jsonl",
                                                  DOCS / "gpu" / "h100_spp.jsonl"]
        experiments = {r.get("experiment") for r in plot.load(inputs)}
        with tempfile.TemporaryDirectory() as out:
            self.assertEqual(plot.main([str(p) for p in inputs] + ["--out-dir", out]), 0)
            made = {p.name for p in pathlib.Path(out).glob("*.png")}
            for p in pathlib.Path(out).glob("*.png"):
                self.assertGreater(p.stat().st_size, 10_000, p.name)
        expected = {"embree": ["embree.png"], "embree_build": ["embree_build.png"], "spp": ["spp.png"],
                    "matrix": ["accuracy_speed.png"],
                    # two devices each (PoCL here and the H100): one chart per device
                    "paper": ["paper_pthread_skylake_avx512_Intel_R_Xeon_R_Pr.png", "paper_NVIDIA_H100_80GB_HBM3.png"],
                    "scale": ["scale_pthread_skylake_avx512_Intel_R_Xeon_R_Pr.png", "scale_NVIDIA_H100_80GB_HBM3.png"]}
        for experiment, names in expected.items():
            if experiment in experiments:
                for name in names:
                    self.assertIn(name, made)
        self.assertTrue({"embree", "paper", "scale", "spp", "matrix"} <= experiments)

    def test_rows_of_no_known_experiment_are_an_error(self):
        with tempfile.TemporaryDirectory() as out:
            rows = pathlib.Path(out) / "rows.jsonl"
            rows.write_text(json.dumps({"experiment": "unknown"}) + "\n")
            self.assertEqual(plot.main([str(rows), "--out-dir", out]), 1)


if __name__ == "__main__":
    unittest.main()
