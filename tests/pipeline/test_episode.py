"""End-to-end episodes with the shipped model: stage bookkeeping, determinism, failures reported cleanly."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rtg.pipeline import STAGES, EpisodeConfig, run_episode
from rtg.pipeline.config import EpisodeResult, ExecutionConfig
from rtg.pipeline.runner import EpisodesConfig, episode_configs, markdown_report, run_episodes, summarize
from rtg.planning import PlannerConfig
from rtg.sim import SimConfig


@pytest.fixture(scope="module")
def model():
    from rtg.grasp_net import QualityModel

    return QualityModel.load()


def _consistent(r: EpisodeResult) -> None:
    # a stage succeeds only if it ran, and stages run in order
    for s in STAGES:
        assert not getattr(r, s) or r.attempted[s]
    assert not r.attempted["reached"] or r.discovered
    assert not r.attempted["grasped"] or r.reached
    if r.success:
        assert r.failed_stage is None and r.reason is None
    else:
        assert r.failed_stage in STAGES and r.reason
    assert r.timings["total"] > 0


def test_episode_is_deterministic_and_consistent(model):
    cfg = EpisodeConfig(seed=1, sim=SimConfig(num_objects=2), planner=PlannerConfig(budget=20))
    a = run_episode(cfg, model=model)
    b = run_episode(cfg, model=model)
    _consistent(a)
    assert a.attempted["discovered"] and a.discovered, a.reason
    assert a.grasp is not None and 0.0 <= a.quality <= 1.0
    assert a.quality_evaluations <= 20
    for k in ("discovered", "reached", "grasped", "grasp", "quality", "pose", "failed_stage", "query"):
        assert getattr(a, k) == getattr(b, k), k
    json.dumps(a.to_dict())  # JSON-ready


def test_planned_grasp_lies_on_the_target(model):
    from rtg.sim import SimConfig, World

    cfg = EpisodeConfig(seed=4, sim=SimConfig(num_objects=3), planner=PlannerConfig(budget=20))
    r = run_episode(cfg, model=model)
    assert r.grasp is not None, r.reason
    with World(SimConfig(num_objects=3, object_split="test")) as w:
        obs = w.reset(seed=4)
    u, v = int(round(r.grasp[0])), int(round(r.grasp[1]))
    assert obs.seg[v, u] == r.target["id"]


def test_empty_table_fails_discovery_cleanly(model):
    r = run_episode(EpisodeConfig(seed=0, sim=SimConfig(num_objects=0)), model=model)
    _consistent(r)
    assert r.failed_stage == "discovered" and not r.attempted["reached"]
    assert "empty" in r.reason


def test_query_that_matches_nothing(model):
    # ask for every colour until one is absent from the scene
    from rtg.colors import COLOR_NAMES
    from rtg.sim import SimConfig, World

    with World(SimConfig(num_objects=1, object_split="test")) as w:
        present = {o.color for o in w.reset(seed=2).objects}
    absent = next(c for c in COLOR_NAMES if c not in present)
    r = run_episode(EpisodeConfig(seed=2, sim=SimConfig(num_objects=1), query=f"color={absent}"), model=model)
    _consistent(r)
    assert r.failed_stage == "discovered" and absent in r.reason


def test_unreachable_grasp_reports_the_reach_stage():
    from rtg.grasp import image_grasp_to_pose
    from rtg.pipeline.episode import StageFailed, reach_and_grasp
    from rtg.sim import SimConfig, World
    from rtg.trajectory.reaching import Obstacles

    with World(SimConfig(num_objects=1, object_split="test")) as w:
        obs = w.reset(seed=0)
        res = EpisodeResult(seed=0)
        # a grasp 1.5 m below the table, far outside the workspace
        with pytest.raises(StageFailed) as info:
            pose = image_grasp_to_pose(np.array([320.0, 240.0, 2.2, 0.0]), obs.K)
            reach_and_grasp(EpisodeConfig(), w, obs, pose, Obstacles(), w.object_ids[0], res)
        assert info.value.stage == "reached"
        assert res.attempted["reached"] and not res.reached


def test_runner_summary_resume_and_report(tmp_path, model, monkeypatch):
    import rtg.pipeline.runner as runner

    monkeypatch.setattr("rtg.planning.scoring.resolve_model", lambda path: model)
    cfg = EpisodesConfig(n=2, seed=10, min_objects=0, max_objects=1, searches=("random",),
                         base=EpisodeConfig(planner=PlannerConfig(budget=5)))
    rep = run_episodes(cfg, tmp_path, progress=False)
    assert rep["n"] == 2 and len(rep["episodes"]) == 2
    for s in STAGES:
        k = rep["counts"][s]
        assert 0 <= k <= 2 and rep["rates"][s] == k / 2
        lo, hi = rep["wilson95"][s]
        assert lo <= rep["rates"][s] <= hi
    lines = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == 2
    # resume: nothing left to run, same report
    calls = []
    monkeypatch.setattr(runner, "_run_one", lambda c: calls.append(c) or {})
    rep2 = run_episodes(cfg, tmp_path, resume=True, progress=False)
    assert calls == [] and rep2["counts"] == rep["counts"]
    # a run killed while writing its last record: the torn line is dropped and that episode runs again
    log = tmp_path / "episodes.jsonl"
    log.write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    monkeypatch.undo()
    monkeypatch.setattr("rtg.planning.scoring.resolve_model", lambda path: model)
    rep3 = run_episodes(cfg, tmp_path, resume=True, progress=False)
    strip = [{k: v for k, v in r.items() if k not in ("timings", "seconds")} for r in rep["episodes"]]
    assert [{k: v for k, v in r.items() if k not in ("timings", "seconds")} for r in rep3["episodes"]] == strip
    again = [json.loads(ln) for ln in log.read_text().splitlines()]
    assert log.read_text().endswith("\n") and [r["seed"] for r in again] == [r["seed"] for r in rep["episodes"]]
    md = markdown_report(rep)
    assert "object discovery" in md and "robot grasping" in md and "robot reaching" in md
    assert json.loads((tmp_path / "report.json").read_text())["n"] == 2


def test_episode_configs_compare_searches_on_the_same_scenes():
    cfgs = episode_configs(EpisodesConfig(n=3, seed=5, searches=("ucb", "random")))
    assert [c.seed for c in cfgs] == [5, 5, 6, 6, 7, 7]
    assert [c.planner.search for c in cfgs] == ["ucb", "random"] * 3
    assert cfgs[0].sim.num_objects == cfgs[1].sim.num_objects
    assert all(1 <= c.sim.num_objects <= 4 for c in cfgs)


def test_summarize_counts_attempted_separately():
    recs = [
        {"discovered": True, "reached": True, "grasped": False, "quality_evaluations": 10, "grasp": [0, 0, 0, 0],
         "attempted": {"discovered": True, "reached": True, "grasped": True}, "timings": {"total": 1.0},
         "failed_stage": "grasped"},
        {"discovered": False, "reached": False, "grasped": False, "quality_evaluations": 0, "grasp": None,
         "attempted": {"discovered": True, "reached": False, "grasped": False}, "timings": {"total": 3.0},
         "failed_stage": "discovered"},
    ]
    s = summarize(recs)
    assert s["counts"] == {"discovered": 1, "reached": 1, "grasped": 0}
    assert s["attempted"] == {"discovered": 2, "reached": 1, "grasped": 1}
    assert s["rates_when_attempted"]["reached"] == 1.0
    assert s["seconds_per_episode"] == 2.0
    assert s["failures"] == {"grasped": 1, "discovered": 1}


def test_bad_episode_config():
    from rtg.errors import ConfigError

    with pytest.raises(ConfigError, match="search"):
        PlannerConfig(search="grid")
    with pytest.raises(ConfigError, match="color"):
        EpisodeConfig(query="color=chartreuse")
    with pytest.raises(ConfigError, match="planner"):
        EpisodeConfig(planner="ucb")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="budget"):
        PlannerConfig(budget=0)
    with pytest.raises(ConfigError, match="grip_force"):
        ExecutionConfig(grip_force=0.0)


def test_demo_and_episodes_cli_run_end_to_end(tmp_path, capsys):
    from rtg.cli import main

    assert main(["demo", "--seed", "0", "--objects", "2", "--no-video", "--out", str(tmp_path / "demo")]) == 0
    out = capsys.readouterr().out
    assert "object discovery" in out and (tmp_path / "demo" / "report.json").exists()
    js = tmp_path / "ep.json"
    assert main(["episodes", "--n", "1", "--budget", "5", "--search", "random", "--quiet",
                 "--out", str(tmp_path / "eps"), "--json", str(js)]) == 0
    rep = json.loads(js.read_text())
    assert set(rep["counts"]) == set(STAGES) and rep["n"] == 1 and len(rep["episodes"]) == 1
    assert (tmp_path / "eps" / "report.md").exists()
