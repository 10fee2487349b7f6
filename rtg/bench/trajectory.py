"""``rtg bench trajectory``: the slides' two comparisons, measured in one run.

(a) **Generators** on the same seeded random reaches, with and without an obstacle on the straight line:
plain DMP (the impedance DMP rolled out with u = 0), impedance DMP + iLQR (:func:`plan_reach`) and the
minimum-jerk straight line — path length, peak / mean jerk, final error, constraint violations, planning time.

(b) **Optimisers** on the same problems: rtg's iLQR, direct shooting (L-BFGS-B on U with the adjoint gradient,
:mod:`rtg.bench.trajectory_shooting`) and, when ``crocoddyl`` is importable, Crocoddyl's ``SolverDDP`` and
``SolverFDDP`` on the same LQR problem (horizon 200, 6-D state, 3-D control: the reach's impedance model with
the tracking cost). Times are medians over ``repeats`` solves in this process; the headline figure is the
default iLQR / Crocoddyl-DDP time ratio ``optimisers.lqr.ratio_ilqr_to_crocoddyl_ddp``, with Tassa's μ = 1
schedule (``ilqr_tassa``) alongside. On the constrained reaches: iLQR ms per iteration and final costs of iLQR
and shooting.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from rtg.bench.trajectory_shooting import solve_shooting
from rtg.errors import ConfigError
from rtg.jsonio import write_json as _write_json
from rtg.trajectory.demos import minimum_jerk
from rtg.trajectory.ilqr import ILQR, ILQRConfig
from rtg.trajectory.metrics import trajectory_metrics
from rtg.trajectory.reaching import Obstacles, ReachConfig, build_reach_problem, default_dmp, plan_reach

__all__ = ["TrajectoryBenchConfig", "run_benchmark", "sample_reaches", "sim_reach_success", "write_json"]

HOME = np.array([0.30, 0.0, 0.70])


@dataclass(frozen=True)
class TrajectoryBenchConfig:
    """Settings of :func:`run_benchmark`.

    Attributes:
        n_reaches: random reaches per condition (with / without obstacle).
        seed: seed of the reaches.
        repeats: timed solves per optimiser on the LQR problem (median reported).
        lqr_horizon: horizon of the LQR comparison, steps.
        use_crocoddyl: compare with Crocoddyl when importable.
        plot_dir: where to write PNG plots (None: no plots).
        sim_reaches: closed-loop reaches on the simulated Panda (0: skip; needs rtg.sim).
    """

    n_reaches: int = 20
    seed: int = 0
    repeats: int = 5
    lqr_horizon: int = 200
    use_crocoddyl: bool = True
    plot_dir: str | None = None
    sim_reaches: int = 0

    def __post_init__(self) -> None:
        for name in ("n_reaches", "repeats", "lqr_horizon"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ConfigError(f"TrajectoryBenchConfig.{name}: expected an int ≥ 1, found {v!r}")
        if not isinstance(self.sim_reaches, int) or self.sim_reaches < 0:
            raise ConfigError(f"TrajectoryBenchConfig.sim_reaches: expected an int ≥ 0, found {self.sim_reaches!r}")


def sample_reaches(n: int, rng: np.random.Generator, with_obstacle: bool) -> list[dict]:
    """n random reaches from near the home TCP to pre-grasp points over the object workspace.

    With an obstacle: a sphere of radius 4–7 cm centred on the straight line at 40–60 % of the way.
    """
    out = []
    for _ in range(n):
        x0 = HOME + rng.uniform(-0.03, 0.03, 3)
        goal = np.array([rng.uniform(0.42, 0.68), rng.uniform(-0.18, 0.18), 0.40 + rng.uniform(0.08, 0.14)])
        obs = None
        if with_obstacle:
            c = x0 + rng.uniform(0.4, 0.6) * (goal - x0)
            obs = Obstacles.spheres([c], [rng.uniform(0.04, 0.07)])
        out.append({"x0": x0, "goal": goal, "obstacles": obs})
    return out


def _median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def _summ(rows: list[dict]) -> dict[str, float]:
    keys = rows[0].keys()
    s = {}
    for k in keys:
        v = np.array([r[k] for r in rows], dtype=float)
        s[k + "_mean"] = float(v.mean())
        s[k + "_max"] = float(v.max())
    s["violation_rate"] = float(np.mean([r["violated"] for r in rows]))
    return s


def _generators(reaches: list[dict], cfg: ReachConfig, table: float) -> tuple[dict, list]:
    dmp = default_dmp()
    rows = {"plain_dmp": [], "dmp_ilqr": [], "min_jerk": []}
    ms_per_iter, examples = [], []
    for r in reaches:
        x0, goal, obs = r["x0"], r["goal"], r["obstacles"]
        _, _, _, cons = build_reach_problem(x0, goal, obs, table, cfg, dmp=dmp)
        t0 = time.perf_counter()
        ref = dmp.generate(x0, goal, cfg.duration, cfg.dt)
        t_dmp = time.perf_counter() - t0
        t0 = time.perf_counter()
        plan = plan_reach(x0, goal, obs, table, cfg, dmp=dmp)
        t_ilqr = time.perf_counter() - t0
        ms_per_iter.append(1e3 * plan.result.solve_time / max(plan.result.n_backward, 1))
        t0 = time.perf_counter()
        t = np.arange(cfg.horizon + 1) * cfg.dt
        mj, *_ = minimum_jerk(x0, goal, t, cfg.duration)
        t_mj = time.perf_counter() - t0
        runs = (("plain_dmp", ref.x, t_dmp), ("dmp_ilqr", plan.trajectory.x, t_ilqr), ("min_jerk", mj, t_mj))
        for name, x, tp in runs:
            m = trajectory_metrics(x, cfg.dt, goal, cons)
            m["planning_time_ms"] = 1e3 * tp
            rows[name].append(m)
        examples.append(
            {"x0": x0, "goal": goal, "obs": obs, "plain_dmp": ref.x, "dmp_ilqr": plan.trajectory.x, "min_jerk": mj}
        )
    summary = {k: _summ(v) for k, v in rows.items()}
    summary["dmp_ilqr"]["ms_per_iteration_median"] = float(np.median(ms_per_iter))
    summary["dmp_ilqr"]["ms_per_iteration_max"] = float(np.max(ms_per_iter))
    return summary, examples


def _crocoddyl_solvers(dyn, cost, x0: np.ndarray, T: int, repeats: int) -> dict:
    import crocoddyl

    nx, nu = dyn.nx, dyn.nu
    Q, R, Qf = cost.Q, cost.R, cost.Qf
    xr = np.broadcast_to(cost.x_ref, (T + 1, nx))
    N = np.zeros((nx, nu))
    running = [
        crocoddyl.ActionModelLQR(dyn.A[0], dyn.B[0], Q, R, N, dyn.c[t], -Q @ xr[t], np.zeros(nu)) for t in range(T)
    ]
    terminal = crocoddyl.ActionModelLQR(dyn.A[0], dyn.B[0], Qf, R, N, np.zeros(nx), -Qf @ xr[T], np.zeros(nu))
    problem = crocoddyl.ShootingProblem(x0, running, terminal)
    if hasattr(problem, "nthreads"):
        problem.nthreads = 1
    out = {"version": getattr(crocoddyl, "__version__", "unknown")}
    U0 = np.zeros((T, nu))
    X0 = dyn.rollout(x0, U0)
    for name in ("SolverDDP", "SolverFDDP"):
        solver = getattr(crocoddyl, name)(problem)

        def run(solver=solver):
            solver.solve(list(X0), list(U0), 100, True, 1e-9)
            return solver

        t, s = _median_time(run, repeats)
        X, U = np.array(s.xs), np.array(s.us)
        out[name] = {"time_ms": 1e3 * t, "iterations": int(s.iter), "cost": float(cost.value(X, U))}
    return out


def _optimisers(cfg: TrajectoryBenchConfig, reach_cfg: ReachConfig, obstacle_reaches: list[dict], table: float) -> dict:
    dmp = default_dmp()
    dt = 0.01
    T = cfg.lqr_horizon
    lqr_cfg = ReachConfig(duration=T * dt, dt=dt)
    x0, goal = HOME, np.array([0.60, 0.10, 0.50])
    dyn, _, _, _ = build_reach_problem(x0, goal, None, table, lqr_cfg, dmp=dmp)
    from rtg.trajectory.costs import QuadraticCost

    ref = dmp.generate(x0, goal, T * dt, dt)
    x_ref = np.concatenate([ref.x, ref.xd], axis=1)
    x_ref[-1] = np.r_[goal, 0, 0, 0]
    cost = QuadraticCost(
        np.diag([lqr_cfg.w_track] * 3 + [0.0] * 3),
        lqr_cfg.w_u * np.eye(3),
        np.diag([lqr_cfg.w_goal_pos] * 3 + [lqr_cfg.w_goal_vel] * 3),
        x_ref=x_ref,
    )
    # perturb the start so that the problem is not already solved by u = 0
    z0 = np.r_[x0 + np.array([0.02, -0.03, 0.01]), 0.1, 0.0, -0.1]
    out: dict = {"lqr": {"horizon": T, "nx": 6, "nu": 3}}
    lqr = out["lqr"]
    # "ilqr": the default config (μ starts at 0, as Crocoddyl's reg_min start); "ilqr_tassa": Tassa's μ = 1 start.
    for name, icfg in (("ilqr", ILQRConfig()), ("ilqr_tassa", ILQRConfig(mu_init=1.0))):
        solver = ILQR(dyn, cost, T, icfg)
        t, res = _median_time(lambda solver=solver: solver.solve(z0), cfg.repeats)
        lqr[name] = {
            "time_ms": 1e3 * t,
            "iterations": res.iterations,
            "backward_passes": res.n_backward,
            "ms_per_backward_pass": 1e3 * t / res.n_backward,
            "mu_init": icfg.mu_init,
            "cost": res.cost,
            "converged": res.converged,
        }
    t, sh = _median_time(lambda: solve_shooting(dyn, cost, T, z0), max(1, min(cfg.repeats, 3)))
    lqr["shooting_lbfgsb"] = {
        "time_ms": 1e3 * t,
        "iterations": sh.iterations,
        "cost": sh.cost,
        "converged": sh.converged,
    }
    lqr["crocoddyl"] = None
    if cfg.use_crocoddyl:
        try:
            lqr["crocoddyl"] = _crocoddyl_solvers(dyn, cost, z0, T, cfg.repeats)
        except ImportError:
            lqr["crocoddyl"] = None
    if lqr["crocoddyl"]:
        c = lqr["crocoddyl"]
        # headline: default iLQR time / Crocoddyl SolverDDP time, same problem, same process (issue: ≤ 10, aim 5)
        lqr["ratio_ilqr_to_crocoddyl_ddp"] = lqr["ilqr"]["time_ms"] / c["SolverDDP"]["time_ms"]
        lqr["ratio_ilqr_to_crocoddyl_fddp"] = lqr["ilqr"]["time_ms"] / c["SolverFDDP"]["time_ms"]
        lqr["ratio_ilqr_tassa_to_crocoddyl_ddp"] = lqr["ilqr_tassa"]["time_ms"] / c["SolverDDP"]["time_ms"]
        lqr["ratio_ilqr_tassa_to_crocoddyl_fddp"] = lqr["ilqr_tassa"]["time_ms"] / c["SolverFDDP"]["time_ms"]
    # constrained reaches: one penalty round, the same problem for both optimisers
    rows = []
    for r in obstacle_reaches:
        d, cst, _, _ = build_reach_problem(r["x0"], r["goal"], r["obstacles"], table, reach_cfg, dmp=dmp)
        Tr = d.c.shape[0]
        zr = np.r_[r["x0"], 0, 0, 0]
        res = ILQR(d, cst, Tr, reach_cfg.ilqr).solve(zr)
        shr = solve_shooting(d, cst, Tr, zr, max_iterations=3000)
        rows.append(
            {
                "ilqr_cost": res.cost,
                "ilqr_ms": 1e3 * res.solve_time,
                "ilqr_ms_per_iteration": 1e3 * res.solve_time / max(res.n_backward, 1),
                "ilqr_iterations": res.iterations,
                "shooting_cost": shr.cost,
                "shooting_ms": 1e3 * shr.solve_time,
                "shooting_iterations": shr.iterations,
            }
        )
    out["constrained"] = {
        "n": len(rows),
        "horizon": reach_cfg.horizon,
        **{k + "_median": float(np.median([r[k] for r in rows])) for k in rows[0]},
        "shooting_over_ilqr_cost_median": float(np.median([r["shooting_cost"] / r["ilqr_cost"] for r in rows])),
        "ilqr_ms_per_iteration_max": float(np.max([r["ilqr_ms_per_iteration"] for r in rows])),
    }
    return out


def sim_reach_success(n: int, seed: int = 0) -> dict:
    """Closed-loop reaches on the simulated Panda from home to random pre-grasp poses (no settle phase).

    Targets: x ~ U(0.40, 0.70), y ~ U(−0.20, 0.20), z = table + U(0.08, 0.15) m, top-down orientation with a
    random yaw in [−90°, 90°]. Success: final TCP within 1 cm and 5° of the target and no table contact.
    """
    from rtg.sim import SimConfig, World
    from rtg.trajectory.execute import ExecuteConfig, execute_reach

    rng = np.random.default_rng(seed)
    cfg = ExecuteConfig(settle_steps=0)
    pos, rot, ok, contact = [], [], [], []
    world = World(SimConfig(num_objects=0))
    try:
        world.reset(seed=seed)
        for _ in range(n):
            world.robot.home()
            z = world.table_height + rng.uniform(0.08, 0.15)
            goal = np.array([rng.uniform(0.40, 0.70), rng.uniform(-0.20, 0.20), z])
            yaw = rng.uniform(-np.pi / 2, np.pi / 2)
            ex = execute_reach(world, goal, np.array([np.cos(yaw / 2), np.sin(yaw / 2), 0.0, 0.0]), config=cfg)
            pos.append(ex.position_error)
            rot.append(np.rad2deg(ex.rotation_error))
            ok.append(ex.success)
            contact.append(ex.table_contact)
    finally:
        world.close()
    return {
        "n": n,
        "success_rate": float(np.mean(ok)),
        "position_error_m_max": float(np.max(pos)),
        "position_error_m_median": float(np.median(pos)),
        "rotation_error_deg_max": float(np.max(rot)),
        "table_contacts": int(np.sum(contact)),
    }


def _plots(plot_dir: Path, examples: list[dict], optim: dict) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_dir.mkdir(parents=True, exist_ok=True)
    files = []
    ex = examples[0]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for name, style in (("plain_dmp", "--"), ("dmp_ilqr", "-"), ("min_jerk", ":")):
        x = ex[name]
        s = np.linalg.norm(x[:, :2] - ex["x0"][:2], axis=1)
        axes[0].plot(s, x[:, 2], style, label=name)
        axes[1].plot(np.arange(len(x)) * 0.01, np.linalg.norm(np.gradient(x, 0.01, axis=0), axis=1), style, label=name)
    if ex["obs"] is not None:
        c, r = ex["obs"].centres[0], ex["obs"].radii[0]
        sc = np.linalg.norm(c[:2] - ex["x0"][:2])
        axes[0].add_patch(plt.Circle((sc, c[2]), r, color="grey", alpha=0.4))
    axes[0].axhline(0.40, color="k", lw=0.8)
    axes[0].set_xlabel("horizontal distance from start (m)")
    axes[0].set_ylabel("z (m)")
    axes[0].set_aspect("equal")
    axes[0].legend()
    axes[1].set_xlabel("t (s)")
    axes[1].set_ylabel("speed (m/s)")
    fig.suptitle("Three trajectory generators on one reach with an obstacle")
    fig.tight_layout()
    p = plot_dir / "trajectory_generators.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files.append(str(p))
    lqr = optim["lqr"]
    names = ["ilqr", "ilqr_tassa", "shooting_lbfgsb"]
    times = [lqr[n]["time_ms"] for n in names]
    if lqr.get("crocoddyl"):
        names += ["crocoddyl DDP", "crocoddyl FDDP"]
        times += [lqr["crocoddyl"]["SolverDDP"]["time_ms"], lqr["crocoddyl"]["SolverFDDP"]["time_ms"]]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.barh(names, times)
    ax.set_xscale("log")
    ax.set_xlabel(f"solve time (ms), LQR horizon {lqr['horizon']}, 6-D state, 3-D control")
    fig.tight_layout()
    p = plot_dir / "trajectory_optimisers.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files.append(str(p))
    return files


def run_benchmark(config: TrajectoryBenchConfig | None = None) -> dict:
    """Run both comparisons; returns the JSON-ready report (keys documented in ``rtg bench trajectory --help``)."""
    config = config or TrajectoryBenchConfig()
    rng = np.random.default_rng(config.seed)
    reach_cfg = ReachConfig()
    table = 0.40
    free = sample_reaches(config.n_reaches, rng, with_obstacle=False)
    blocked = sample_reaches(config.n_reaches, rng, with_obstacle=True)
    default_dmp()  # fit once, outside the timings
    gen_free, _ = _generators(free, reach_cfg, table)
    gen_obs, examples = _generators(blocked, reach_cfg, table)
    optim = _optimisers(config, reach_cfg, blocked, table)
    report = {
        "config": asdict(config),
        "reach_config": {"duration_s": reach_cfg.duration, "dt_s": reach_cfg.dt, "horizon": reach_cfg.horizon},
        "generators": {"no_obstacle": gen_free, "obstacle": gen_obs},
        "optimisers": optim,
    }
    if config.sim_reaches:
        report["sim_reaches"] = sim_reach_success(config.sim_reaches, config.seed)
    if config.plot_dir:
        report["plots"] = _plots(Path(config.plot_dir), examples, optim)
    return report


def write_json(report: dict, path: str | Path) -> None:
    """Write the report as strict JSON atomically, keys sorted (:func:`rtg.jsonio.write_json`)."""
    _write_json(report, path, sort_keys=True)
