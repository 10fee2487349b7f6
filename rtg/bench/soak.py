"""Soak test: many episodes in one process, watching memory, file descriptors and PyBullet connections.

Each episode builds and closes its own World, so a leak shows as growth of the resident set (RSS), of open
file descriptors or of PyBullet clients still connected; the report gives them after every checkpoint.
"""

from __future__ import annotations

import os
import resource
import time
from dataclasses import asdict, dataclass
from typing import Any

from rtg.errors import ConfigError
from rtg.pipeline.config import EpisodeConfig

__all__ = ["SoakConfig", "run_soak"]


@dataclass(frozen=True)
class SoakConfig:
    """Settings of :func:`run_soak`.

    Attributes:
        n: episodes.
        checkpoints: episode counts at which memory is recorded (each in [1, n]).
        seed: first episode seed; episode i uses ``seed + i``.
        num_objects: objects per scene.
        budget: grasp-search budget (quality evaluations per episode).
        search: grasp search method.
        object_split: object split of the scenes.
    """

    n: int = 200
    checkpoints: tuple[int, ...] = (50, 200)
    seed: int = 0
    num_objects: int = 3
    budget: int = 20
    search: str = "ucb"
    object_split: str = "test"

    def __post_init__(self) -> None:
        if self.n < 1 or any(c < 1 or c > self.n for c in self.checkpoints):
            raise ConfigError(f"SoakConfig: expected 1 <= checkpoints <= n, found n={self.n}, {self.checkpoints}")


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def _connected_clients(max_id: int) -> int:
    import pybullet as pb

    return sum(1 for i in range(max_id + 1) if pb.getConnectionInfo(physicsClientId=i)["isConnected"])


def run_soak(cfg: SoakConfig, *, progress: bool = True) -> dict[str, Any]:
    """Run ``cfg.n`` episodes in this process; returns the report (``checkpoints`` list, ``crashes``,
    ``episodes``: per episode its ``seed`` and whether it was ``grasped``, so that two runs pair up, ...)."""
    import pybullet as pb
    from tqdm import tqdm

    from rtg.grasp_net import QualityModel
    from rtg.pipeline.episode import run_episode
    from rtg.planning import PlannerConfig
    from rtg.sim import SimConfig

    model = QualityModel.load()
    marks, crashes, max_client = [], 0, 0
    t0 = time.perf_counter()
    grasped = 0
    episodes: list[dict[str, Any]] = []
    for i in tqdm(range(cfg.n), desc="soak", disable=not progress):
        ec = EpisodeConfig(seed=cfg.seed + i, sim=SimConfig(num_objects=cfg.num_objects, object_split=cfg.object_split),
                           planner=PlannerConfig(search=cfg.search, budget=cfg.budget))
        try:
            ok = bool(run_episode(ec, model=model).grasped)
            grasped += int(ok)
            episodes.append({"seed": cfg.seed + i, "grasped": ok})
        except Exception:  # noqa: BLE001 - run_episode must never raise; count it and go on
            crashes += 1
            episodes.append({"seed": cfg.seed + i, "grasped": False, "crashed": True})
        probe = pb.connect(pb.DIRECT)  # the next free client id tells how many were ever made
        max_client = max(max_client, probe)
        pb.disconnect(physicsClientId=probe)
        if i + 1 in cfg.checkpoints:
            marks.append({
                "episodes": i + 1,
                "rss_mb": _rss_mb(),
                "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                "open_fds": len(os.listdir("/proc/self/fd")),
                "connected_pybullet_clients": _connected_clients(max_client),
                "seconds": time.perf_counter() - t0,
            })
    first, last = marks[0], marks[-1]
    return {
        "config": asdict(cfg),
        "checkpoints": marks,
        "rss_growth_mb": last["rss_mb"] - first["rss_mb"],
        "crashes": crashes,
        "grasped": grasped,
        "seconds_per_episode": last["seconds"] / cfg.n,
        "episodes": episodes,
    }
