"""``rtg bench soak`` on one episode: the JSON it writes, no client left connected (rtg.bench.soak)."""

from __future__ import annotations

import json

from rtg.cli import main


def test_bench_soak_writes_json(tmp_path):
    path = tmp_path / "soak.json"
    argv = ["bench", "soak", "--n", "1", "--checkpoints", "1", "--budget", "5", "--objects", "1", "--json", str(path)]
    assert main(argv) == 0
    data = json.loads(path.read_text())
    assert data["crashes"] == 0 and data["config"]["n"] == 1
    (cp,) = data["checkpoints"]
    assert cp["episodes"] == 1 and cp["connected_pybullet_clients"] == 0 and cp["rss_mb"] > 0
    (ep,) = data["episodes"]
    assert ep["seed"] == 0 and ep["grasped"] == bool(data["grasped"])
