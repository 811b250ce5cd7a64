"""Workspace analysis: a metric over the reachable workspace and where it peaks.

Two ways to cover the workspace:

- :func:`task_space_grid` — a rectangular grid of the task plane, closed-form IK at every
  point (2-DOF arms), masked to the points the arm reaches within its joint limits;
- :func:`joint_space_grid` — a regular grid over the joint limits mapped by FK, which works
  for any arm, redundant ones included. :func:`bin_to_task_grid` turns it into a task-plane
  map (the best or worst value among the configurations that reach each cell), and
  :func:`best_sample_per_cell` says which sample that is.

:func:`global_indices` reduces a task-plane map of the isotropy index to the design indices
of the whole workspace: the global conditioning index, the reachable area and the share of it
that is well conditioned.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from manip.arm import Arm, Elbow, rr_elbow, rr_shoulder, wrap_angle
from manip.errors import ManipError
from manip.linalg import gram_max
from manip.metrics import (
    isotropy_index,
    jacobian_invariants,
    metric_function,
    metric_of_invariants,
    snapped_determinant,
)
from manip.selfmotion import (
    Engine,
    SelfMotionBudget,
    best_over_self_motion,
    check_chain,
    turns_freely,
)


@dataclass(frozen=True)
class Extremum:
    """Where a metric takes its smallest or largest value."""

    value: float
    x: np.ndarray  # (2,) task coordinates
    q: np.ndarray  # (n,) joint coordinates


@dataclass(frozen=True)
class SearchReport:
    """How :func:`self_motion_task_grid` found its map.

    Attributes:
        budget: the search's budget.
        sampled: ``(ny, nx)`` the best value among the samples alone, before the ascent (NaN
            where unreachable).
        converged: ``(ny, nx)`` where the ascent of the best start converged within the
            budget's steps (its step fell below ``1e-7`` rad).
    """

    budget: SelfMotionBudget
    sampled: np.ndarray
    converged: np.ndarray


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
        isotropy: ``(ny, nx)`` isotropy index of the configurations ``q`` (NaN where
            unreachable) when the grid was asked for it (``with_isotropy``), else None; the
            same array as ``values`` when the metric is the isotropy index.
        search: for the best over a self-motion, how it was found (else None).
    """

    x_axis: np.ndarray
    y_axis: np.ndarray
    reachable: np.ndarray
    q: np.ndarray
    values: np.ndarray
    metric: str
    isotropy: np.ndarray | None = None
    search: SearchReport | None = None

    @cached_property
    def points(self) -> np.ndarray:
        """``(ny, nx, 2)`` task coordinates, built on first use (the metric does not need it)."""
        points = np.empty((self.y_axis.size, self.x_axis.size, 2))
        points[..., 0] = self.x_axis[None, :]
        points[..., 1] = self.y_axis[:, None]
        return points


@dataclass(frozen=True)
class JointGrid:
    """A metric on a joint-space grid: ``q: (N, n)``, ``points: (N, 2)``, ``values: (N,)``;
    ``isotropy: (N,)`` the isotropy index of each sample when asked for, else None."""

    q: np.ndarray
    points: np.ndarray
    values: np.ndarray
    metric: str
    isotropy: np.ndarray | None = None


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
    rows_done: Callable[[TaskGrid, slice], None] | None = None,
    *,
    with_isotropy: bool = False,
    tally: IsotropyTally | None = None,
    threads: int = 1,
) -> TaskGrid:
    """The metric at every reachable point of a ``resolution²`` task-plane grid (2-DOF arms).

    For the RR arm the metric comes from the elbow angle alone (:func:`_rr_block`); other
    2-DOF arms evaluate the closed-form IK and the Jacobian at every point. The grid is
    computed a block of rows at a time, bottom to top: after each block ``progress(done,
    total)`` is called with counts of points, and ``rows_done(grid, rows)`` with the grid
    being filled and the rows that are now final (a caller can start on them, e.g. write them
    out, while the rest is computed).

    ``with_isotropy`` also fills ``grid.isotropy`` (for :func:`global_indices`); ``tally`` adds
    each block's isotropy to an :class:`IsotropyTally` while the block is in the CPU cache,
    without a map of the whole grid (the cheaper way to the global indices). The isotropy
    index is a function of the same two invariants of ``J Jᵀ`` as every metric
    (:func:`manip.metrics.metric_of_invariants`), so it costs one more closed form per point,
    and nothing when the metric is the isotropy index itself.

    ``threads`` blocks are computed at once, one on the calling thread and the others on
    helper threads (NumPy releases the GIL inside each pass over a block); the callbacks and
    the tally still see the blocks one by one, bottom to top, on the calling thread, so the
    grid, the tally's sums and the order of the calls are the same for any ``threads``.
    """
    if threads < 1:
        raise ManipError(f"task_space_grid: threads {threads} must be >= 1")
    metric_function(metric)  # an unknown name fails here, before any work
    x_axis, y_axis = square_axes(arm, resolution)
    nx, ny = x_axis.size, y_axis.size
    q = np.empty((ny, nx, arm.dof))
    values = np.empty((ny, nx))
    reachable = np.empty((ny, nx), dtype=bool)
    isotropy = None
    if with_isotropy:
        isotropy = values if metric == "isotropy" else np.empty((ny, nx))
    separate_isotropy = isotropy is not None and isotropy is not values
    grid = TaskGrid(x_axis, y_axis, reachable, q, values, metric, isotropy)
    rows_per_block = max(1, BLOCK_POINTS // nx)
    blocks = [slice(row, min(row + rows_per_block, ny)) for row in range(0, ny, rows_per_block)]
    threads = min(threads, len(blocks))
    # Without a map, a block's isotropy goes to scratch rows reused block after block (one
    # set of rows per thread).
    scratch = None
    if tally is not None and metric != "isotropy" and not separate_isotropy:
        scratch = np.empty((threads, rows_per_block, nx))
    a1, a2 = arm.lengths if arm.dof == 2 else (0.0, 0.0)
    solve_block = _rr_block if arm.joints == "RR" and a1 * a2 > 0.0 else _ik_jacobian_block

    def solve(rows: slice, slot: int) -> tuple[int, float, int] | None:
        """The block ``rows`` (``slot``: its thread's scratch), and its isotropy's sums."""
        isotropy_rows = None
        if separate_isotropy:
            isotropy_rows = isotropy[rows]  # type: ignore[index]
        elif scratch is not None:
            isotropy_rows = scratch[slot, : rows.stop - rows.start]
        solve_block(
            arm, metric, elbow, x_axis, y_axis[rows], q[rows], reachable[rows], values[rows],
            isotropy_rows,
        )  # fmt: skip
        _mark_unreachable(
            reachable[rows], q[rows], values[rows], isotropy_rows if separate_isotropy else None
        )
        if tally is None:  # the unreachable nodes are masked out, not read
            return None
        return tally.block_sums(
            values[rows] if metric == "isotropy" else isotropy_rows, reachable[rows]
        )

    def finish(rows: slice, sums: tuple[int, float, int] | None) -> None:
        if tally is not None:
            tally.add_sums(*sums)  # type: ignore[misc]
        if rows_done is not None:
            rows_done(grid, rows)
        if progress is not None:
            progress(rows.stop * nx, ny * nx)

    # Blocks of whole rows, not single points: each block is one vectorised pass whose
    # temporaries stay in the CPU cache, and its x and y come from the axes by broadcasting.
    if threads == 1:
        for rows in blocks:
            finish(rows, solve(rows, 0))
        return grid
    # Each thread takes the next block not yet taken (a thread slowed by the job's other
    # threads takes fewer); the calling thread finishes the blocks done, in order, between
    # its own.
    # A failure or an interrupt on any thread stops the others after their current block.
    taken = itertools.count()
    sums: list[tuple[int, float, int] | None] = [None] * len(blocks)
    solved = [threading.Event() for _ in blocks]
    stop = threading.Event()

    def take_blocks(slot: int) -> None:
        try:
            while not stop.is_set() and (index := next(taken)) < len(blocks):
                sums[index] = solve(blocks[index], slot)
                solved[index].set()
        except BaseException:
            stop.set()
            raise

    finished = 0
    with ThreadPoolExecutor(threads - 1, thread_name_prefix="manip-grid") as helpers:
        pending = [helpers.submit(take_blocks, slot) for slot in range(1, threads)]
        try:
            while not stop.is_set() and (index := next(taken)) < len(blocks):
                sums[index] = solve(blocks[index], 0)
                solved[index].set()
                while finished < len(blocks) and solved[finished].is_set():
                    finish(blocks[finished], sums[finished])
                    finished += 1
        except BaseException:
            stop.set()
            raise
        for future in pending:
            future.result()  # a helper's failure is raised here
    for index in range(finished, len(blocks)):
        finish(blocks[index], sums[index])
    return grid


def _mark_unreachable(
    reachable: np.ndarray,
    q: np.ndarray,
    values: np.ndarray,
    isotropy: np.ndarray | None = None,
) -> None:
    """NaN in ``q: (rows, nx, n)``, ``values: (rows, nx)`` and ``isotropy`` (the same shape, if
    given) where ``reachable`` is False.

    By adding ``0`` or ``NaN``, a plain vectorised pass per column: a masked assignment into
    the interleaved ``q`` (``np.copyto(..., where=)``) measured ten times slower.
    """
    if reachable.all():
        return
    poison = np.where(reachable, 0.0, np.nan)  # (rows, nx)
    values += poison
    if isotropy is not None:
        isotropy += poison
    for j in range(q.shape[-1]):  # the joints (two)
        column = q[..., j]
        np.add(column, poison, out=column)


def _ik_jacobian_block(
    arm: Arm,
    metric: str,
    elbow: Elbow,
    x_axis: np.ndarray,
    y_rows: np.ndarray,
    q_out: np.ndarray,
    reachable_out: np.ndarray,
    values_out: np.ndarray,
    isotropy_out: np.ndarray | None = None,
) -> None:
    """Closed-form IK, the Jacobian at the solution and the metric of it (and its isotropy
    index into ``isotropy_out``, if given), for any 2-DOF arm."""
    points = np.empty((y_rows.size, x_axis.size, 2))  # (rows, nx, 2)
    points[..., 0] = x_axis[None, :]
    points[..., 1] = y_rows[:, None]
    q, reachable, jacobian = arm.inverse_kinematics_with_jacobian(points, elbow=elbow)
    q_out[...] = q
    reachable_out[...] = reachable
    invariants = jacobian_invariants(jacobian)
    values_out[...] = metric_of_invariants(metric)(*invariants)
    if isotropy_out is not None:
        isotropy_out[...] = metric_of_invariants("isotropy")(*invariants)


def _rr_block(
    arm: Arm,
    metric: str,
    elbow: Elbow,
    x_axis: np.ndarray,
    y_rows: np.ndarray,
    q_out: np.ndarray,
    reachable_out: np.ndarray,
    values_out: np.ndarray,
    isotropy_out: np.ndarray | None = None,
) -> None:
    """The RR arm's IK and metric on a block of rows, from the elbow angle alone.

    Turning the whole arm by ``q₁`` turns the Jacobian, ``J(q₁, q₂) = R(q₁) J(0, q₂)``, and
    leaves ``J Jᵀ``'s eigenvalues unchanged, so every metric depends on ``q₂`` only (for
    Yoshikawa's measure this is the classic ``w = a₁ a₂ |sin q₂|``; Yoshikawa 1985). With
    ``m = a₂ sin q₂`` and ``n = a₂ cos q₂`` the Jacobian at ``q₁ = 0`` is

        relative angles: J = [[−m, −m], [a₁ + n, n]],   absolute: J = J_rel T = [[0, −m], [a₁, n]],

    so ``J Jᵀ = [[a, b], [b, c]]`` and ``det(J Jᵀ) = (a₁ m)²`` (both conventions) come from the
    IK's own ``cos q₂, sin q₂``: no Jacobian, sine or cosine is evaluated. ``q₁`` is still
    solved, for the grid's joint coordinates and the joint limits. The isotropy index
    ``√det / λ_max`` into ``isotropy_out`` (if given) comes from the same two invariants.
    """
    a1, a2 = arm.lengths
    sign = -1.0 if elbow == "up" else 1.0
    x_row = x_axis[None, :]  # (1, nx)
    y_column = y_rows[:, None]  # (rows, 1)
    r_sq = y_column * y_column + x_row * x_row  # (rows, nx)
    cos_q2, sin_q2, q2, reachable = rr_elbow(r_sq, a1, a2, sign, tolerance=1e-9)
    rr_shoulder(x_row, y_column, cos_q2, sin_q2, a1, a2, out=q_out[..., 0])
    if arm.angle_convention == "absolute":
        q_out[..., 1] = wrap_angle(q_out[..., 0] + q2)
    else:
        q_out[..., 1] = q2
    if arm.restricting.any():  # only joints whose limits restrict (a full turn does not)
        reachable &= arm.within_limits(q_out)
    reachable_out[...] = reachable

    m = np.multiply(a2, sin_q2, out=sin_q2)
    n = np.multiply(a2, cos_q2, out=cos_q2)
    if arm.angle_convention == "absolute":
        a = m * m
        b = -m * n
        c = n * n
        c += a1 * a1
    else:
        a = m * m
        a *= 2.0
        b = 2.0 * n
        b += a1
        b *= m
        np.negative(b, out=b)
        c = n + a1
        c *= c
        c += n * n
    lambda_max = gram_max(a, b, c)
    determinant = np.multiply(a1, m, out=m)
    determinant *= determinant
    np.minimum(determinant, lambda_max * lambda_max, out=determinant)
    determinant = snapped_determinant(lambda_max, determinant)
    values_out[...] = metric_of_invariants(metric)(lambda_max, determinant)
    if isotropy_out is not None:
        # √det / λ_max in place (λ_max ≥ (a₁ + a₂ cos q₂)² + ... > 0 for a₁ a₂ > 0), clamped
        # to 1 as metrics.isotropy_index clamps the rounding at an isotropic point.
        np.sqrt(determinant, out=isotropy_out)
        np.divide(isotropy_out, lambda_max, out=isotropy_out)
        np.minimum(isotropy_out, 1.0, out=isotropy_out)


@dataclass(frozen=True)
class _SearchTargets:
    """The nodes of a grid that the self-motion search maps: ``candidates`` (flat node indices
    within the reach annulus) at ``px, py``; the points searched, ``targets: (K, 2)`` (one per
    distinct radius where the arm turns freely, ``inverse`` mapping each candidate to its
    radius; else the candidates themselves) and their ``neighbours``."""

    candidates: np.ndarray
    px: np.ndarray
    py: np.ndarray
    rotational: bool
    targets: np.ndarray
    inverse: np.ndarray | None
    neighbours: np.ndarray


def _search_targets(arm: Arm, x_axis: np.ndarray, y_axis: np.ndarray) -> _SearchTargets:
    nx, ny = x_axis.size, y_axis.size
    lengths = np.asarray(arm.lengths)
    total = float(lengths.sum())
    inner = max(0.0, 2.0 * float(lengths.max()) - total)  # any limits only shrink the annulus
    r_sq = x_axis[None, :] ** 2 + y_axis[:, None] ** 2  # (ny, nx)
    slack = 1e-9 * total
    candidates = np.flatnonzero(
        (r_sq <= (total + slack) ** 2) & (r_sq >= max(inner - slack, 0.0) ** 2)
    )
    rows, columns = np.divmod(candidates, nx)
    px, py = x_axis[columns], y_axis[rows]
    rotational = turns_freely(arm)
    inverse = None
    if rotational:
        # The node's offset from the centre in half-steps: (2i − (n − 1)) is an integer, so
        # nodes at one radius share one key exactly. Keys are sorted: the next radius out
        # and in are each radius's neighbours.
        key = (2 * columns - (nx - 1)) ** 2 + (2 * rows - (ny - 1)) ** 2
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        targets = np.stack([np.hypot(px[first], py[first]), np.zeros(first.size)], axis=-1)
        order = np.arange(first.size)
        neighbours = np.stack([order - 1, np.where(order + 1 < first.size, order + 1, -1)], -1)
    else:
        targets = np.stack([px, py], axis=-1)
        neighbours = _grid_neighbours(candidates, nx, ny)
    return _SearchTargets(candidates, px, py, rotational, targets, inverse, neighbours)


def self_motion_search_points(arm: Arm, resolution: int) -> int:
    """How many points :func:`self_motion_task_grid` searches at ``resolution``: the distinct
    radii of the grid's reachable nodes where the arm turns freely, else the nodes."""
    x_axis, y_axis = square_axes(arm, resolution)
    return int(_search_targets(arm, x_axis, y_axis).targets.shape[0])


def self_motion_task_grid(
    arm: Arm,
    metric: str,
    resolution: int,
    budget: SelfMotionBudget | None = None,
    reduce: Literal["max", "min"] = "max",
    progress: Callable[[int, int], None] | None = None,
    *,
    with_isotropy: bool = False,
    engine: Engine = "reference",
) -> TaskGrid:
    """The best (``reduce="max"``) or worst value over the self-motion at every task point.

    For a redundant chain of revolute joints every reachable point is reached by an
    ``(n − 2)``-dimensional family of configurations. :func:`manip.selfmotion.best_over_self_motion`
    searches it at each point — Halton samples of the distal joints, each with the closed-form
    IK of the RR arm it leaves, then gradient ascent from the best few (``budget``; None: the
    default) — at a cost linear in the points, samples and steps. ``q`` holds the
    configuration found, ``values`` the metric there (of :meth:`Arm.jacobian` at ``q``),
    ``search`` what the samples alone gave and where the ascent converged.

    Turning the whole arm by ``q₁`` turns every Jacobian, ``J(q₁ + δ, q₂, …) = R(δ) J(q)``, and
    leaves the metrics unchanged (see :func:`_rr_block`). So where the limits allow any such
    turn (a full-turn ``q₁`` in relative angles, no restricting limit in absolute ones) the
    best value is a function of the radius: the search runs once per distinct radius of the
    grid's nodes (about an eighth of them, by the grid's own symmetry) and each node gets its
    radius's configuration turned to its bearing.

    ``engine``: what runs the ascent (:func:`manip.selfmotion.best_over_self_motion`).
    """
    check_chain(arm)
    metric_function(metric)  # an unknown name fails here, before any work
    budget = SelfMotionBudget() if budget is None else budget
    x_axis, y_axis = square_axes(arm, resolution)
    nx, ny = x_axis.size, y_axis.size
    search = _search_targets(arm, x_axis, y_axis)
    candidates, px, py, targets = search.candidates, search.px, search.py, search.targets
    rotational, inverse, neighbours = search.rotational, search.inverse, search.neighbours
    report = None
    if progress is not None:  # in grid nodes, whether the search runs per node or per radius

        def report(done: int, total: int) -> None:
            progress(round(done / total * candidates.size), candidates.size)

    found = best_over_self_motion(
        arm, metric, targets, budget, reduce, report, neighbours, engine=engine
    )
    q_found, sampled, converged = found.q, found.sampled, found.converged
    if rotational:
        q_relative = arm.to_relative(q_found)[inverse]
        q_relative[:, 0] += np.arctan2(py, px)
        q_found = wrap_angle(arm.from_relative(q_relative))
        sampled, converged = sampled[inverse], converged[inverse]
    q = np.full((ny * nx, arm.dof), np.nan)
    values = np.full(ny * nx, np.nan)
    q[candidates] = q_found
    metric_of = metric_function(metric)
    isotropy = np.full(ny * nx, np.nan) if with_isotropy and metric != "isotropy" else None
    for start in range(0, candidates.size, BLOCK_POINTS):  # the metric of the found q
        block = candidates[start : start + BLOCK_POINTS]
        jacobian = arm.jacobian(q[block])  # (B, 2, n)
        values[block] = metric_of(jacobian)
        if isotropy is not None:
            isotropy[block] = isotropy_index(jacobian)
    reachable = ~np.isnan(q[:, 0])
    values[~reachable] = np.nan
    if with_isotropy and isotropy is None:
        isotropy = values
    elif isotropy is not None:
        isotropy[~reachable] = np.nan
    sampled_map = np.full(ny * nx, np.nan)
    sampled_map[candidates] = sampled
    converged_map = np.zeros(ny * nx, dtype=bool)
    converged_map[candidates] = converged
    shape = (ny, nx)
    return TaskGrid(
        x_axis,
        y_axis,
        reachable.reshape(shape),
        q.reshape(*shape, arm.dof),
        values.reshape(shape),
        metric,
        None if isotropy is None else isotropy.reshape(shape),
        SearchReport(budget, sampled_map.reshape(shape), converged_map.reshape(shape)),
    )


def _grid_neighbours(cells: np.ndarray, nx: int, ny: int) -> np.ndarray:
    """``(K, 4)``: for each of the flat node indices ``cells``, the position in ``cells`` of
    its left, right, lower and upper grid neighbour (−1 where that is not among them)."""
    position = np.full(nx * ny, -1)
    position[cells] = np.arange(cells.size)
    rows, columns = np.divmod(cells, nx)
    neighbours = np.full((cells.size, 4), -1)
    for k, (dr, dc) in enumerate([(0, -1), (0, 1), (-1, 0), (1, 0)]):
        r, c = rows + dr, columns + dc
        inside = (r >= 0) & (r < ny) & (c >= 0) & (c < nx)
        neighbours[inside, k] = position[r[inside] * nx + c[inside]]
    return neighbours


def joint_space_grid(
    arm: Arm, metric: str, resolution: int, *, with_isotropy: bool = False
) -> JointGrid:
    """The metric on ``resolution`` samples per joint over the joint limits (any arm), and the
    isotropy index of every sample with ``with_isotropy``.

    Revolute joints with full-turn limits are sampled without the duplicate endpoint.
    """
    if resolution < 2:
        raise ManipError(f"grid.resolution: {resolution} must be >= 2 points per joint")
    metric_function(metric)  # an unknown name fails here, before any work
    axes = []
    for joint, (lo, hi) in zip(arm.joints, arm.limits, strict=True):
        full_turn = joint == "R" and hi - lo >= 2.0 * np.pi - 1e-12
        axes.append(np.linspace(lo, hi, resolution, endpoint=not full_turn))
    q = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, arm.dof)  # (N, n)
    invariants = jacobian_invariants(arm.jacobian(q))
    values = metric_of_invariants(metric)(*invariants)
    isotropy = None
    if with_isotropy:
        isotropy = values if metric == "isotropy" else metric_of_invariants("isotropy")(*invariants)
    return JointGrid(q, arm.forward_kinematics(q), values, metric, isotropy)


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
    flat, inside = _nearest_cells(points, x_axis, y_axis)
    fill = -np.inf if reduce == "max" else np.inf
    grid = np.full(x_axis.size * y_axis.size, fill)
    (np.maximum if reduce == "max" else np.minimum).at(grid, flat, values[inside])
    landed = np.bincount(flat, minlength=grid.size) > 0
    grid[~landed] = np.nan
    return grid.reshape(y_axis.size, x_axis.size)


def _nearest_cells(
    points: np.ndarray, x_axis: np.ndarray, y_axis: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The flat index ``row * nx + column`` of the nearest grid node of each of the ``points:
    (N, 2)`` that fall on the grid, and the ``(N,)`` mask of those that do."""
    dx = x_axis[1] - x_axis[0]
    dy = y_axis[1] - y_axis[0]
    column = np.rint((points[:, 0] - x_axis[0]) / dx).astype(np.int64)
    row = np.rint((points[:, 1] - y_axis[0]) / dy).astype(np.int64)
    inside = (column >= 0) & (column < x_axis.size) & (row >= 0) & (row < y_axis.size)
    return row[inside] * x_axis.size + column[inside], inside


def best_sample_per_cell(
    points: np.ndarray, values: np.ndarray, x_axis: np.ndarray, y_axis: np.ndarray
) -> np.ndarray:
    """Which of the samples ``values: (N,)`` at ``points: (N, 2)`` is the largest in each cell.

    The cells are those of :func:`bin_to_task_grid` (each sample goes to its nearest node), so
    ``values[best]`` is ``bin_to_task_grid(..., reduce="max")`` where ``best >= 0``. Returns
    ``(ny, nx)`` sample indices, ``-1`` where no sample landed: anything else known of the
    samples (their isotropy index, their configuration) can be mapped the same way. One sort
    of the samples by (cell, value); the last of each cell's run is its best.
    """
    flat, inside = _nearest_cells(points, x_axis, y_axis)
    samples = np.flatnonzero(inside)
    order = np.lexsort((values[samples], flat))  # by cell, then by value
    cells = flat[order]
    last = np.ones(cells.size, dtype=bool)
    last[:-1] = cells[1:] != cells[:-1]
    best = np.full(x_axis.size * y_axis.size, -1, dtype=np.int64)
    best[cells[last]] = samples[order[last]]
    return best.reshape(y_axis.size, x_axis.size)


@dataclass(frozen=True)
class GlobalIndices:
    """Design indices of a whole workspace ``W`` (see :func:`global_indices`).

    Attributes:
        gci: the global conditioning index, the mean of ``1/κ`` over ``W``, in ``[0, 1]``.
        area: the reachable area ``|W|`` (square units of the arm's lengths, m²).
        dexterous_fraction: the share of ``|W|`` where ``1/κ`` is at least the threshold.
        dexterous_area: that part's area, ``area * dexterous_fraction``.
    """

    gci: float
    area: float
    dexterous_fraction: float

    @property
    def dexterous_area(self) -> float:
        return self.area * self.dexterous_fraction


@dataclass
class IsotropyTally:
    """Running sums of the isotropy index over the reachable nodes of a task-plane grid, added
    a block of nodes at a time (:func:`task_space_grid`'s ``tally``), for
    :func:`global_indices`: the indices without keeping a map of the whole grid."""

    dexterous_threshold: float
    count: int = 0
    total: float = 0.0
    dexterous: int = 0

    def add(self, isotropy: np.ndarray, reachable: np.ndarray) -> None:
        """The nodes ``isotropy`` where ``reachable`` (the same shape); what the others hold
        (NaN, or anything) does not count."""
        self.add_sums(*self.block_sums(isotropy, reachable))

    def block_sums(self, isotropy: np.ndarray, reachable: np.ndarray) -> tuple[int, float, int]:
        """What :meth:`add` would add for these nodes, ``(count, total, dexterous)``, without
        adding it (a helper thread computes a block's sums; the sums are added in order)."""
        count = int(np.count_nonzero(reachable))
        # Zero where unreachable, then plain sums: a masked sum (np.sum(where=)) is much
        # slower on a block (benchmarks/README.md, target 7).
        masked = np.where(reachable, isotropy, 0.0)
        if self.dexterous_threshold > 0.0:  # the zeros never reach it
            dexterous = int(np.count_nonzero(masked >= self.dexterous_threshold))
        else:
            dexterous = count
        return count, float(masked.sum()), dexterous

    def add_sums(self, count: int, total: float, dexterous: int) -> None:
        """Add one block's :meth:`block_sums`."""
        self.count += count
        self.total += total
        self.dexterous += dexterous

    def indices(self, cell_area: float) -> GlobalIndices:
        """The indices of what was added, each node standing for ``cell_area``."""
        if self.count == 0:
            return GlobalIndices(float("nan"), 0.0, float("nan"))
        count = self.count
        return GlobalIndices(self.total / count, count * float(cell_area), self.dexterous / count)


def global_indices(
    isotropy: np.ndarray, cell_area: float, dexterous_threshold: float
) -> GlobalIndices:
    """The global indices of the workspace sampled by a task-plane grid.

    ``isotropy: (ny, nx)`` holds the isotropy index ``1/κ = σ_min/σ_max`` of the configuration
    at each node (NaN where the node is not reachable); each node stands for its cell of
    ``cell_area = h_x h_y``. With ``W`` the reachable set and ``N`` its nodes:

    - global conditioning index (Gosselin & Angeles 1991, doi:10.1115/1.2912772, their
      definition of the index; see docs/design.md)
      ``η = ∫_W (1/κ) dW / ∫_W dW ≈ (1/N) Σ_i 1/κ_i`` — the area-weighted mean over the task
      plane (the nodes have equal cells);
    - reachable area ``|W| = ∫_W dW ≈ N h_x h_y``; the cells cut by the boundary ``∂W`` are
      counted whole or not at all, so ``| N h_x h_y − |W| |`` is at most the area of the band
      of points within ``h/√2`` of ``∂W``: about ``√2 h L`` for a boundary of length ``L``
      (much less in practice, where the cells in and out cancel);
    - dexterous fraction ``|{x ∈ W : 1/κ(x) ≥ t}| / |W|`` with ``t = dexterous_threshold``.

    A grid without a reachable node has area 0 and NaN for the two means. The same as an
    :class:`IsotropyTally` of the map's blocks.
    """
    tally = IsotropyTally(dexterous_threshold)
    tally.add(isotropy, ~np.isnan(isotropy))
    return tally.indices(cell_area)


def _extremum_indices(flat_values: np.ndarray) -> tuple[int, int]:
    """Flat indices of the smallest and largest value, NaN (unreachable) ignored."""
    # fmin/fmax skip NaN; the first index holding each extremum is the one argmin/argmax of
    # the reachable values gives, without gathering them (a 2000² map is 4 M values).
    if not flat_values.size or np.isnan(low := np.fmin.reduce(flat_values)):
        raise ManipError("workspace: no reachable point on the grid; raise grid.resolution")
    high = np.fmax.reduce(flat_values)
    return int(np.argmax(flat_values == low)), int(np.argmax(flat_values == high))


def metric_extrema(
    values: np.ndarray, points: np.ndarray, q: np.ndarray
) -> tuple[Extremum, Extremum]:
    """Smallest and largest finite value with their task and joint coordinates.

    ``values: (...)``, ``points: (..., 2)``, ``q: (..., n)``; NaN entries (unreachable) are
    ignored; ``inf`` (a condition number at a singularity) counts as the largest value.
    """
    flat_values = values.reshape(-1)
    flat_points = points.reshape(-1, 2)
    flat_q = q.reshape(-1, q.shape[-1])
    low, high = _extremum_indices(flat_values)
    return (
        Extremum(float(flat_values[low]), flat_points[low].copy(), flat_q[low].copy()),
        Extremum(float(flat_values[high]), flat_points[high].copy(), flat_q[high].copy()),
    )


def task_grid_extrema(grid: TaskGrid) -> tuple[Extremum, Extremum]:
    """:func:`metric_extrema` of a task grid (NaN exactly where unreachable), without
    building its points: the two extrema's task coordinates come from the axes.
    """
    flat_values = grid.values.reshape(-1)
    flat_q = grid.q.reshape(-1, grid.q.shape[-1])
    nx = grid.x_axis.size

    def at(index: int) -> Extremum:
        x = np.array([grid.x_axis[index % nx], grid.y_axis[index // nx]])
        return Extremum(float(flat_values[index]), x, flat_q[index].copy())

    low, high = _extremum_indices(flat_values)
    return at(low), at(high)
