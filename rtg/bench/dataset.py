"""``rtg bench dataset``: generation throughput (1 vs 2 workers), label sanity, physics vs metric agreement.

Throughput is labelled grasps per second per core, everything included (scene reset and settling,
rendering, sampling, collision checks, labels, crops), measured on the SAME shards with one worker (in this
process) and with two (a warm process pool), in the same run. Scaling efficiency = rate(2) / (2 · rate(1)).
The machine these figures come from may be shared with other jobs: the JSON records the load average
before and after, and a busy machine lowers the 2-worker figure.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from rtg.errors import ConfigError
from rtg.grasp_net.generate import TIMING_KEYS, GenerateConfig, ShardResult, generate_shard, shard_specs

__all__ = ["DatasetBenchConfig", "run_dataset_benchmark"]


@dataclass(frozen=True)
class DatasetBenchConfig:
    """What ``rtg bench dataset`` measures.

    Attributes:
        generate: the generation config of the timed shards (``physics`` is ignored there).
        physics_objects: objects of a separate run with the physics label, for the confusion table (0 = none).
        physics_grasps_per_image: grasps per image in that run.
        workers: worker counts compared (the first is the baseline).
        repeats: timed rounds, interleaved across worker counts; the best (shortest) round of each counts,
            which filters out other jobs on a shared machine.
    """

    generate: GenerateConfig = GenerateConfig(num_objects=8, poses_per_object=2, cameras_per_pose=1,
                                              grasps_per_image=60)
    physics_objects: int = 0
    physics_grasps_per_image: int = 20
    workers: tuple[int, ...] = (1, 2)
    repeats: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.generate, GenerateConfig):
            raise ConfigError(f"DatasetBenchConfig.generate: expected a GenerateConfig, found {self.generate!r}")
        if not isinstance(self.physics_objects, int) or self.physics_objects < 0:
            raise ConfigError(
                f"DatasetBenchConfig.physics_objects: expected an int >= 0, found {self.physics_objects!r}"
            )
        if not isinstance(self.physics_grasps_per_image, int) or self.physics_grasps_per_image < 1:
            raise ConfigError("DatasetBenchConfig.physics_grasps_per_image: expected an int >= 1")
        if not self.workers or any(not isinstance(w, int) or w < 1 for w in self.workers) or self.workers[0] != 1:
            raise ConfigError(f"DatasetBenchConfig.workers: expected ints >= 1 starting with 1, found {self.workers!r}")
        if not isinstance(self.repeats, int) or self.repeats < 1:
            raise ConfigError(f"DatasetBenchConfig.repeats: expected an int >= 1, found {self.repeats!r}")


def _warm(_: int) -> int:
    """Import and cache what a shard needs, then wait a little so every worker of the pool takes one."""
    from rtg.sim.objects import list_assets

    list_assets("train")
    list_assets("test")
    time.sleep(0.5)
    return os.getpid()


def _timed_runs(specs, workers: tuple[int, ...], repeats: int) -> dict[int, tuple[list[float], list[ShardResult]]]:
    """Time the same shards with each worker count, ``repeats`` rounds interleaved (one warm pool per count)."""
    from rtg.parallel import make_executor

    executors = {w: make_executor("process", w) for w in workers}
    out: dict[int, tuple[list[float], list[ShardResult]]] = {w: ([], []) for w in workers}
    try:
        for w, ex in executors.items():
            if w > 1:
                list(ex.imap_unordered(_warm, list(range(w))))
        for _ in range(repeats):
            for w, ex in executors.items():
                t0 = time.perf_counter()
                results: list[ShardResult | None] = [None] * len(specs)
                for i, r in ex.imap_unordered(generate_shard, specs):
                    results[i] = r
                out[w][0].append(time.perf_counter() - t0)
                out[w][1][:] = results  # type: ignore[assignment]
        return out
    finally:
        for ex in executors.values():
            ex.close()


def run_dataset_benchmark(config: DatasetBenchConfig | None = None) -> dict[str, Any]:
    """Run the benchmark.

    Returns:
        JSON-ready dict: ``grasps`` (labelled grasps per run), ``seconds_all_rounds``, ``seconds`` (best round) /
        ``grasps_per_second`` /
        ``grasps_per_second_per_core`` per worker count, ``scaling_efficiency`` (rate(W)/(W·rate(1)) for each
        W > 1), ``grasps_per_cpu_second`` (per worker count, from the jobs' CPU time: the per-core rate without
        the other jobs of a shared machine; equal counts mean no per-grasp parallel overhead),
        ``identical_across_workers``, ``positive_rate`` (robust ε > 0.002), ``positive_rate_by_source``
        (random / antipodal), ``collision_rate``, ``time_fraction`` (share of a shard's time per stage, one
        worker), ``seconds_per_grasp_by_stage``, ``loadavg_before``/``_after``, ``cpu_count``, ``config``, and
        with ``physics_objects`` > 0 ``physics`` (confusion table of ``grasp_success`` against the robust
        label, ``agreement``, the physics label's positive rate and seconds per grasp).
    """
    from rtg.grasp_net.format import DEFAULT_METRIC_THRESH

    cfg = config if config is not None else DatasetBenchConfig()
    gen = dataclasses.replace(cfg.generate, physics=False)
    specs = shard_specs(gen)
    load_before = os.getloadavg()
    generate_shard(specs[0])  # warm this process's caches (asset list, meshes)
    out: dict[str, Any] = {"cpu_count": os.cpu_count(), "loadavg_before": list(load_before)}
    timed = _timed_runs(specs, cfg.workers, cfg.repeats)
    runs = {w: (min(ts), rs) for w, (ts, rs) in timed.items()}
    base_t, base = runs[1]
    n = sum(r.counts["grasps"] for r in base)
    out["grasps"] = n
    out["shards"] = len(specs)
    out["repeats"] = cfg.repeats
    out["seconds_all_rounds"] = {str(w): ts for w, (ts, _) in timed.items()}
    out["seconds"] = {str(w): t for w, (t, _) in runs.items()}
    out["grasps_per_second"] = {str(w): n / t for w, (t, _) in runs.items()}
    out["grasps_per_second_per_core"] = {str(w): n / t / w for w, (t, _) in runs.items()}
    out["grasps_per_cpu_second"] = {str(w): n / sum(r.cpu_seconds for r in rs) for w, (_, rs) in runs.items()}
    out["scaling_efficiency"] = {str(w): (n / t) / (w * n / base_t) for w, (t, _) in runs.items() if w > 1}
    out["identical_across_workers"] = all(
        all(np.array_equal(a.arrays[k], b.arrays[k]) for k in a.arrays)
        for w, (_, rs) in runs.items() for a, b in zip(base, rs)
    )
    rfc = np.concatenate([r.arrays["robust_ferrari_canny"] for r in base])
    src = np.concatenate([r.row_source for r in base])
    pos = rfc > DEFAULT_METRIC_THRESH
    out["positive_rate"] = float(pos.mean()) if n else 0.0
    out["positive_rate_by_source"] = {
        name: (float(pos[src == s].mean()) if np.any(src == s) else None)
        for s, name in ((0, "random"), (1, "antipodal"))
    }
    out["rows_by_source"] = {"random": int(np.sum(src == 0)), "antipodal": int(np.sum(src == 1))}
    out["ferrari_canny_positive_rate"] = float(np.mean(np.concatenate([r.arrays["ferrari_canny"] for r in base])
                                                       > DEFAULT_METRIC_THRESH))
    out["force_closure_rate"] = float(np.mean(np.concatenate([r.arrays["force_closure"] for r in base])))
    out["collision_rate"] = sum(r.counts["collisions"] for r in base) / max(n, 1)
    stage = {k: sum(r.timings[k] for r in base) for k in TIMING_KEYS if k != "physics"}
    total = sum(stage.values())
    out["time_fraction"] = {k: v / total for k, v in stage.items()}
    out["seconds_per_grasp_by_stage"] = {k: v / max(n, 1) for k, v in stage.items()}
    out["config"] = gen.to_json_dict()
    if cfg.physics_objects > 0:
        pcfg = dataclasses.replace(gen, physics=True, num_objects=cfg.physics_objects,
                                   grasps_per_image=cfg.physics_grasps_per_image, seed=gen.seed + 1)
        t0 = time.perf_counter()
        prs = [generate_shard(s) for s in shard_specs(pcfg)]
        dt = time.perf_counter() - t0
        metric = np.concatenate([r.arrays["robust_ferrari_canny"] for r in prs]) > DEFAULT_METRIC_THRESH
        phys = np.concatenate([r.arrays["grasp_success"] for r in prs]).astype(bool)
        m = len(phys)
        table = {
            "physics1_metric1": int(np.sum(phys & metric)), "physics1_metric0": int(np.sum(phys & ~metric)),
            "physics0_metric1": int(np.sum(~phys & metric)), "physics0_metric0": int(np.sum(~phys & ~metric)),
        }
        out["physics"] = {
            "grasps": m, "confusion": table, "agreement": float(np.mean(phys == metric)) if m else None,
            "physics_positive_rate": float(phys.mean()) if m else None,
            "metric_positive_rate": float(metric.mean()) if m else None,
            "seconds": dt, "seconds_per_grasp_physics": sum(r.timings["physics"] for r in prs) / max(m, 1),
            "config": pcfg.to_json_dict(),
        }
    out["loadavg_after"] = list(os.getloadavg())
    return out
