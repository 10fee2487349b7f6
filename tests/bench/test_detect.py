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


def test_bench_detect_realistic_scenes_break_results_down_by_condition(tmp_path):
    from rtg.cli import main

    out = tmp_path / "bench.json"
    rc = main(["bench", "detect", "--scene", "realistic", "--scenes", "3", "--split", "primitives", "--seed", "2",
               "--max-objects", "2", "--no-depth-only", "--no-progress", "--json", str(out)])
    assert rc == 0
    report = json.loads(out.read_text())
    assert report["config"]["scene"] == "realistic"
    assert all({"conditions", "bins"} <= set(s) for s in report["scenes"])
    for variant in ("grabcut", "depth_seed"):
        groups = report["breakdown"][variant]
        assert set(groups) == {"camera_tilt", "noise", "robot_in_view"}
        for bins in groups.values():  # every scene falls in exactly one bin of each condition
            assert sum(b["n_images"] for b in bins.values()) == 3
        assert set(groups["camera_tilt"]) <= {"0-20", "20-40", "40-60", "60+"}
        assert "exceptions" in report["results"][variant]


def test_condition_bins():
    from rtg.bench.detect import condition_bins

    assert condition_bins({"camera_tilt_deg": 19.9, "noise": True, "robot_in_view": False}) == {
        "camera_tilt": "0-20", "noise": "on", "robot_in_view": "no"}
    assert condition_bins({"camera_tilt_deg": 40.0})["camera_tilt"] == "40-60"
    assert condition_bins({"camera_tilt_deg": 65.0})["camera_tilt"] == "60+"
