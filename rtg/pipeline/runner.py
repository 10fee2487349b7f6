"""Many episodes: per-component success with Wilson intervals, Markdown report, resumable records.

Every finished episode is appended to ``<out>/episodes.jsonl`` at once, so an interrupted run loses at most
the episodes in flight, and ``resume=True`` skips the seeds already recorded there.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from rtg.bo_search.grasp_search import SEARCH_METHODS
from rtg.errors import ConfigError
from rtg.eval import summarize_rate
from rtg.jsonio import complete_lines, dumps, write_json
from rtg.pipeline.config import STAGES, EpisodeConfig

__all__ = ["EpisodesConfig", "episode_configs", "run_episodes", "summarize", "markdown_report"]


@dataclass(frozen=True)
class EpisodesConfig:
    """A batch of episodes on seeded scenes.

    Attributes:
        n: number of episodes (scenes).
        seed: episode i uses seed ``seed + i`` (scene, query and search).
        object_split: object set.
        min_objects, max_objects: objects per scene, drawn per episode from the episode's seed.
        searches: grasp searches to compare on the same scenes (each scene runs once per search).
        base: the other episode settings (query, use_mask, the planner's budget and model, ...); its
            ``sim.num_objects``, ``sim.object_split`` and ``planner.search`` are set per episode.
    """

    n: int = 48
    seed: int = 0
    object_split: str = "test"
    min_objects: int = 1
    max_objects: int = 4
    searches: tuple[str, ...] = ("ucb",)
    base: EpisodeConfig = EpisodeConfig()

    def __post_init__(self) -> None:
        if self.n < 1:
            raise ConfigError(f"EpisodesConfig.n: expected >= 1, found {self.n}")
        if not 0 <= self.min_objects <= self.max_objects:
            raise ConfigError(
                f"EpisodesConfig.min_objects/max_objects: expected 0 <= min <= max, found "
                f"{self.min_objects}, {self.max_objects}"
            )
        bad = [s for s in self.searches if s not in SEARCH_METHODS]
        if bad or not self.searches:
            raise ConfigError(
                f"EpisodesConfig.searches: expected a non-empty subset of {SEARCH_METHODS}, found {self.searches}"
            )


def episode_configs(cfg: EpisodesConfig) -> list[EpisodeConfig]:
    """The episodes of a batch, in order: every scene once per search."""
    out = []
    for i in range(cfg.n):
        seed = cfg.seed + i
        k = int(np.random.default_rng([seed, 99]).integers(cfg.min_objects, cfg.max_objects + 1))
        for s in cfg.searches:
            sim = replace(cfg.base.sim, num_objects=k, object_split=cfg.object_split)
            out.append(replace(cfg.base, seed=seed, sim=sim, planner=replace(cfg.base.planner, search=s)))
    return out


def _run_one(config: EpisodeConfig) -> dict[str, Any]:
    """Top-level job for the executors: one episode → its JSON record (model loaded once per process)."""
    from rtg.pipeline.episode import run_episode
    from rtg.planning.scoring import resolve_model

    r = run_episode(config, model=resolve_model(config.planner.model)).to_dict()
    r["search"] = config.planner.search
    r["use_mask"] = config.use_mask
    return r


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The seed paper's table for a list of episode records (one search)."""
    n = len(records)
    counts = {s: int(sum(bool(r[s]) for r in records)) for s in STAGES}
    attempted = {s: int(sum(bool(r["attempted"][s]) for r in records)) for s in STAGES}
    rates, wilson, rates_attempted = {}, {}, {}
    for s in STAGES:
        rs = summarize_rate(counts[s], n)
        rates[s], wilson[s] = rs.rate, [rs.low, rs.high]
        rates_attempted[s] = counts[s] / attempted[s] if attempted[s] else None
    stage_time: dict[str, float] = {}
    for r in records:
        for k, v in r["timings"].items():
            stage_time[k] = stage_time.get(k, 0.0) + float(v) / max(n, 1)
    evals = [r["quality_evaluations"] for r in records if r["attempted"]["discovered"] and r["grasp"] is not None]
    failures: dict[str, int] = {}
    for r in records:
        if r["failed_stage"]:
            failures[r["failed_stage"]] = failures.get(r["failed_stage"], 0) + 1
    return {
        "n": n,
        "counts": counts,
        "attempted": attempted,
        "rates": rates,
        "rates_when_attempted": rates_attempted,
        "wilson95": wilson,
        "quality_evaluations_mean": float(np.mean(evals)) if evals else 0.0,
        "seconds_per_episode": stage_time.get("total", 0.0),
        "seconds_per_stage": stage_time,
        "failures": failures,
    }


def markdown_report(report: dict[str, Any]) -> str:
    """The per-component table (as in the seed slides) for every search, in Markdown."""
    lines = ["# rtg episodes", ""]
    cfg = report.get("config", {})
    lines.append(f"{report['n']} scenes, split `{cfg.get('object_split')}`, seed {cfg.get('seed')}, "
                 f"{cfg.get('min_objects')}–{cfg.get('max_objects')} objects per scene.")
    lines.append("")
    for search, s in report["by_search"].items():
        lines += [f"## search: {search}", "", "| component | k/n | rate | 95 % Wilson | rate when attempted |",
                  "| --- | --- | --- | --- | --- |"]
        names = {"discovered": "object discovery", "grasped": "robot grasping", "reached": "robot reaching"}
        for st in ("discovered", "grasped", "reached"):
            lo, hi = s["wilson95"][st]
            ra = s["rates_when_attempted"][st]
            ra_s = "—" if ra is None else f"{ra:.3f} ({s['counts'][st]}/{s['attempted'][st]})"
            k_n = f"{s['counts'][st]}/{s['n']}"
            lines.append(f"| {names[st]} | {k_n} | {s['rates'][st]:.3f} | [{lo:.3f}, {hi:.3f}] | {ra_s} |")
        lines += ["", f"quality evaluations per episode: {s['quality_evaluations_mean']:.1f}; "
                  f"seconds per episode: {s['seconds_per_episode']:.2f}", ""]
        split = ", ".join(f"{k} {v:.2f}" for k, v in s["seconds_per_stage"].items() if k != "total")
        lines += [f"seconds per stage: {split}", ""]
        if s["failures"]:
            lines += ["failures by stage: " + ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items())), ""]
    return "\n".join(lines)


def run_episodes(
    cfg: EpisodesConfig,
    out: Path | None = None,
    *,
    workers: int = 1,
    backend: str = "process",
    address: str | None = None,
    retries: int = 3,
    resume: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the batch and return the report (keys: ``n``, ``counts``, ``rates``, ``wilson95``,
    ``quality_evaluations_mean``, ``seconds_per_episode``, ``episodes``, ``by_search``, ``config``).

    The top-level ``counts``/``rates``/``wilson95`` are those of the first search in ``cfg.searches``.

    Args:
        cfg: the batch.
        out: folder for ``episodes.jsonl`` (appended as episodes finish), ``report.json`` and ``report.md``;
            None: nothing is written.
        workers: episodes run at a time, each in its own process (1: in this process).
        backend: ``"process"`` (this machine) or ``"ray"`` (a Ray cluster, ``rtg[cluster]``).
        address: the Ray cluster, ``HOST:PORT`` of its head or ``auto`` (the one ``ray start`` runs on this
            machine); None: a local Ray with ``workers`` CPUs. Records come back to this process (videos,
            ``--video``, are written on the node that ran the episode).
        retries: times an episode lost with its Ray worker or node is run again before the run stops with
            WorkerLostError (the records written until then stay; ``resume``).
        resume: skip the episodes already recorded in ``out``.
        progress: show a progress bar.
    """
    from tqdm import tqdm

    from rtg.parallel import make_executor

    jobs = episode_configs(cfg)
    done: dict[tuple[int, str], dict] = {}
    log = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        log_path = out / "episodes.jsonl"
        if resume and log_path.exists():
            for line in complete_lines(log_path):  # a torn last record is dropped: that episode runs again
                if line.strip():
                    r = json.loads(line)
                    done[(r["seed"], r["search"])] = r
        elif log_path.exists():
            log_path.unlink()
        log = log_path.open("a")
    todo = [j for j in jobs if (j.seed, j.planner.search) not in done]
    ex = make_executor(backend, workers=workers, address=address, retries=retries)
    try:
        bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc="episodes", disable=not progress)
        for _, rec in ex.imap_unordered(_run_one, todo):
            done[(rec["seed"], rec["search"])] = rec
            if log is not None:
                log.write(dumps(rec, indent=None) + "\n")
                log.flush()
            bar.update(1)
        bar.close()
    finally:
        ex.close()
        if log is not None:
            log.close()
    records = [done[(j.seed, j.planner.search)] for j in jobs]
    by_search = {s: summarize([r for r in records if r["search"] == s]) for s in cfg.searches}
    first = by_search[cfg.searches[0]]
    report = {**first, "by_search": by_search, "episodes": records,
              "config": {**asdict(cfg), "workers": workers, "backend": backend}}
    if out is not None:
        write_json(report, out / "report.json")
        (out / "report.md").write_text(markdown_report(report))
    return report
