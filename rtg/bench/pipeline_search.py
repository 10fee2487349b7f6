"""The search methods on the pipeline's own objective: the GQ-CNN's quality over the target's mask.

For each simulated scene (World, test split; scene i is built from ``SeedSequence([seed, i])``) the planner's
own first half runs (:meth:`rtg.planning.Planner.search_problem`: discovery, selection of the largest object,
choice of the camera or top-down view, the network on that view's depth), and the landscape is exactly what
:func:`rtg.bo_search.plan_grasp` searches (:func:`rtg.bo_search.grasp_objective`: the same bounds, the same
outside-mask value, the same quality function). Per scene:

* **reference optimum** ``q*``: ``dense`` points uniform in the bounds, scored in batches of ``dense_batch``,
  then a local refinement of the best ``refine_top`` of them (``refine_rounds`` rounds of ``refine_samples``
  Gaussian steps around each, the step halving every round, keeping improvements); its seconds are recorded;
* **searches**: every method of ``methods`` ``repeats`` times through :func:`rtg.bo_search.plan_grasp` with
  ``budget`` grasps (run r of every method draws from ``default_rng([seed, i, 1, r])``, so the methods are
  compared on the same scenes and seeds); the best-so-far curve, which grasps called the network (centre inside
  the mask), and the wall seconds of the search.

Summary per method (:func:`summarise`): grasps tried and network evaluations until the best-so-far reaches
90 / 95 / 99 % of ``q*`` (median and quartiles over every run, a run that never reaches it counting as
"not reached": a quantile that falls among those is null, and ``not_reached`` counts them), the fraction of
``q*`` reached at budgets 5, 10, 20, 50 (median, quartiles), how many runs beat the dense search, and the
seconds per search. Scenes without a search (no object found, empty mask) or with ``q* <= 0`` are listed in
``skipped`` and left out.

Resumable: every finished scene is appended (one JSON line, flushed and synced) to ``scenes.jsonl`` under the
output folder, after a first line that holds the config; a run with ``resume=True`` reads it back, drops a torn
last line, and runs only the missing scenes. A checkpoint of another config (anything but ``scenes``) is refused.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rtg.bo_search.grasp_search import SEARCH_METHODS, GraspObjective, grasp_objective, plan_grasp
from rtg.errors import ConfigError, SearchError
from rtg.jsonio import atomic_path, complete_lines, dumps

__all__ = ["PipelineSearchConfig", "run_pipeline_search_benchmark", "summarise", "dense_optimum", "format_table",
           "paired_episodes"]

#: The scene kinds the benchmark accepts (the simulator's).
SCENE_KINDS = ("tabletop", "realistic")


@dataclass(frozen=True)
class PipelineSearchConfig:
    """Settings of :func:`run_pipeline_search_benchmark` (the ``rtg bench pipeline-search`` options).

    Attributes:
        scenes: simulated scenes (test split); scene i is built from ``SeedSequence([seed, i])``.
        objects: objects per scene.
        scene: the simulator's scene kind, ``tabletop`` or ``realistic``.
        methods: search methods (names of ``rtg.bo_search.SEARCH_METHODS``).
        repeats: searches per method and scene (run r draws from ``default_rng([seed, i, 1, r])``).
        budget: grasps tried per search (network evaluations plus rejected points outside the mask).
        dense: uniform points of the reference search per scene.
        dense_batch: points per network call of the reference search.
        refine_top: best dense points refined locally (0: no refinement).
        refine_rounds: refinement rounds (the Gaussian step, 5 % of each bound's width at first, halves each round).
        refine_samples: refinement steps per refined point and round.
        budgets: budgets at which the fraction of the optimum reached is reported (those above ``budget`` dropped).
        fractions: fractions of the optimum whose first reach is reported.
        seed: base seed of the scenes and searches.
    """

    scenes: int = 200
    objects: int = 3
    scene: str = "tabletop"
    methods: tuple[str, ...] = SEARCH_METHODS
    repeats: int = 3
    budget: int = 50
    dense: int = 20000
    dense_batch: int = 2048
    refine_top: int = 5
    refine_rounds: int = 4
    refine_samples: int = 100
    budgets: tuple[int, ...] = (5, 10, 20, 50)
    fractions: tuple[float, ...] = (0.9, 0.95, 0.99)
    seed: int = 0

    def __post_init__(self) -> None:
        for m in self.methods:
            if m not in SEARCH_METHODS:
                raise ConfigError(f"PipelineSearchConfig.methods: expected names from {list(SEARCH_METHODS)}, "
                                  f"found {m!r}")
        if self.scene not in SCENE_KINDS:
            raise ConfigError(f"PipelineSearchConfig.scene: expected one of {SCENE_KINDS}, found {self.scene!r}")
        ints = {"scenes": self.scenes, "objects": self.objects, "repeats": self.repeats, "budget": self.budget,
                "dense": self.dense, "dense_batch": self.dense_batch}
        bad = {k: v for k, v in ints.items() if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1)}
        if bad or not self.methods:
            raise ConfigError(f"PipelineSearchConfig: expected ints >= 1 and at least one method, found {bad or ''}"
                              f"{'' if self.methods else 'no method'}")
        if min(self.refine_top, self.refine_rounds, self.refine_samples, self.seed) < 0:
            raise ConfigError("PipelineSearchConfig: refine_top, refine_rounds, refine_samples and seed must be >= 0")
        if not self.budgets or min(self.budgets) < 1:
            raise ConfigError(f"PipelineSearchConfig.budgets: expected budgets >= 1, found {self.budgets}")
        if not self.fractions or not all(0 < f <= 1 for f in self.fractions):
            raise ConfigError(f"PipelineSearchConfig.fractions: expected fractions in (0, 1], found {self.fractions}")

    def as_dict(self) -> dict[str, Any]:
        """The config as it reads back from JSON."""
        return json.loads(dumps({k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()},
                                indent=None))


def scene_seed(seed: int, i: int) -> int:
    """The World seed of scene ``i``: the first word of ``SeedSequence([seed, i])``."""
    return int(np.random.SeedSequence([seed, i]).generate_state(1)[0])


def dense_optimum(obj: GraspObjective, cfg: PipelineSearchConfig, rng: np.random.Generator) -> dict[str, Any]:
    """The reference optimum of one objective: uniform points, then local refinement of the best few.

    Returns:
        ``q_star`` (the best value), ``q_uniform`` (the best of the uniform points), ``x_star`` (4,) search
        point, ``evaluations`` (points scored, refinement included), ``network_evaluations`` (those inside the
        mask), ``seconds``.
    """
    t0 = time.perf_counter()
    lo, hi = obj.bounds[:, 0], obj.bounds[:, 1]
    X = lo + (hi - lo) * rng.random((cfg.dense, 4))
    y = np.concatenate([obj(X[k:k + cfg.dense_batch]) for k in range(0, cfg.dense, cfg.dense_batch)])
    y = np.where(np.isfinite(y), y, -np.inf)
    n_net = int(obj.to_image(X)[1].sum())
    q_uniform = float(np.max(y))
    top = np.argsort(-y, kind="stable")[:cfg.refine_top]
    P, py = X[top].copy(), y[top].copy()
    n_eval = cfg.dense
    for r in range(cfg.refine_rounds if len(P) else 0):
        step = 0.05 * (hi - lo) * 0.5 ** r
        C = (P[:, None, :] + rng.standard_normal((len(P), cfg.refine_samples, 4)) * step).reshape(-1, 4)
        C = np.clip(C, lo, hi)
        cy = obj(C)
        n_net += int(obj.to_image(C)[1].sum())
        n_eval += len(C)
        cy = np.where(np.isfinite(cy), cy, -np.inf).reshape(len(P), cfg.refine_samples)
        j = np.argmax(cy, axis=1)
        better = cy[np.arange(len(P)), j] > py
        P[better] = C.reshape(len(P), cfg.refine_samples, 4)[better, j[better]]
        py[better] = cy[better, j[better]]
    ib = int(np.argmax(py)) if len(P) else -1
    q_star = max(q_uniform, float(py[ib])) if len(P) else q_uniform
    x_star = P[ib] if len(P) and py[ib] >= q_uniform else X[int(np.argmax(y))]
    return {"q_star": q_star, "q_uniform": q_uniform, "x_star": x_star.tolist(), "evaluations": n_eval,
            "network_evaluations": n_net, "seconds": time.perf_counter() - t0}


def _run_scene(i: int, cfg: PipelineSearchConfig, world: Any, planner: Any) -> dict[str, Any]:
    """One scene: the planner's search problem, its dense optimum and every method's searches."""
    t0 = time.perf_counter()
    obs = world.reset(seed=scene_seed(cfg.seed, i))
    sp = planner.search_problem(obs.depth, obs.K, obs.rgb, rng=np.random.default_rng([cfg.seed, i, 0]))
    rec: dict[str, Any] = {"scene": i, "world_seed": scene_seed(cfg.seed, i), "view": sp.view}
    if not sp.ok:
        return {**rec, "skipped": sp.reason, "seconds": time.perf_counter() - t0}
    quality_fn = sp.quality_fn()
    gs_cfg = planner.config.grasp_search
    obj = grasp_objective(sp.depth, sp.mask, quality_fn, gs_cfg)
    rec["mask_px"] = int(obj.mask.sum())
    rec["dense"] = dense_optimum(obj, cfg, np.random.default_rng([cfg.seed, i, 2]))
    runs: dict[str, list[dict[str, Any]]] = {}
    for m in cfg.methods:
        runs[m] = []
        for r in range(cfg.repeats):
            t = time.perf_counter()
            try:
                gp = plan_grasp(sp.depth, sp.mask, quality_fn, method=m, budget=cfg.budget,
                                rng=np.random.default_rng([cfg.seed, i, 1, r]), config=gs_cfg)
                curve = np.nan_to_num(gp.result.best_so_far, nan=gs_cfg.outside_value).tolist()
                inside, error = gp.inside.astype(int).tolist(), None
            except SearchError as exc:  # no evaluable grasp: the objective's best so far stays outside_value
                curve, inside, error = [float(gs_cfg.outside_value)] * cfg.budget, [0] * cfg.budget, str(exc)
            runs[m].append({"curve": curve, "inside": inside, "seconds": time.perf_counter() - t, "error": error})
    return {**rec, "runs": runs, "seconds": time.perf_counter() - t0}


def _q(v: np.ndarray) -> dict[str, float | None]:
    """Median and quartiles; a quantile that touches a run that never reached (``inf``) is None."""
    big = 1e18  # inf stands in as a huge finite value, so that interpolating next to it stays huge (not NaN)
    w = np.where(np.isinf(v), big, v)
    out: dict[str, float | None] = {}
    for name, p in (("median", 50), ("q1", 25), ("q3", 75)):
        x = float(np.percentile(w, p)) if len(w) else None
        out[name] = x if x is not None and x < big / 10 else None
    return out


def summarise(records: list[dict[str, Any]], cfg: PipelineSearchConfig) -> dict[str, Any]:
    """The per-method table from finished scene records (module docstring).

    Returns:
        ``{"scenes_used", "skipped" [{scene, reason}], "dense" {q_star, seconds, uniform_fraction (the best uniform
        point / q*): median/q1/q3},
        "methods" {method: {"tries_to_reach" {fraction: {median, q1, q3, reached, not_reached}},
        "network_evals_to_reach" (the same in network evaluations), "quality_at" {budget: {median, q1, q3}},
        "curve_median" (budget,), "beats_dense" {runs, of, max_ratio}, "seconds_per_search" {median, q1, q3},
        "errors"}}, "paired_vs_random" {method: {budget: {median_difference, wins, losses, ties, p_wilcoxon}}}
        (:func:`_paired`; when random is among the methods)}``.
    """
    used = [r for r in records if "dense" in r and r["dense"]["q_star"] > 0]
    skipped = [{"scene": r["scene"], "reason": r.get("skipped") or f"q* = {r['dense']['q_star']:g} <= 0"}
               for r in records if r not in used]
    budgets = [b for b in cfg.budgets if b <= cfg.budget]
    out: dict[str, Any] = {"scenes_used": len(used), "skipped": skipped, "methods": {}}
    if not used:
        return out
    q_star = np.array([r["dense"]["q_star"] for r in used])
    out["dense"] = {"q_star": _q(q_star), "seconds": _q(np.array([r["dense"]["seconds"] for r in used])),
                    "uniform_fraction": _q(np.array([r["dense"]["q_uniform"] for r in used]) / q_star)}
    for m in cfg.methods:
        frac, inside, secs, errors = [], [], [], 0
        for r in used:
            for run in r["runs"][m][:cfg.repeats]:
                frac.append(np.asarray(run["curve"][:cfg.budget]) / r["dense"]["q_star"])
                inside.append(np.cumsum(run["inside"][:cfg.budget]))
                secs.append(run["seconds"])
                errors += run["error"] is not None
        F, N = np.array(frac), np.array(inside)
        tries, evals = {}, {}
        for f in cfg.fractions:
            hit = F >= f - 1e-12
            first = np.where(hit.any(axis=1), np.argmax(hit, axis=1), -1)
            t = np.where(first >= 0, first + 1.0, np.inf)
            e = np.where(first >= 0, N[np.arange(len(N)), np.maximum(first, 0)].astype(float), np.inf)
            n_hit = int((first >= 0).sum())
            tries[str(f)] = {**_q(t), "reached": n_hit, "not_reached": len(t) - n_hit}
            evals[str(f)] = {**_q(e), "reached": n_hit, "not_reached": len(t) - n_hit}
        best = F.max(axis=1)
        out["methods"][m] = {
            "runs": len(F), "tries_to_reach": tries, "network_evals_to_reach": evals,
            "quality_at": {str(b): _q(F[:, b - 1]) for b in budgets},
            "curve_median": np.median(F, axis=0).tolist(),
            "beats_dense": {"runs": int((best > 1).sum()), "of": len(F), "max_ratio": float(best.max())},
            "seconds_per_search": _q(np.array(secs)), "errors": errors}
    if "random" in cfg.methods:
        out["paired_vs_random"] = {m: {str(b): _paired(used, m, "random", b, cfg.repeats) for b in budgets}
                                   for m in cfg.methods if m != "random"}
    return out


def _paired(used: list[dict[str, Any]], a: str, b: str, budget: int, repeats: int) -> dict[str, Any]:
    """Paired comparison of two methods on the same scenes: per scene the mean over the repeats of best-so-far /
    q* after ``budget`` grasps; the median difference ``a − b``, scenes won / lost / tied by ``a``, and the
    two-sided Wilcoxon signed-rank p-value (1 when every difference is 0)."""
    from scipy.stats import wilcoxon

    def per_scene(m: str) -> np.ndarray:
        return np.array([np.mean([run["curve"][budget - 1] for run in r["runs"][m][:repeats]]) / r["dense"]["q_star"]
                         for r in used])

    d = per_scene(a) - per_scene(b)
    p = 1.0 if not np.any(d != 0) else float(wilcoxon(d).pvalue)
    return {"median_difference": float(np.median(d)), "wins": int((d > 0).sum()), "losses": int((d < 0).sum()),
            "ties": int((d == 0).sum()), "p_wilcoxon": p}


def _checkpoint(path: Path, cfg: PipelineSearchConfig, resume: bool) -> dict[int, dict[str, Any]]:
    """Finished scenes of ``path`` (resume) or a fresh checkpoint holding the config line."""
    head = dumps({"config": {k: v for k, v in cfg.as_dict().items() if k != "scenes"}}, indent=None) + "\n"
    if not resume or not path.exists() or not path.read_text().strip():
        with atomic_path(path) as tmp:
            tmp.write_text(head)
        return {}
    lines = complete_lines(path)  # a torn last scene is dropped (and cut from the file): it runs again
    try:
        found = json.loads(lines[0])["config"]
    except (IndexError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"{path}: not a pipeline-search checkpoint ({e}); delete it or run without --resume") from e
    want = json.loads(head)["config"]
    if found != want:
        diff = sorted(k for k in set(found) | set(want) if found.get(k) != want.get(k))
        raise ConfigError(f"{path}: checkpoint of another config ({', '.join(diff)} differ); run with its settings "
                          f"or without --resume")
    done: dict[int, dict[str, Any]] = {}
    for ln in lines[1:]:
        rec = json.loads(ln)
        done[int(rec["scene"])] = rec
    return done


def run_pipeline_search_benchmark(cfg: PipelineSearchConfig, out: Path, *, resume: bool = False,
                                  progress: bool = True, model: Any = None) -> dict[str, Any]:
    """Run the missing scenes (appending them to ``out/scenes.jsonl``) and summarise every finished one.

    Args:
        cfg: :class:`PipelineSearchConfig`.
        out: folder of the checkpoint ``scenes.jsonl``.
        resume: continue from the checkpoint (else it is started afresh).
        progress: tqdm progress bar over the scenes.
        model: a loaded GQ-CNN (None: the shipped checkpoint).

    Returns:
        JSON-ready ``{"config", "summary" (:func:`summarise`), "scenes_run", "wall_seconds"}``.
    """
    from tqdm import tqdm

    from rtg.planning import Planner, PlannerConfig
    from rtg.sim import SimConfig, World

    t0 = time.perf_counter()
    path = Path(out) / "scenes.jsonl"
    done = _checkpoint(path, cfg, resume)
    todo = [i for i in range(cfg.scenes) if i not in done]
    planner = Planner(PlannerConfig(), model=model)
    bar = tqdm(total=cfg.scenes, initial=cfg.scenes - len(todo), desc="bench pipeline-search", disable=not progress)
    try:
        if todo:
            with World(SimConfig(num_objects=cfg.objects, object_split="test", scene=cfg.scene)) as world, \
                    path.open("a") as fh:
                for i in todo:
                    done[i] = _run_scene(i, cfg, world, planner)
                    fh.write(dumps(done[i], indent=None) + "\n")
                    fh.flush()
                    os.fsync(fh.fileno())
                    bar.update(1)
    finally:
        bar.close()
    records = [done[i] for i in range(cfg.scenes) if i in done]
    return {"config": cfg.as_dict(), "summary": summarise(records, cfg), "scenes_run": len(todo),
            "wall_seconds": time.perf_counter() - t0}


def _fmt(d: dict[str, Any], digits: int = 0) -> str:
    def one(x: float | None) -> str:
        return "n.r." if x is None else f"{x:.{digits}f}"

    return f"{one(d['median'])} [{one(d['q1'])}, {one(d['q3'])}]"


def format_table(result: dict[str, Any]) -> list[str]:
    """Markdown rows: per method, tries to reach each fraction (not reached), quality at each budget, seconds."""
    s, cfg = result["summary"], result["config"]
    budgets = [b for b in cfg["budgets"] if b <= cfg["budget"]]
    head = (["method"] + [f"tries to {f:.0%} (not reached)" for f in cfg["fractions"]]
            + [f"q/q* at {b}" for b in budgets] + ["s / search", "beat dense"])
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for m, e in s["methods"].items():
        cells = [m] + [f"{_fmt(e['tries_to_reach'][str(f)], 1)} ({e['tries_to_reach'][str(f)]['not_reached']})"
                       for f in cfg["fractions"]]
        cells += [_fmt(e["quality_at"][str(b)], 3) for b in budgets]
        cells += [_fmt(e["seconds_per_search"], 2), f"{e['beats_dense']['runs']}/{e['beats_dense']['of']}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def paired_episodes(path: Path, a: str, b: str) -> dict[str, Any]:
    """Paired comparison of two searches on the same episodes (an ``rtg episodes --search a,b`` log).

    Args:
        path: the run's ``episodes.jsonl`` (one record per episode and search: ``seed``, ``search``,
            ``success``, ``quality``).
        a, b: the two search names.

    Returns:
        ``{"episodes" (seeds with both), "successes" {a, b}, "only_a", "only_b" (discordant pairs),
        "p_sign" (exact two-sided binomial test on the discordant pairs; 1 without any), "quality" {median a,
        median b, median_difference, a_higher, b_higher, p_wilcoxon} (the network's quality of the grasp
        executed, on the episodes where both searches planned one)}``.

    Raises:
        ConfigError: no episode has both searches.
    """
    from scipy.stats import binomtest, wilcoxon

    by: dict[tuple[int, str], dict[str, Any]] = {}
    for ln in Path(path).read_text().splitlines():
        if ln.strip():
            r = json.loads(ln)
            by[(int(r["seed"]), r["search"])] = r
    seeds = sorted(s for s, m in by if m == a and (s, b) in by)
    if not seeds:
        raise ConfigError(f"{path}: no episode was run with both {a!r} and {b!r}")
    sa = np.array([bool(by[(s, a)]["success"]) for s in seeds])
    sb = np.array([bool(by[(s, b)]["success"]) for s in seeds])
    only_a, only_b = int((sa & ~sb).sum()), int((~sa & sb).sum())
    qa = np.array([np.nan if by[(s, a)]["quality"] is None else by[(s, a)]["quality"] for s in seeds], float)
    qb = np.array([np.nan if by[(s, b)]["quality"] is None else by[(s, b)]["quality"] for s in seeds], float)
    ok = np.isfinite(qa) & np.isfinite(qb)
    d = qa[ok] - qb[ok]
    quality = {f"median_{a}": float(np.median(qa[ok])) if ok.any() else None,
               f"median_{b}": float(np.median(qb[ok])) if ok.any() else None,
               "median_difference": float(np.median(d)) if ok.any() else None,
               f"{a}_higher": int((d > 0).sum()), f"{b}_higher": int((d < 0).sum()),
               "p_wilcoxon": float(wilcoxon(d).pvalue) if np.any(d != 0) else 1.0}
    return {"episodes": len(seeds), "searches": [a, b], "successes": {a: int(sa.sum()), b: int(sb.sum())},
            "only_a": only_a, "only_b": only_b,
            "p_sign": float(binomtest(only_a, only_a + only_b).pvalue) if only_a + only_b else 1.0,
            "quality": quality}
