"""Targets 5 and 5b: what writing the recording and the parquet files costs in a tracking job.

One tracking job (``task=tracking``, the config's defaults: RR arm, circle, pseudoinverse,
2000 steps) with 1024 rollouts runs in this process through
``runner.job.run_job(runner.build.build(cfg), ...)``, with a timer around every function it
calls (monkeypatched for the run, restored after). The logging share is

    (open_recording + log_* + tracking_blueprint + stream/close_recording + write_parquet
     + the files' syncs before their rename) / job

— everything that puts the results into ``run.rrd``, ``timeseries.parquet`` and
``summary.parquet`` (goal: at most 15 %), in the job's wall time: the calls on the job's
thread and its waits, at the end, for rerun's encoder (``close_recording``) and for the
table's writer thread (``TableAppender.close``). The writer thread's own gathering and
writing of ``timeseries.parquet`` runs beside the job (on a second core) and is printed, wall
and CPU, but not added: what of it the job waits for is the wait (counting both would count
that part twice). A wider share adds building the frames (``pd.DataFrame``). The fastest of
the repeats is reported, with every phase. The job runs on both engines, interleaved
(``sim.engine=reference``: target 5; ``sim.engine=compiled``, issue 24: target 5b, goal at
most 10 %): once the simulation is compiled, the same writing is a larger share of a shorter
job.

Then the recording is read back (``rerun.chunk.RrdReader``) to show what a viewer would
get: how many rollouts have full time series and arm animations (bounded by
``recording.max_rollouts``) and how many rollouts appear in it at all.

Usage: ``uv run python benchmarks/logging_share.py [--quick] [--rollouts N] [--steps N]``.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from _bench import (
    WRITER_THREAD,
    TimedPandas,
    compose_config,
    machine,
    missing_phases,
    parser,
    phase_timers,
    print_phases,
    run_whole_job,
    seconds,
    value_line,
)

DT = 0.01
RECORDING_PREFIX = "recording: "
PARQUET_PREFIX = "write_parquet "
SYNCED_PREFIX = "synced before its rename: "


RECORDING_FUNCTIONS = (
    "open_recording",
    "log_outcomes",
    "log_paths",
    "log_arm_animation",
    "log_time_series",
    "blueprint",  # the job's: its plots' ranges and legends, then tracking_blueprint's layout
    "tracking_blueprint",
    "stream_recording",
    "close_recording",
)
BUILD, CONFIG_COLUMNS = "build (config checks)", "config_columns"
COMPUTE = "compute (simulation, statistics, series, shapes drawn)"
COMPILED_LOOP = "manip.compiled.run (the compiled loop: simulation, statistics, series)"
ENGINES = ("reference", "compiled")
PANDAS = "pd.DataFrame (summary, timeseries table)"
TIMESERIES_WRITE = f"timeseries.parquet gathered and written {WRITER_THREAD}"
WRITER_CPU = f"timeseries.parquet gathered and written, CPU {WRITER_THREAD}"
GATHER = "timeseries_columns (gathering the table)"
#: The phases of every tracking job (checked after the run), then those of each engine's.
EXPECTED = [
    BUILD,
    CONFIG_COLUMNS,
    COMPUTE,
    "initial_configurations",
    "chosen_rollouts (was logged_rollouts)",
    f"{PARQUET_PREFIX}summary.parquet",
    TIMESERIES_WRITE,
    GATHER,
    f"{PARQUET_PREFIX}waiting for the writer thread",
    f"{SYNCED_PREFIX}timeseries.parquet",
    f"{SYNCED_PREFIX}run.rrd",
    *(f"{RECORDING_PREFIX}{name}" for name in RECORDING_FUNCTIONS),
    PANDAS,
]
EXPECTED_OF_ENGINE = {
    "reference": ["derived_series (metric, manipulability, limits)", "RolloutStatistics.add"],
    "compiled": [COMPILED_LOOP],
}
#: Phases that run inside another one (not added to the remainder twice).
INSIDE = {
    CONFIG_COLUMNS: BUILD,
    GATHER: TIMESERIES_WRITE,
    "initial_configurations": COMPUTE,
    "derived_series (metric, manipulability, limits)": COMPUTE,
    "RolloutStatistics.add": COMPUTE,
    "chosen_rollouts (was logged_rollouts)": COMPUTE,
    COMPILED_LOOP: COMPUTE,
    "summary.parquet synced": f"{PARQUET_PREFIX}summary.parquet",
    f"{RECORDING_PREFIX}tracking_blueprint": f"{RECORDING_PREFIX}blueprint",
}


def synced_label(path) -> str:
    """The label of ``runner.disk.fsync_file(path)``: by the file (a temporary named
    ``.<name>.<random>.tmp``) and the thread syncing it."""
    name = Path(path).name[1:].rsplit(".", 2)[0]
    if threading.current_thread().name.startswith("manip-table"):
        return f"{name} synced {WRITER_THREAD}"
    if name == "summary.parquet":
        return "summary.parquet synced"  # inside its write_parquet
    return f"{SYNCED_PREFIX}{name}"


def run_with_phases(cfg, out: Path) -> tuple[dict[str, float], float]:
    import runner.build as build
    import runner.disk as disk
    import runner.job as job
    import runner.tasks.tracking as tracking
    import runner.tasks.tracking_compiled as tracking_compiled
    import runner.writers.tracking_tables as tracking_tables
    from runner.writers import rerun_common, tables, tracking_view

    patches = [
        (build, "build", BUILD),
        (build, "_columns", CONFIG_COLUMNS),  # called by build (the kinds, for their specs)
        # The simulation runs inside compute, a block of steps at a time (a generator).
        # Both engines' passes, as compute_by_engine calls them.
        (tracking_compiled, "compute", COMPUTE),
        (tracking_compiled, "compute_compiled", COMPUTE),
        (tracking_compiled, "run", COMPILED_LOOP),
        (tracking, "initial_configurations", "initial_configurations"),
        (tracking_compiled, "initial_configurations", "initial_configurations"),
        (tracking, "derived_series", "derived_series (metric, manipulability, limits)"),
        (tracking.RolloutStatistics, "add", "RolloutStatistics.add"),
        # Which rollouts get full series; was logged_rollouts, which also took error_norm.
        (tracking, "chosen_rollouts", "chosen_rollouts (was logged_rollouts)"),
        (tracking_compiled, "chosen_rollouts", "chosen_rollouts (was logged_rollouts)"),
        (job, "write_parquet", lambda frame, path: f"{PARQUET_PREFIX}{Path(path).name}"),
        # Beside the rest of the job, on a second core: shown, not added (its wait is).
        (tables.TableAppender, "_write", TIMESERIES_WRITE),
        # Called by the write above, on the writer thread: building the table, not writing it.
        (tracking_tables, "timeseries_columns", GATHER),
        (tables.TableAppender, "close", f"{PARQUET_PREFIX}waiting for the writer thread"),
        # The files' syncs at atomic_output's rename (the table's on the writer thread, once
        # TableAppender.finish does it; then the rename's sync finds nothing left to write).
        (disk, "fsync_file", synced_label),
    ]
    for name in RECORDING_FUNCTIONS:
        # Shared primitives are called through rerun_common, the view's own by name there.
        owner = rerun_common if hasattr(rerun_common, name) else tracking_view
        patches.append((owner, name, f"{RECORDING_PREFIX}{name}"))
    with phase_timers(patches) as totals, thread_cpu(tables.TableAppender, "_write") as cpu:
        original_pd, original_writers_pd = job.pd, tracking_tables.pd
        # The summary frame is built in runner.writers.tracking_tables, the job's in runner.job.
        job.pd = tracking_tables.pd = TimedPandas(totals, PANDAS)
        try:
            started = time.perf_counter()
            run_whole_job(cfg, out)
            total = time.perf_counter() - started
        finally:
            job.pd, tracking_tables.pd = original_pd, original_writers_pd
    return {**totals, WRITER_CPU: cpu[0]}, total


@contextmanager
def thread_cpu(owner, name: str) -> Iterator[list[float]]:
    """The CPU seconds of the thread running ``owner.name``, summed over its calls, as
    ``[seconds]`` (filled in as the calls return)."""
    original = getattr(owner, name)
    spent = [0.0]

    def wrapper(*args, **kwargs):
        started = time.thread_time()
        try:
            return original(*args, **kwargs)
        finally:
            spent[0] += time.thread_time() - started

    setattr(owner, name, wrapper)
    try:
        yield spent
    finally:
        setattr(owner, name, original)


def describe_recording(path: Path, rollouts: int) -> None:
    """What a viewer gets: entities, rows, which rollouts have series, per-rollout outcomes."""
    from rerun.chunk import RrdReader

    rows: Counter = Counter()
    instances: Counter = Counter()  # the most instances of one component in a static chunk
    entities: set[str] = set()
    for chunk in RrdReader(path).stream():
        entity = str(chunk.entity_path)
        entities.add(entity)
        if not chunk.is_static:
            rows[entity] += chunk.num_rows
            continue
        batch = chunk.to_record_batch()
        for column in batch.columns:
            lengths = getattr(column, "value_lengths", None)
            if lengths is not None and len(column):
                instances[entity] = max(instances[entity], int(max(lengths().to_pylist() or [0])))
    animated = {e for e in entities if e.startswith("/tracking/world/arm/rollout_")}
    named = {int(m.group(1)) for e in entities if (m := re.search(r"rollout_(\d+)", e))}
    print(
        f"recording: {path.stat().st_size / 2**20:.1f} MiB, {len(entities)} entities, "
        f"{sum(rows.values()):,} temporal rows; full series and arm animations for "
        f"{len(animated)} rollouts ({sorted(named)})"
    )
    per_rollout = sorted(e for e, n in instances.items() if n == rollouts)
    print(
        f"    entities with one instance per rollout ({rollouts}): "
        f"{', '.join(per_rollout) or 'none (no per-rollout outcomes for all rollouts)'}"
    )


def logging_share(phases: dict[str, float], total: float) -> float:
    """The share of ``total`` spent writing the recording and the parquet files, printed with
    the wider share that adds building the frames."""
    counted = (RECORDING_PREFIX, PARQUET_PREFIX, SYNCED_PREFIX)
    # A phase inside another (tracking_blueprint in blueprint) is in that one's time.
    writing = sum(v for k, v in phases.items() if k.startswith(counted) and k not in INSIDE)
    tables = sum(v for k, v in phases.items() if k.startswith("pd.DataFrame"))
    print(
        f"recording + parquet {seconds(writing)} of {seconds(total)} on the job's thread, its "
        f"waits included; with building the frames {seconds(writing + tables)} "
        f"({100 * (writing + tables) / total:.1f} %); beside it, not added: the writer thread "
        f"gathering ({seconds(phases.get(GATHER, 0.0))}) and writing timeseries.parquet, "
        f"{seconds(phases.get(TIMESERIES_WRITE, 0.0))} wall, "
        f"{seconds(phases.get(WRITER_CPU, 0.0))} CPU"
    )
    return 100.0 * writing / total


#: Each engine's target line: the reference's (target 5) and the compiled path's (issue 24).
TARGETS = {"reference": ("5", "<= 15"), "compiled": ("5b", "<= 10")}


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument("--rollouts", type=int, default=None, help="batch size (1024)")
    args_parser.add_argument("--steps", type=int, default=None, help="steps (2000)")
    args_parser.add_argument(
        "--job-override", action="append", default=[], help="extra override (repeatable)"
    )
    args_parser.add_argument(
        "--engine",
        action="append",
        choices=ENGINES,
        default=None,
        help="run only this engine's job (repeatable; default both: targets 5 and 5b)",
    )
    args = args_parser.parse_args()
    rollouts = args.rollouts or (32 if args.quick else 1024)
    steps = args.steps or (50 if args.quick else 2000)
    repeats = args.repeats or (1 if args.quick else 3)
    print(machine())
    overrides = [
        "task=tracking",
        f"sim.rollouts={rollouts}",
        f"sim.duration={steps * DT:g}",
        f"sim.dt={DT}",
        *args.job_override,
    ]
    engines = [engine for engine in ENGINES if engine in (args.engine or ENGINES)]
    configs = {engine: compose_config(*overrides, f"sim.engine={engine}") for engine in engines}
    scratch = Path(tempfile.mkdtemp(prefix="manip-bench-logging-"))
    try:
        out = scratch / "job"
        runs: dict[str, list] = {engine: [] for engine in engines}
        for _ in range(repeats):  # the engines interleaved, side by side
            for engine, cfg in configs.items():
                shutil.rmtree(out, ignore_errors=True)  # else the job finds itself finished
                runs[engine].append(run_with_phases(cfg, out))
        for engine in engines:
            phases, total = min(runs[engine], key=lambda run: run[1])
            print(f"job: {' '.join(overrides)} sim.engine={engine}; fastest of {repeats} runs")
            print_phases("phases", phases, total, INSIDE)
            missing_phases([*EXPECTED, *EXPECTED_OF_ENGINE[engine]], phases)
            share = logging_share(phases, total)
            target, goal = TARGETS[engine]
            value_line(
                target,
                f"logging share (rrd + parquet) of a tracking job at {rollouts} rollouts, "
                f"sim.engine={engine}",
                share,
                goal,
                "%",
            )
        describe_recording(out / "run.rrd", rollouts)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
