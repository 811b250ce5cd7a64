"""Behavioural tests of manip.simulation: closed-loop rates, drift, redundancy, singularities."""

import numpy as np
import pytest

from manip.arm import Arm, rp_arm, rr_arm, rrr_arm, wrap_angle
from manip.controllers import (
    Augmented,
    Command,
    DampedLeastSquares,
    JointSpace,
    NullSpace,
    Pseudoinverse,
    TaskPriority,
    TaskSpace,
)
from manip.errors import IncompatibleControllerError, ManipError
from manip.secondary import LinkAngle
from manip.simulation import STATUSES, configurations_reaching, joint_reference, simulate
from manip.trajectories import Line, circle

PI = np.pi
FLOAT_FIELDS = ("t", "q", "qdot", "x", "x_desired", "error", "sigma_min")
FLAG_FIELDS = ("near_singular", "speed_jump", "singular")


def assert_all_finite(rollouts):
    for name in FLOAT_FIELDS:
        assert np.isfinite(getattr(rollouts, name)).all(), f"non-finite values in {name}"
    assert set(rollouts.status) <= set(STATUSES)


def assert_rollouts_equal(a, b, atol=1e-12):
    for name in FLOAT_FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=atol, err_msg=name)
    for name in (*FLAG_FIELDS, "status", "diverged_at"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def select_rollout(rollouts, r):
    """Rollout ``r`` of a batch as a batch of one."""
    fields = {}
    for name in rollouts.__dataclass_fields__:
        value = getattr(rollouts, name)
        if name == "t" or value is None:
            fields[name] = value
        elif value.ndim == 1:  # status, diverged_at: (R,)
            fields[name] = value[r : r + 1]
        else:  # (T+1, R, ...)
            fields[name] = value[:, r : r + 1]
    return type(rollouts)(**fields)


def rr_start_on(path, offset=(0.0, 0.0), elbow="up"):
    """An RR configuration on ``path`` at t = 0 (IK), shifted by ``offset`` in joint space."""
    q, reachable = rr_arm().inverse_kinematics(path.position(0.0), elbow=elbow)
    assert reachable
    return q + np.asarray(offset)


def augmented_singular_setup():
    """RRR with q1 frozen at 0 by the constraint row (1, 0, 0) on a circle through (1, 0).

    With q1 = 0 the last two links (1 + 1) start at b = (1, 0); reaching b folds them
    (q3 = pi): [J; C] loses rank there while J (and C) keep full rank, an algorithmic
    singularity, at t = period / 2. The circle stays within 1.42 of b, so the links are never
    stretched.
    """
    path = circle((1.5, 0.5), np.sqrt(0.5), period=4.0, phase=PI / 4)  # starts at (2, 1)
    sub_arm = Arm("RR", (1.0, 1.0))
    q_sub, _ = sub_arm.inverse_kinematics(path.position(0.0) - np.array([1.0, 0.0]))
    return path, np.array([0.0, *q_sub])


# ---------------------------------------------------------------------- recorded quantities
def test_rollouts_shapes_and_recorded_quantities_are_consistent():
    arm = rrr_arm()
    path = circle((1.5, 0.5), 0.6, period=2.0)
    q0 = configurations_reaching(arm, path.position(0.0), 3, np.random.default_rng(0))
    controller = Pseudoinverse(gain=2.0)
    rollouts = simulate(arm, path, controller, q0 + 0.05, dt=0.02, duration=1.0, speed_jump=0.5)
    steps = 50
    assert rollouts.t.shape == (steps + 1,)
    np.testing.assert_allclose(rollouts.t, 0.02 * np.arange(steps + 1))
    assert rollouts.q.shape == rollouts.qdot.shape == (steps + 1, 3, 3)
    assert rollouts.x.shape == rollouts.x_desired.shape == rollouts.error.shape == (steps + 1, 3, 2)
    assert rollouts.sigma_min.shape == rollouts.singular.shape == (steps + 1, 3)
    assert rollouts.status.shape == rollouts.diverged_at.shape == (3,)
    np.testing.assert_array_equal(rollouts.q[0], q0 + 0.05)
    np.testing.assert_allclose(rollouts.x, arm.forward_kinematics(rollouts.q), atol=1e-14)
    np.testing.assert_allclose(
        rollouts.x_desired, np.broadcast_to(path.position(rollouts.t)[:, None], (51, 3, 2))
    )
    np.testing.assert_allclose(rollouts.error, rollouts.x_desired - rollouts.x, atol=1e-14)
    np.testing.assert_allclose(rollouts.error_norm, np.linalg.norm(rollouts.error, axis=-1))
    # Euler: q_{k+1} = q_k + dt qdot_k, and qdot_k is the controller's command at q_k.
    np.testing.assert_allclose(np.diff(rollouts.q, axis=0), 0.02 * rollouts.qdot[:-1], atol=1e-14)
    sigma = np.linalg.svd(arm.jacobian(rollouts.q), compute_uv=False)
    np.testing.assert_allclose(rollouts.sigma_min, sigma[..., 1], atol=1e-12)
    # Flags from their definitions.
    jumps = np.linalg.norm(np.diff(rollouts.qdot, axis=0), axis=-1) > 0.5
    np.testing.assert_array_equal(rollouts.speed_jump[1:], jumps)
    assert not rollouts.speed_jump[0].any()
    np.testing.assert_array_equal(rollouts.near_singular, rollouts.sigma_min < 1e-3)
    np.testing.assert_array_equal(rollouts.singular, rollouts.near_singular | rollouts.speed_jump)
    np.testing.assert_array_equal(rollouts.diverged_at, -1)


def test_simulate_rejects_invalid_arguments():
    arm, path = rr_arm(), circle((3.0, 0.0), 1.0)
    q0 = rr_start_on(path)[None]
    with pytest.raises(ManipError):
        simulate(arm, path, TaskSpace(), q0, dt=0.0, duration=1.0)
    with pytest.raises(ManipError):
        simulate(arm, path, TaskSpace(), q0, dt=0.1, duration=0.05)
    with pytest.raises(ManipError):
        simulate(arm, path, TaskSpace(), q0, dt=0.1, duration=1.0, integrator="midpoint")
    with pytest.raises(ManipError):
        simulate(arm, path, TaskSpace(), np.zeros((1, 3)), dt=0.1, duration=1.0)
    with pytest.raises(IncompatibleControllerError):
        simulate(arm, path, NullSpace(), q0, dt=0.1, duration=1.0)


def test_tracking_from_the_path_is_ok_and_accurate():
    path = circle((3.0, 1.0), 0.5, period=5.0)
    rollouts = simulate(rr_arm(), path, TaskSpace(gain=5.0), rr_start_on(path)[None], 0.01, 2.0)
    np.testing.assert_array_equal(rollouts.status, ["ok"])
    assert not rollouts.singular.any()
    assert rollouts.error_norm.max() < 2e-3  # Euler's O(dt) tracking lag


# ---------------------------------------------------------------------- closed-loop rates
@pytest.mark.parametrize("controller_class", [TaskSpace, JointSpace])
def test_closed_loop_error_decays_as_exp_minus_k_t_on_moving_circle(controller_class):
    # Two rollouts, one started on the path and one off it: their difference isolates the
    # decay of the initial error from Euler's small O(dt) tracking lag (superposition).
    arm, gain, dt = rr_arm(), 5.0, 1e-3
    path = circle((3.0, 1.0), 0.5, period=5.0)
    q0 = np.stack([rr_start_on(path), rr_start_on(path, (0.02, -0.03))])
    rollouts = simulate(arm, path, controller_class(gain=gain), q0, dt, 0.5)
    assert_all_finite(rollouts)
    if controller_class is JointSpace:
        q_desired, _ = arm.inverse_kinematics(rollouts.x_desired)
        error = q_desired - rollouts.q  # the joint error, the state of this loop
    else:
        error = rollouts.error
    steps = np.arange(rollouts.t.size)
    e0 = error[0, 1]
    # Plain: e(t) ~ e0 exp(-K t) within a few percent (Euler's rate and the tracking lag).
    plain = e0 * np.exp(-gain * rollouts.t)[:, None]
    relative = np.linalg.norm(error[:, 1] - plain, axis=-1) / np.linalg.norm(plain, axis=-1)
    assert relative.max() < 0.03
    difference = error[:, 1] - error[:, 0]
    for rate, tolerance in [
        (np.exp(-gain * rollouts.t), 0.015),  # Euler's rate exp(-K t - K^2 dt t / 2 ...)
        ((1.0 - gain * dt) ** steps, 1e-3 if controller_class is TaskSpace else 1e-9),
    ]:
        predicted = e0[None] * rate[:, None]
        relative = np.linalg.norm(difference - predicted, axis=-1)
        relative /= np.linalg.norm(predicted, axis=-1)
        assert relative.max() < tolerance
    # The exponential is visible: after 0.5 s the error is about exp(-2.5) = 8 % of e0.
    ratio = np.linalg.norm(error[-1, 1]) / np.linalg.norm(e0)
    assert ratio == pytest.approx(np.exp(-2.5), rel=0.05)


@pytest.mark.parametrize("gain_dt", [0.3, 1.0, 1.9])
def test_euler_contracts_stationary_joint_error_by_one_minus_k_dt_per_step(gain_dt):
    # A circle with an astronomically long period is a (numerically) fixed target.
    arm, dt = rr_arm(), 0.01
    path = circle((3.0, 1.0), 0.5, period=1e12)
    q0 = rr_start_on(path, (0.03, -0.02))[None]
    rollouts = simulate(arm, path, JointSpace(gain=gain_dt / dt), q0, dt, 0.3)
    q_desired, _ = arm.inverse_kinematics(rollouts.x_desired[:, 0])
    error = q_desired - rollouts.q[:, 0]
    predicted = error[0] * ((1.0 - gain_dt) ** np.arange(rollouts.t.size))[:, None]
    np.testing.assert_allclose(error, predicted, atol=1e-12)  # K dt = 1.9 alternates in sign
    assert_all_finite(rollouts)


@pytest.mark.parametrize("gain_dt", [0.3, 1.0, 1.5])
def test_euler_contracts_stationary_task_error_by_one_minus_k_dt_per_step(gain_dt):
    arm, dt = rr_arm(), 0.01
    path = circle((3.0, 1.0), 0.5, period=1e12)
    q0 = rr_start_on(path, (3e-4, -2e-4))[None]
    rollouts = simulate(arm, path, TaskSpace(gain=gain_dt / dt), q0, dt, 0.1)
    error = rollouts.error[:, 0]
    steps = np.arange(rollouts.t.size)
    predicted = error[0] * ((1.0 - gain_dt) ** steps)[:, None]
    # Exactly e_{k+1} = (1 - K dt) e_k - R_k, with R_k the Taylor remainder of FK over the
    # step dq = dt qdot: |R_k| <= max|d^2x|/2 |dq|^2 <= (3*1 + 2*2)/2 |dq|^2. As
    # |1 - K dt| <= 1, the deviation from (1 - K dt)^k e0 is at most the sum of the |R_j|.
    remainder = 3.5 * np.sum((dt * rollouts.qdot[:-1, 0]) ** 2, axis=-1)
    bound = np.concatenate([[0.0], np.cumsum(remainder)]) + 1e-15
    deviation = np.linalg.norm(error - predicted, axis=-1)
    assert np.all(deviation <= bound)
    assert bound[-1] < 2e-3 * np.linalg.norm(error[0])  # so the rate is checked to 0.2 %
    if gain_dt == 1.0:
        assert np.linalg.norm(error[1]) < 1e-3 * np.linalg.norm(error[0])  # one-step deadbeat


@pytest.mark.parametrize("controller_class", [TaskSpace, JointSpace])
def test_gain_beyond_euler_stability_limit_does_not_converge_and_stays_finite(controller_class):
    arm, dt = rr_arm(), 0.01
    path = circle((3.0, 1.0), 0.5, period=5.0)
    q0 = rr_start_on(path, (0.02, -0.03))[None]
    stable = simulate(arm, path, controller_class(gain=1.0 / dt), q0, dt, 1.0)
    unstable = simulate(arm, path, controller_class(gain=2.5 / dt), q0, dt, 1.0)
    assert_all_finite(unstable)
    e0 = unstable.error_norm[0, 0]
    assert stable.error_norm[-10:].max() < 1e-3 * e0
    # |1 - K dt| = 1.5 > 1: the error grows instead of shrinking ...
    assert unstable.error_norm[3, 0] > 2.0 * e0
    assert unstable.error_norm[-20:].min() > e0
    # ... and the run is flagged (the jittering speeds are jumps), never "ok".
    assert unstable.status[0] in ("singular", "diverged")
    assert unstable.speed_jump.any()


def test_joint_error_grows_by_one_minus_k_dt_when_unstable_until_wrapped():
    arm, dt = rr_arm(), 0.01
    path = circle((3.0, 1.0), 0.5, period=1e12)
    q0 = rr_start_on(path, (0.01, -0.005))[None]
    rollouts = simulate(arm, path, JointSpace(gain=2.5 / dt), q0, dt, 0.05)
    q_desired, _ = arm.inverse_kinematics(rollouts.x_desired[:, 0])
    error = q_desired - rollouts.q[:, 0]
    predicted = error[0] * ((-1.5) ** np.arange(6))[:, None]  # |e| = 0.08 < pi by step 5
    np.testing.assert_allclose(error, predicted, atol=1e-12)


def test_prismatic_joint_beyond_stability_limit_is_frozen_and_marked_diverged():
    # No wrapping for a prismatic joint: its error grows as 2^k until |q| passes 1e6.
    arm, dt = rp_arm(), 0.01
    path = circle((0.0, 0.0), 1.0, period=5.0)
    q0 = np.array([[0.1, 1.1], [0.1, 1.1]])
    gains = np.array([3.0 / dt, 1.0])
    rollouts = simulate(arm, path, JointSpace(gain=gains), q0, dt, 1.0)
    assert_all_finite(rollouts)
    np.testing.assert_array_equal(rollouts.status, ["diverged", "ok"])
    k = rollouts.diverged_at[0]
    assert 10 < k < 100 and rollouts.diverged_at[1] == -1
    assert np.abs(rollouts.q).max() < 1e6
    # Frozen at its last finite state, with zero commanded speed from then on.
    np.testing.assert_array_equal(
        rollouts.q[k - 1 :, 0], np.broadcast_to(rollouts.q[k - 1, 0], (101 - k + 1, 2))
    )
    np.testing.assert_array_equal(rollouts.qdot[k:, 0], 0.0)
    # The stable rollout of the same batch is unaffected.
    alone = simulate(arm, path, JointSpace(gain=1.0), q0[1:], dt, 1.0)
    np.testing.assert_allclose(rollouts.q[:, 1], alone.q[:, 0], atol=1e-14)


# ---------------------------------------------------------------------- drift of open loop
def drift_runs(count=3):
    arm = rrr_arm()
    path = circle((1.5, 0.5), 0.6, period=2.0)
    q0 = configurations_reaching(arm, path.position(0.0), 1, np.random.default_rng(1))
    return arm, path, np.repeat(q0, count, axis=0)


def test_open_loop_pseudoinverse_drifts_over_cycles_and_feedback_removes_it():
    arm, path, q0 = drift_runs()
    dt, period = 0.01, 2.0
    # Per-rollout gains: rollout 0 open loop (K = 0), rollout 1 closed loop (K = 5).
    gains = np.array([0.0, 5.0, 20.0])  # per rollout: open loop, then two closed loops
    rollouts = simulate(arm, path, Pseudoinverse(gain=gains), q0, dt, 3 * period)
    assert_all_finite(rollouts)
    cycle_ends = [round(c * period / dt) for c in (1, 2, 3)]
    errors = rollouts.error_norm[cycle_ends]  # (cycle, rollout)
    open_loop, closed_loop = errors[:, 0], errors[:, 1]
    # Open loop: Euler's error accumulates, about linearly (~0.016 per cycle here).
    assert open_loop[0] > 0.01
    assert np.all(np.diff(open_loop) > 0.01)
    assert open_loop[2] > 2.5 * open_loop[0]
    # Closed loop: bounded at Euler's O(dt / K) lag, no growth from cycle to cycle.
    assert np.all(closed_loop <= 1.1 * closed_loop[0])
    assert closed_loop[2] < 0.1 * open_loop[2]
    assert rollouts.error_norm[round(period / dt) :, 1].max() < 0.01
    lag = rollouts.error_norm[round(period / dt) :, 1:].max(axis=0)
    assert lag[1] < 0.5 * lag[0]  # a larger gain, a smaller lag


def test_open_loop_euler_drift_is_first_order_in_dt_and_rk4_is_far_smaller():
    arm, path, q0 = drift_runs()
    q0, period = q0[:1], 2.0
    drift = {}
    for integrator, dt in [("euler", 0.01), ("euler", 0.005), ("rk4", 0.02), ("rk4", 0.01)]:
        rollouts = simulate(arm, path, Pseudoinverse(gain=0.0), q0, dt, period, integrator)
        assert_all_finite(rollouts)
        drift[integrator, dt] = rollouts.error_norm[-1, 0]
    # Global error O(dt) for Euler, O(dt^4) for RK4: halving dt divides by 2 and 16.
    assert drift["euler", 0.01] / drift["euler", 0.005] == pytest.approx(2.0, rel=0.15)
    assert drift["rk4", 0.02] / drift["rk4", 0.01] == pytest.approx(16.0, rel=0.25)
    assert drift["rk4", 0.01] < 1e-6 * drift["euler", 0.01]
    assert drift["rk4", 0.01] < 1e-8


def test_rk4_tracks_more_accurately_than_euler_in_closed_loop():
    path = circle((3.0, 1.0), 0.5, period=2.0)
    q0 = rr_start_on(path)[None]
    euler = simulate(rr_arm(), path, TaskSpace(gain=2.0), q0, 0.02, 2.0, "euler")
    rk4 = simulate(rr_arm(), path, TaskSpace(gain=2.0), q0, 0.02, 2.0, "rk4")
    assert rk4.error_norm.max() < 0.01 * euler.error_norm.max()


# ---------------------------------------------------------------------- redundancy
def test_nullspace_potential_term_lowers_v_relative_to_plain_pseudoinverse():
    arm = rrr_arm()
    path = circle((1.5, 0.5), 0.6, period=2.0)
    q0 = configurations_reaching(arm, path.position(0.0), 4, np.random.default_rng(2))
    plain = simulate(arm, path, Pseudoinverse(gain=5.0), q0, 0.01, 4.0)
    projected = simulate(arm, path, NullSpace(gain=5.0, potential_gain=1.0), q0, 0.01, 4.0)
    potential = NullSpace().potential
    np.testing.assert_allclose(potential(q0), 0.5 * np.sum(q0**2, axis=-1))
    v_plain, v_projected = potential(plain.q), potential(projected.q)  # (T+1, R)
    assert np.all(v_projected.mean(axis=0) < v_plain.mean(axis=0))
    assert np.all(v_projected[-1] < v_plain[-1] - 1e-3)
    # Both track the same path equally well: the potential term is in the null space.
    assert projected.error_norm.max() < 0.02 and plain.error_norm.max() < 0.02
    np.testing.assert_array_equal(projected.status, "ok")


def test_nullspace_self_motion_at_fixed_target_descends_v_at_the_projected_gradient_rate():
    arm, dt, k0 = rrr_arm(), 0.01, 2.0
    path = circle((1.2, 0.8), 0.1, period=1e12)  # fixed target
    q0 = configurations_reaching(arm, path.position(0.0), 3, np.random.default_rng(3))
    rollouts = simulate(arm, path, NullSpace(gain=5.0, potential_gain=k0), q0, dt, 3.0)
    v = NullSpace().potential(rollouts.q)
    assert np.all(np.diff(v, axis=0) <= 1e-9)  # monotone descent along the self-motion
    # The end effector stays put up to Euler's second-order leak, corrected by the gain.
    assert rollouts.error_norm.max() < 5e-3
    # dV/dt = grad V . qdot = -k0 |N grad V|^2 (+ a tiny task term); N = v3 v3^T by SVD.
    _, _, vt = np.linalg.svd(arm.jacobian(rollouts.q[:-1]))
    along_null = np.einsum("tri,tri->tr", vt[..., 2, :], rollouts.q[:-1])
    predicted = -k0 * dt * np.sum(along_null**2, axis=0)
    np.testing.assert_allclose(v[-1] - v[0], predicted, rtol=0.03, atol=1e-5)
    assert np.all(v[-1] - v[0] < -1e-4)


def test_augmented_constraint_freezes_first_joint_and_flags_algorithmic_singularity():
    arm = rrr_arm()
    path, q0 = augmented_singular_setup()
    rows = np.array([[1.0, 0.0, 0.0]])
    dt = 0.01
    rollouts = simulate(
        arm, path, Augmented(gain=5.0, constraint=((1.0, 0.0, 0.0),)), q0[None], dt, 4.0
    )
    assert_all_finite(rollouts)
    # sigma_min reported is that of the augmented Jacobian [J; C], by numpy's SVD.
    augmented = np.concatenate(
        [arm.jacobian(rollouts.q[:, 0]), np.broadcast_to(rows, (rollouts.t.size, 1, 3))], axis=1
    )
    sigma_a = np.linalg.svd(augmented, compute_uv=False)[:, -1]
    np.testing.assert_allclose(rollouts.sigma_min[:, 0], sigma_a, atol=1e-12)
    # The singular step is flagged, half way round, and the run is marked.
    flagged = np.flatnonzero(rollouts.singular[:, 0])
    assert flagged.size > 0 and rollouts.status[0] == "singular"
    assert np.all(np.abs(rollouts.t[flagged] - 2.0) < 0.1)
    worst = np.argmin(sigma_a)
    assert sigma_a[worst] < 1e-3
    # ... an algorithmic singularity: J itself has full rank there, the last links fold.
    sigma_j = np.linalg.svd(arm.jacobian(rollouts.q[worst, 0]), compute_uv=False)
    assert sigma_j[1] > 0.3
    assert abs(abs(rollouts.q[worst, 0, 2]) - PI) < 0.05
    # Before the singularity the constraint holds exactly (q1 stays 0) and tracking is tight.
    before = rollouts.t < 1.8
    np.testing.assert_allclose(rollouts.q[before, 0, 0], 0.0, atol=1e-12)
    assert rollouts.error_norm[before].max() < 2e-3


def test_augmented_sweep_over_configurations_flags_every_rollout_on_a_wide_circle():
    # With q1 frozen the last two links start 1 from the base and reach 2, but this circle
    # passes 2.5 from every such start: each rollout must hit [J; C] losing rank.
    arm = rrr_arm()
    path = circle((0.0, 0.0), 1.5, period=4.0)
    q0 = configurations_reaching(arm, path.position(0.0), 4, np.random.default_rng(4))
    rows = np.array([[1.0, 0.0, 0.0]])
    rollouts = simulate(
        arm, path, Augmented(gain=5.0, constraint=((1.0, 0.0, 0.0),)), q0, 0.02, 4.0
    )
    assert_all_finite(rollouts)
    np.testing.assert_array_equal(rollouts.status, "singular")
    assert np.all(rollouts.singular.any(axis=0))
    jacobian = arm.jacobian(rollouts.q)  # (T+1, R, 2, 3)
    augmented = np.concatenate([jacobian, np.broadcast_to(rows, (*jacobian.shape[:2], 1, 3))], -2)
    sigma_a = np.linalg.svd(augmented, compute_uv=False)[..., -1]
    np.testing.assert_allclose(rollouts.sigma_min, sigma_a, atol=1e-12)
    assert np.all(sigma_a.min(axis=0) < 0.05)


def test_augmented_without_singularity_keeps_constraint_and_status_ok():
    arm = rrr_arm()
    q0 = np.array([0.0, 0.8, 1.2])
    start = arm.forward_kinematics(q0)
    path = circle((start[0] - 0.2, start[1]), 0.2, period=4.0)  # starts at FK(q0)
    rollouts = simulate(
        arm, path, Augmented(gain=5.0, constraint=((1.0, 0.0, 0.0),)), q0[None], 0.01, 4.0
    )
    np.testing.assert_array_equal(rollouts.status, ["ok"])
    np.testing.assert_allclose(rollouts.q[:, 0, 0], 0.0, atol=1e-12)
    assert rollouts.error_norm.max() < 2e-3


# ---------------------------------------------------------------------- batches
BATCH_CASES = {
    "task_space": (rr_arm, lambda: TaskSpace(gain=3.0)),
    "joint_space": (rr_arm, lambda: JointSpace(gain=3.0)),
    "pseudoinverse": (rrr_arm, lambda: Pseudoinverse(gain=3.0)),
    "nullspace": (rrr_arm, lambda: NullSpace(gain=3.0, potential_gain=0.5)),
    "augmented": (rrr_arm, lambda: Augmented(gain=3.0, constraint=((1.0, 0.0, 0.0),))),
    "dls": (rrr_arm, lambda: DampedLeastSquares(gain=3.0, damping=0.1)),
}


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("name", sorted(BATCH_CASES))
def test_recorded_position_is_the_forward_kinematics_of_the_recorded_state(name, integrator):
    # x is taken from the controller's command at each step's own state (RK4's intermediate
    # stages are not recorded), not recomputed afterwards.
    make_arm, make_controller = BATCH_CASES[name]
    arm = make_arm()
    path = circle((1.5, 0.5), 0.5, period=2.0)
    rng = np.random.default_rng(6)
    q0 = configurations_reaching(arm, path.position(0.0), 4, rng) + rng.normal(0, 0.3, (4, arm.dof))
    rollouts = simulate(arm, path, make_controller(), q0, 0.02, 1.0, integrator)
    np.testing.assert_allclose(rollouts.x, arm.forward_kinematics(rollouts.q), rtol=0, atol=2e-15)
    np.testing.assert_array_equal(rollouts.error, rollouts.x_desired - rollouts.x)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("name", sorted(BATCH_CASES))
def test_batch_of_rollouts_equals_each_rollout_alone(name, integrator):
    make_arm, make_controller = BATCH_CASES[name]
    arm = make_arm()
    path = circle((1.5, 0.5), 0.5, period=2.0)
    rng = np.random.default_rng(5)
    q0 = configurations_reaching(arm, path.position(0.0), 3, rng) + rng.normal(
        0, 0.05, (3, arm.dof)
    )
    batch = simulate(arm, path, make_controller(), q0, 0.02, 0.6, integrator)
    for r in range(3):
        alone = simulate(arm, path, make_controller(), q0[r : r + 1], 0.02, 0.6, integrator)
        assert_rollouts_equal(select_rollout(batch, r), alone)


def test_per_rollout_gain_array_equals_separate_scalar_runs():
    arm = rrr_arm()
    path = circle((1.5, 0.5), 0.5, period=2.0)
    q0 = configurations_reaching(arm, path.position(0.0), 1, np.random.default_rng(6)) + 0.1
    gains = np.array([0.0, 1.0, 4.0, 10.0])
    batch = simulate(arm, path, NullSpace(gain=gains), np.repeat(q0, 4, axis=0), 0.02, 1.0)
    finals = []
    for r, gain in enumerate(gains):
        alone = simulate(arm, path, NullSpace(gain=float(gain)), q0, 0.02, 1.0)
        assert_rollouts_equal(select_rollout(batch, r), alone)
        finals.append(alone.error_norm[-1, 0])
    assert finals[0] > finals[1] > finals[2] > finals[3]  # more gain, less error


# ---------------------------------------------------------------------- singularities
def singular_cases():
    rr, rr_equal, rrr = rr_arm(), Arm("RR", (1.0, 1.0)), rrr_arm()
    return {
        # Starts stretched (q2 = 0, sigma_min exactly 0) and leaves along the outer boundary.
        "rr-start-stretched": (
            rr,
            circle((4.0, 0.0), 1.0, period=4.0),
            [0.0, 0.0],
            TaskSpace(gain=5.0),
        ),
        # Starts folded on the inner boundary (q2 = pi) and follows it.
        "rr-inner-boundary": (
            rr,
            circle((0.0, 0.0), 1.0, period=4.0),
            [0.0, PI],
            TaskSpace(gain=5.0),
        ),
        # Equal links reach the base: a line through the origin, where J vanishes in rank.
        "rr-through-origin": (
            rr_equal,
            Line((-1.5, 0.0), (1.5, 0.0), period_s=4.0),
            None,
            TaskSpace(gain=5.0),
        ),
        "rr-joint-through-origin": (
            rr_equal,
            Line((-1.5, 0.0), (1.5, 0.0), period_s=4.0),
            None,
            JointSpace(gain=5.0),
        ),
        # Redundant arm leaving its fully stretched configuration.
        "rrr-start-stretched": (
            rrr,
            circle((2.0, 0.0), 1.0, period=4.0),
            [0.0, 0.0, 0.0],
            Pseudoinverse(gain=5.0),
        ),
        "rrr-nullspace-stretched": (
            rrr,
            circle((2.0, 0.0), 1.0, period=4.0),
            [0.0, 0.0, 0.0],
            NullSpace(gain=5.0),
        ),
    }


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("name", sorted(singular_cases()))
def test_paths_through_singularities_stay_finite_and_are_flagged(name, integrator):
    arm, path, q0, controller = singular_cases()[name]
    if q0 is None:
        q0, _ = arm.inverse_kinematics(path.position(0.0))
    q0 = np.asarray(q0, dtype=float)[None]
    with np.errstate(all="raise"):  # no overflow, no 0/0 on the way
        rollouts = simulate(arm, path, controller, q0, 0.01, 2.0, integrator)
    assert_all_finite(rollouts)
    assert rollouts.singular.any()
    if not isinstance(controller, JointSpace):
        # The joint-space loop never inverts J(q): its flag here is the speed jump where the
        # IK flips branch at the origin, and the lagging arm need not come within tolerance.
        assert rollouts.near_singular.any()
        assert rollouts.sigma_min.min() < controller.singular_tolerance
    else:
        assert rollouts.speed_jump.any()
    np.testing.assert_array_equal(rollouts.status, ["singular"])
    np.testing.assert_array_equal(rollouts.diverged_at, [-1])


def test_task_space_recovers_after_starting_at_a_singularity():
    arm, path, q0, controller = singular_cases()["rr-start-stretched"]
    rollouts = simulate(arm, path, controller, np.array([q0]), 0.01, 4.0, "rk4")
    assert rollouts.sigma_min[0, 0] == 0.0 and rollouts.near_singular[0, 0]
    assert not rollouts.near_singular[1:].any()
    assert rollouts.error_norm[100:].max() < 1e-3


def test_line_beyond_outer_boundary_stays_finite_and_flags_speed_jumps():
    path = Line((2.0, 0.0), (5.5, 0.0), period_s=4.0)  # 0.5 beyond the reach 5
    q0 = rr_start_on(path)[None]
    rollouts = simulate(rr_arm(), path, TaskSpace(gain=5.0), q0, 0.01, 4.0)
    assert_all_finite(rollouts)
    assert rollouts.speed_jump.any()
    np.testing.assert_array_equal(rollouts.status, ["singular"])
    assert rollouts.error_norm[200, 0] > 0.4  # the far end is out of reach
    assert np.linalg.norm(rollouts.x, axis=-1).max() <= 5.0 + 1e-12


def test_singularity_lock_at_stretched_start_with_radial_command_is_finite():
    # Stretched with the target moving radially inward: the only needed direction is the one
    # J cannot produce, the damped inverse returns zero and the arm stays put (flagged).
    path = Line((5.0, 0.0), (2.0, 0.0), period_s=4.0)
    rollouts = simulate(rr_arm(), path, TaskSpace(gain=5.0), np.array([[0.0, 0.0]]), 0.01, 2.0)
    assert_all_finite(rollouts)
    assert rollouts.near_singular.all()
    np.testing.assert_allclose(rollouts.q, 0.0, atol=1e-12)
    assert rollouts.error_norm[-1, 0] == pytest.approx(3.0, abs=1e-9)


# ---------------------------------------------------------------------- helpers
def test_joint_reference_is_ik_of_path_with_consistent_joint_velocity():
    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=5.0)
    for elbow in ("up", "down"):
        reference = joint_reference(arm, path, 0.7, 3, elbow, 1e-3)
        assert reference.q.shape == reference.qdot.shape == (3, 2)
        np.testing.assert_allclose(arm.forward_kinematics(reference.q), reference.x, atol=1e-12)
        np.testing.assert_allclose(reference.x[0], path.position(0.7))
        jacobian = arm.jacobian(reference.q[0])
        np.testing.assert_allclose(jacobian @ reference.qdot[0], path.velocity(0.7), atol=1e-12)
        # q_d(t) differentiated numerically.
        h = 1e-6
        q_plus, _ = arm.inverse_kinematics(path.position(0.7 + h), elbow=elbow)
        q_minus, _ = arm.inverse_kinematics(path.position(0.7 - h), elbow=elbow)
        np.testing.assert_allclose(reference.qdot[0], (q_plus - q_minus) / (2 * h), atol=1e-6)


@pytest.mark.parametrize("period", [1e-3, 1e4])
def test_joint_reference_by_central_differences_is_the_inverse_jacobians_rate(period):
    # A tolerance above every σ_min sends q̇_d through the central difference of the IK; at
    # these regular points it must equal J(q_d)⁻¹ ẋ_d (closed form) on either elbow, for a
    # fast and a slow path alike (the step is relative to the period).
    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=period, phase=0.3)
    t = 0.37 * period
    for elbow in ("up", "down"):
        reference = joint_reference(arm, path, t, 2, elbow, 100.0)
        q_desired, _ = arm.inverse_kinematics(path.position(t), elbow=elbow)
        np.testing.assert_array_equal(reference.q, [q_desired, q_desired])
        np.testing.assert_array_equal(reference.xdot, [path.velocity(t)] * 2)
        expected = np.linalg.solve(arm.jacobian(q_desired), path.velocity(t))
        np.testing.assert_allclose(reference.qdot, [expected, expected], rtol=1e-7)


def test_configurations_reaching_returns_distinct_solutions_on_the_target():
    arm = rrr_arm()
    target = np.array([1.2, 0.9])
    q = configurations_reaching(arm, target, 5, np.random.default_rng(7))
    assert q.shape == (5, 3)
    np.testing.assert_allclose(
        arm.forward_kinematics(q), np.broadcast_to(target, (5, 2)), atol=1e-8
    )
    assert np.all((q > -PI) & (q <= PI))
    assert len(np.unique(np.round(q, 6), axis=0)) == 5
    # The first is the damped-Newton IK from the fixed seed, every joint bent by 0.5 rad.
    first, converged = arm.inverse_kinematics_numeric(target[None], np.full((1, 3), 0.5))
    assert converged.all()
    np.testing.assert_allclose(q[0], wrap_angle(first[0]), atol=1e-12)
    rr_q = configurations_reaching(rr_arm(), np.array([3.0, 1.0]), 2, np.random.default_rng(0))
    np.testing.assert_allclose(rr_arm().forward_kinematics(rr_q), [[3.0, 1.0]] * 2, atol=1e-12)
    # The 2-DOF arm's configurations are on the asked elbow: the elbow left of the line from
    # the base to the target ("up", target × elbow > 0) or right of it.
    target = np.array([3.0, 1.0])
    for elbow, sign in (("up", 1.0), ("down", -1.0)):
        q = configurations_reaching(rr_arm(), target, 2, np.random.default_rng(0), elbow)
        np.testing.assert_allclose(rr_arm().forward_kinematics(q), [target] * 2, atol=1e-12)
        elbows = rr_arm().joint_positions(q)[:, 1]
        assert np.all(sign * (target[0] * elbows[:, 1] - target[1] * elbows[:, 0]) > 0.1)
    with pytest.raises(ManipError):
        configurations_reaching(rr_arm(), np.array([6.0, 0.0]), 1, np.random.default_rng(0))
    with pytest.raises(ManipError):
        configurations_reaching(arm, np.array([3.5, 0.0]), 2, np.random.default_rng(0))


class _RecordingGenerator:
    """A generator that keeps every array ``uniform`` draws (the IK seeds)."""

    def __init__(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)
        self.draws: list[np.ndarray] = []

    def uniform(self, low, high, size):
        draw = self._rng.uniform(low, high, size)
        self.draws.append(draw)
        return draw


def test_configurations_reaching_seeds_fill_the_limit_box_and_pi_where_unbounded():
    # The docstring's law: the random seeds are uniform over the joint limits, and over a
    # turn (-pi, pi) for a joint whose limits are infinite. Seeds drawn outside the box (a
    # limit replaced by -pi or pi) waste attempts on solutions that are then dropped, and a
    # box collapsed to pi makes every seed alike, so the configurations stop spreading over
    # the self-motion.
    arm = Arm("RRR", (1.0, 1.0, 1.0), limits=((-np.inf, np.inf), (0.2, 1.4), (-1.4, -0.2)))
    target = arm.forward_kinematics(np.array([0.3, 0.8, -0.8]))
    rng = _RecordingGenerator(3)
    q = configurations_reaching(arm, target, 12, rng)
    seeds = np.concatenate(rng.draws)
    lower = np.array([-PI, 0.2, -1.4])
    upper = np.array([PI, 1.4, -0.2])
    assert np.all((seeds >= lower) & (seeds <= upper))
    width = upper - lower
    assert np.all(seeds.min(axis=0) < lower + 0.15 * width)
    assert np.all(seeds.max(axis=0) > upper - 0.15 * width)
    assert q.shape == (12, 3)
    assert arm.within_limits(q).all()
    np.testing.assert_allclose(arm.forward_kinematics(q), [target] * 12, atol=1e-8)
    assert len(np.unique(np.round(q, 6), axis=0)) == 12
    # A target that one attempt's seeds do not serve: the second attempt draws new seeds
    # (not the first's again, which would give its configurations twice).
    target = arm.forward_kinematics(np.array([0.3, 0.7, -0.7]))
    rng = _RecordingGenerator(3)
    q = configurations_reaching(arm, target, 12, rng)
    assert len(rng.draws) >= 2
    np.testing.assert_allclose(arm.forward_kinematics(q), [target] * 12, atol=1e-8)
    assert len(np.unique(np.round(q, 6), axis=0)) == 12


def test_joint_space_tracks_a_path_along_the_singular_inner_boundary():
    # On r = 1 the RR arm (3, 2) is folded (q2 = pi) and J is singular, yet the IK moves
    # smoothly: the feedforward must follow the IK, not the min-norm inverse of J.
    result = simulate(
        rr_arm(),
        circle((0.0, 0.0), 1.0, period=4.0),
        JointSpace(gain=5.0),
        np.array([[0.0, np.pi]]),
        0.01,
        4.0,
        "rk4",
    )
    assert result.error_norm.max() < 1e-8


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("block_steps", [1, 7, 64])
def test_blocks_are_the_whole_run_to_the_last_bit(integrator, block_steps):
    from manip.simulation import simulate_blocks

    arm = rrr_arm()
    path = circle((1.5, 0.0), 0.75, period=1.0)
    q0 = configurations_reaching(arm, path.position(np.asarray(0.0)), 6, np.random.default_rng(3))
    controller = Augmented(gain=5.0, constraint=((1.0, 0.0, 0.0),))  # jitter: flagged steps
    whole = simulate(arm, path, controller, q0, 0.01, 1.5, integrator)
    blocks = list(
        simulate_blocks(arm, path, controller, q0, 0.01, 1.5, integrator, block_steps=block_steps)
    )
    assert all(len(b.t) == block_steps for b in blocks[:-1])
    for name in ["t", "q", "qdot", "x", "x_desired", "error", "sigma_min", "near_singular",
                 "speed_jump", "singular"]:  # fmt: skip
        joined = np.concatenate([getattr(b, name) for b in blocks])
        np.testing.assert_array_equal(joined, getattr(whole, name), err_msg=name)
    np.testing.assert_array_equal(blocks[-1].status, whole.status)
    np.testing.assert_array_equal(blocks[-1].diverged_at, whole.diverged_at)
    assert whole.speed_jump.any()  # the block boundaries must carry the previous command over


def test_a_rollout_is_the_same_alone_as_in_its_batch():
    """Each rollout's arithmetic does not depend on the others: re-simulating some of them
    gives their series to the last bit (what lets a job keep only some rollouts' series)."""
    arm = rrr_arm()
    path = circle((1.5, 0.0), 0.75, period=1.0)
    q0 = configurations_reaching(arm, path.position(np.asarray(0.0)), 12, np.random.default_rng(4))
    for controller in (
        Augmented(gain=5.0, constraint=((1.0, 0.0, 0.0),)),
        NullSpace(gain=5.0),
        Pseudoinverse(gain=5.0),
    ):
        whole = simulate(arm, path, controller, q0, 0.01, 1.0)
        some = [1, 5, 11]
        alone = simulate(arm, path, controller, q0[some], 0.01, 1.0)
        for name in ["q", "qdot", "x", "sigma_min", "singular"]:
            np.testing.assert_array_equal(getattr(alone, name), getattr(whole, name)[:, some])


def test_a_run_of_one_step_is_one_explicit_euler_step_by_default():
    # duration = dt is allowed (T = 1: samples at 0 and dt), and the default integrator is
    # Euler: q₁ = q₀ + Δt q̇(0, q₀), with q̇(0, q₀) = J⁻¹ (ẋ_d + K e) computed here.
    from manip.simulation import simulate_blocks

    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=5.0)
    q0 = np.array([[0.2, 1.1], [0.4, -1.3]])
    controller = Pseudoinverse(gain=4.0)
    (block,) = simulate_blocks(arm, path, controller, q0, 0.01, 0.01)
    np.testing.assert_array_equal(block.t, [0.0, 0.01])
    error = path.position(0.0) - arm.forward_kinematics(q0)
    rate = np.linalg.solve(arm.jacobian(q0), (path.velocity(0.0) + 4.0 * error)[..., None])[..., 0]
    np.testing.assert_allclose(block.qdot[0], rate, rtol=1e-12)
    np.testing.assert_allclose(block.q[1], q0 + 0.01 * rate, rtol=1e-12)


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_joint_space_follows_the_ik_of_its_own_elbow(elbow):
    # The joint reference is the IK on the controller's elbow: started on it, the rollout stays
    # on it at the IK of the path at every sample; started on the other, it is pulled over.
    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=2.0)
    other = "down" if elbow == "up" else "up"
    q0 = np.stack([arm.inverse_kinematics(path.position(0.0), elbow=e)[0] for e in (elbow, other)])
    progress = []
    run = simulate(
        arm, path, JointSpace(gain=20.0, elbow=elbow), q0, 0.01, 0.5,
        progress=lambda done, total: progress.append((done, total)),
    )  # fmt: skip
    q_desired, _ = arm.inverse_kinematics(path.position(run.t), elbow=elbow)
    np.testing.assert_allclose(run.q[:, 0], q_desired, atol=1e-3)
    np.testing.assert_allclose(run.q[-1, 1], q_desired[-1], atol=1e-3)
    # Under 200 samples the progress is reported at every one, then once at the end.
    assert progress == [(k, 51) for k in range(51)] + [(51, 51)]


@pytest.mark.parametrize("samples", [399, 401])
def test_progress_is_reported_every_samples_over_200_steps_then_at_the_end(samples):
    # (T + 1) // 200 samples apart: every sample for 399, every second one for 401.
    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=2.0)
    progress = []
    simulate(
        arm, path, Pseudoinverse(gain=5.0), np.array([[0.2, 1.1]]), 0.01, (samples - 1) * 0.01,
        progress=lambda done, total: progress.append((done, total)),
    )  # fmt: skip
    every = samples // 200
    assert progress == [(k, samples) for k in range(0, samples, every)] + [(samples, samples)]


class _FirstRolloutBroken(Pseudoinverse):
    """The pseudoinverse law, but rollout 0's command and σ_min are NaN, and no x is given."""

    def command(self, arm, q, reference):
        command = super().command(arm, q, reference)
        qdot, sigma = command.qdot.copy(), command.sigma_min.copy()
        qdot[0], sigma[0] = np.nan, np.nan
        return Command(qdot, sigma)


def test_a_non_finite_command_freezes_only_its_rollout_and_nothing_non_finite_is_kept():
    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=2.0)
    q0 = np.array([[0.2, 1.1], [0.4, -1.3]])
    run = simulate(arm, path, _FirstRolloutBroken(gain=5.0), q0, 0.01, 0.2)
    alone = simulate(arm, path, Pseudoinverse(gain=5.0), q0[1:], 0.01, 0.2)
    assert run.status.tolist() == ["diverged", "ok"] and run.diverged_at.tolist() == [0, -1]
    np.testing.assert_array_equal(run.q[:, 0], np.broadcast_to(q0[0], (21, 2)))  # frozen
    np.testing.assert_array_equal(run.qdot[:, 0], 0.0)
    np.testing.assert_array_equal(run.sigma_min[:, 0], 0.0)  # NaN is not recorded
    np.testing.assert_allclose(run.q[:, 1], alone.q[:, 0], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(run.sigma_min[:, 1], alone.sigma_min[:, 0], rtol=1e-13)
    # No x from the controller: the forward kinematics of each state.
    np.testing.assert_allclose(run.x, arm.forward_kinematics(run.q), atol=1e-12)
    assert run.secondary_error is None


def test_task_priority_records_the_norm_of_its_secondary_error_at_every_sample():
    arm = rrr_arm()
    path = circle((1.5, 0.0), 0.5, period=2.0)
    q0 = configurations_reaching(arm, path.position(np.asarray(0.0)), 3, np.random.default_rng(2))
    secondary = LinkAngle(3, (0.4,))
    run = simulate(arm, path, TaskPriority(gain=5.0, secondary=secondary), q0, 0.01, 0.3)
    expected = np.abs(secondary.error(arm, run.q)[..., 0])  # one row: the norm is |e₂|
    np.testing.assert_allclose(run.secondary_error, expected, rtol=1e-12, atol=1e-15)
    assert np.all(expected[0] > 0.01)


class _FirstRolloutRunsAway(Pseudoinverse):
    """The pseudoinverse law, but rollout 0 is commanded 10⁹ rad/s: finite, past the bound."""

    def command(self, arm, q, reference):
        command = super().command(arm, q, reference)
        qdot = command.qdot.copy()
        qdot[0] = 1e9
        return Command(qdot, command.sigma_min, command.x)


def test_a_state_past_the_divergence_bound_is_not_taken_and_marks_the_next_step():
    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=2.0)
    q0 = np.array([[0.2, 1.1], [0.4, -1.3]])
    run = simulate(arm, path, _FirstRolloutRunsAway(gain=5.0), q0, 0.01, 0.1)
    # Step 0 would reach |q| = 10⁷ > DIVERGENCE_BOUND: sample 1 is where it diverged.
    assert run.diverged_at.tolist() == [1, -1] and run.status.tolist() == ["diverged", "ok"]
    np.testing.assert_array_equal(run.q[:, 0], np.broadcast_to(q0[0], (11, 2)))
    np.testing.assert_array_equal(run.qdot[0, 0], [1e9, 1e9])  # commanded while alive
    np.testing.assert_array_equal(run.qdot[1:, 0], 0.0)


def test_simulate_joins_its_blocks_into_the_one_block_run(monkeypatch):
    import manip.simulation
    from manip.simulation import simulate_blocks

    arm = rr_arm()
    path = circle((3.0, 1.0), 0.5, period=2.0)
    q0 = np.array([[0.2, 1.1], [0.4, -1.3]])
    controller = Pseudoinverse(gain=5.0)
    (one,) = simulate_blocks(arm, path, controller, q0, 0.01, 0.3, block_steps=31)
    monkeypatch.setattr(manip.simulation, "BLOCK_SAMPLES", 14)  # blocks of 7 samples: 5 blocks
    whole = simulate(arm, path, controller, q0, 0.01, 0.3)
    for name, value in one.series().items():
        np.testing.assert_array_equal(getattr(whole, name), value, err_msg=name)
    np.testing.assert_array_equal(whole.status, one.status)
