"""A workspace result as tables and a recording.

- :class:`GridTable` — ``grid.parquet``: ``x, y, q1 … qn`` and the metric, one row per
  reachable sample, handed to the writer thread band by band as the grid is computed;
- :func:`summary_row` — the one row of ``summary.parquet`` (before the config columns);
- :func:`log_workspace` — ``run.rrd``: heat map, boundary, ellipses, the arm at the extrema.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import rerun as rr

from manip.workspace import Extremum, TaskGrid
from runner.tasks.workspace import WorkspaceResult
from runner.writers import recording

#: Points per row group of grid.parquet: a band of rows is handed to the writer thread as
#: soon as it is computed, so writing overlaps computing the rest of the grid.
BAND_POINTS = 2**18

Columns = dict[str, np.ndarray]


class GridTable:
    """``grid.parquet``, appended with ``append(columns)`` (see :class:`TableAppender`).

    Pass :meth:`rows_done` to :func:`runner.tasks.workspace.compute`: the reachable rows of the
    task grid go out in bands as they become final. :meth:`finish` appends what was not
    streamed (the samples of a joint-space grid).
    """

    def __init__(self, append: Callable[[Callable[[], Columns]], None], metric: str) -> None:
        self.append = append
        self.metric = metric
        self.start = 0  # first row not handed over yet

    def rows_done(self, grid: TaskGrid, rows: slice) -> None:
        band_rows = max(1, BAND_POINTS // grid.x_axis.size)
        if rows.stop - self.start >= band_rows or rows.stop == grid.y_axis.size:
            band = slice(self.start, rows.stop)
            self.append(lambda: task_grid_rows(grid, band, self.metric))
            self.start = rows.stop

    def finish(self, result: WorkspaceResult) -> None:
        samples = result.joint_samples  # None where the task grid went out in bands
        if samples is not None:
            table = grid_columns(
                samples.points[:, 0], samples.points[:, 1], list(samples.q.T), samples.values,
                self.metric,
            )  # fmt: skip
            self.append(lambda: table)


def grid_columns(
    x: np.ndarray, y: np.ndarray, q: list[np.ndarray], values: np.ndarray, metric: str
) -> Columns:
    """grid.parquet's columns: ``x, y, q1 … qn`` and the metric, one row a sample."""
    return {"x": x, "y": y, **{f"q{i + 1}": column for i, column in enumerate(q)}, metric: values}


def task_grid_rows(grid: TaskGrid, rows: slice, metric: str) -> Columns:
    """The reachable nodes of ``rows`` of the grid, one boolean gather per column."""
    reachable = grid.reachable[rows]
    return grid_columns(
        np.broadcast_to(grid.x_axis[None, :], reachable.shape)[reachable],
        np.broadcast_to(grid.y_axis[rows, None], reachable.shape)[reachable],
        [grid.q[rows, :, i][reachable] for i in range(grid.q.shape[-1])],
        grid.values[rows][reachable],
        metric,
    )


def _extremum_columns(prefix: str, extremum: Extremum) -> dict[str, float]:
    columns = {f"{prefix}_x": float(extremum.x[0]), f"{prefix}_y": float(extremum.x[1])}
    columns.update({f"{prefix}_q{i + 1}": float(v) for i, v in enumerate(extremum.q)})
    return columns


def _converged_share(result: WorkspaceResult) -> float:
    """The share of reachable points whose self-motion ascent converged; NaN for the other
    methods."""
    grid = result.task_grid
    if grid is None or grid.search is None:
        return float("nan")
    return float(np.mean(grid.search.converged[grid.reachable]))


def summary_row(result: WorkspaceResult) -> dict[str, Any]:
    """The job's summary: the metric's extrema (where, in task and joint coordinates), mean,
    median, the workspace's global indices (:class:`manip.workspace.GlobalIndices`: ``gci``,
    ``area``, ``dexterous_fraction``, ``dexterous_area``), how the workspace was sampled
    (``samples``; ``map_method`` and ``map_budget``, and for a self-motion search
    ``map_converged``, the share of points whose ascent converged) and the heat map's extent."""
    spec = result.spec
    x_axis, y_axis = result.x_axis, result.y_axis
    indices = result.indices
    return {
        "task": "workspace",
        "status": "ok",
        "error": "",
        "arm": spec.arm.name,
        "metric": spec.metric,
        "min": result.low.value,
        "max": result.high.value,
        "mean": float(np.mean(result.values)),
        "median": float(np.median(result.values)),
        "gci": indices.gci,
        "area": indices.area,
        "dexterous_fraction": indices.dexterous_fraction,
        "dexterous_area": indices.dexterous_area,
        "points": int(result.values.size),
        "samples": result.samples,
        "map_method": result.map_method,
        "map_budget": result.map_budget,
        "map_converged": _converged_share(result),
        **_extremum_columns("argmin", result.low),
        **_extremum_columns("argmax", result.high),
        "ellipses": len(result.ellipses.centers),
        # The heat map's extent, so that a sweep view can rebuild it from grid.parquet.
        "grid_x_min": float(x_axis[0]),
        "grid_x_max": float(x_axis[-1]),
        "grid_y_min": float(y_axis[0]),
        "grid_y_max": float(y_axis[-1]),
    }


def blueprint(result: WorkspaceResult):
    """The recording's layout: the heat map's view, 5 % beyond the grid so that markers and
    labels on the reach circle are not cut by the border."""
    x_axis, y_axis = result.x_axis, result.y_axis
    margin = 0.05 * float(x_axis[-1] - x_axis[0])
    low, high = result.low.value, result.high.value
    return recording.workspace_blueprint(
        result.spec.metric,
        x_range=(float(x_axis[0]) - margin, float(x_axis[-1]) + margin),
        y_range=(float(y_axis[0]) - margin, float(y_axis[-1]) + margin),
        name=f"{result.spec.metric} over the workspace, {low:.4g} (dark) to {high:.4g} (bright)",
    )


def log_workspace(rec: rr.RecordingStream, result: WorkspaceResult) -> None:
    """Everything of the result into ``rec``: heat map, reach boundary, ellipses, the arm at the
    metric's minimum and maximum."""
    arm, metric = result.spec.arm, result.spec.metric
    x_axis, y_axis = result.x_axis, result.y_axis
    recording.log_heatmap(
        rec,
        result.heat_map,
        (float(x_axis[0]), float(x_axis[-1])),
        (float(y_axis[0]), float(y_axis[-1])),
        metric,
    )
    inner, outer = arm.radial_range
    if arm.joints[0] == "R" and arm.limits[0][1] - arm.limits[0][0] >= 2 * np.pi - 1e-9:
        phase = np.linspace(0.0, 2.0 * np.pi, 256)
        circle = np.stack([np.cos(phase), np.sin(phase)], axis=-1)
        recording.log_boundary(rec, [r * circle for r in (inner, outer) if r > 0])
    ellipses = result.ellipses
    recording.log_ellipses(rec, ellipses.outlines, ellipses.centers, ellipses.axes)
    low, high = result.low, result.high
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
