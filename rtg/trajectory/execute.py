"""Closed-loop execution of a planned reach on the simulated Panda.

At every control step t (``steps_per_control`` simulation steps, 240 Hz physics) the TCP state z = [x, ẋ] is
measured and the iLQR policy gives u_t = K_t (z − x̄_t) + k_t + ū_t (slides, eq. 7: the mean of the
linear-Gaussian controller). The impedance model M ẍ + C ẋ + K(x − x_g) = f(s) + u, driven by that u, is
integrated alongside as the virtual (reference) dynamics: its next position is the Cartesian target, which
with the planned orientation (slerp on the phase) goes through the robot's inverse kinematics to the joint
position controllers at every simulation step (:meth:`PandaRobot.follow_cartesian` with a policy callback).
When the arm tracks perfectly the model state equals the measured one and the motion is the plan; when the
arm lags, the feedback K_t (z − x̄_t) drives the reference ahead until the measured state catches up. (Using
the one-step prediction from the *measured* state as the target instead leaves the arm lagging by its own
joint-controller lag: the position part of B K is O(dt²).)

When the target moves by more than ``replan_distance`` (``target_fn``), the reach is re-planned from the
measured state to the new goal, warm-started with the remaining controls of the previous plan, over the
remaining time (at least ``min_replan_duration``). After the policy's horizon the robot settles on the
pre-grasp pose with the robot's refined IK (:meth:`PandaRobot.move_tcp`).

This module does not import :mod:`rtg.sim`: it drives any object with the ``World`` / ``PandaRobot``
interface (``world.robot``, ``world.table_id``, ``world.table_height``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from rtg.errors import ConfigError, TrajectoryError
from rtg.trajectory.dmp import ImpedanceDMP
from rtg.trajectory.reaching import Obstacles, ReachConfig, ReachPlan, plan_reach
from rtg.trajectory.rotations import normalize_quat, quat_angle

__all__ = ["ExecuteConfig", "ReachExecution", "execute_reach"]

SIM_HZ = 240.0


@dataclass(frozen=True)
class ExecuteConfig:
    """Settings of :func:`execute_reach`.

    Attributes:
        steps_per_control: simulation steps per control step (the plan's dt = steps_per_control / 240 s).
        reach: planning settings (its ``dt`` is replaced by the control step).
        settle_steps: simulation steps of the final settle on the pre-grasp pose (0: none).
        replan_distance: re-plan when the target moved more than this, m.
        min_replan_duration: shortest horizon of a re-plan, s.
        tol_pos, tol_rot: success tolerances on the final TCP pose, m and rad.
    """

    steps_per_control: int = 4
    reach: ReachConfig = field(default_factory=ReachConfig)
    settle_steps: int = 240
    replan_distance: float = 0.01
    min_replan_duration: float = 0.6
    tol_pos: float = 0.01
    tol_rot: float = float(np.deg2rad(5.0))

    def __post_init__(self) -> None:
        if not (isinstance(self.steps_per_control, int) and self.steps_per_control >= 1):
            raise ConfigError(f"ExecuteConfig.steps_per_control: expected an int ≥ 1, found {self.steps_per_control!r}")
        if not (isinstance(self.settle_steps, int) and self.settle_steps >= 0):
            raise ConfigError(f"ExecuteConfig.settle_steps: expected an int ≥ 0, found {self.settle_steps!r}")
        for name in ("replan_distance", "min_replan_duration", "tol_pos", "tol_rot"):
            if not (getattr(self, name) > 0):
                raise ConfigError(f"ExecuteConfig.{name}: expected > 0, found {getattr(self, name)!r}")

    @property
    def dt(self) -> float:
        return self.steps_per_control / SIM_HZ


@dataclass
class ReachExecution:
    """Outcome of :func:`execute_reach`.

    Attributes:
        success: final pose within tol_pos and tol_rot of the (last) pre-grasp pose, and no table contact.
        position_error: final TCP position error, m. rotation_error: final orientation error, rad.
        policy_position_error: error at the end of the policy's horizon, before the settle, m.
        table_contact: whether the robot touched the table at any control step.
        replans: number of re-plans.
        tcp: (N, 3) measured TCP positions at every control step, m.
        goal: (3,) final pre-grasp position. q_goal: (4,) final pre-grasp orientation.
        plan: the last plan executed.
    """

    success: bool
    position_error: float
    rotation_error: float
    policy_position_error: float
    table_contact: bool
    replans: int
    tcp: np.ndarray
    goal: np.ndarray
    q_goal: np.ndarray
    plan: ReachPlan


def _resample(U: np.ndarray, T: int) -> np.ndarray:
    """Controls (T0, nu) resampled to T steps (linear interpolation on normalised time)."""
    if U.shape[0] == 0:
        return np.zeros((T, U.shape[1]))
    s0 = np.linspace(0.0, 1.0, U.shape[0])
    s1 = np.linspace(0.0, 1.0, T)
    return np.stack([np.interp(s1, s0, U[:, j]) for j in range(U.shape[1])], axis=1)


def execute_reach(
    world,
    goal: np.ndarray,
    q_goal: np.ndarray,
    obstacles: Obstacles | None = None,
    config: ExecuteConfig | None = None,
    *,
    dmp: ImpedanceDMP | None = None,
    target_fn: Callable[[int], tuple[np.ndarray, np.ndarray]] | None = None,
) -> ReachExecution:
    """Plan a reach from the robot's current TCP pose and run its feedback policy in closed loop.

    Args:
        world: an ``rtg.sim.World`` (uses ``world.robot``, ``world.table_id``, ``world.table_height``).
        goal: (3,) pre-grasp TCP position, m, world frame.
        q_goal: (4,) pre-grasp orientation (x, y, z, w), Panda TCP frame convention.
        obstacles: spheres / boxes to avoid.
        config: :class:`ExecuteConfig`.
        dmp: fitted DMP (None: the shipped demonstrations' fit).
        target_fn: optional ``target_fn(control_step) -> (goal (3,), q_goal (4,))`` giving the current target
            (a moving object); a change beyond ``replan_distance`` triggers a warm-started re-plan.

    Returns:
        :class:`ReachExecution`.

    Raises:
        TrajectoryError: a bad goal (see :func:`plan_reach`) or a world without a robot.
    """
    config = config or ExecuteConfig()
    robot = getattr(world, "robot", None)
    if robot is None:
        raise TrajectoryError("execute_reach: the world has no robot (SimConfig.with_robot is False?)")
    rcfg = replace(config.reach, dt=config.dt)
    table = float(world.table_height)
    goal = np.asarray(goal, dtype=np.float64)
    q_goal = normalize_quat(q_goal, "execute_reach q_goal")
    p0, q0 = robot.tcp_pose()
    plan = plan_reach(p0, goal, obstacles, table, rcfg, q0=q0, q_goal=q_goal, dmp=dmp, xd0=robot.tcp_velocity())
    state = {"plan": plan, "t": 0, "goal": goal, "q_goal": q_goal, "replans": 0, "contact": False, "model": None}
    tcp: list[np.ndarray] = []
    total_steps = plan.result.U.shape[0]

    def policy(i: int):
        p, q = robot.tcp_pose()
        v = robot.tcp_velocity()
        tcp.append(p)
        if robot.contacts_with(world.table_id) > 0:
            state["contact"] = True
        if target_fn is not None:
            g_new, qg_new = target_fn(i)
            g_new = np.asarray(g_new, dtype=np.float64)
            if np.linalg.norm(g_new - state["goal"]) > config.replan_distance:
                old = state["plan"]
                remaining = max((total_steps - i) * config.dt, config.min_replan_duration)
                T_new = int(round(remaining / config.dt))
                warm = _resample(old.result.U[state["t"] :], T_new)
                state["plan"] = plan_reach(
                    p, g_new, obstacles, table, rcfg, q0=q, q_goal=qg_new, dmp=dmp, U0=warm, xd0=v, duration=remaining
                )
                state.update(t=0, goal=g_new, q_goal=normalize_quat(qg_new), replans=state["replans"] + 1, model=None)
        cur: ReachPlan = state["plan"]
        res = cur.result
        t = state["t"]
        if t >= res.U.shape[0]:  # horizon done (after a re-plan that outlasts the loop): hold the goal
            return state["goal"], state["q_goal"]
        u = res.control(np.r_[p, v], t)  # the policy acts on the measured TCP state
        zm = state["model"] if state["model"] is not None else np.r_[p, v]
        zm = cur.dynamics.step(zm, u, t)  # the impedance model, driven by u, is the Cartesian reference
        state["model"] = zm
        state["t"] = t + 1
        return zm[:3], cur.trajectory.q[t + 1]

    n_controls = total_steps
    placeholder = np.zeros((n_controls, 3))
    robot.follow_cartesian(placeholder, q_goal, steps_per_waypoint=config.steps_per_control, callback=policy)
    # Finish a re-planned horizon that outlasts the original one.
    extra = state["plan"].result.U.shape[0] - state["t"]
    if extra > 0:
        robot.follow_cartesian(np.zeros((extra, 3)), np.asarray(q_goal), config.steps_per_control, callback=policy)
    p_end, _ = robot.tcp_pose()
    policy_err = float(np.linalg.norm(p_end - state["goal"]))
    if config.settle_steps > 0:
        robot.move_tcp(state["goal"], state["q_goal"], max_steps=config.settle_steps)
        if robot.contacts_with(world.table_id) > 0:
            state["contact"] = True
    p_f, q_f = robot.tcp_pose()
    ep = float(np.linalg.norm(p_f - state["goal"]))
    er = float(quat_angle(q_f, state["q_goal"]))
    ok = ep <= config.tol_pos and er <= config.tol_rot and not state["contact"]
    return ReachExecution(
        success=bool(ok),
        position_error=ep,
        rotation_error=er,
        policy_position_error=policy_err,
        table_contact=bool(state["contact"]),
        replans=int(state["replans"]),
        tcp=np.array(tcp),
        goal=state["goal"],
        q_goal=state["q_goal"],
        plan=state["plan"],
    )

