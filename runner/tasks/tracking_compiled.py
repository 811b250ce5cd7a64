"""The tracking task on the compiled path (``sim.engine``, :mod:`manip.compiled`).

The same passes as :func:`runner.tasks.tracking.compute`: every rollout's statistics, then the
full series of the recorded rollouts (alone, a second time, when the job has more rollouts
than it records), but each pass is one fused compiled loop that makes the samples, their
flags and the statistics together; the statistics go through
:class:`runner.tasks.tracking.RolloutStatistics`, so the summary's columns are built as the
reference builds them.
"""

from __future__ import annotations

import numpy as np

from manip.arm import Arm
from manip.compiled import CompiledRun, run, supports
from manip.compiled import layout as columns
from manip.controllers import Controller
from manip.pose import orientation_row
from manip.pose_tracking import PoseTask
from runner.specs import TrackingSpec
from runner.tasks.tracking import (
    Progress,
    RecordedRollouts,
    RolloutStatistics,
    TrackingResult,
    chosen_rollouts,
    compute,
    cycle_steps,
    initial_configurations,
    tracking_result,
)

#: ``sim.engine=auto`` compiles a job whose simulation on the reference is expected to take at
#: least this long: a compiled job's start (importing numba, loading its law's loop from the
#: cache) costs about a second more than the reference's, so a shorter job is not worth it.
AUTO_MIN_REFERENCE_SECONDS = 2.0
#: The reference's cost of a job of ``S`` samples and ``R`` rollouts, ``S (a + b R)``: ``a`` a
#: step's NumPy calls whatever the batch, ``b`` a rollout's share (benchmarks/README.md,
#: targets 4 and 10).
REFERENCE_STEP_SECONDS = 60e-6
REFERENCE_ROLLOUT_STEP_SECONDS = 0.75e-6


def reference_seconds(samples: int, rollouts: int) -> float:
    """The expected simulation time of a job on the reference path (what ``auto`` weighs)."""
    return samples * (REFERENCE_STEP_SECONDS + rollouts * REFERENCE_ROLLOUT_STEP_SECONDS)


def resolved_engine(
    engine: str, arm: Arm, controller: Controller, integrator: str, samples: int, rollouts: int,
    task: PoseTask | None = None,
) -> str:  # fmt: skip
    """``"compiled"`` or ``"reference"``: what ``sim.engine`` runs for this controller and a
    job of ``samples`` samples of ``rollouts`` rollouts (under the pose ``task`` if given).
    ``reference`` and ``compiled`` are what they say (``runner.build`` rejects ``compiled``
    where no kernel fits); ``auto`` (the default) is compiled where a kernel fits and the job
    is long enough to gain from it (:data:`AUTO_MIN_REFERENCE_SECONDS`), else the reference."""
    if engine == "reference" or not supports(arm, controller, integrator, task):
        return "reference"
    if engine == "compiled":
        return "compiled"
    expected = reference_seconds(samples, rollouts)
    return "compiled" if expected >= AUTO_MIN_REFERENCE_SECONDS else "reference"


def _run(spec: TrackingSpec, q_initial: np.ndarray, recorded, progress) -> CompiledRun:
    sim = spec.sim
    return run(
        spec.arm, spec.trajectory, spec.controller, q_initial, sim.dt, sim.duration,
        sim.integrator, sim.speed_jump, metric=spec.metric, cycle_steps=cycle_steps(spec),
        recorded=recorded, decimation=spec.recording.decimation, progress=progress,
        task=spec.pose_task,
    )  # fmt: skip


def statistics_of(spec: TrackingSpec, result: CompiledRun) -> RolloutStatistics:
    """The compiled run's totals as the :class:`RolloutStatistics` the blocks would give."""
    count = len(result.status)
    pose = spec.pose_task is not None
    statistics = RolloutStatistics(
        count, spec.arm.is_revolute, cycle_steps(spec), orientation_row(spec.arm) if pose else None
    )
    totals, counts = result.totals, result.counts
    statistics.samples = result.samples
    statistics.first["error"] = totals[:, columns.ERROR_FIRST]
    statistics.last["error"] = totals[:, columns.ERROR_LAST]
    statistics.largest["error"] = totals[:, columns.ERROR_MAX]
    statistics.sums["error_squares"] = totals[:, columns.ERROR_SQUARES]
    statistics.largest["qdot"] = totals[:, columns.QDOT_MAX]
    statistics.smallest["sigma_min"] = totals[:, columns.SIGMA_MIN]
    for name, column in (
        ("singular_steps", columns.SINGULAR_STEPS),
        ("near_singular_steps", columns.NEAR_SINGULAR_STEPS),
        ("speed_jump_steps", columns.SPEED_JUMP_STEPS),
        ("limit_steps", columns.LIMIT_STEPS),
    ):
        statistics.counts[name] = counts[:, column]
    statistics.smallest["metric"] = totals[:, columns.METRIC_MIN]
    statistics.sums["metric"] = totals[:, columns.METRIC_SUM]
    statistics.smallest["yoshikawa"] = totals[:, columns.YOSHIKAWA_MIN]
    statistics.sums["yoshikawa"] = totals[:, columns.YOSHIKAWA_SUM]
    if result.recorded.secondary_error is not None:
        statistics.first["secondary_error"] = totals[:, columns.SECONDARY_FIRST]
        statistics.last["secondary_error"] = totals[:, columns.SECONDARY_LAST]
        statistics.largest["secondary_error"] = totals[:, columns.SECONDARY_MAX]
    if pose:
        statistics.last["orientation_error"] = totals[:, columns.ORIENTATION_LAST]
        statistics.largest["orientation_error"] = totals[:, columns.ORIENTATION_MAX]
    ends = int(counts[0, columns.CYCLE_ENDS]) if count else 0  # the same for every rollout
    statistics.cycle_ends = [(result.cycle_q[i], result.cycle_x[i]) for i in range(2 - ends, 2)]
    if count and counts[0, columns.LAST_CYCLE_SINGULAR] >= 0:
        statistics.last_cycle_singular = counts[:, columns.LAST_CYCLE_SINGULAR]
    return statistics


def compute_compiled(
    spec: TrackingSpec, q_initial: np.ndarray, progress: Progress | None
) -> TrackingResult:
    """:func:`runner.tasks.tracking.compute` on the compiled path."""
    count = len(q_initial)
    limits = (spec.recording.timeseries_rollouts, spec.recording.max_rollouts)
    records_all = any(limit is None or limit >= count for limit in limits)
    passes = 1 if records_all else 2
    steps = round(spec.sim.duration / spec.sim.dt) + 1

    def first_pass(done: int, total: int) -> None:
        if progress is not None:
            progress(done, passes * total)

    first = _run(spec, q_initial, range(count) if records_all else (), first_pass)
    statistics = statistics_of(spec, first).columns()
    status = np.where(
        (statistics["limit_steps"] > 0) & (first.status != "diverged"), "joint_limit",
        first.status,
    )  # fmt: skip
    final_error = statistics["error_final"]
    in_timeseries = chosen_rollouts(final_error, spec.recording.timeseries_rollouts)
    shown = chosen_rollouts(final_error, spec.recording.max_rollouts)
    recorded_ids = sorted(set(in_timeseries) | set(shown))
    if records_all:
        everything = RecordedRollouts(list(range(count)), first.steps, first.recorded,
                                      first.derived)  # fmt: skip
        recorded = everything.subset(recorded_ids)
    else:

        def second_pass(done: int, total: int) -> None:
            if progress is not None:
                progress(steps + done, passes * steps)

        second = _run(spec, q_initial[recorded_ids], range(len(recorded_ids)), second_pass)
        recorded = RecordedRollouts(recorded_ids, second.steps, second.recorded, second.derived)
    return tracking_result(
        spec, q_initial, status, statistics, in_timeseries, shown, recorded, engine="compiled"
    )


def compute_by_engine(spec: TrackingSpec, *, progress=None) -> TrackingResult:
    """The tracking result of ``spec`` by the engine ``sim.engine`` resolves to: the compiled
    kernels (:func:`compute_compiled`) or the NumPy library (:func:`runner.tasks.tracking.
    compute`)."""
    sim = spec.sim
    samples = round(sim.duration / sim.dt) + 1
    engine = resolved_engine(
        sim.engine, spec.arm, spec.controller, sim.integrator, samples, sim.rollouts,
        spec.pose_task,
    )  # fmt: skip
    if engine == "compiled":
        return compute_compiled(spec, initial_configurations(spec), progress)
    return compute(spec, progress=progress)
