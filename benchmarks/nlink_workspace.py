"""Target 7: workspace maps of n-link arms at a cost linear in the work, not exponential in n.

- **9a** the RRRR workspace job at the defaults (``grid.resolution=201``, ``metric=isotropy``,
  the search's default budget), the whole job as ``manip-run`` runs it once Hydra has composed
  it (the spec built, the map, ellipses, ``grid.parquet``, ``run.rrd``, the summary):
  goal ≤ 20 s. **9b** the same for 8 unit links: ≤ 120 s, and **9c** its largest isotropy
  index ≥ 0.99 (printed in %: the fixed line format has no unitless figure).
- **Cost against the joint count**, 3 – 10 unit links at the same resolution: the library map
  (``manip.workspace.self_motion_task_grid``) and the whole job, with the points the search
  ran on (one per distinct radius: the arm turns as a whole) and the time per point; beside it
  today's exhaustive grid (``exhaustive_self_motion_task_grid``, ``grid.joint_resolution=48``
  samples per distal joint) for RRR, timed, and for RRRR timed on 12² distal samples and
  scaled to 48² (its cost is one identical pass over the grid per sample).
- **Convergence**: the new map against the exhaustive one for RRR (201², 48 samples) and RRRR
  (101², 32² samples), every metric at the default budget: the worst shortfall of a node
  (relative to max(1, |value|)), the share of nodes the search beats by more than 1e-6 and
  the mean gain; then the budget (``grid.samples`` with and without the ascent) against the
  shortfall, for RRRR against the exhaustive map and for 8 links against a map with 8x the
  samples, 2x the starts and 4x the steps.
- **9** the 8-link library map (201², isotropy, the default budget) on the NumPy reference
  (``engine="reference"``, the search as on main at 77a3a2b) against the compiled ascent
  (``engine="compiled"``, :mod:`manip.compiled.selfmotion`), alternating, CPU seconds of the
  process (``time.process_time``: every thread's; the wall time beside it); the maps must be
  identical. Goal ≤ 0.5x. Before it, in fresh child processes with an empty
  ``NUMBA_CACHE_DIR``, the kernel's first-run compile and, in another, its load from that
  cache (numba's import and the cached kernel), each stated apart.
- **Memory**: the peak resident size of the 8-link job at 201² and 601² in fresh child
  processes (``VmHWM``), for ``runner.memory``'s model.

Times are minima of ``--repeats`` runs; the machine is shared, so the load average is printed
first. Usage: ``uv run python benchmarks/nlink_workspace.py [--quick] [--links 3-10]
[--skip-convergence] [--skip-memory] [--only-9]`` (``--only-9``: target 9 alone, ~2 minutes).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _bench import ROOT, machine, parser, peak_rss_mib, ratio_line, seconds, value_line

# The exhaustive reference map lives with the tests' helpers.
sys.path.insert(0, str(ROOT / "tests"))

DEFAULT_RESOLUTION = 201
#: n -> distal samples per joint the exhaustive map is timed with, then scaled to 48 per joint
#: (its cost is one identical pass over the grid per sample)
EXHAUSTIVE_TIMED = {3: 48, 4: 12, 5: 4}


def chain(n: int, *extra: str) -> list[str]:
    """Overrides of a workspace job on ``n`` unit revolute links."""
    lengths = ",".join(["1.0"] * n)
    return [
        "task=workspace",
        "arm=rrr",
        f"arm.name=r{n}",
        f"arm.joints={'R' * n}",
        f"arm.lengths=[{lengths}]",
        *extra,
    ]


def whole_job(overrides: list[str]) -> tuple[float, dict]:
    """One whole job into a fresh directory: its seconds and its summary row."""
    from runner.api import compose_config, execute
    from runner.context import JobContext

    cfg = compose_config(overrides)
    with tempfile.TemporaryDirectory(prefix="manip-bench-nlink-") as directory:
        started = time.perf_counter()
        summary = execute(cfg, JobContext(Path(directory) / "job", overrides))
        elapsed = time.perf_counter() - started
    return elapsed, summary.iloc[0].to_dict()


def timed(repeats: int, function, *args):
    """The fastest of ``repeats`` calls ``function(*args)``: ``(seconds, its result)``."""
    best = None
    for _ in range(repeats):
        started = time.perf_counter()
        result = function(*args)
        elapsed = time.perf_counter() - started
        if best is None or elapsed < best[0]:
            best = (elapsed, result)
    return best


# ------------------------------------------------------------------------------------ targets
def targets(resolution: int, repeats: int) -> None:
    print(f"\nTargets: whole jobs at grid.resolution={resolution}, the default budget")
    times, rows = {}, {}
    for n in (4, 8):
        overrides = chain(n, f"grid.resolution={resolution}")
        runs = [whole_job(overrides) for _ in range(repeats)]
        times[n], rows[n] = min(runs, key=lambda run: run[0])
        print(
            f"    {n} links: {seconds(times[n])}; {rows[n]['map_budget']}; "
            f"map_converged {rows[n]['map_converged']:.4f}; max {rows[n]['max']:.6f}",
            flush=True,
        )
    max_isotropy = rows[8]["max"]
    value_line("9a", f"RRRR workspace job, defaults ({resolution}^2)", times[4], "<= 20", "s")
    value_line("9b", f"8-link workspace job, defaults ({resolution}^2)", times[8], "<= 120", "s")
    value_line("9c", "8-link workspace job, max isotropy index", 100 * max_isotropy, ">= 99", "%")


# ------------------------------------------------------------------------------------ target 9
def kernel_child() -> None:
    """In this fresh process: the first compiled ascent (numba's import and the kernel, compiled
    or loaded from ``NUMBA_CACHE_DIR``), CPU and wall seconds as JSON."""
    from manip.arm import Arm
    from manip.compiled.selfmotion_plan import ascend

    arm = Arm("R" * 8, (1.0,) * 8)
    cpu, wall = time.process_time(), time.perf_counter()
    ascend(arm, "isotropy", "max", np.array([0.5]), np.full((1, 6), 0.3), np.ones(1),
           np.array([[3.0, 0.0]]), 5)  # fmt: skip
    print(json.dumps({"cpu": time.process_time() - cpu, "wall": time.perf_counter() - wall}))


def kernel_costs() -> None:
    print("\nThe compiled ascent's start, in fresh processes with an empty NUMBA_CACHE_DIR:")
    with tempfile.TemporaryDirectory(prefix="manip-bench-numba-") as directory:
        for what in ("first run (compiles, writes the cache)", "second run (loads the cache)"):
            done = subprocess.run(
                [sys.executable, __file__, "--kernel-child"], cwd=ROOT, capture_output=True,
                text=True, check=True, env={**os.environ, "NUMBA_CACHE_DIR": directory},
            )  # fmt: skip
            cost = json.loads(done.stdout.strip().splitlines()[-1])
            print(f"    {what}: {cost['cpu']:.2f} s CPU, {cost['wall']:.2f} s wall", flush=True)


def target_9(resolution: int, repeats: int) -> None:
    from manip.arm import Arm
    from manip.compiled.cache import thread_count
    from manip.workspace import self_motion_task_grid

    arm = Arm("R" * 8, (1.0,) * 8)
    self_motion_task_grid(arm, "isotropy", 11, engine="compiled")  # the kernel loaded (cache)
    print(
        f"\nTarget 9: the 8-link library map ({resolution}^2, isotropy, default budget), "
        f"NumPy vs compiled ({thread_count()} threads), alternating, {repeats} rounds"
    )
    best: dict[str, tuple[float, float]] = {}
    maps = {}
    for _ in range(repeats):
        for engine in ("reference", "compiled"):
            cpu, wall = time.process_time(), time.perf_counter()
            maps[engine] = self_motion_task_grid(arm, "isotropy", resolution, engine=engine)
            spent = (time.process_time() - cpu, time.perf_counter() - wall)
            best[engine] = min(best.get(engine, spent), spent)
            print(f"    {engine:>9}: {spent[0]:.2f} s CPU, {spent[1]:.2f} s wall", flush=True)
    reference, compiled = maps["reference"], maps["compiled"]
    same = np.array_equal(reference.values, compiled.values, equal_nan=True) and np.array_equal(
        reference.q, compiled.q, equal_nan=True
    )
    difference = np.nanmax(np.abs(reference.values - compiled.values))
    print(
        f"    maps {'identical (values and configurations, bit for bit)' if same else 'DIFFER'}"
        f"; largest difference {difference:.1e}; wall {best['reference'][1]:.2f} vs "
        f"{best['compiled'][1]:.2f} s ({best['compiled'][1] / best['reference'][1]:.3f}x)"
    )
    ratio_line(
        9, "8-link map, compiled / NumPy (CPU s, best of each)",
        best["compiled"][0] / best["reference"][0], "<= 0.5",
    )  # fmt: skip


# ------------------------------------------------------------------------------------ cost
def cost_table(links: list[int], resolution: int, repeats: int) -> None:
    from reference_maps import exhaustive_self_motion_task_grid

    from manip.arm import Arm
    from manip.workspace import self_motion_task_grid

    print(f"\nCost against the joint count ({resolution}^2 grid, isotropy, default budget):")
    print(
        f"    {'n':>3} {'library map':>12} {'whole job':>10} {'radii':>6} {'per radius':>11} "
        f"{'converged':>9} {'max':>7} {'mean':>7}   exhaustive (48 per distal joint)"
    )
    for n in links:
        arm = Arm("R" * n, (1.0,) * n)
        library, grid = timed(repeats, self_motion_task_grid, arm, "isotropy", resolution)
        job = min(whole_job(chain(n, f"grid.resolution={resolution}"))[0] for _ in range(repeats))
        radii = _distinct_radii(grid)
        converged = float(np.mean(grid.search.converged[grid.reachable]))
        exhaustive = ""
        if n in EXHAUSTIVE_TIMED:  # timed on `per_joint` samples per joint, scaled to 48
            per_joint = EXHAUSTIVE_TIMED[n]
            part, _ = timed(
                1, exhaustive_self_motion_task_grid, arm, "isotropy", resolution, per_joint
            )
            old = part * (48 / per_joint) ** (n - 2)
            scaled = (
                "" if per_joint == 48 else f", scaled from {per_joint}^{n - 2}: {seconds(part)}"
            )
            exhaustive = f"{seconds(old)} (48^{n - 2} samples{scaled}): {old / library:.0f}x"
        print(
            f"    {n:>3} {seconds(library):>12} {seconds(job):>10} {radii:>6} "
            f"{seconds(library / radii):>11} {converged:>9.4f} {np.nanmax(grid.values):>7.4f} "
            f"{np.nanmean(grid.values):>7.4f}   {exhaustive}",
            flush=True,
        )


def _distinct_radii(grid) -> int:
    nx, ny = grid.x_axis.size, grid.y_axis.size
    rows, columns = np.nonzero(grid.reachable)
    return int(np.unique((2 * columns - (nx - 1)) ** 2 + (2 * rows - (ny - 1)) ** 2).size)


# ------------------------------------------------------------------------------------ convergence
def shortfall(new, reference, metric: str) -> np.ndarray:
    """How far each node of ``new`` is below ``reference`` (positive: worse), relative to
    max(1, |value|); for the condition number (the largest over the self-motion) in 1/κ."""
    reached = reference.reachable
    if metric == "condition":
        a, b = -1.0 / new.values[reached], -1.0 / reference.values[reached]
    else:
        a, b = new.values[reached], reference.values[reached]
    return (b - a) / np.maximum(1.0, np.abs(b))


def convergence(quick: bool) -> None:
    from reference_maps import exhaustive_self_motion_task_grid

    from manip.arm import Arm
    from manip.selfmotion import SelfMotionBudget
    from manip.workspace import self_motion_task_grid

    cases = [(3, 21 if quick else 201, 12 if quick else 48)]
    cases.append((4, 21 if quick else 101, 8 if quick else 32))
    print("\nConvergence: the default search against the exhaustive grid, every node it reaches")
    print(
        f"    {'arm':>5} {'grid':>5} {'samples':>8} {'metric':>10} {'worst shortfall':>16} "
        f"{'better by >1e-6':>16} {'mean gain':>10}"
    )
    for n, resolution, per_joint in cases:
        arm = Arm("R" * n, (1.0,) * n)
        for metric in ("isotropy", "yoshikawa", "sigma_min", "condition"):
            reference = exhaustive_self_motion_task_grid(arm, metric, resolution, per_joint)
            new = self_motion_task_grid(arm, metric, resolution)
            missing = int(np.sum(reference.reachable & ~new.reachable))
            short = shortfall(new, reference, metric)
            print(
                f"    {'R' * n:>5} {resolution:>5} {f'{per_joint}^{n - 2}':>8} {metric:>10} "
                f"{short.max():>16.1e} {100 * np.mean(short < -1e-6):>15.1f}% "
                f"{-short.mean():>10.1e}"
                + (f"  ({missing} nodes not reached!)" if missing else ""),
                flush=True,
            )
    resolution = 21 if quick else 101
    per_joint = 8 if quick else 32
    bigger = SelfMotionBudget(256, 8, 40) if quick else SelfMotionBudget(8192, 8, 400)
    references = [
        (
            4,
            f"the exhaustive map, {per_joint}^2 samples",
            exhaustive_self_motion_task_grid,
            per_joint,
        ),
        (8, f"the search with {bigger.describe()}", self_motion_task_grid, bigger),
    ]
    print(f"\nConvergence in the budget ({resolution}^2 grid, 4 starts; shortfall as above)")
    print(
        f"    {'samples':>8} {'steps':>5} {'metric':>10} {'worst':>9} {'99th %':>9} "
        f"{'mean':>9} {'nodes >1e-3':>11} {'time':>8}"
    )
    sample_counts = [16, 64] if quick else [64, 256, 1024, 4096]
    for n, name, reference_of, size in references:
        arm = Arm("R" * n, (1.0,) * n)
        for metric in ("isotropy", "yoshikawa"):
            reference = reference_of(arm, metric, resolution, size)
            print(f"  {n} unit links against {name}:")
            for samples in sample_counts:
                for steps in (0, 100):
                    budget = SelfMotionBudget(samples, 4, steps)
                    elapsed, new = timed(1, self_motion_task_grid, arm, metric, resolution, budget)
                    short = shortfall(new, reference, metric)
                    print(
                        f"    {samples:>8} {steps:>5} {metric:>10} {short.max():>9.1e} "
                        f"{np.quantile(short, 0.99):>9.1e} {short.mean():>9.1e} "
                        f"{100 * np.mean(short > 1e-3):>10.2f}% {seconds(elapsed):>8}",
                        flush=True,
                    )


# ------------------------------------------------------------------------------------ memory
def child(n: int, resolution: int) -> None:
    """Run one job in this fresh process; print its peak resident size."""
    import runner.job  # noqa: F401  (what every job imports, before the baseline)
    from runner.api import compose_config
    from runner.build import build
    from runner.memory import estimate

    overrides = chain(n, f"grid.resolution={resolution}")
    estimated = estimate(build(compose_config(overrides))).bytes / 2**20
    before = peak_rss_mib()
    elapsed, _ = whole_job(overrides)
    print(
        json.dumps(
            {
                "peak_mib": peak_rss_mib(),
                "before_mib": before,
                "estimate_mib": estimated,
                "seconds": elapsed,
            }
        )
    )


def memory(quick: bool) -> None:
    print("\nMemory: peak resident size of the 8-link job in a fresh process (VmHWM)")
    for resolution in [21] if quick else [201, 601]:
        done = subprocess.run(
            [sys.executable, __file__, "--child", "8", str(resolution)],
            cwd=ROOT, capture_output=True, text=True, check=True,
        )  # fmt: skip
        result = json.loads(done.stdout.strip().splitlines()[-1])
        grown = result["peak_mib"] - result["before_mib"]
        print(
            f"    {resolution}^2: peak {result['peak_mib']:.0f} MiB, of which {grown:.0f} MiB the "
            f"job ({1024 * 1024 * grown / resolution**2:.0f} B a grid point); runner.memory's "
            f"estimate {result['estimate_mib']:.0f} MiB; {seconds(result['seconds'])}",
            flush=True,
        )


def main() -> None:
    arguments = parser(__doc__.splitlines()[0])
    arguments.add_argument(
        "--links", default=None, help="joint counts of the cost table, e.g. 3-10"
    )
    arguments.add_argument("--resolution", type=int, default=None, help="points per axis")
    arguments.add_argument("--skip-convergence", action="store_true")
    arguments.add_argument("--skip-memory", action="store_true")
    arguments.add_argument("--only-9", action="store_true", help="target 9 alone")
    arguments.add_argument("--child", type=int, nargs=2, default=None, help=argparse.SUPPRESS)
    arguments.add_argument("--kernel-child", action="store_true", help=argparse.SUPPRESS)
    args = arguments.parse_args()
    if args.child is not None:
        child(*args.child)
        return
    if args.kernel_child:
        kernel_child()
        return
    print(machine())
    resolution = args.resolution or (21 if args.quick else DEFAULT_RESOLUTION)
    repeats = args.repeats or (1 if args.quick else 2)
    first, _, last = (args.links or ("3-5" if args.quick else "3-10")).partition("-")
    links = list(range(int(first), int(last or first) + 1))
    if not args.quick:  # a compile from an empty cache is ~25 s of CPU: not for CI
        kernel_costs()
    target_9(resolution, repeats)
    if args.only_9:
        print(f"\n{machine()}")
        return
    targets(resolution, repeats)
    cost_table(links, resolution, repeats)
    if not args.skip_convergence:
        convergence(args.quick)
    if not args.skip_memory:
        memory(args.quick)
    print(f"\n{machine()}")


if __name__ == "__main__":
    main()
