"""Target 6: what a sweep of tiny jobs costs, a sweeper against Hydra's default one.

Both sides are the same ``manip-run`` multirun in a fresh process,

    python -m runner -m seed=range(100) grid.resolution=5 hydra/sweeper=<NAME> hydra.sweep.dir=...

100 workspace jobs of 25 grid points each, so the job itself is almost free and what is
timed is the sweep machinery. ``--sweeper NAME`` (a ``conf/hydra/sweeper/NAME.yaml`` or an
installed sweeper plugin) is timed against ``basic``, Hydra's default ``BasicSweeper``,
interleaved; goal: at most 0.6x. The candidate's output layout is compared with the basic
sweeper's (job directories, their files, the sweep table), since a faster sweeper must not
lose it. The default candidate is ``fast`` (``hydra_plugins/manip_sweeper``, the sweeper
``conf/config.yaml`` selects); ``--sweeper basic`` times basic against itself, which shows
the noise of the measurement.

A breakdown of one more basic sweep follows, run in-process with timers around Hydra's
compose (twice per job with the basic sweeper: ``validate_batch_is_legal`` composes every
job up front, the launcher again, see /work/shared/notes/hydra-1.3.md), Hydra's per-job
wrapper and manip's job; and the fixed costs: interpreter start, imports, Hydra's setup,
the sweep table and ``sweep.rrd`` at the end.

Usage: ``uv run python benchmarks/sweep_overhead.py [--quick] [--sweeper NAME] [--jobs N]``.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import ROOT, machine, parser, ratio_line, seconds

JOB_OVERRIDES = ["grid.resolution=5"]
INSTRUMENTED = "--instrumented-sweep"


def sweep_command(sweeper: str, jobs: int, sweep_dir: Path, extra: list[str]) -> list[str]:
    return [
        sys.executable,
        "-m",
        "runner",
        "-m",
        f"seed=range({jobs})",
        *JOB_OVERRIDES,
        *extra,
        f"hydra/sweeper={sweeper}",
        f"hydra.sweep.dir={sweep_dir}",
    ]


def timed_run(command: list[str]) -> float:
    started = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    elapsed = time.perf_counter() - started
    if result.returncode != 0:
        tail = " | ".join(result.stderr.strip().splitlines()[-5:])
        raise SystemExit(f"error: {' '.join(command[2:])} exited {result.returncode}: {tail}")
    return elapsed


def layout(sweep_dir: Path) -> tuple[list[str], list[tuple[str, tuple[str, ...]]], int]:
    """The sweep directory's own files, each job directory's files, the sweep table's rows."""
    import pandas as pd

    own = sorted(p.name for p in sweep_dir.iterdir() if p.is_file())
    jobs = sorted(
        (p.name, tuple(sorted(q.name for q in p.iterdir())))
        for p in sweep_dir.iterdir()
        if p.is_dir()
    )
    rows = len(pd.read_parquet(sweep_dir / "summary.parquet"))
    return own, jobs, rows


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument(
        "--sweeper",
        default="fast",
        help="hydra/sweeper option to compare with basic (default: fast, the project's)",
    )
    args_parser.add_argument("--jobs", type=int, default=None, help="jobs in the sweep (100)")
    args_parser.add_argument(
        "--override", action="append", default=[], help="extra sweep override (repeatable)"
    )
    args = args_parser.parse_args()
    jobs = args.jobs or (3 if args.quick else 100)
    repeats = args.repeats or (1 if args.quick else 3)
    print(machine())

    scratch = Path(tempfile.mkdtemp(prefix="manip-bench-sweep-"))
    try:
        sides = {"basic": "basic", "candidate": args.sweeper}
        best = {side: float("inf") for side in sides}
        kept: dict[str, Path] = {}
        for round_number in range(repeats):
            for side, sweeper in sides.items():
                sweep_dir = scratch / f"{side}-{round_number}"
                elapsed = timed_run(sweep_command(sweeper, jobs, sweep_dir, args.override))
                if elapsed < best[side]:
                    best[side] = elapsed
                    if side in kept:
                        shutil.rmtree(kept[side], ignore_errors=True)
                    kept[side] = sweep_dir
                else:
                    shutil.rmtree(sweep_dir, ignore_errors=True)
        print(
            f"{jobs}-job sweep ({' '.join(JOB_OVERRIDES + args.override)}), whole process: "
            f"basic {seconds(best['basic'])}, hydra/sweeper={args.sweeper} "
            f"{seconds(best['candidate'])} (min of {repeats} interleaved repeats)"
        )
        same = layout(kept["basic"]) == layout(kept["candidate"])
        print(
            f"output layout of hydra/sweeper={args.sweeper}: "
            f"{'the same as basic' if same else 'DIFFERENT from basic'} (job directories, "
            "their files, the sweep table)"
        )
        ratio_line(
            6,
            f"{jobs}-job sweep, hydra/sweeper={args.sweeper} / basic",
            best["candidate"] / best["basic"],
            "<= 0.6",
        )
        breakdown(args, jobs, scratch)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def instrumented(sweep_arguments: list[str]) -> None:
    """Run a sweep in this process, as ``manip-run`` would, with timers; print them as JSON.

    The timers wrap Hydra's compose of a job (``ConfigLoaderImpl.load_sweep_config``, called
    once per job by ``validate_batch_is_legal`` and once more by the launcher), Hydra's
    per-job wrapper (``hydra.core.utils.run_job``: job directory, logging setup, the
    ``.hydra/*.yaml`` files, callbacks) and manip's ``runner.job.run_job`` inside it (the job
    once its spec is built: compute and write), and the sweep table at the end.
    """
    started = time.perf_counter()
    import hydra._internal.callbacks as hydra_callbacks
    import hydra._internal.config_loader_impl as config_loader
    import hydra._internal.core_plugins.basic_launcher as basic_launcher
    import hydra.core.utils as hydra_utils
    import hydra.plugins.sweeper as sweeper
    from _bench import phase_timers

    import runner.app
    import runner.cli  # the Hydra app: runner.app.main imports it when called
    import runner.job
    import runner.sweep.table

    imported = time.perf_counter()
    patches = [
        (config_loader.ConfigLoaderImpl, "load_sweep_config", "compose"),
        (sweeper.Sweeper, "validate_batch_is_legal", "validate_batch_is_legal"),
        # Hydra's plugin scan may execute basic_launcher again, which then binds run_job from
        # hydra.core.utils: patch it there first, then in the module as it is now.
        (hydra_utils, "run_job", "hydra run_job"),
        (basic_launcher, "run_job", "hydra run_job"),
        (hydra_utils, "configure_log", "configure_log"),
        (hydra_utils, "_save_config", "save .hydra/*.yaml"),
        (hydra_callbacks.Callbacks, "on_job_start", "callbacks"),
        (hydra_callbacks.Callbacks, "on_job_end", "callbacks"),
        # runner.api.execute imports run_job from runner.job at every call: it gets the timer.
        (runner.job, "run_job", "manip run_job"),
        (runner.sweep.table, "write_sweep_table", "sweep table + sweep.rrd"),
    ]
    sys.argv = ["manip-run", *sweep_arguments]
    with phase_timers(patches) as totals:
        try:
            runner.app.main()
        except SystemExit as stop:
            if stop.code not in (None, 0):
                raise
    report = dict(totals)
    missing = [label for _, _, label in patches if label not in report]
    if missing:  # a timer that never ran: the code moved, and the breakdown would lie
        print(f"warning: phases not timed (moved or not called?): {', '.join(missing)}")
    report["imports"] = imported - started
    report["main"] = time.perf_counter() - imported
    print(json.dumps(report))


def breakdown(args, jobs: int, scratch: Path) -> None:
    """Where a basic sweep's time goes: one more sweep, instrumented (not in the ratio)."""
    sweep_dir = scratch / "instrumented"
    command = sweep_command("basic", jobs, sweep_dir, args.override)
    command = [sys.executable, __file__, INSTRUMENTED, *command[3:]]
    started = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    process = time.perf_counter() - started
    if result.returncode != 0:
        raise SystemExit(f"error: the instrumented sweep failed: {result.stderr[-1000:]}")
    lines = result.stdout.strip().splitlines()
    for line in lines:
        if line.startswith("warning:"):
            print(f"instrumented sweep: {line}")
    t = json.loads(lines[-1])
    validation = t.get("validate_batch_is_legal", 0.0)
    launch_compose = t.get("compose", 0.0) - validation  # validation composes through it too
    hydra_job = t.get("hydra run_job", 0.0)
    manip_job = t.get("manip run_job", 0.0)
    logging_setup, yamls = t.get("configure_log", 0.0), t.get("save .hydra/*.yaml", 0.0)
    callbacks = t.get("callbacks", 0.0)
    hydra_rest = hydra_job - manip_job - logging_setup - yamls - callbacks
    sweep_end = t.get("sweep table + sweep.rrd", 0.0)
    fixed_main = t["main"] - validation - launch_compose - hydra_job - sweep_end
    start_up = process - t["main"] - t["imports"]
    per_job = [
        ("compose for validate_batch_is_legal", validation),
        ("compose for the launch (load_sweep_config)", launch_compose),
        ("manip run_job (the job itself)", manip_job),
        ("Hydra: configure_log (logging set up twice a job)", logging_setup),
        ("Hydra: .hydra/config.yaml, hydra.yaml, overrides.yaml", yamls),
        ("Hydra: callbacks on_job_start / on_job_end", callbacks),
        ("Hydra: rest of run_job (deepcopies, job dir)", hydra_rest),
    ]
    fixed = [
        ("interpreter start (to the script's first line)", start_up),
        ("imports (hydra, runner, pandas, rerun)", t["imports"]),
        ("Hydra: primary compose, sweeper and launcher setup", fixed_main),
        ("sweep table + sweep.rrd at the end", sweep_end),
    ]
    total_per_job = sum(value for _, value in per_job)
    print(
        f"where the time of a basic {jobs}-job sweep goes (one more run, instrumented: "
        f"{seconds(process)}):"
    )
    print(f"    per job: {seconds(total_per_job / jobs)}")
    for name, value in per_job:
        share = 100 * value / total_per_job if total_per_job else 0.0
        print(f"        {name:<56} {seconds(value / jobs):>9}  {share:5.1f} %")
    print(f"    fixed: {seconds(sum(value for _, value in fixed))}")
    for name, value in fixed:
        print(f"        {name:<56} {seconds(value):>9}")


if __name__ == "__main__":
    if sys.argv[1:2] == [INSTRUMENTED]:  # the child of breakdown(): the rest is manip-run's
        instrumented(sys.argv[2:])
    else:
        main()
