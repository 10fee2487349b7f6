"""``rtg bench sim`` on a tiny configuration: the JSON it writes (rtg.bench.sim)."""

from __future__ import annotations

import json

from rtg.cli import main


def test_bench_sim_writes_json(tmp_path):
    path = tmp_path / "sim.json"
    rc = main(["bench", "sim", "--scenes", "1", "--frames", "1", "--steps", "10", "--objects", "0",
               "--json", str(path)])
    assert rc == 0
    data = json.loads(path.read_text())
    assert data["render_ms_per_frame"] > 0 and data["steps_per_second"] > 0
    assert data["config"]["scenes"] == 1
