"""Target 3: a whole workspace job against the library-level field.

The job is ``runner.job.run_job(runner.build.build(cfg), JobContext(out))`` in this process
on a config from Hydra's ``compose`` (everything ``manip-run`` does for one job but the Hydra
launch: the config checks, the grid, ellipses, ``run.rrd``, ``grid.parquet``,
``summary.parquet``). Its marginal cost per grid point,

    (t_job(1000²) − t_job(250²)) / (1000² − 250²),

is compared with the library field alone, ``task_space_grid(arm, metric, 1000)`` / 1000²,
timed beside it (goal: at most 2x). The peak memory of the 1000 x 1000 job is the peak
resident size of a child process that composes and runs only that job (goal: under 1 GiB;
``VmHWM``, see ``_bench.peak_rss_mib`` for why not ``ru_maxrss``). A per-phase
breakdown of the large job (timers wrapped around the functions the job calls) follows.

Target 3b (issue 24): the marginal cost per grid point of the whole job from the command line,
``python -m runner task=workspace grid.resolution=N`` (a fresh interpreter per job: Hydra,
imports, everything), between a 2000² and a 500² job, against the lean per-point loop of
``grid_field.py`` (scalar IK and ``np.linalg.svd`` of one 2 x 2 Jacobian a point) on an
evenly spread sample of the same grid's points, timed beside them: the loop's cost per point
over the job's marginal (goal: at least 100x).

Usage: ``uv run python benchmarks/workspace_job.py [--quick] [--high N] [--low N]
[--cli-high N] [--cli-low N] [--baseline-tree DIR]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import (
    ROOT,
    WRITER_THREAD,
    TimedPandas,
    compose_config,
    interleaved_min,
    machine,
    missing_phases,
    parser,
    peak_rss_mib,
    phase_timers,
    print_phases,
    ratio_line,
    run_whole_job,
    seconds,
    value_line,
)

OVERRIDES = ["task=workspace", "arm=rr", "metric=isotropy"]
#: Points of the grid that the per-point loop of target 3b runs over.
LOOP_SAMPLE = 4000


def job_config(resolution: int):
    return compose_config(*OVERRIDES, f"grid.resolution={resolution}")


def child(resolution: int) -> None:
    """Run one job of ``resolution``² points in this (fresh) process; print its peak RSS."""
    import runner.job  # noqa: F401  (imports before the baseline, as before: pandas, rerun)

    cfg = job_config(resolution)
    before = peak_rss_mib()
    with tempfile.TemporaryDirectory() as directory:
        started = time.perf_counter()
        run_whole_job(cfg, Path(directory) / "job")
        elapsed = time.perf_counter() - started
    print(json.dumps({"peak_mib": peak_rss_mib(), "before_mib": before, "seconds": elapsed}))


def measure_child(resolution: int) -> dict:
    result = subprocess.run(
        [sys.executable, __file__, "--child", str(resolution)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(result.stdout.strip().splitlines()[-1])


#: The phases every job of an RR arm on its task grid goes through (checked after the run).
BUILD, CONFIG_COLUMNS = "build (config checks)", "config_columns"
FIELD = "the library field (its blocks; both threads' time summed)"
CLOSED = f"grid.parquet closed and synced {WRITER_THREAD}"
EXPECTED = [
    BUILD,
    CONFIG_COLUMNS,
    FIELD,
    "task_grid_extrema",
    "ellipse configurations",
    "manipulability_ellipses",
    "write_parquet summary.parquet",
    f"grid.parquet, a band of rows {WRITER_THREAD}",
    CLOSED,
    "waiting for the writer thread",
    "recording: open_recording",
    "recording: log_heatmap",
    "recording: log_boundary",
    "recording: log_ellipses",
    "recording: log_arm_poses",
    "recording: log_points",
    "recording: workspace_blueprint",
    "recording: stream_recording (opens run.rrd)",
    "recording: close_recording (waits for rerun's writer)",
    "pd.DataFrame (summary, grid table)",
]
#: Phases that run inside another one (not added to the remainder twice).
INSIDE = {CONFIG_COLUMNS: BUILD}


def phases_of_job(cfg, out: Path) -> tuple[dict[str, float], float]:
    """One run of the job with a timer around each function it calls."""
    import manip.workspace as workspace
    import runner.build as build
    import runner.job as job
    import runner.tasks.workspace as workspace_task
    from runner.writers import rerun_common, tables, workspace_view

    patches = [
        (build, "build", BUILD),
        (build, "_columns", CONFIG_COLUMNS),  # called by build (the kinds, for their specs)
        (workspace, "_rr_block", FIELD),
        (workspace, "_ik_jacobian_block", FIELD),
        (workspace, "_mark_unreachable", FIELD),
        (workspace_task, "task_grid_extrema", "task_grid_extrema"),
        (workspace_task, "metric_extrema", "metric_extrema"),  # joint-space grids only
        (workspace_task, "ellipse_configurations", "ellipse configurations"),
        (workspace_task, "manipulability_ellipses", "manipulability_ellipses"),
        (job, "write_parquet", lambda frame, path: f"write_parquet {Path(path).name}"),
        (tables.TableAppender, "_write", f"grid.parquet, a band of rows {WRITER_THREAD}"),
        (tables.TableAppender, "_finish", CLOSED),
        (tables.TableAppender, "close", "waiting for the writer thread"),
        (rerun_common, "open_recording", "recording: open_recording"),
        (rerun_common, "log_heatmap", "recording: log_heatmap"),
        (workspace_view, "log_boundary", "recording: log_boundary"),
        (workspace_view, "log_ellipses", "recording: log_ellipses"),
        (workspace_view, "log_arm_poses", "recording: log_arm_poses"),
        (rerun_common, "log_points", "recording: log_points"),
        (workspace_view, "workspace_blueprint", "recording: workspace_blueprint"),
        (rerun_common, "stream_recording", "recording: stream_recording (opens run.rrd)"),
        (rerun_common, "close_recording", "recording: close_recording (waits for rerun's writer)"),
    ]
    with phase_timers(patches) as totals:
        original_pd = job.pd
        job.pd = TimedPandas(totals, "pd.DataFrame (summary, grid table)")
        try:
            started = time.perf_counter()
            run_whole_job(cfg, out)
            total = time.perf_counter() - started
        finally:
            job.pd = original_pd
    return dict(totals), total


def cli_job(resolution: int, out: Path, tree: Path = ROOT) -> float:
    """One workspace job of ``resolution``² points from the command line, into ``out``, of
    the code in ``tree`` (``python -m`` imports ``runner`` and ``manip`` from its working
    directory first); returns the CPU seconds (user + system, every thread) the child used."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(
        [sys.executable, "-m", "runner", *OVERRIDES, f"grid.resolution={resolution}",
         f"hydra.run.dir={out}"],
        cwd=tree, check=True, capture_output=True,
    )  # fmt: skip
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def cli_marginal(high: int, low: int, repeats: int, baseline: Path | None = None) -> None:
    """Target 3b: the command line's marginal cost per grid point against the lean loop;
    with ``baseline`` (a tree of older code, e.g. ``git archive main | tar -x -C DIR``) its
    jobs too, interleaved with this tree's, and its ratios first."""
    import numpy as np
    from grid_field import lean_isotropy

    from manip.arm import rr_arm
    from manip.workspace import task_space_grid

    arm = rr_arm()
    grid = task_space_grid(arm, "isotropy", high)
    count = high * high
    pick = np.linspace(0, count - 1, min(LOOP_SAMPLE, count)).round().astype(np.int64)
    sample = grid.points.reshape(-1, 2)[pick]
    if not np.allclose(
        lean_isotropy(arm.lengths, sample), grid.values.reshape(-1)[pick], rtol=0, atol=1e-9,
        equal_nan=True,
    ):  # fmt: skip
        raise SystemExit("error: the per-point loop and the field disagree")
    scratch = Path(tempfile.mkdtemp(prefix="manip-bench-workspace-cli-"))
    try:
        out = scratch / "job"

        def clean() -> None:
            shutil.rmtree(out, ignore_errors=True)

        trees = {"": ROOT} if baseline is None else {"baseline ": baseline, "": ROOT}
        cpu: dict[str, float] = {
            f"{tree}cli {size}": float("inf") for tree in trees for size in ("high", "low")
        }

        def cli(name: str, resolution: int, tree: Path) -> None:
            cpu[name] = min(cpu[name], cli_job(resolution, out, tree))

        def loop_cpu() -> None:
            started = time.process_time()
            lean_isotropy(arm.lengths, sample)
            cpu["loop"] = min(cpu.get("loop", float("inf")), time.process_time() - started)

        sides = {}
        for tree_name, tree in trees.items():
            for size, resolution in (("high", high), ("low", low)):
                name = f"{tree_name}cli {size}"
                sides[name] = lambda name=name, resolution=resolution, tree=tree: cli(
                    name, resolution, tree
                )
        sides["loop"] = loop_cpu
        best = interleaved_min(sides, repeats, between=clean)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    loop = best["loop"] / len(sample)
    from runner.tasks.workspace import grid_threads

    print(
        f"the job's grid on {grid_threads()} threads, beside its table writer and rerun's encoder"
    )
    for tree_name, tree in trees.items():
        marginal = (best[f"{tree_name}cli high"] - best[f"{tree_name}cli low"]) / (
            count - low * low
        )
        # CPU seconds are less disturbed by a loaded machine than wall time (but sum the
        # threads).
        cpu_high, cpu_low = cpu[f"{tree_name}cli high"], cpu[f"{tree_name}cli low"]
        cpu_marginal = (cpu_high - cpu_low) / (count - low * low)
        which = f"{tree_name}({tree})" if tree_name else "this tree"
        print(
            f"{which}: CPU (user + system, all threads): job {high} x {high} "
            f"{seconds(cpu_high)}, {low} x {low} {seconds(cpu_low)}: marginal "
            f"{cpu_marginal * 1e9:.0f} ns a point; the loop "
            f"{cpu['loop'] / len(sample) * 1e6:.2f} µs a point: "
            f"{cpu['loop'] / len(sample) / cpu_marginal:.0f}x"
        )
        print(
            f"{which}: from the command line: job {high} x {high} "
            f"{seconds(best[f'{tree_name}cli high'])}, job {low} x {low} "
            f"{seconds(best[f'{tree_name}cli low'])}: marginal {marginal * 1e9:.0f} ns a point; "
            f"the lean per-point loop {loop * 1e6:.2f} µs a point ({len(sample)} points; min of "
            f"{repeats} interleaved repeats)"
        )
        if tree_name:
            print(f"baseline 3b: {loop / marginal:.3g}x (this tree's below)")
            continue
        ratio_line(
            "3b", "lean per-point loop / workspace job's marginal per point (command line)",
            loop / marginal, ">= 100",
        )  # fmt: skip


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument("--high", type=int, default=None, help="large grid (points/axis)")
    args_parser.add_argument("--low", type=int, default=None, help="small grid (points/axis)")
    args_parser.add_argument("--cli-high", type=int, default=None, help="target 3b large grid")
    args_parser.add_argument("--cli-low", type=int, default=None, help="target 3b small grid")
    args_parser.add_argument(
        "--baseline-tree", type=Path, default=None,
        help="target 3b: also time the jobs of the code in this directory (an exported older "
        "tree), interleaved",
    )  # fmt: skip
    args_parser.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    args = args_parser.parse_args()
    if args.child is not None:
        child(args.child)
        return
    high = args.high or (120 if args.quick else 1000)
    low = args.low or (30 if args.quick else 250)
    repeats = args.repeats or (2 if args.quick else 7)
    print(machine())

    from manip.workspace import task_space_grid
    from runner.build import build

    cfg_high, cfg_low = job_config(high), job_config(low)
    spec_high = build(cfg_high)
    arm, metric = spec_high.arm, spec_high.metric
    scratch = Path(tempfile.mkdtemp(prefix="manip-bench-workspace-"))
    try:
        out = scratch / "job"

        def clean() -> None:
            # A job skips itself when its directory holds a finished summary of the same config.
            shutil.rmtree(out, ignore_errors=True)

        sides = {
            "job high": lambda: run_whole_job(cfg_high, out),
            "job low": lambda: run_whole_job(cfg_low, out),
            "field": lambda: task_space_grid(arm, metric, high),
        }
        for run in sides.values():  # warm up: first rerun log call, imports, page faults
            run()
            clean()
        best = interleaved_min(sides, repeats, between=clean)
        runs = []
        for _ in range(min(repeats, 3)):  # the phases of the fastest of a few runs
            runs.append(phases_of_job(cfg_high, out))
            clean()
        phases, total = min(runs, key=lambda run: run[1])
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    points_high, points_low = high * high, low * low
    marginal = (best["job high"] - best["job low"]) / (points_high - points_low)
    library = best["field"] / points_high
    print(
        f"job {high} x {high}: {seconds(best['job high'])}, job {low} x {low}: "
        f"{seconds(best['job low'])}, library field {high} x {high}: {seconds(best['field'])} "
        f"(min of {repeats} interleaved repeats)"
    )
    print(
        f"marginal job cost {marginal * 1e9:.0f} ns a point, library field "
        f"{library * 1e9:.0f} ns a point"
    )
    ratio_line(
        3, "workspace job marginal cost per point / library field", marginal / library, "<= 2"
    )
    print_phases(f"phases of one {high} x {high} job", phases, total, INSIDE)
    missing_phases(EXPECTED, phases)

    memory = measure_child(high)
    line = (
        f"peak RSS of a child running the {high} x {high} job: {memory['peak_mib']:.0f} MiB "
        f"(after imports and config: {memory['before_mib']:.0f} MiB"
    )
    if not args.quick:  # one more interpreter start, skipped in CI
        line += f"; a 5 x 5 job peaks at {measure_child(5)['peak_mib']:.0f} MiB"
    print(line + ")")
    value_line(
        3, f"peak memory of the {high} x {high} workspace job", memory["peak_mib"], "< 1024", "MiB"
    )
    cli_marginal(
        args.cli_high or (120 if args.quick else 2000),
        args.cli_low or (30 if args.quick else 500),
        1 if args.quick else min(repeats, 3),
        args.baseline_tree,
    )


if __name__ == "__main__":
    main()
