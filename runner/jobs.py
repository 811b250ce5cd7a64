"""The two kinds of job. Each takes a composed config and an output directory, computes with
:mod:`manip`, and writes ``run.rrd``, ``summary.parquet`` and a long table.

They do not depend on Hydra's runtime state, so tests can call them on a config from
``compose()``; :mod:`runner.app` supplies the output directory and the job's overrides.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from manip.arm import Arm, wrap_angle
from manip.ellipses import manipulability_ellipses
from manip.metrics import metric_function, singular_values
from manip.simulation import Rollouts, configurations_reaching, simulate
from manip.workspace import (
    Extremum,
    TaskGrid,
    bin_to_task_grid,
    joint_space_grid,
    metric_extrema,
    self_motion_task_grid,
    square_axes,
    task_grid_extrema,
    task_space_grid,
)
from runner import recording
from runner.build import Job, build_job, plain
from runner.context import JobContext
from runner.progress import progress_bar
from runner.tables import (
    FAILURE,
    GRID,
    RECORDING,
    SUMMARY,
    TIMESERIES,
    TableAppender,
    atomic_output,
    flatten_config,
    write_parquet,
)

APPLICATION_ID = "manip"
log = logging.getLogger(__name__)


def run_job(cfg: DictConfig, context: JobContext, job: Job | None = None) -> pd.DataFrame:
    """Check the config, run the job it describes, write its files; returns the summary table.

    Raises :class:`runner.build.ConfigError` before any work for a bad value. ``job`` is the
    already built and checked job, if the caller has it.
    """
    started = time.perf_counter()
    job = build_job(cfg) if job is None else job
    config_columns = flatten_config(cfg)
    previous = finished_summary(context.output_dir, config_columns)
    if previous is not None:
        log.info("%s: already finished in %s, skipped", context.name, context.output_dir)
        return previous
    # Results of another config would stand for this job until replaced: remove them now, so
    # that a run that fails or is killed midway reads as failed or missing, not as those.
    for name in (SUMMARY, GRID, TIMESERIES, RECORDING):
        (context.output_dir / name).unlink(missing_ok=True)
    context.output_dir.mkdir(parents=True, exist_ok=True)
    rec = recording.open_recording(APPLICATION_ID, context.name, config_columns)
    compute = _workspace if job.task == "workspace" else _tracking
    table_path = context.output_dir / (GRID if job.task == "workspace" else TIMESERIES)
    # Both files are written while the job goes on computing and logging: the long table on
    # a thread (pyarrow releases the GIL), band by band as the grid is computed; the
    # recording by rerun's own thread once the job knows its blueprint. On a second core
    # neither costs much wall time (target 3).
    with (
        ThreadPoolExecutor(max_workers=1, thread_name_prefix="manip-table") as writer,
        atomic_output(context.output_dir / RECORDING) as recording_path,
        atomic_output(table_path) as table_temporary,
    ):
        table = TableAppender(table_temporary, writer)
        outputs = JobOutputs(
            write_table=table.append,
            stream_recording=lambda blueprint: recording.stream_recording(
                rec, recording_path, blueprint
            ),
        )
        try:
            summary = compute(cfg, job, rec, outputs)
        except BaseException:
            # The job's own error is the one to report; the files are discarded either way.
            with contextlib.suppress(Exception):
                recording.close_recording(rec)
            with contextlib.suppress(Exception):
                table.close()
            raise
        try:
            recording.close_recording(rec)
        finally:
            table.close()  # waits for the writes; a failed one fails the job here
    job_columns = {"job": context.job_number}
    run_columns = {
        "overrides": context.name,
        "wall_time_s": time.perf_counter() - started,
        **config_columns,
    }
    # One frame, not one column at a time (39 config columns were 15 ms a job).
    summary = pd.concat(
        [
            pd.DataFrame(job_columns, index=summary.index),
            summary,
            pd.DataFrame(run_columns, index=summary.index),
        ],
        axis=1,
    )
    # The summary goes last: its presence means the job's other files are complete.
    write_parquet(summary, context.output_dir / SUMMARY)
    (context.output_dir / FAILURE).unlink(missing_ok=True)
    return summary


@dataclasses.dataclass(frozen=True)
class JobOutputs:
    """How a job hands over its files while it still computes (see :func:`run_job`).

    ``write_table(columns)`` calls ``columns()`` for rows of the long table (grid or time
    series) and appends them, both in the background; calls append in order;
    ``stream_recording(blueprint)`` starts writing the recording, everything logged so far
    and from then on (once).
    """

    write_table: Callable[[Callable[[], dict[str, np.ndarray]]], None]
    stream_recording: Callable[[object], None]


def finished_summary(output_dir: Path, config_columns: dict) -> pd.DataFrame | None:
    """The summary a job with the same resolved config already left in ``output_dir``, if any.

    This is what lets an interrupted sweep resume: rerun into the same sweep directory and the
    jobs that finished are not computed again. Any difference in config reruns the job.
    """
    path = output_dir / SUMMARY
    if not path.exists():
        return None
    summary = pd.read_parquet(path)
    if len(summary) == 0 or set(config_columns) - set(summary.columns):
        return None
    stored = summary.iloc[0]
    if all(_same_value(stored[key], value) for key, value in config_columns.items()):
        return summary
    return None


def _same_value(stored: object, value: object) -> bool:
    """Equality of a config value and its parquet round trip (null may come back as NaN)."""
    missing = [v is None or (isinstance(v, float) and np.isnan(v)) for v in (stored, value)]
    return all(missing) if any(missing) else bool(stored == value)


# ---------------------------------------------------------------------- workspace
def _extremum_columns(prefix: str, extremum: Extremum) -> dict[str, float]:
    columns = {f"{prefix}_x": float(extremum.x[0]), f"{prefix}_y": float(extremum.x[1])}
    columns.update({f"{prefix}_q{i + 1}": float(v) for i, v in enumerate(extremum.q)})
    return columns


def _task_grid(
    cfg: DictConfig,
    arm: Arm,
    metric: str,
    resolution: int,
    rows_done: Callable[[TaskGrid, slice], None] | None = None,
) -> TaskGrid | None:
    """The metric on a task-plane grid: closed-form IK for 2-DOF arms, the best value over the
    self-motion for redundant revolute chains; None for chains with neither.

    ``rows_done(grid, rows)`` is called as rows of the grid become final, bottom to top.
    """
    with progress_bar(f"{metric} grid", "pt" if arm.dof == 2 else "sample") as progress:
        if arm.dof == 2:
            elbow = plain(cfg.grid.elbow)
            return task_space_grid(arm, metric, resolution, elbow, progress, rows_done)
        if arm.joints == "R" * arm.dof:
            samples = int(cfg.grid.joint_resolution)
            grid = self_motion_task_grid(arm, metric, resolution, samples, progress=progress)
            if rows_done is not None:
                rows_done(grid, slice(0, grid.y_axis.size))
            return grid
    return None


#: Points per row group of grid.parquet: a band of rows is handed to the writer thread as
#: soon as it is computed, so writing overlaps computing the rest of the grid (target 3).
BAND_POINTS = 2**18


class _GridBands:
    """Hands the reachable rows of a grid to ``write_table`` band by band, as they are done."""

    def __init__(self, write_table: Callable, metric: str) -> None:
        self.write_table = write_table
        self.metric = metric
        self.start = 0  # first row not handed over yet

    def rows_done(self, grid: TaskGrid, rows: slice) -> None:
        band_rows = max(1, BAND_POINTS // grid.x_axis.size)
        if rows.stop - self.start >= band_rows or rows.stop == grid.y_axis.size:
            band = slice(self.start, rows.stop)
            self.write_table(lambda: _grid_rows_table(grid, band, self.metric))
            self.start = rows.stop


def _grid_table(
    x: np.ndarray, y: np.ndarray, q: list[np.ndarray], values: np.ndarray, metric: str
) -> dict[str, np.ndarray]:
    """grid.parquet's columns: ``x, y, q1 … qn`` and the metric, one row a sample."""
    return {"x": x, "y": y, **{f"q{i + 1}": column for i, column in enumerate(q)}, metric: values}


def _grid_rows_table(grid: TaskGrid, rows: slice, metric: str) -> dict[str, np.ndarray]:
    """The reachable nodes of ``rows`` of the grid, one boolean gather per column."""
    reachable = grid.reachable[rows]
    return _grid_table(
        np.broadcast_to(grid.x_axis[None, :], reachable.shape)[reachable],
        np.broadcast_to(grid.y_axis[rows, None], reachable.shape)[reachable],
        [grid.q[rows, :, i][reachable] for i in range(grid.q.shape[-1])],
        grid.values[rows][reachable],
        metric,
    )


def _ellipse_configurations(cfg: DictConfig, arm: Arm, metric: str) -> np.ndarray:
    """Configurations ``(N, n)`` at the reachable nodes of the sparse ellipse grid.

    The sparse grid's outer nodes sit on the reach circle, where every arm is singular: one
    extra node per side keeps the drawn ellipses inside. Exactly singular configurations
    (a degenerate ellipse is a segment) are left out.
    """
    resolution = int(cfg.grid.ellipse_resolution)
    sparse = _task_grid(cfg, arm, metric, resolution + 2)
    if sparse is None:
        return np.empty((0, arm.dof))
    inner = (slice(1, -1), slice(1, -1))
    q = sparse.q[inner][sparse.reachable[inner]]  # (N, n)
    return q[singular_values(arm.jacobian(q))[:, 1] > 0.0]


def _workspace(cfg: DictConfig, job: Job, rec, outputs: JobOutputs) -> pd.DataFrame:
    arm, metric = job.arm, job.metric
    resolution = int(cfg.grid.resolution)
    # The grid table is gathered and written on the writer thread, band by band.
    bands = _GridBands(outputs.write_table, metric)
    grid = _task_grid(cfg, arm, metric, resolution, rows_done=bands.rows_done)
    if grid is not None:
        heat_map = grid.values
        x_axis, y_axis = grid.x_axis, grid.y_axis
        values = grid.values[grid.reachable]  # (N,) for the summary's statistics
        low, high = task_grid_extrema(grid)
        samples = "task_grid" if arm.dof == 2 else "task_grid_best_over_self_motion"
    else:
        # Neither closed-form IK nor a revolute self-motion: sample the joint space.
        samples_grid = joint_space_grid(arm, metric, int(cfg.grid.joint_resolution))
        points, q, values = samples_grid.points, samples_grid.q, samples_grid.values
        x_axis, y_axis = square_axes(arm, resolution)
        heat_map = bin_to_task_grid(points, values, x_axis, y_axis, reduce="max")
        samples = "joint_grid"
        table = _grid_table(points[:, 0], points[:, 1], list(q.T), values, metric)
        outputs.write_table(lambda: table)
        low, high = metric_extrema(values, points, q)
    ellipse_q = _ellipse_configurations(cfg, arm, metric)
    ellipses = manipulability_ellipses(arm, ellipse_q, scale=float(cfg.grid.ellipse_scale))

    # 5 % margin, so that markers and labels on the reach circle are not cut by the border.
    margin = 0.05 * float(x_axis[-1] - x_axis[0])
    outputs.stream_recording(
        recording.workspace_blueprint(
            metric,
            x_range=(float(x_axis[0]) - margin, float(x_axis[-1]) + margin),
            y_range=(float(y_axis[0]) - margin, float(y_axis[-1]) + margin),
            name=f"{metric} over the workspace, {low.value:.4g} (dark) to {high.value:.4g} "
            "(bright)",
        )
    )
    recording.log_heatmap(
        rec,
        heat_map,
        (float(x_axis[0]), float(x_axis[-1])),
        (float(y_axis[0]), float(y_axis[-1])),
        metric,
    )
    inner, outer = arm.radial_range
    if arm.joints[0] == "R" and arm.limits[0][1] - arm.limits[0][0] >= 2 * np.pi - 1e-9:
        phase = np.linspace(0.0, 2.0 * np.pi, 256)
        circle = np.stack([np.cos(phase), np.sin(phase)], axis=-1)
        recording.log_boundary(rec, [r * circle for r in (inner, outer) if r > 0])
    recording.log_ellipses(rec, ellipses.outlines, ellipses.centers, ellipses.axes)
    recording.log_arm_poses(rec, "min", arm.joint_positions(low.q), f"{metric} min {low.value:.4g}")
    recording.log_arm_poses(
        rec, "max", arm.joint_positions(high.q), f"{metric} max {high.value:.4g}"
    )
    recording.log_points(
        rec,
        "extrema",
        np.stack([low.x, high.x]),
        [f"min {low.value:.4g}", f"max {high.value:.4g}"],
    )

    summary = {
        "task": "workspace",
        "status": "ok",
        "error": "",
        "arm": arm.name,
        "metric": metric,
        "min": low.value,
        "max": high.value,
        "mean": float(np.mean(values)),
        "median": float(np.median(values)),
        "points": int(values.size),
        "samples": samples,
        **_extremum_columns("argmin", low),
        **_extremum_columns("argmax", high),
        "ellipses": len(ellipses.centers),
        # The heat map's extent, so that a sweep view can rebuild it from grid.parquet.
        "grid_x_min": float(x_axis[0]),
        "grid_x_max": float(x_axis[-1]),
        "grid_y_min": float(y_axis[0]),
        "grid_y_max": float(y_axis[-1]),
    }
    return pd.DataFrame([summary])


# ---------------------------------------------------------------------- tracking
def initial_configurations(cfg: DictConfig, job: Job) -> np.ndarray:
    """``(R, n)`` start configurations: on the path's first point, plus the initial error.

    Rollout 0 adds ``sim.initial_error`` to every joint; the others start from other
    configurations that reach the first point (for a redundant arm, samples of its
    self-motion) plus a random offset of at most ``sim.initial_error`` per joint.
    """
    arm = job.arm
    rollouts = int(cfg.sim.rollouts)
    rng = np.random.default_rng(int(cfg.seed))
    start = job.trajectory.position(np.asarray(0.0))
    q = configurations_reaching(arm, start, rollouts, rng, elbow=plain(cfg.controller.elbow))
    error = float(cfg.sim.initial_error)
    offsets = np.full((rollouts, arm.dof), error)
    offsets[1:] = rng.uniform(-error, error, size=(rollouts - 1, arm.dof))
    return q + offsets


def logged_rollouts(rollouts: Rollouts, limit: int) -> list[int]:
    """Which rollouts get full series in the recording: the worst, the best, then the first few.

    Every rollout is in the parquet tables; a recording with hundreds of arm animations
    would not be usable in the viewer.
    """
    final_error = rollouts.error_norm[-1]
    priority = [int(np.argmax(final_error)), int(np.argmin(final_error)), *range(len(final_error))]
    return sorted(list(dict.fromkeys(priority))[:limit])


def simulate_job(
    cfg: DictConfig,
    job: Job,
    q_initial: np.ndarray,
    progress: Callable[[int, int], None] | None = None,
) -> Rollouts:
    """:func:`manip.simulation.simulate` with the ``sim.*`` settings of ``cfg``."""
    return simulate(
        job.arm,
        job.trajectory,
        job.controller,
        q_initial,
        dt=float(cfg.sim.dt),
        duration=float(cfg.sim.duration),
        integrator=plain(cfg.sim.integrator),
        speed_jump=float(cfg.sim.speed_jump),
        progress=progress,
    )


def _tracking(cfg: DictConfig, job: Job, rec, outputs: JobOutputs) -> pd.DataFrame:
    arm = job.arm
    q_initial = initial_configurations(cfg, job)
    with progress_bar(f"simulating {len(q_initial)} rollout(s)", "step") as progress:
        result = simulate_job(cfg, job, q_initial, progress)
    steps, count = result.sigma_min.shape
    metric_of = metric_function(job.metric)
    metric_values = np.empty((steps, count))  # (T+1, R)
    # Blocks of steps: the Jacobians of every step at once would be (T+1, R, 2, n) floats.
    block = max(1, 2**18 // count)
    for start in range(0, steps, block):
        metric_values[start : start + block] = metric_of(
            arm.jacobian(result.q[start : start + block])
        )
    error_norm = result.error_norm  # (T+1, R)
    speed = np.abs(result.qdot).max(axis=-1)  # (T+1, R)

    summary = pd.DataFrame(
        {
            "task": "tracking",
            "rollout": np.arange(count),
            "status": result.status,
            "error": "",
            "arm": arm.name,
            "metric": job.metric,
            "error_initial": error_norm[0],
            "error_final": error_norm[-1],
            "error_max": error_norm.max(axis=0),
            "error_rms": np.sqrt(np.mean(error_norm**2, axis=0)),
            "qdot_max": speed.max(axis=0),
            "sigma_min": result.sigma_min.min(axis=0),
            "singular_steps": result.singular.sum(axis=0),
            "near_singular_steps": result.near_singular.sum(axis=0),
            "speed_jump_steps": result.speed_jump.sum(axis=0),
            "metric_min": metric_values.min(axis=0),
            "metric_mean": metric_values.mean(axis=0),
            **{f"q{i + 1}_initial": q_initial[:, i] for i in range(arm.dof)},
            # The path as placed (centre and radii are derived from the arm when null).
            "path": json.dumps(
                {"kind": type(job.trajectory).__name__, **dataclasses.asdict(job.trajectory)}
            ),
        }
    )

    limit = cfg.recording.timeseries_rollouts
    in_table = list(range(count)) if limit is None else logged_rollouts(result, int(limit))
    summary["in_timeseries"] = np.isin(np.arange(count), in_table)

    # Long table: rollout-major so that one rollout's rows are contiguous.
    def long(values: np.ndarray) -> np.ndarray:
        values = values[:, in_table]
        return np.swapaxes(values, 0, 1).reshape(-1, *values.shape[2:])

    table = {
        "rollout": np.repeat(np.asarray(in_table, dtype=np.int32), steps),
        "step": np.tile(np.arange(steps, dtype=np.int32), len(in_table)),
        "t": np.tile(result.t, len(in_table)),
    }
    q_long, qdot_long = long(result.q), long(result.qdot)
    for i in range(arm.dof):
        table[f"q{i + 1}"] = q_long[:, i]
    for i in range(arm.dof):
        table[f"qdot{i + 1}"] = qdot_long[:, i]
    x_long, xd_long, e_long = long(result.x), long(result.x_desired), long(result.error)
    table.update(
        {
            "x": x_long[:, 0],
            "y": x_long[:, 1],
            "x_d": xd_long[:, 0],
            "y_d": xd_long[:, 1],
            "error": long(error_norm),
            "error_x": e_long[:, 0],
            "error_y": e_long[:, 1],
            # metric=sigma_min is the position Jacobian's; "sigma_min" is the controller's
            # (of [J; C] for the augmented one), so the metric gets its own column name.
            (job.metric if job.metric != "sigma_min" else "metric_sigma_min"): long(metric_values),
            "sigma_min": long(result.sigma_min),
            "singular": long(result.singular),
            "near_singular": long(result.near_singular),
            "speed_jump": long(result.speed_jump),
        }
    )
    outputs.write_table(lambda: table)

    shown = logged_rollouts(result, int(cfg.recording.max_rollouts))
    outputs.stream_recording(recording.tracking_blueprint(shown))
    # Every rollout's start and outcome (a point each), whatever max_rollouts is.
    start = arm.to_relative(q_initial)
    start = np.where(arm.is_revolute, wrap_angle(start), start)  # joint variables
    first, last = 0, arm.dof - 1
    recording.log_outcomes(
        rec,
        start[:, [first, last]],
        list(result.status),
        summary["singular_steps"].to_numpy(),
        (f"q{first + 1} at the start", f"q{last + 1} at the start (joint variable)"),
    )
    recording.log_paths(
        rec, result.x_desired[:, 0], np.swapaxes(result.x[:, shown], 0, 1), rollouts=shown
    )
    joint_names = [f"q{i + 1}" for i in range(arm.dof)]
    for r in shown:
        recording.log_arm_animation(rec, result.t, arm.joint_positions(result.q[:, r]), r)
        series = {
            "error": (
                np.column_stack([error_norm[:, r], result.error[:, r]]),
                ["|e|", "e_x", "e_y"],
            ),
            "q": (result.q[:, r], joint_names),
            "qdot": (result.qdot[:, r], [f"qdot{i + 1}" for i in range(arm.dof)]),
            "metric": (metric_values[:, r], [job.metric]),
            "singular": (result.sigma_min[:, r], ["sigma_min"]),
        }
        for kind, (values, names) in series.items():
            # Coloured by rollout, like its arm and path; named "r<k> <component>".
            colors = np.repeat(recording.rollout_color(r)[None], len(names), axis=0)
            recording.log_time_series(
                rec,
                recording.tracking_series_entity(kind, r),
                result.t,
                values,
                [f"r{r} {name}" for name in names],
                colors=colors,
            )
        flagged = np.flatnonzero(result.singular[:, r])
        if flagged.size:
            # Only the flagged steps, as points on the sigma_min curve.
            recording.log_time_series(
                rec,
                f"{recording.tracking_series_entity('singular', r)}/flagged",
                result.t[flagged],
                result.sigma_min[flagged, r],
                [f"r{r} flagged"],
                colors=np.array([[255, 255, 255]], dtype=np.uint8),
                style="points",
            )
    return summary
