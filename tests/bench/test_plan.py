"""``rtg bench plan`` on one scene: the JSON it writes (rtg.bench.plan)."""

from __future__ import annotations

import json

from rtg.cli import main


def test_bench_plan_writes_json(tmp_path):
    path = tmp_path / "plan.json"
    assert main(["bench", "plan", "--scenes", "1", "--searches", "cem", "--budget", "10", "--repeats", "2",
                 "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data["config"] == {"scenes": 1, "budget": 10, "seed": 0, "searches": ["cem"], "scene": "tabletop",
                              "repeats": 2}
    assert data["top_down_views"] == {"cem": 0}
    assert data["deterministic"] is True  # the two repeats found the same grasp
    # the fastest repeat counts: its total is at most the median of both
    assert 0 < data["searches"]["cem"]["total"] <= data["total_all_repeats"]["cem"]
    assert 0 <= data["grasps_found"]["cem"] <= 1 and data["model_load_seconds"] > 0
    assert set(data["searches"]) == {"cem"}
    q = data["quality"]["cem"]
    assert len(q["per_scene"]) == 1 and (q["mean"] is None or 0.0 <= q["mean"] <= 1.0)


def test_jaw_check_on_a_bar() -> None:
    """A 20-px-wide vertical bar: a horizontal jaw line across it straddles it with a 15-px half opening, not with
    an 8-px one, nor along the bar; the extent along the line is the bar's width."""
    import numpy as np

    from rtg.bench.plan import _jaw_check

    mask = np.zeros((60, 80), bool)
    mask[:, 30:50] = True
    centre, off, extent = _jaw_check(mask, 40.0, 30.0, 0.0, 15.0)
    assert centre and off and 18.0 <= extent <= 21.0
    assert _jaw_check(mask, 40.0, 30.0, 0.0, 8.0)[1] is False
    assert _jaw_check(mask, 40.0, 30.0, np.pi / 2, 15.0)[1] is False
    assert _jaw_check(mask, 10.0, 30.0, 0.0, 15.0) == (False, True, 0.0)  # centre off the bar: no extent
    # a hole in the bar (no depth there) is part of it: the extent runs through it, a fingertip in it is on the bar
    holed = mask.copy()
    holed[25:35, 42:46] = False
    centre, off, extent = _jaw_check(holed, 40.0, 30.0, 0.0, 15.0)
    assert centre and off and 18.0 <= extent <= 21.0
    assert _jaw_check(holed, 36.0, 30.0, 0.0, 8.0)[1] is False  # the tip at u = 44 lands in the hole: on the bar


def test_plan_benchmark_rejects_no_repeats() -> None:
    import pytest

    from rtg.bench.plan import run_plan_benchmark
    from rtg.errors import ConfigError

    with pytest.raises(ConfigError, match="repeats"):
        run_plan_benchmark(scenes=1, repeats=0)


def test_real_plan_benchmark_on_recorded_files(tmp_path) -> None:
    """``rtg bench plan --real`` on a folder laid out as recorded frames (one World scene written as
    NAME-color.png, NAME-depth.png in mm and camera_params.json): one row per discovered object, counts that add up."""
    import cv2
    import numpy as np

    from rtg.sim import SimConfig, World

    with World(SimConfig(num_objects=2, object_split="test")) as w:
        obs = w.reset(seed=3)
    d = np.where(np.isfinite(obs.depth), obs.depth, 0.0)
    cv2.imwrite(str(tmp_path / "000000-depth.png"), np.round(d * 1000.0).astype(np.uint16))
    cv2.imwrite(str(tmp_path / "000000-color.png"), obs.rgb[..., ::-1])
    K = obs.K
    (tmp_path / "camera_params.json").write_text(json.dumps(
        {"fx": K[0, 0], "fy": K[1, 1], "x_offset": K[0, 2], "y_offset": K[1, 2]}))
    path = tmp_path / "real.json"
    assert main(["bench", "plan", "--real", str(tmp_path), "--searches", "cem", "--budget", "10",
                 "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data["n_objects"] == len(data["objects"]) >= 1
    assert data["jaws_straddle"] <= data["centre_on_mask"] <= data["planned"] <= data["n_objects"]
    assert data["straddled_of_narrower"] <= data["narrower_than_opening"]
    for row in data["objects"]:
        assert row["frame"] == "000000" and row["view"] == "camera"  # the World's camera is like training's
        if row["quality"] is not None:
            assert row["centre_on_mask"] and 0.0 <= row["quality"] <= 1.0
