"""``rtg bench plan`` on one scene: the JSON it writes (rtg.bench.plan)."""

from __future__ import annotations

import json

from rtg.cli import main


def test_bench_plan_writes_json(tmp_path):
    path = tmp_path / "plan.json"
    assert main(["bench", "plan", "--scenes", "1", "--searches", "cem", "--budget", "10", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data["config"] == {"scenes": 1, "budget": 10, "seed": 0, "searches": ["cem"], "scene": "tabletop"}
    assert data["top_down_views"] == {"cem": 0}
    assert 0 <= data["grasps_found"]["cem"] <= 1 and data["model_load_seconds"] > 0
    assert set(data["searches"]) == {"cem"}
