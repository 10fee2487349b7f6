"""``rtg bench detect`` end to end on two small scenes (rtg.bench.detect)."""

from __future__ import annotations

import json

import pytest


def test_bench_detect_cli_end_to_end(tmp_path):
    from rtg.cli import main

    out = tmp_path / "bench.json"
    rc = main(["bench", "detect", "--scenes", "2", "--split", "primitives", "--seed", "1", "--max-objects", "3",
               "--no-progress", "--json", str(out)])
    assert rc == 0
    report = json.loads(out.read_text())
    res = report["results"]
    assert set(res) == {"grabcut", "depth_seed", "grabcut_depth_only"}
    for r in res.values():
        assert r["n_images"] == 2 and r["n_objects"] >= 2
        assert 0.0 <= r["mean_iou"] <= 1.0 and r["ms_per_image"] > 0
    assert res["grabcut"]["preferred_queries"] == 2
    assert report["grabcut_gain_mean_iou"] == pytest.approx(res["grabcut"]["mean_iou"] - res["depth_seed"]["mean_iou"])
