"""``rtg bench pipeline-search`` on a tiny configuration: structure, reference optimum, determinism, resume."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rtg.bench.pipeline_search import (
    PipelineSearchConfig,
    dense_optimum,
    paired_episodes,
    run_pipeline_search_benchmark,
    summarise,
)
from rtg.bo_search import GraspSearchConfig, grasp_objective
from rtg.errors import ConfigError

TINY = PipelineSearchConfig(scenes=2, objects=1, repeats=1, budget=8, dense=400, dense_batch=256, refine_top=2,
                            refine_rounds=2, refine_samples=20, budgets=(2, 5, 8, 50))


def _records(out: Path) -> list[dict]:
    recs = [json.loads(ln) for ln in (out / "scenes.jsonl").read_text().splitlines()[1:]]
    for r in recs:  # wall seconds differ between runs
        r.pop("seconds")
        if "dense" in r:
            r["dense"].pop("seconds")
            for runs in r["runs"].values():
                for run in runs:
                    run.pop("seconds")
    return sorted(recs, key=lambda r: r["scene"])


@pytest.fixture(scope="module")
def full(tmp_path_factory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("full")
    return run_pipeline_search_benchmark(TINY, out, progress=False), out


def test_structure_and_reference(full) -> None:
    res, out = full
    s = res["summary"]
    assert res["scenes_run"] == 2 and s["scenes_used"] + len(s["skipped"]) == 2
    assert s["scenes_used"] >= 1, "a one-object test scene should give a search"
    recs = [json.loads(ln) for ln in (out / "scenes.jsonl").read_text().splitlines()[1:]]
    for m in TINY.methods:
        e = s["methods"][m]
        assert e["runs"] == s["scenes_used"] * TINY.repeats
        assert set(e["quality_at"]) == {"2", "5", "8"}, "budgets above the search budget are dropped"
        assert len(e["curve_median"]) == TINY.budget
        for f in TINY.fractions:
            t = e["tries_to_reach"][str(f)]
            assert t["reached"] + t["not_reached"] == e["runs"]
            assert e["network_evals_to_reach"][str(f)]["reached"] == t["reached"]
        # the dense search's optimum against every method's best: the count that beat it is the raw one
        beat = sum(max(run["curve"]) > r["dense"]["q_star"] for r in recs if "dense" in r for run in r["runs"][m])
        assert e["beats_dense"]["runs"] == beat and e["beats_dense"]["of"] == e["runs"]
    for r in recs:
        if "dense" in r:
            d = r["dense"]
            assert d["q_star"] >= d["q_uniform"] and d["evaluations"] == 400 + 2 * 2 * 20
            assert 0 < d["network_evaluations"] <= d["evaluations"]
            for runs in r["runs"].values():
                for run in runs:
                    assert len(run["curve"]) == TINY.budget and np.all(np.diff(run["curve"]) >= 0)


def test_deterministic_and_resume(full, tmp_path: Path) -> None:
    """One scene, then --resume to two: the same records as the full run, and the finished scene not rerun."""
    _, out_full = full
    first = run_pipeline_search_benchmark(replace(TINY, scenes=1), tmp_path, progress=False)
    assert first["scenes_run"] == 1
    with (tmp_path / "scenes.jsonl").open("a") as fh:
        fh.write('{"scene": 1, "torn')  # interrupted while writing the next scene
    second = run_pipeline_search_benchmark(TINY, tmp_path, resume=True, progress=False)
    assert second["scenes_run"] == 1
    assert _records(tmp_path) == _records(out_full)
    again = run_pipeline_search_benchmark(TINY, tmp_path, resume=True, progress=False)
    assert again["scenes_run"] == 0 and again["summary"] == second["summary"]
    with pytest.raises(ConfigError, match="budget"):
        run_pipeline_search_benchmark(replace(TINY, budget=9), tmp_path, resume=True, progress=False)


def _record(scene: int, q_star: float, curves: list[list[float]]) -> dict:
    runs = [{"curve": c, "inside": [1] * len(c), "seconds": 1.0, "error": None} for c in curves]
    return {"scene": scene, "dense": {"q_star": q_star, "q_uniform": q_star, "seconds": 1.0},
            "runs": {"random": runs}}


def test_summarise_counts_not_reached_and_beating_runs() -> None:
    cfg = PipelineSearchConfig(methods=("random",), repeats=2, budget=4, budgets=(1, 4), fractions=(0.5, 0.99))
    recs = [_record(0, 1.0, [[0.1, 0.6, 0.6, 0.995], [0.2, 0.2, 0.2, 0.2]]),
            _record(1, 2.0, [[0.4, 1.2, 1.2, 2.5], [1.0, 1.0, 1.0, 1.0]]),
            {"scene": 2, "skipped": "no grasp: nothing"}]
    s = summarise(recs, cfg)
    e = s["methods"]["random"]
    assert s["scenes_used"] == 2 and s["skipped"] == [{"scene": 2, "reason": "no grasp: nothing"}]
    t = e["tries_to_reach"]["0.5"]  # tries 2, never, 2, 1
    assert t["reached"] == 3 and t["not_reached"] == 1 and t["median"] == 2.0 and t["q1"] == 1.75 and t["q3"] is None
    t = e["tries_to_reach"]["0.99"]  # 4, never, 4, never: the median falls among the runs not reached
    assert t["reached"] == 2 and t["not_reached"] == 2 and t["median"] is None and t["q1"] == 4.0
    assert e["quality_at"]["1"]["median"] == pytest.approx(np.median([0.1, 0.2, 0.2, 0.5]))
    assert e["beats_dense"] == {"runs": 1, "of": 4, "max_ratio": 1.25}



def test_paired_comparison_on_the_same_scenes() -> None:
    cfg = PipelineSearchConfig(methods=("ucb", "random"), repeats=1, budget=2, budgets=(1, 2))
    recs = []
    for i, (u, r) in enumerate([(0.5, 0.1), (0.6, 0.2), (0.3, 0.3), (0.1, 0.4)]):
        rec = _record(i, 1.0, [[u, u]])
        rec["runs"]["ucb"] = rec["runs"].pop("random")
        rec["runs"]["random"] = _record(i, 1.0, [[r, r]])["runs"]["random"]
        recs.append(rec)
    p = summarise(recs, cfg)["paired_vs_random"]["ucb"]["2"]
    assert (p["wins"], p["losses"], p["ties"]) == (2, 1, 1)
    assert p["median_difference"] == pytest.approx(0.2) and 0 < p["p_wilcoxon"] <= 1


def test_dense_optimum_finds_a_known_peak() -> None:
    depth = np.full((60, 80), 0.7)
    mask = np.zeros((60, 80), bool)
    mask[20:40, 30:50] = True
    peak = np.array([41.0, 27.0])

    def quality(G: np.ndarray) -> np.ndarray:
        return np.exp(-np.sum((G[:, :2] - peak) ** 2, axis=1) / 2.0) * np.cos(G[:, 3]) ** 2

    obj = grasp_objective(depth, mask, quality, GraspSearchConfig())
    d = dense_optimum(obj, PipelineSearchConfig(dense=2000, refine_top=3), np.random.default_rng(0))
    assert d["q_star"] > 0.99 and d["q_star"] >= d["q_uniform"]
    assert np.allclose(d["x_star"][:2], peak, atol=0.2)


def test_bad_config_is_refused() -> None:
    with pytest.raises(ConfigError, match="methods"):
        PipelineSearchConfig(methods=("grid",))
    with pytest.raises(ConfigError, match="fractions"):
        PipelineSearchConfig(fractions=(1.5,))


def test_paired_episodes(tmp_path: Path) -> None:
    rows = [(0, "ucb", True, 0.9), (0, "random", False, 0.1), (1, "ucb", True, 0.8), (1, "random", True, 0.3),
            (2, "ucb", False, None), (2, "random", True, 0.5), (3, "ucb", True, 0.7), (4, "random", True, 0.2)]
    path = tmp_path / "episodes.jsonl"
    path.write_text("".join(json.dumps({"seed": s, "search": m, "success": ok, "quality": q}) + "\n"
                            for s, m, ok, q in rows))
    p = paired_episodes(path, "ucb", "random")
    assert p["episodes"] == 3 and p["successes"] == {"ucb": 2, "random": 2}  # seeds 3 and 4 lack a partner
    assert (p["only_a"], p["only_b"], p["p_sign"]) == (1, 1, 1.0)
    assert p["quality"]["ucb_higher"] == 2 and p["quality"]["median_difference"] == pytest.approx(0.65)
    with pytest.raises(ConfigError, match="both"):
        paired_episodes(path, "ucb", "cem")
