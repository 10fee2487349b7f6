"""Impedance DMP: convergence to the goal, reproduction, goal-change invariance, orientation, bad demos."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import ConfigError, TrajectoryError
from rtg.trajectory import ImpedanceDMP, shipped_demos, synthesize_demos
from rtg.trajectory.dmp import reach_frame
from rtg.trajectory.rotations import quat_angle


@pytest.fixture(scope="module")
def demos():
    return synthesize_demos(10, 3)


def test_rests_at_goal_whatever_the_weights(rng):
    dmp = ImpedanceDMP(n_basis=20)
    x0, goal = np.array([0.3, 0.0, 0.7]), np.array([0.6, -0.1, 0.5])
    for scale in (1.0, 1e2, 1e4):
        dmp.set_weights(scale * rng.normal(size=(20, 3)))
        traj = dmp.generate(x0, goal, duration=4.0, dt=0.01, tau=1.0)
        assert np.linalg.norm(traj.x[-1] - goal) < 1e-3
        assert np.linalg.norm(traj.xd[-1]) < 1e-2
        assert np.linalg.norm(traj.x[0] - x0) == 0.0


def test_fitted_motion_ends_at_goal_at_its_duration(demos):
    dmp = ImpedanceDMP().fit(demos)
    for t, x in demos:
        traj = dmp.generate(x[0], x[-1], t[-1], 0.01)
        assert np.linalg.norm(traj.x[-1] - x[-1]) < 1e-3


def test_reproduces_each_demo_within_two_percent(demos):
    for t, x in demos:
        dmp = ImpedanceDMP(n_basis=30).fit([(t, x)])
        traj = dmp.generate(x[0], x[-1], t[-1], 0.005)
        xi = np.stack([np.interp(t, traj.t, traj.x[:, j]) for j in range(3)], axis=1)
        rmse = np.sqrt(np.mean(np.sum((xi - x) ** 2, axis=1)))
        extent = np.linalg.norm(x.max(0) - x.min(0))
        assert rmse <= 0.02 * extent
        assert dmp.fit_rmse_[0] == pytest.approx(rmse, rel=0.2)


def test_averaged_fit_reproduces_the_mean_shape(demos):
    # demos from one shape (same lift ratio) but different starts, goals and lengths: the average is that shape
    base_t, base_x = demos[0]
    same = []
    rng = np.random.default_rng(0)
    for t, x in demos[:5]:
        R = reach_frame(base_x[-1] - base_x[0])
        D0 = np.linalg.norm(base_x[-1] - base_x[0])
        canon = (base_x - base_x[0]) @ R / D0
        d = x[-1] - x[0]
        tt = np.linspace(0, t[-1], t.shape[0])
        xc = np.stack([np.interp(tt / tt[-1], base_t / base_t[-1], canon[:, j]) for j in range(3)], axis=1)
        same.append((tt, x[0] + np.linalg.norm(d) * xc @ reach_frame(d).T + rng.normal(0, 0, (t.shape[0], 3))))
    dmp = ImpedanceDMP().fit(same)
    assert np.all(dmp.fit_rmse_ <= 0.02 * dmp.extents_)
    assert dmp.n_demos_ == 5 and dmp.durations_.shape == (5,)


def test_same_shape_under_goal_change(demos):
    t, x = demos[0]
    dmp = ImpedanceDMP().fit([(t, x)])
    a = dmp.generate(x[0], x[-1], 1.2, 0.01)
    # a new start and goal: another direction and distance (includes a zero component in g − x0)
    x0b, gb = np.array([0.25, 0.1, 0.65]), np.array([0.55, 0.1, 0.5])
    b = dmp.generate(x0b, gb, 1.2, 0.01)

    def canon(traj, x0, g):
        d = g - x0
        return (traj.x - x0) @ reach_frame(d) / np.linalg.norm(d)

    np.testing.assert_allclose(canon(a, x[0], x[-1]), canon(b, x0b, gb), atol=1e-9)
    # the lift stays a lift towards world up
    assert (b.x[:, 2] - np.linspace(x0b[2], gb[2], len(b))).max() > 0.02


def test_zero_length_reach_holds_position(demos):
    dmp = ImpedanceDMP().fit(demos)
    p = np.array([0.5, 0.0, 0.5])
    traj = dmp.generate(p, p, 1.0, 0.01)
    np.testing.assert_allclose(traj.x, np.broadcast_to(p, traj.x.shape), atol=1e-12)


def test_orientation_arrives_aligned(demos):
    dmp = ImpedanceDMP().fit(demos)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    qg = np.array([0.9238795, 0.3826834, 0.0, 0.0])  # 45° about x from q0
    traj = dmp.generate([0.3, 0, 0.7], [0.5, 0.1, 0.5], 1.0, 0.01, q0=q0, q_goal=qg)
    assert quat_angle(traj.q[0], q0) < 1e-9
    assert quat_angle(traj.q[-1], qg) < 1e-6
    ang = quat_angle(traj.q[:-1], traj.q[1:])
    assert ang[0] < 1e-4 and ang[-1] < 1e-4 and ang.max() > 10 * ang[0]  # starts and ends at rest
    np.testing.assert_allclose(np.linalg.norm(traj.q, axis=1), 1.0, atol=1e-12)


def test_generate_matches_continuous_ode(demos):
    """The discrete model integrates M ẍ + C ẋ + K(x − g) = f(s): compare with scipy's ODE solver."""
    from scipy.integrate import solve_ivp

    dmp = ImpedanceDMP().fit(demos)
    x0, g, tau = np.array([0.3, 0.0, 0.7]), np.array([0.6, 0.1, 0.5]), 1.1
    M, C, K = dmp.impedance(tau)

    def rhs(t, z):
        f = dmp.forcing(dmp.phase(np.array([t]), tau), x0, g)[0]
        return np.concatenate([z[3:], (f - C * z[3:] - K * (z[:3] - g)) / M])

    sol = solve_ivp(rhs, (0, tau), np.r_[x0, 0, 0, 0], t_eval=np.linspace(0, tau, 111), rtol=1e-10, atol=1e-12)
    traj = dmp.generate(x0, g, tau, tau / 1100)
    np.testing.assert_allclose(traj.x[::10], sol.y[:3].T, atol=2e-4)


def test_expm_small_matches_scipy(rng):
    from scipy.linalg import expm

    from rtg.trajectory.dmp import expm_small

    for scale in (1e-3, 0.3, 5.0, 60.0):
        A = scale * rng.normal(size=(3, 3))
        np.testing.assert_allclose(expm_small(A), expm(A), rtol=1e-11, atol=1e-13)


def test_shipped_demos_load_and_fit():
    demos = shipped_demos()
    assert len(demos) == 10
    assert len({len(t) for t, _ in demos}) > 1  # different lengths
    dmp = ImpedanceDMP().fit(demos)
    assert np.all(np.isfinite(dmp.weights_))
    assert np.median(dmp.fit_rmse_ / dmp.extents_) < 0.05


@pytest.mark.parametrize(
    "bad, match",
    [
        ([(np.arange(5.0), np.zeros((4, 3)))], "same T"),
        ([(np.arange(5.0), np.zeros((5, 2)))], "same T"),
        ([(np.arange(1.0), np.zeros((1, 3)))], "at least 3"),
        ([(np.arange(5.0), np.full((5, 3), np.nan))], "NaN"),
        ([(np.array([0.0, 1.0, 1.0, 2.0]), np.outer(np.arange(4.0), np.ones(3)))], "increasing"),
        ([(np.arange(5.0), np.ones((5, 3)))], "coincide"),
        ([], "at least one"),
        ([np.zeros(3)], "pair"),
    ],
)
def test_bad_demos(bad, match):
    with pytest.raises(TrajectoryError, match=match):
        ImpedanceDMP().fit(bad)


def test_bad_generate_and_config(demos):
    with pytest.raises(TrajectoryError, match="not fitted"):
        ImpedanceDMP().generate(np.zeros(3), np.ones(3), 1.0, 0.01)
    dmp = ImpedanceDMP().fit(demos)
    with pytest.raises(TrajectoryError, match="duration"):
        dmp.generate(np.zeros(3), np.ones(3), 0.0, 0.01)
    with pytest.raises(TrajectoryError, match="goal"):
        dmp.generate(np.zeros(3), np.array([np.nan, 0, 0]), 1.0, 0.01)
    with pytest.raises(TrajectoryError, match="dt"):
        dmp.generate(np.zeros(3), np.ones(3), 1.0, 2.0)
    with pytest.raises(TrajectoryError, match="q0 and q_goal"):
        dmp.generate(np.zeros(3), np.ones(3), 1.0, 0.01, q0=np.array([0, 0, 0, 1.0]))
    with pytest.raises(ConfigError, match="n_basis"):
        ImpedanceDMP(n_basis=1)
    with pytest.raises(ConfigError, match="alpha_z"):
        ImpedanceDMP(alpha_z=-1.0)
