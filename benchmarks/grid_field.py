"""Targets 1 and 2: the metric field over a task-plane grid, at the library level.

Target 1: ``manip.workspace.task_space_grid(rr_arm(), "isotropy", 1000)`` (closed-form IK,
Jacobian and metric at 10⁶ points) against a NumPy floor measured beside it: ``np.sin`` and
``np.cos`` once each over an array of as many points (angles in [-π, π]). Goal: <= 4x.

Target 2: the same field against the per-point way (the MATLAB port), timed on an evenly
spread sample of the grid's points and extrapolated to all of them, in two versions: with
the library's calls (``arm.inverse_kinematics`` of that one point, ``arm.jacobian``,
``np.linalg.svd``, σ_min / σ_max) and lean (scalar ``math`` IK, a 2 x 2 ``np.array``,
``np.linalg.svd``), which is what a MATLAB port looks like. Both must reproduce the field's
values. Goal: the field >= 200x faster. If Robotics Toolbox for Python is importable, its
per-point ``manipulability`` (inverse condition number of the translational rows: the same
isotropy index) on the field's IK solutions is timed too (optional, never needed):

    uv run --with roboticstoolbox-python python benchmarks/grid_field.py

Usage: ``uv run python benchmarks/grid_field.py [--quick] [--resolution N] [--sample N]``.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from _bench import interleaved_min, machine, parser, ratio_line, seconds

from manip.arm import rr_arm
from manip.workspace import task_space_grid

METRIC = "isotropy"


def per_point_isotropy(arm, points: np.ndarray) -> np.ndarray:
    """The MATLAB-port loop: IK, Jacobian, SVD and the ratio, one point at a time."""
    values = np.full(len(points), np.nan)
    for i, point in enumerate(points):
        q, reachable = arm.inverse_kinematics(point)
        if not reachable:
            continue
        sigma = np.linalg.svd(arm.jacobian(q), compute_uv=False)
        values[i] = sigma[-1] / sigma[0]
    return values


def lean_isotropy(lengths: tuple[float, float], points: np.ndarray) -> np.ndarray:
    """The same loop written as the MATLAB original was: scalar ``math`` IK, a 2 x 2 array.

    Elbow-up branch (``q₂ ≤ 0``), as :func:`task_space_grid` uses by default; the SVD is
    still ``np.linalg.svd`` of the one Jacobian.
    """
    a1, a2 = lengths
    inner, outer = abs(a1 - a2), a1 + a2
    values = np.full(len(points), np.nan)
    for i, (x, y) in enumerate(points.tolist()):
        r_sq = x * x + y * y
        if not inner * inner - 1e-9 <= r_sq <= outer * outer + 1e-9:
            continue
        cos_q2 = min(max((r_sq - a1 * a1 - a2 * a2) / (2.0 * a1 * a2), -1.0), 1.0)
        q2 = -math.acos(cos_q2)
        q1 = math.atan2(y, x) - math.atan2(a2 * math.sin(q2), a1 + a2 * math.cos(q2))
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        jacobian = np.array([[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12]])
        sigma = np.linalg.svd(jacobian, compute_uv=False)
        values[i] = sigma[-1] / sigma[0]
    return values


def toolbox_isotropy(robot, q: np.ndarray) -> np.ndarray:
    """Robotics Toolbox's ``manipulability`` per configuration (x, y rows of its Jacobian)."""
    axes = [True, True, False, False, False, False]
    values = np.full(len(q), np.nan)
    for i, qi in enumerate(q):
        if np.all(np.isfinite(qi)):
            values[i] = robot.manipulability(qi, method="invcondition", axes=axes)
    return values


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument("--resolution", type=int, default=None, help="grid points per axis")
    args_parser.add_argument("--sample", type=int, default=None, help="points of the loop")
    args = args_parser.parse_args()
    resolution = args.resolution or (120 if args.quick else 1000)
    sample_size = args.sample or (200 if args.quick else 2000)
    repeats = args.repeats or (3 if args.quick else 15)
    print(machine())

    arm = rr_arm()
    count = resolution * resolution
    angles = np.linspace(-np.pi, np.pi, count)

    def field():
        return task_space_grid(arm, METRIC, resolution)

    def floor():
        np.sin(angles)
        np.cos(angles)

    field()  # warm up (page faults of the first allocation, imports)
    best = interleaved_min({"field": field, "floor": floor}, repeats)
    print(
        f"grid field {resolution} x {resolution} ({count:,} points): {seconds(best['field'])} "
        f"({best['field'] / count * 1e9:.1f} ns a point); sin+cos floor: {seconds(best['floor'])}"
        f"; min of {repeats} interleaved repeats"
    )
    ratio_line(1, "grid field / sin+cos floor", best["field"] / best["floor"], "<= 4")

    # Target 2: the per-point loop on an evenly spread sample of the same grid's points.
    grid = field()
    flat_points = grid.points.reshape(-1, 2)
    flat_values = grid.values.reshape(-1)
    pick = np.linspace(0, count - 1, min(sample_size, count)).round().astype(np.int64)
    sample = flat_points[pick]
    loops = {
        "library calls": lambda: per_point_isotropy(arm, sample),
        "lean scalar": lambda: lean_isotropy(arm.lengths, sample),
    }
    expected = flat_values[pick]
    for name, loop in loops.items():
        # Same work on both sides: each loop reproduces the field's values.
        if not np.allclose(loop(), expected, rtol=0, atol=1e-9, equal_nan=True):
            print(f"error: the {name} loop and the field disagree", file=sys.stderr)
            raise SystemExit(1)
    loop_best = interleaved_min(loops, 1 if args.quick else 5)
    reachable_share = float(np.mean(np.isfinite(expected)))
    print(
        f"per-point loops over {len(sample)} grid points ({100 * reachable_share:.0f} % "
        "reachable; the issue quotes about 26 µs a point):"
    )
    descriptions = {
        "library calls": "arm.inverse_kinematics(point), arm.jacobian(q), np.linalg.svd",
        "lean scalar": "math-module IK, a 2 x 2 np.array, np.linalg.svd",
    }
    for name, description in descriptions.items():
        per_point = loop_best[name] / len(sample)
        print(
            f"    {name:<14} {per_point * 1e6:6.1f} µs a point, {seconds(per_point * count)} "
            f"extrapolated to the grid ({description})"
        )
    for name in loops:
        extrapolated = loop_best[name] / len(sample) * count
        ratio_line(
            2, f"per-point svd loop ({name}) / grid field", extrapolated / best["field"], ">= 200"
        )

    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("Robotics Toolbox for Python not installed: its ratio is skipped (optional)")
        return
    robot = rtb.DHRobot([rtb.RevoluteDH(a=arm.lengths[0]), rtb.RevoluteDH(a=arm.lengths[1])])
    toolbox_pick = pick[::4]  # every 4th point of the sample: the same spread, a quarter the time
    toolbox_sample = len(toolbox_pick)
    q_sample = grid.q.reshape(-1, 2)[toolbox_pick]  # the field's IK: only the metric is timed
    toolbox_isotropy(robot, q_sample[:5])  # warm up
    started = time.perf_counter()
    toolbox_values = toolbox_isotropy(robot, q_sample)
    toolbox_time = time.perf_counter() - started
    agree = np.allclose(toolbox_values, flat_values[toolbox_pick], atol=1e-9, equal_nan=True)
    toolbox_per_point = toolbox_time / toolbox_sample
    print(
        f"Robotics Toolbox {rtb.__version__} manipulability(invcondition): "
        f"{toolbox_per_point * 1e6:.1f} µs a point over {toolbox_sample} points, IK not included "
        f"(values {'agree' if agree else 'DISAGREE'} with the field)"
    )
    ratio_line(
        "2 (optional)",
        "Robotics Toolbox per-point manipulability / grid field",
        toolbox_per_point * count / best["field"],
        ">= 200",
    )


if __name__ == "__main__":
    main()
