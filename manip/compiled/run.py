"""Running the compiled loop (:mod:`manip.compiled.engine`) from Python: the desired motion,
the state between calls, and the results as the NumPy reference gives them.

:func:`run` returns every rollout's statistics and the full series of the rollouts asked for;
:func:`simulate` is :func:`manip.simulation.simulate` (every series of every rollout) on the
compiled path. numba is imported by the first call (:func:`manip.compiled.cache.load_engine`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from manip.arm import Arm, wrap_angle
from manip.compiled import layout
from manip.compiled.cache import load_engine, thread_count
from manip.compiled.plan import METRIC_CODES, TASK_PRIORITY, Plan, arm_arrays, plan_for
from manip.controllers import Controller
from manip.errors import ManipError
from manip.linalg import damped_pseudoinverse_apply
from manip.metrics import metric_function, singular_values, task_singular_values
from manip.pose import pose_jacobian
from manip.pose_tracking import PoseTask
from manip.pose_workspace import pose_inverse_kinematics
from manip.simulation import DIVERGENCE_BOUND, INTEGRATORS, Rollouts, simulated_steps
from manip.trajectories import Trajectory

#: Samples of all rollouts per call of the loop (a progress report between calls) ...
CALL_SAMPLES = 2**22
#: ... and at most this many steps per call (the desired motion of a call is computed ahead).
CALL_STEPS = 2**15


class NoKernelError(ManipError):
    """No compiled kernel implements this controller (its class, objective or secondary
    task), arm or integrator."""


def joint_references(
    arm: Arm, trajectory: Trajectory, times: np.ndarray, elbow: str, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """``q_d, q̇_d: (T, n)`` at ``times: (T,)``: :func:`manip.simulation.joint_reference` for
    many instants at once (the IK of the path, ``q̇_d = J(q_d)⁻¹ ẋ_d`` where ``J`` is regular,
    else the central difference of the IK along the path)."""
    x_desired = trajectory.position(times)
    xdot_desired = trajectory.velocity(times)
    q_desired, _ = arm.inverse_kinematics(x_desired, elbow=elbow)  # type: ignore[arg-type]
    jacobian = arm.jacobian(q_desired)
    regular = singular_values(jacobian)[..., 1] >= tolerance
    qdot_desired = np.empty_like(q_desired)
    # Only where J is regular: at an exact singularity J Jᵀ has no inverse.
    qdot_desired[regular] = damped_pseudoinverse_apply(
        jacobian[regular], xdot_desired[regular], 0.0
    )
    if not regular.all():
        irregular = times[~regular]
        step = 1e-6 * trajectory.period
        q_after, _ = arm.inverse_kinematics(trajectory.position(irregular + step), elbow=elbow)  # type: ignore[arg-type]
        q_before, _ = arm.inverse_kinematics(trajectory.position(irregular - step), elbow=elbow)  # type: ignore[arg-type]
        change = q_after - q_before
        change = np.where(arm.is_revolute, wrap_angle(change), change)
        qdot_desired[~regular] = change / (2.0 * step)
    return q_desired, qdot_desired


def pose_joint_references(
    arm: Arm, trajectory: Trajectory, task: PoseTask, times: np.ndarray, elbow: str,
    tolerance: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``q_d, q̇_d: (T, n)`` of a 3R arm at ``times: (T,)`` under a pose task:
    :func:`manip.pose_tracking.pose_joint_reference` for many instants at once (the closed-form
    pose IK on ``elbow``'s branch, ``q̇_d = J(q_d)⁻¹ (φ̇_d, ẋ_d)`` where regular, else the
    central difference of the IK along the path)."""
    branch = 0 if elbow == "up" else 1

    def ik(at: np.ndarray) -> np.ndarray:
        phi, _ = task.desired(trajectory, at)
        return pose_inverse_kinematics(arm, trajectory.position(at), phi)[0][:, branch]

    q_desired = ik(times)
    jacobian = pose_jacobian(arm, q_desired)
    regular = task_singular_values(jacobian)[:, -1] >= tolerance
    qdot_desired = np.empty_like(q_desired)
    if regular.any():
        _, rate = task.desired(trajectory, times[regular])
        target = np.concatenate([rate[:, None], trajectory.velocity(times[regular])], axis=-1)
        qdot_desired[regular] = np.linalg.solve(jacobian[regular], target[..., None])[..., 0]
    if not regular.all():
        irregular = times[~regular]
        step = 1e-6 * trajectory.period
        qdot_desired[~regular] = wrap_angle(ik(irregular + step) - ik(irregular - step)) / (
            2.0 * step
        )
    return q_desired, qdot_desired


def _references(
    arm: Arm, trajectory: Trajectory, plan: Plan, elbow: str, times: np.ndarray, dt: float,
    rk4: bool, task: PoseTask | None = None,
) -> np.ndarray:  # fmt: skip
    """``(T, 3, 4 + 2n)``: ``x_d, ẋ_d`` (and ``q_d, q̇_d``) at ``t``, ``t + Δt/2``, ``t + Δt``
    (the last two for RK4 only); ``(T, 3, 6 + 2n)`` under a pose ``task``, with ``φ_d, φ̇_d``."""
    n = arm.dof
    references = np.zeros((len(times), 3, 4 + 2 * n + (2 if task is not None else 0)))
    for stage, stage_times in enumerate((times, times + 0.5 * dt, times + dt)[: 3 if rk4 else 1]):
        references[:, stage, 0:2] = trajectory.position(stage_times)
        references[:, stage, 2:4] = trajectory.velocity(stage_times)
        if task is not None:
            phi, phidot = task.desired(trajectory, stage_times)
            references[:, stage, 4 + 2 * n] = phi
            references[:, stage, 5 + 2 * n] = phidot
        if plan.needs_joint_reference:
            q_desired, qdot_desired = (
                joint_references(arm, trajectory, stage_times, elbow, plan.tolerance)
                if task is None
                else pose_joint_references(
                    arm, trajectory, task, stage_times, elbow, plan.tolerance
                )
            )
            references[:, stage, 4 : 4 + n] = q_desired
            references[:, stage, 4 + n : 4 + 2 * n] = qdot_desired
    return references


@dataclass(frozen=True)
class CompiledRun:
    """What :func:`run` found.

    Attributes:
        samples: ``T + 1``.
        totals, counts: ``(R, ...)`` every rollout's statistics, columns named in
            :mod:`manip.compiled.engine` (``ERROR_FIRST``, ..., ``SINGULAR_STEPS``, ...).
        cycle_q, cycle_x: ``(2, R, n)``, ``(2, R, 2)`` the states at the last two cycle ends
            (``counts[:, CYCLE_ENDS]`` of them are set).
        status, diverged_at: ``(R,)`` as :class:`manip.simulation.Rollouts` has them.
        steps: ``(K,)`` the samples recorded (every ``decimation``-th).
        recorded: the series of the rollouts asked for, ``(K, S, ...)``.
        derived: ``metric``, ``yoshikawa``, ``error_norm``, ``at_limit`` of those, ``(K, S)``.
    """

    samples: int
    totals: np.ndarray
    counts: np.ndarray
    cycle_q: np.ndarray
    cycle_x: np.ndarray
    status: np.ndarray
    diverged_at: np.ndarray
    steps: np.ndarray
    recorded: Rollouts
    derived: dict[str, np.ndarray]


def run(
    arm: Arm,
    trajectory: Trajectory,
    controller: Controller,
    q_initial: np.ndarray,
    dt: float,
    duration: float,
    integrator: str = "euler",
    speed_jump: float = 5.0,
    *,
    metric: str = "isotropy",
    cycle_steps: int | None = None,
    recorded: Sequence[int] = (),
    decimation: int = 1,
    progress: Callable[[int, int], None] | None = None,
    task: PoseTask | None = None,
) -> CompiledRun:
    """Simulate every row of ``q_initial: (R, n)`` as :func:`manip.simulation.simulate_blocks`
    does, keeping the statistics of every rollout and the series of the rollouts ``recorded``
    (every ``decimation``-th sample); ``metric`` is the job's metric of ``J(q)``,
    ``cycle_steps`` the path's period in steps (``None``: no cycle statistics); ``task`` a pose
    task (None: the position). Raises :class:`NoKernelError` where no kernel fits."""
    if not dt > 0:
        raise ManipError(f"sim.dt: {dt} must be > 0")
    if not duration >= dt:
        raise ManipError(f"sim.duration: {duration} must be >= sim.dt ({dt})")
    if integrator not in INTEGRATORS:
        raise ManipError(f"sim.integrator: {integrator!r} is not one of {INTEGRATORS}")
    metric_function(metric)
    if task is None:
        controller.check(arm)
    else:
        controller.check_task(arm, task_rows=3)
    q = np.array(np.atleast_2d(q_initial), dtype=float)
    if q.shape[-1] != arm.dof:
        raise ManipError(f"q_initial: {q.shape[-1]} coordinates, arm has {arm.dof} joints")
    count, n = q.shape
    plan = plan_for(arm, controller, integrator, count, task)
    if plan is None:
        raise NoKernelError(
            f"sim.engine: no compiled kernel for controller {type(controller).__name__} "
            f"with integrator {integrator!r} on arm {arm.name or arm.joints}"
            + (" under task_space=pose" if task is not None else "")
        )
    engine = load_engine()
    steps = simulated_steps(dt, duration)
    t = np.arange(steps + 1) * dt
    elbow = getattr(controller, "elbow", "up")
    rk4 = integrator == "rk4"

    recorded = list(recorded)
    slots = np.full(count, -1, dtype=np.int64)
    slots[recorded] = np.arange(len(recorded))
    kept = steps // decimation + 1
    # Rollout-major, as the long table is: a recorded rollout's samples are contiguous.
    shape = (len(recorded), kept)
    rec_q = np.zeros((*shape, n))
    rec_qdot = np.zeros((*shape, n))
    rec_x = np.zeros((*shape, 4))
    rec_scalars = np.zeros((*shape, layout.SCALARS))
    rec_flags = np.zeros((*shape, layout.FLAGS), dtype=np.bool_)

    alive = np.ones(count, dtype=np.bool_)
    diverged_at = np.full(count, -1, dtype=np.int64)
    previous_qdot = np.zeros((count, n))
    totals, counts = layout.initial_totals(count)
    cycle_q = np.zeros((2, count, n))
    cycle_x = np.zeros((2, count, 2))
    arm_tuple = arm_arrays(arm).as_tuple()
    plan_tuple = plan.as_tuple()
    per_call = max(1, min(CALL_STEPS, CALL_SAMPLES // count))
    # Writable copies: numba compiles a read-only array (a broadcast gain) as another type.
    gains = [np.array(g, dtype=float) for g in (plan.gain, plan.null_gain, plan.secondary_gain)]
    loop = engine.loop_of(plan.law, plan.pose)
    threads = min(thread_count(), count)

    def advance(thread: int, first: int, stop: int, references: np.ndarray) -> None:
        loop(
            thread, threads, first, stop, steps, float(dt), rk4, float(speed_jump),
            DIVERGENCE_BOUND, arm_tuple, plan_tuple, *gains, references,
            METRIC_CODES[metric], cycle_steps or 0, q, alive, diverged_at, previous_qdot,
            totals, counts, cycle_q, cycle_x, slots, decimation, rec_q, rec_qdot, rec_x,
            rec_scalars, rec_flags,
        )  # fmt: skip

    with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
        for first in range(0, steps + 1, per_call):
            stop = min(first + per_call, steps + 1)
            if progress is not None:
                progress(first, steps + 1)
            references = _references(arm, trajectory, plan, elbow, t[first:stop], dt, rk4, task)
            if pool is None:
                advance(0, first, stop, references)
            else:
                calls = [pool.submit(advance, thread, first, stop, references)
                         for thread in range(threads)]  # fmt: skip
                for call in calls:
                    call.result()
    if progress is not None:
        progress(steps + 1, steps + 1)

    status = np.where(counts[:, layout.SINGULAR_STEPS] > 0, "singular", "ok").astype(object)
    status[diverged_at >= 0] = "diverged"
    status = status.astype(str)
    # The series as Rollouts has them, (K, S, ...): views of the rollout-major records.
    rec_q, rec_qdot, rec_x, rec_scalars, flags = (
        np.swapaxes(record, 0, 1) for record in (rec_q, rec_qdot, rec_x, rec_scalars, rec_flags)
    )
    near, jump = flags[..., layout.NEAR_SINGULAR], flags[..., layout.SPEED_JUMP]
    series = Rollouts(
        t=t[::decimation],
        q=rec_q,
        qdot=rec_qdot,
        x=rec_x[..., 0:2],
        x_desired=rec_x[..., 2:4],
        error=rec_x[..., 2:4] - rec_x[..., 0:2],  # rollout-major too (a ufunc keeps the order)
        sigma_min=rec_scalars[..., layout.SIGMA],
        near_singular=near,
        speed_jump=jump,
        singular=near | jump,
        status=status[recorded],
        diverged_at=diverged_at[recorded],
        secondary_error=(
            rec_scalars[..., layout.SECONDARY] if plan.law == TASK_PRIORITY else None
        ),
        **_orientation_series(rec_scalars, task is not None),
    )
    derived = {
        "metric": rec_scalars[..., layout.METRIC],
        "yoshikawa": rec_scalars[..., layout.YOSHIKAWA],
        "error_norm": rec_scalars[..., layout.ERROR_NORM],
        "at_limit": flags[..., layout.AT_LIMIT],
    }
    return CompiledRun(
        samples=steps + 1,
        totals=totals,
        counts=counts,
        cycle_q=cycle_q,
        cycle_x=cycle_x,
        status=status,
        diverged_at=diverged_at,
        steps=np.arange(0, steps + 1, decimation),
        recorded=series,
        derived=derived,
    )


def _orientation_series(scalars: np.ndarray, pose: bool) -> dict[str, np.ndarray | None]:
    """The recorded tip angle, its desired value and ``wrap(φ_d − φ)`` under a pose task (as
    :class:`manip.simulation.Rollouts` has them), else None."""
    if not pose:
        return {"orientation": None, "orientation_desired": None, "orientation_error": None}
    phi, phi_desired = scalars[..., layout.PHI], scalars[..., layout.PHI_DESIRED]
    return {
        "orientation": phi,
        "orientation_desired": phi_desired,
        "orientation_error": wrap_angle(phi_desired - phi),
    }


def simulate(
    arm: Arm,
    trajectory: Trajectory,
    controller: Controller,
    q_initial: np.ndarray,
    dt: float,
    duration: float,
    integrator: str = "euler",
    speed_jump: float = 5.0,
    progress: Callable[[int, int], None] | None = None,
    task: PoseTask | None = None,
) -> Rollouts:
    """:func:`manip.simulation.simulate` on the compiled path: every sample of every rollout."""
    count = len(np.atleast_2d(q_initial))
    return run(
        arm, trajectory, controller, q_initial, dt, duration, integrator, speed_jump,
        recorded=range(count), progress=progress, task=task,
    ).recorded  # fmt: skip
