"""A workspace result as tables (its recording: :mod:`runner.writers.workspace_view`).

- :class:`GridTable` — ``grid.parquet``: ``x, y, q1 … qn`` and the metric, one row per
  reachable sample, handed to the writer thread band by band as the grid is computed;
- :func:`summary_row` — the one row of ``summary.parquet`` (before the config columns).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from manip.pose_workspace import PoseTaskGrid
from manip.workspace import Extremum, TaskGrid
from runner.tasks.workspace import WorkspaceResult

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
    """The reachable nodes of ``rows`` of the grid, one boolean gather per column; a pose
    map adds each point's tip angle ``phi`` and ``orientation_range``."""
    reachable = grid.reachable[rows]
    columns = grid_columns(
        np.broadcast_to(grid.x_axis[None, :], reachable.shape)[reachable],
        np.broadcast_to(grid.y_axis[rows, None], reachable.shape)[reachable],
        [grid.q[rows, :, i][reachable] for i in range(grid.q.shape[-1])],
        grid.values[rows][reachable],
        metric,
    )
    if isinstance(grid, PoseTaskGrid):
        columns["phi"] = grid.orientation[rows][reachable]  # type: ignore[index]
        columns["orientation_range"] = grid.orientation_range[rows][reachable]  # type: ignore[index]
    return columns


def pose_columns(result: WorkspaceResult) -> dict[str, Any]:
    """A pose map's summary columns (none for a position map): the task space and the length
    used, ``dexterous_workspace_area`` (every orientation reachable; Kumar & Waldron 1981)
    and the mean orientation range over the reachable points."""
    grid = result.task_grid
    if not isinstance(grid, PoseTaskGrid):
        return {}
    assert grid.orientation_range is not None
    return {
        **result.spec.task_space.summary_columns(),
        "dexterous_workspace_area": grid.dexterous_area(),
        "orientation_range_mean": float(np.mean(grid.orientation_range[grid.reachable])),
        "orientation_samples": grid.orientation_samples,
    }


def _extremum_columns(prefix: str, extremum: Extremum) -> dict[str, float]:
    columns = {f"{prefix}_x": float(extremum.x[0]), f"{prefix}_y": float(extremum.x[1])}
    columns.update({f"{prefix}_q{i + 1}": float(v) for i, v in enumerate(extremum.q)})
    return columns


def summary_row(result: WorkspaceResult) -> dict[str, Any]:
    """The job's summary: the metric's extrema (where, in task and joint coordinates), mean,
    median, the workspace's global indices (:class:`manip.workspace.GlobalIndices`: ``gci``,
    ``area``, ``dexterous_fraction``, ``dexterous_area``), how the workspace was sampled
    (``samples``; ``map_method`` and ``map_budget``, and for a self-motion search
    ``map_converged``, the share of points whose ascent converged, and ``engine``, what ran the
    ascent) and the heat map's extent."""
    spec = result.spec
    x_axis, y_axis = result.x_axis, result.y_axis
    indices = result.indices
    return {
        "task": "workspace",
        "status": "ok",
        "error": None,  # NA: not set; a failed job's row says why
        "arm": spec.arm.name,
        "metric": spec.metric,
        "min": result.low.value,
        "max": result.high.value,
        "mean": result.mean,
        "median": result.median,
        "gci": indices.gci,
        "area": indices.area,
        "dexterous_fraction": indices.dexterous_fraction,
        "dexterous_area": indices.dexterous_area,
        "points": int(result.values.size),
        "samples": result.samples,
        "map_method": result.map_method,
        "map_budget": result.map_budget,
        "map_converged": result.map_converged,
        "engine": result.engine,
        **_extremum_columns("argmin", result.low),
        **_extremum_columns("argmax", result.high),
        "ellipses": len(result.ellipses.centers),
        # The heat map's extent, so that a sweep view can rebuild it from grid.parquet.
        "grid_x_min": float(x_axis[0]),
        "grid_x_max": float(x_axis[-1]),
        "grid_y_min": float(y_axis[0]),
        "grid_y_max": float(y_axis[-1]),
        **pose_columns(result),
    }
