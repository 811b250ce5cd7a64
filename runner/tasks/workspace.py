"""The workspace task: a metric over the reachable workspace, its ellipses and extrema.

:func:`compute` is pure (no I/O); :mod:`runner.writers.workspace_tables` turns its result
into ``summary.parquet`` and ``grid.parquet``, :mod:`runner.writers.workspace_view` into
``run.rrd``. Three ways to cover the workspace, by what the arm allows (the summary's
``samples``, and ``map_method``):

- ``task_grid`` (``closed_form_ik``): a ``resolution²`` grid of the task plane with
  closed-form IK at every point (2-DOF arms, on the ``grid.elbow`` branch);
- ``task_grid_best_over_self_motion`` (``self_motion_search``): the same grid, each point with
  the largest value found over the arm's self-motion (redundant chains of revolute joints):
  ``grid.samples`` Halton samples of the distal joints, the ``grid.starts`` best refined by
  ``grid.refine_steps`` quasi-Newton steps (:mod:`manip.selfmotion`), the ascent on the
  compiled kernel or the NumPy library by ``grid.engine`` (:func:`resolved_grid_engine`);
- ``joint_grid`` (``joint_grid_binned``): ``joint_resolution`` samples per joint mapped by FK
  and binned into the task grid's cells, the best value per cell (any other arm).

The summary's ``map_budget`` says what the method spent.

Whatever the metric, the job also computes the isotropy index of the configuration each
point holds (for the RR arm from the same closed form of the elbow angle as the metric) and
reduces it to the workspace's global indices (:func:`manip.workspace.global_indices`: the
global conditioning index, the reachable area and its well-conditioned share). Where the
workspace is covered by more configurations than one per point (the self-motion of a
redundant arm, the joint-space samples of a cell), that configuration is the one with the
largest value of the job's metric, so for ``metric=isotropy`` the indices are of the best
conditioning reachable at each point, for Yoshikawa's measure and ``σ_min`` of the
configuration that is best for it, and for ``metric=condition`` (the largest condition number,
as the heat map shows it) of the worst conditioned one.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from manip.arm import Arm
from manip.compiled.selfmotion_plan import supports_self_motion
from manip.ellipses import Ellipses, manipulability_ellipses
from manip.metrics import singular_values
from manip.pose_workspace import PoseTaskGrid, pose_task_grid
from manip.selfmotion import SelfMotionBudget, turns_freely
from manip.workspace import (
    Extremum,
    GlobalIndices,
    IsotropyTally,
    JointGrid,
    TaskGrid,
    best_sample_per_cell,
    joint_space_grid,
    metric_extrema,
    self_motion_search_points,
    self_motion_task_grid,
    square_axes,
    task_grid_extrema,
    task_space_grid,
)
from runner.specs import WorkspaceSpec

Progress = Callable[[int, int], None]
RowsDone = Callable[[TaskGrid, slice], None]

#: ``grid.engine=auto`` compiles a search whose run on the reference is expected to take at
#: least this long: the compiled ascent's start (importing numba, loading the kernel from the
#: cache) costs about 0.7 s of CPU, so a shorter search is not worth it.
AUTO_MIN_REFERENCE_SECONDS = 2.0
#: The reference's cost of a search, ``P n (S a + T R b)`` for ``P`` points searched, ``n``
#: joints, ``S`` samples and ``T`` starts of at most ``R`` steps: ``a`` a sample's share,
#: ``b`` an ascent step's (benchmarks/README.md, targets 9).
REFERENCE_SAMPLE_SECONDS = 2e-8
REFERENCE_STEP_SECONDS = 1e-7


def reference_seconds(points: int, dof: int, budget: SelfMotionBudget) -> float:
    """The expected time of a self-motion search on the reference (what ``auto`` weighs)."""
    steps = budget.starts * budget.refine_steps
    return points * dof * (
        budget.samples * REFERENCE_SAMPLE_SECONDS + steps * REFERENCE_STEP_SECONDS
    )


def resolved_grid_engine(spec: WorkspaceSpec, resolution: int) -> str:
    """``"compiled"`` or ``"reference"``: what ``grid.engine`` runs the self-motion search's
    ascent on for a ``resolution²`` grid. ``reference`` and ``compiled`` are what they say
    (the build rejects ``compiled`` where no kernel fits); ``auto`` (the default) is compiled
    where the kernel fits the arm and metric and the search is expected to take at least
    :data:`AUTO_MIN_REFERENCE_SECONDS` on the reference, else the reference."""
    engine, arm = spec.grid.engine, spec.arm
    if engine == "reference" or not supports_self_motion(arm, spec.metric):
        return "reference"
    if engine == "compiled":
        return "compiled"
    points = self_motion_search_points(arm, resolution)
    expected = reference_seconds(points, arm.dof, spec.grid.self_motion)
    return "compiled" if expected >= AUTO_MIN_REFERENCE_SECONDS else "reference"


@dataclass(frozen=True)
class WorkspaceResult:
    """What a workspace job found.

    Attributes:
        spec: the job's spec.
        samples: how the workspace was covered (see the module docstring).
        map_method, map_budget: the method that made the map and what it spent.
        x_axis, y_axis: ``(nx,)``, ``(ny,)`` the task-plane grid of the heat map.
        heat_map: ``(ny, nx)`` the metric there, NaN where unreachable.
        task_grid: the task-plane grid with its configurations, or None (``joint_grid``).
        joint_samples: the joint-space samples (``joint_grid`` only).
        values: ``(N,)`` the metric at every reachable sample, for the statistics.
        low, high: where the metric is smallest and largest.
        ellipses: manipulability ellipses on the sparser ellipse grid.
        indices: the workspace's global indices (gci, area, dexterous fraction).
        mean, median: of ``values``.
        map_converged: the share of reachable points whose self-motion ascent converged; NaN
            for the other methods.
        boundary: the reach circles, closed polylines ``(K, 2)`` (inner one only where it has
            a radius), where the first joint turns fully; else none.
        low_pose, high_pose: ``(n + 1, 2)`` the joint positions of the arm at ``low`` and
            ``high`` (base, each joint, end effector).
        engine: what ran the self-motion search's ascent, ``compiled`` or ``reference``
            (:func:`resolved_grid_engine`); ``reference`` for every other map.
    """

    spec: WorkspaceSpec
    samples: str
    map_method: str
    map_budget: str
    x_axis: np.ndarray
    y_axis: np.ndarray
    heat_map: np.ndarray
    task_grid: TaskGrid | None
    joint_samples: JointGrid | None
    values: np.ndarray
    low: Extremum
    high: Extremum
    ellipses: Ellipses
    indices: GlobalIndices
    mean: float
    median: float
    map_converged: float
    boundary: list[np.ndarray]
    low_pose: np.ndarray
    high_pose: np.ndarray
    engine: str = "reference"


def compute(
    spec: WorkspaceSpec, *, progress: Progress | None = None, rows_done: RowsDone | None = None
) -> WorkspaceResult:
    """The metric over the workspace of ``spec.arm``.

    ``progress(done, total)`` is called as the grid fills; ``rows_done(grid, rows)`` as rows
    of a task-plane grid become final, bottom to top, so that a caller can write them out while
    the rest is computed.
    """
    arm, metric = spec.arm, spec.metric
    tally = IsotropyTally(spec.grid.dexterous_threshold)
    grid = task_grid(
        spec, spec.grid.resolution, progress=progress, rows_done=rows_done, tally=tally
    )
    joint_samples = None
    engine = "reference"
    if grid is not None:
        x_axis, y_axis, heat_map = grid.x_axis, grid.y_axis, grid.values
        values = grid.values[grid.reachable]  # (N,)
        low, high = task_grid_extrema(grid)
        samples = "task_grid" if arm.dof == 2 else "task_grid_best_over_self_motion"
        if isinstance(grid, PoseTaskGrid):
            samples, method, budget = pose_sampling(grid)
        elif grid.search is None:
            method, budget = "closed_form_ik", f"1 IK solution per point (elbow {spec.grid.elbow})"
        else:
            # Where the arm turns as a whole the search ran once per radius of the grid.
            where = "per radius" if turns_freely(arm) else "per point"
            method, budget = "self_motion_search", f"{where}: {grid.search.budget.describe()}"
            engine = resolved_grid_engine(spec, spec.grid.resolution)
    else:
        joint_samples = joint_space_grid(
            arm, metric, spec.grid.joint_resolution, with_isotropy=True
        )
        x_axis, y_axis = square_axes(arm, spec.grid.resolution)
        values = joint_samples.values
        # The best sample of each cell: its value is the heat map, its isotropy the cell's.
        best = best_sample_per_cell(joint_samples.points, values, x_axis, y_axis)
        landed = best >= 0
        heat_map = np.where(landed, values[best], np.nan)
        tally.add(joint_samples.isotropy[best], landed)  # type: ignore[index]
        low, high = metric_extrema(values, joint_samples.points, joint_samples.q)
        samples = "joint_grid"
        method = "joint_grid_binned"
        budget = (
            f"{spec.grid.joint_resolution}^{arm.dof} = {values.size} joint samples, "
            "the largest value per cell"
        )
    indices = tally.indices(float((x_axis[1] - x_axis[0]) * (y_axis[1] - y_axis[0])))
    ellipses = manipulability_ellipses(
        arm, ellipse_configurations(spec), scale=spec.grid.ellipse_scale
    )
    return WorkspaceResult(
        spec, samples, method, budget, x_axis, y_axis, heat_map, grid, joint_samples, values,
        low, high, ellipses, indices,
        mean=float(np.mean(values)),
        median=float(np.median(values)),
        map_converged=converged_share(grid),
        boundary=reach_boundary(arm),
        low_pose=arm.joint_positions(low.q),
        high_pose=arm.joint_positions(high.q),
        engine=engine,
    )  # fmt: skip


def pose_sampling(grid: PoseTaskGrid) -> tuple[str, str, str]:
    """``samples``, ``map_method`` and ``map_budget`` of a pose map."""
    angles = f"{grid.orientation_samples} tip angles"
    fixed_samples = ""
    if grid.distal_samples:
        angles += f" x {grid.distal_samples} self-motion samples"
        fixed_samples = f" x {grid.distal_samples * grid.orientation_samples} self-motion samples"
    if grid.fixed_orientation is None:
        return (
            "task_grid_best_over_orientations",
            "pose_closed_form_ik",
            f"{angles} x 2 elbows per point, the largest value",
        )
    return (
        "task_grid_fixed_orientation",
        "pose_closed_form_ik",
        f"tip angle {grid.fixed_orientation:g}{fixed_samples} x 2 elbows per point, the "
        f"largest value; the orientation range over {angles}",
    )


def converged_share(grid: TaskGrid | None) -> float:
    """The share of reachable points whose self-motion ascent converged; NaN for the other
    methods."""
    if grid is None or grid.search is None:
        return float("nan")
    return float(np.mean(grid.search.converged[grid.reachable]))


#: Points of each reach circle's outline (closed: the last is the first).
BOUNDARY_POINTS = 256


def reach_boundary(arm: Arm) -> list[np.ndarray]:
    """The reachable set's boundary where the first joint turns fully, which makes it the
    annulus ``arm.radial_range`` about the base: its circles (the inner one where its radius
    is positive) as closed polylines ``(BOUNDARY_POINTS, 2)``; none for any other arm."""
    if not (arm.joints[0] == "R" and arm.limits[0][1] - arm.limits[0][0] >= 2 * np.pi - 1e-9):
        return []
    inner, outer = arm.radial_range
    phase = np.linspace(0.0, 2.0 * np.pi, BOUNDARY_POINTS)
    circle = np.stack([np.cos(phase), np.sin(phase)], axis=-1)
    return [r * circle for r in (inner, outer) if r > 0]


def task_grid(
    spec: WorkspaceSpec,
    resolution: int,
    *,
    progress: Progress | None = None,
    rows_done: RowsDone | None = None,
    tally: IsotropyTally | None = None,
) -> TaskGrid | None:
    """The metric on a task-plane grid: closed-form IK for 2-DOF arms, the best value over the
    self-motion for redundant revolute chains, the pose map under ``task_space=pose``
    (:mod:`manip.pose_workspace`); None for chains with none of these. ``tally`` gets
    the isotropy index of the grid's configurations at its reachable nodes."""
    arm = spec.arm
    if spec.task_space.is_pose:
        assert spec.task_space.characteristic_length is not None  # resolved by the build
        grid = pose_task_grid(
            arm, spec.metric, resolution, spec.task_space.characteristic_length,
            spec.grid.orientation, spec.grid.orientation_samples, progress=progress,
            distal_samples=spec.grid.pose_samples,
        )  # fmt: skip
        return _whole_grid_done(grid, tally, rows_done)
    if arm.dof == 2:
        return task_space_grid(
            arm, spec.metric, resolution, spec.grid.elbow, progress, rows_done, tally=tally,
            threads=grid_threads(),
        )  # fmt: skip
    if arm.joints == "R" * arm.dof:
        grid = self_motion_task_grid(
            arm, spec.metric, resolution, spec.grid.self_motion, progress=progress,
            with_isotropy=tally is not None, engine=resolved_grid_engine(spec, resolution),
        )  # fmt: skip
        return _whole_grid_done(grid, tally, rows_done)
    return None


def grid_threads() -> int:
    """Threads computing a closed-form task grid's blocks: two where the process may use two
    cores. Not more: the job's table writer and rerun's encoder need a core too, and the
    grid's blocks are what keeps the job's own thread busy while they work."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return min(2, cores)


def _whole_grid_done(
    grid: TaskGrid, tally: IsotropyTally | None, rows_done: RowsDone | None
) -> TaskGrid:
    """``grid``, computed at once rather than row by row: its isotropy into ``tally`` and all
    of its rows reported done."""
    if tally is not None:
        tally.add(grid.isotropy, grid.reachable)  # type: ignore[arg-type]
    if rows_done is not None:
        rows_done(grid, slice(0, grid.y_axis.size))
    return grid


def ellipse_configurations(spec: WorkspaceSpec) -> np.ndarray:
    """Configurations ``(N, n)`` at the reachable nodes of the sparse ellipse grid.

    The sparse grid's outer nodes sit on the reach circle, where every arm is singular: one
    extra node per side keeps the drawn ellipses inside. Exactly singular configurations
    (a degenerate ellipse is a segment) are left out.
    """
    arm = spec.arm
    sparse = task_grid(spec, spec.grid.ellipse_resolution + 2)
    if sparse is None:
        return np.empty((0, arm.dof))
    inner = (slice(1, -1), slice(1, -1))
    q = sparse.q[inner][sparse.reachable[inner]]  # (N, n)
    return q[singular_values(arm.jacobian(q))[:, 1] > 0.0]
