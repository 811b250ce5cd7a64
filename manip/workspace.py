"""Workspace analysis: a metric over the reachable workspace and where it peaks.

Two ways to cover the workspace:

- :func:`task_space_grid` — a rectangular grid of the task plane, closed-form IK at every
  point (2-DOF arms), masked to the points the arm reaches within its joint limits;
- :func:`joint_space_grid` — a regular grid over the joint limits mapped by FK, which works
  for any arm, redundant ones included. :func:`bin_to_task_grid` turns it into a task-plane
  map (the best or worst value among the configurations that reach each cell).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from manip.arm import Arm, Elbow, wrap_angle
from manip.errors import ManipError
from manip.metrics import metric_function


@dataclass(frozen=True)
class Extremum:
    """Where a metric takes its smallest or largest value."""

    value: float
    x: np.ndarray  # (2,) task coordinates
    q: np.ndarray  # (n,) joint coordinates


@dataclass(frozen=True)
class TaskGrid:
    """A metric over a rectangular task-plane grid (``ny x nx`` points, row 0 at the bottom).

    Attributes:
        x_axis: ``(nx,)`` and ``y_axis``: ``(ny,)`` grid coordinates.
        points: ``(ny, nx, 2)`` task coordinates.
        reachable: ``(ny, nx)`` mask of the points the arm reaches within its limits.
        q: ``(ny, nx, n)`` IK solutions (NaN where unreachable).
        values: ``(ny, nx)`` metric (NaN where unreachable).
        metric: the metric's name.
    """

    x_axis: np.ndarray
    y_axis: np.ndarray
    points: np.ndarray
    reachable: np.ndarray
    q: np.ndarray
    values: np.ndarray
    metric: str


@dataclass(frozen=True)
class JointGrid:
    """A metric on a joint-space grid: ``q: (N, n)``, ``points: (N, 2)``, ``values: (N,)``."""

    q: np.ndarray
    points: np.ndarray
    values: np.ndarray
    metric: str


def square_axes(arm: Arm, resolution: int) -> tuple[np.ndarray, np.ndarray]:
    """Axes of a ``resolution x resolution`` grid over the square ``[-reach, reach]²``."""
    if resolution < 2:
        raise ManipError(f"grid.resolution: {resolution} must be >= 2 points per axis")
    reach = arm.reach
    axis = np.linspace(-reach, reach, resolution)
    return axis, axis.copy()


#: Points per block in :func:`task_space_grid`: small enough that the block's temporaries
#: (a few dozen arrays of this length) stay in the CPU cache, which measured about twice as
#: fast as one pass over a 1000 x 1000 grid (benchmarks/README.md).
BLOCK_POINTS = 16_384


def task_space_grid(
    arm: Arm,
    metric: str,
    resolution: int,
    elbow: Elbow = "up",
    progress: Callable[[int, int], None] | None = None,
) -> TaskGrid:
    """The metric at every reachable point of a ``resolution²`` task-plane grid (2-DOF arms).

    ``progress(done, total)`` is called after each block of points.
    """
    metric_of = metric_function(metric)
    x_axis, y_axis = square_axes(arm, resolution)
    points = np.empty((y_axis.size, x_axis.size, 2))  # (ny, nx, 2), row 0 at the bottom
    points[..., 0] = x_axis[None, :]
    points[..., 1] = y_axis[:, None]
    flat_points = points.reshape(-1, 2)
    count = flat_points.shape[0]
    q = np.empty((count, arm.dof))
    values = np.empty(count)
    reachable = np.empty(count, dtype=bool)
    # Blocks of points, not single points: each block is one vectorised pass.
    for start in range(0, count, BLOCK_POINTS):
        block = slice(start, start + BLOCK_POINTS)
        q_block, reachable_block, jacobian = arm.inverse_kinematics_with_jacobian(
            flat_points[block], elbow=elbow
        )
        q[block] = q_block
        reachable[block] = reachable_block
        values[block] = metric_of(jacobian)
        if progress is not None:
            progress(min(start + BLOCK_POINTS, count), count)
    values[~reachable] = np.nan
    q[~reachable] = np.nan
    shape = points.shape[:-1]
    return TaskGrid(
        x_axis,
        y_axis,
        points,
        reachable.reshape(shape),
        q.reshape(*shape, arm.dof),
        values.reshape(shape),
        metric,
    )


def self_motion_task_grid(
    arm: Arm,
    metric: str,
    resolution: int,
    samples: int = 48,
    reduce: Literal["max", "min"] = "max",
    progress: Callable[[int, int], None] | None = None,
) -> TaskGrid:
    """The best (``reduce="max"``) or worst value over the self-motion at every task point.

    For a redundant chain of revolute joints every reachable point is reached by a family of
    configurations. With the distal joints ``q₃ … qₙ`` fixed, links 2 … n form one rigid link
    ``v = a₂ + Σᵢ₌₃ aᵢ e^{j(q₃+…+qᵢ)}`` of length ``|v|`` at angle ``β = arg v`` to link 2, so
    the arm is an RR arm ``(a₁, |v|)`` with closed-form IK (``q₂ = q₂' − β``). Sampling the
    distal joints (``samples`` per joint, both elbow branches) therefore covers the
    self-motion at every grid point with exact IK — a smooth map, unlike binning joint-space
    samples into cells. ``q`` holds the configuration that attains the value.
    """
    if arm.dof < 3 or arm.joints != "R" * arm.dof:
        raise ManipError(
            f"self-motion grid: needs a redundant chain of revolute joints, not {arm.joints!r}"
        )
    if samples < 1:
        raise ManipError(f"grid.joint_resolution: {samples} must be >= 1")
    metric_of = metric_function(metric)
    x_axis, y_axis = square_axes(arm, resolution)
    points = np.empty((y_axis.size, x_axis.size, 2))  # (ny, nx, 2)
    points[..., 0] = x_axis[None, :]
    points[..., 1] = y_axis[:, None]
    flat_points = points.reshape(-1, 2)
    distal_axes = []
    for lo, hi in arm.limits[2:]:
        distal_axes.append(np.linspace(lo, hi, samples, endpoint=hi - lo < 2 * np.pi - 1e-12))
    distal = np.stack(np.meshgrid(*distal_axes, indexing="ij"), -1).reshape(-1, arm.dof - 2)
    lengths = np.asarray(arm.lengths)
    better = np.greater if reduce == "max" else np.less
    best = np.full(flat_points.shape[0], np.nan)
    best_q = np.full((flat_points.shape[0], arm.dof), np.nan)
    # A loop over distal samples and branches (about 100), each one pass over the grid.
    for index, distal_relative in enumerate(distal):
        if progress is not None:
            progress(index, len(distal))
        angles = np.cumsum(distal_relative)  # link i's angle relative to link 2
        rigid = lengths[1] + np.sum(lengths[2:] * np.exp(1j * angles))
        offset = float(np.angle(rigid))
        effective = Arm("RR", (float(lengths[0]), float(abs(rigid))))
        for elbow in ("up", "down"):
            q_pair, reachable = effective.inverse_kinematics(flat_points, elbow=elbow)
            q_relative = np.empty((flat_points.shape[0], arm.dof))
            q_relative[:, 0] = q_pair[:, 0]
            q_relative[:, 1] = wrap_angle(q_pair[:, 1] - offset)
            q_relative[:, 2:] = distal_relative
            q = arm.from_relative(q_relative)
            q = np.where(arm.is_revolute, wrap_angle(q), q)
            reachable &= arm.within_limits(q)
            values = metric_of(arm.jacobian(q))
            take = reachable & (np.isnan(best) | better(values, best))
            best[take] = values[take]
            best_q[take] = q[take]
    shape = points.shape[:-1]
    return TaskGrid(
        x_axis,
        y_axis,
        points,
        ~np.isnan(best).reshape(shape),
        best_q.reshape(*shape, arm.dof),
        best.reshape(shape),
        metric,
    )


def joint_space_grid(arm: Arm, metric: str, resolution: int) -> JointGrid:
    """The metric on ``resolution`` samples per joint over the joint limits (any arm).

    Revolute joints with full-turn limits are sampled without the duplicate endpoint.
    """
    if resolution < 2:
        raise ManipError(f"grid.resolution: {resolution} must be >= 2 points per joint")
    metric_of = metric_function(metric)
    axes = []
    for joint, (lo, hi) in zip(arm.joints, arm.limits, strict=True):
        full_turn = joint == "R" and hi - lo >= 2.0 * np.pi - 1e-12
        axes.append(np.linspace(lo, hi, resolution, endpoint=not full_turn))
    q = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, arm.dof)  # (N, n)
    return JointGrid(q, arm.forward_kinematics(q), metric_of(arm.jacobian(q)), metric)


def bin_to_task_grid(
    points: np.ndarray,
    values: np.ndarray,
    x_axis: np.ndarray,
    y_axis: np.ndarray,
    reduce: Literal["max", "min"] = "max",
) -> np.ndarray:
    """Reduce scattered ``values: (N,)`` at ``points: (N, 2)`` onto the cells of a grid.

    Each sample goes to the nearest grid node; returns ``(ny, nx)`` with NaN where no sample
    landed. ``reduce="max"`` gives the best value reachable at each cell.
    """
    dx = x_axis[1] - x_axis[0]
    dy = y_axis[1] - y_axis[0]
    column = np.rint((points[:, 0] - x_axis[0]) / dx).astype(np.int64)
    row = np.rint((points[:, 1] - y_axis[0]) / dy).astype(np.int64)
    inside = (column >= 0) & (column < x_axis.size) & (row >= 0) & (row < y_axis.size)
    flat = row[inside] * x_axis.size + column[inside]
    fill = -np.inf if reduce == "max" else np.inf
    grid = np.full(x_axis.size * y_axis.size, fill)
    (np.maximum if reduce == "max" else np.minimum).at(grid, flat, values[inside])
    landed = np.bincount(flat, minlength=grid.size) > 0
    grid[~landed] = np.nan
    return grid.reshape(y_axis.size, x_axis.size)


def metric_extrema(
    values: np.ndarray, points: np.ndarray, q: np.ndarray
) -> tuple[Extremum, Extremum]:
    """Smallest and largest finite value with their task and joint coordinates.

    ``values: (...)``, ``points: (..., 2)``, ``q: (..., n)``; NaN entries (unreachable) are
    ignored; ``inf`` (a condition number at a singularity) counts as the largest value.
    """
    flat_values = values.reshape(-1)
    valid = ~np.isnan(flat_values)
    if not valid.any():
        raise ManipError("workspace: no reachable point on the grid; raise grid.resolution")
    flat_points = points.reshape(-1, 2)
    flat_q = q.reshape(-1, q.shape[-1])
    candidates = np.flatnonzero(valid)
    low = candidates[np.argmin(flat_values[candidates])]
    high = candidates[np.argmax(flat_values[candidates])]
    return (
        Extremum(float(flat_values[low]), flat_points[low].copy(), flat_q[low].copy()),
        Extremum(float(flat_values[high]), flat_points[high].copy(), flat_q[high].copy()),
    )
