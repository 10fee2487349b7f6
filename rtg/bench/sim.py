"""Simulator benchmark: render time per frame, physics steps per second, reset time.

Each speed is also given as a ratio against a baseline measured in the same run (the machines are shared and
noisy): rendering against the same ``getCameraImage`` call on an empty client (floor only), stepping against
an empty client's step rate.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from rtg.errors import ConfigError
from rtg.sim.config import SimConfig
from rtg.sim.world import World

__all__ = ["SimBenchConfig", "run_sim_benchmark"]


@dataclass(frozen=True)
class SimBenchConfig:
    """Sizes of the simulator benchmark.

    Attributes:
        scenes: number of seeded resets timed.
        frames: frames rendered per scene.
        steps: physics steps timed per scene.
        num_objects: objects per scene.
        object_split: object split of the scenes (``"train"``, ``"test"``, ``"primitives"``).
        seed: first seed; scene i uses ``seed + i``.
    """

    scenes: int = 5
    frames: int = 10
    steps: int = 480
    num_objects: int = 4
    object_split: str = "test"
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("scenes", "frames", "steps"):
            if getattr(self, name) < 1:
                raise ConfigError(f"SimBenchConfig.{name}: expected >= 1, found {getattr(self, name)}")


def _baseline(cfg: SimConfig, frames: int, steps: int) -> tuple[float, float]:
    """(render s/frame, steps/s) of an empty client with a floor, same camera."""
    import pybullet as pb
    import pybullet_data
    from pybullet_utils.bullet_client import BulletClient

    from rtg.sim.camera import Camera

    c = BulletClient(connection_mode=pb.DIRECT)
    try:
        c.loadURDF(f"{pybullet_data.getDataPath()}/plane.urdf")
        c.setGravity(0, 0, -9.81)
        cam = Camera(cfg.camera)
        t0 = time.perf_counter()
        for _ in range(frames):
            cam.render(c)
        render = (time.perf_counter() - t0) / frames
        t0 = time.perf_counter()
        for _ in range(steps):
            c.stepSimulation()
        rate = steps / (time.perf_counter() - t0)
    finally:
        c.disconnect()
    return render, rate


def run_sim_benchmark(bench: SimBenchConfig) -> dict:
    """Run the benchmark; returns a JSON-ready dict (keys documented in ``rtg bench sim --help``)."""
    cfg = SimConfig(num_objects=bench.num_objects, object_split=bench.object_split)
    world = World(cfg)
    resets, renders, rates = [], [], []
    try:
        for i in range(bench.scenes):
            t0 = time.perf_counter()
            world.reset(seed=bench.seed + i)
            resets.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            for _ in range(bench.frames):
                world.capture()
            renders.append((time.perf_counter() - t0) / bench.frames)
            t0 = time.perf_counter()
            world.step(bench.steps)
            rates.append(bench.steps / (time.perf_counter() - t0))
    finally:
        world.close()
    base_render, base_rate = _baseline(cfg, bench.frames, bench.steps)
    render_ms = 1000 * float(np.median(renders))
    steps_per_s = float(np.median(rates))
    return {
        "config": asdict(bench),
        "image": [cfg.camera.width, cfg.camera.height],
        "render_ms_per_frame": render_ms,
        "steps_per_second": steps_per_s,
        "realtime_factor": steps_per_s * cfg.time_step,
        "reset_seconds_median": float(np.median(resets)),
        "reset_seconds_max": float(np.max(resets)),
        "baseline_empty_render_ms": 1000 * base_render,
        "baseline_empty_steps_per_second": base_rate,
        "render_ratio_to_empty": render_ms / (1000 * base_render),
        "steps_ratio_to_empty": steps_per_s / base_rate,
    }
