"""Target 7: what the global indices (gci, area, dexterous fraction) add to a workspace job.

Side by side, interleaved: the whole 1000² workspace job of the RR arm (``runner.job.run_job``
on a spec from ``runner.build.build``: the grid, ellipses, ``run.rrd``, ``grid.parquet``,
``summary.parquet``) as it runs, and the same job with the indices switched off — the grid
computed without its isotropy tally (``tally=None``), which is the job as it was before them.
The extra cost is the median over interleaved rounds of ``t_with − t_without`` (the two runs
of a round back to back) over the median ``t_without``, in wall time (CPU time printed beside
it), goal at most 10 %.
``metric=yoshikawa`` is the case that costs something: the isotropy index is one more closed
form of the elbow's invariants; with ``metric=isotropy`` the metric itself is tallied, and only
the sums are added (measured too, printed).

The same difference at the library level (``task_space_grid`` with and without the tally) is
printed beside it: less noisy than two whole jobs.

Usage: ``uv run python benchmarks/global_indices.py [--quick] [--resolution N] [--repeats N]``.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
from _bench import (
    compose_config,
    interleaved_min,
    machine,
    parser,
    run_whole_job,
    seconds,
)
from _bench import value_line as target_line


def paired_runs(
    sides: dict[str, Callable[[], object]], repeats: int, between: Callable[[], None]
) -> dict[str, dict[str, np.ndarray]]:
    """Every side once per round, ``repeats`` rounds: ``{side: {"wall": (repeats,), "cpu":
    (repeats,)}}`` seconds, round by round. The CPU time is this process's, every thread (the
    job's writer and rerun's encoder too)."""
    times = {name: {"wall": np.empty(repeats), "cpu": np.empty(repeats)} for name in sides}
    for round_ in range(repeats):
        for name, run in sides.items():
            started, started_cpu = time.perf_counter(), time.process_time()
            run()
            times[name]["cpu"][round_] = time.process_time() - started_cpu
            times[name]["wall"][round_] = time.perf_counter() - started
            between()
    return times


def paired_share(times: dict[str, dict[str, np.ndarray]], clock: str) -> float:
    """The extra cost in %: the median over the rounds of ``with − without``, over the median
    ``without``. A round's two runs are back to back, so what the machine's other tenants do to
    one round cancels in its difference; the median drops the rounds they disturbed anyway."""
    difference = np.median(times["with"][clock] - times["without"][clock])
    return float(100.0 * difference / np.median(times["without"][clock]))


@contextlib.contextmanager
def indices_off() -> Iterator[None]:
    """The workspace task without its global indices: the grid computed without the isotropy
    tally, so the indices are NaN and cost nothing."""
    import runner.tasks.workspace as task

    original = task.task_grid

    def grid_without_indices(*args, **kwargs):
        kwargs["tally"] = None
        return original(*args, **kwargs)

    task.task_grid = grid_without_indices
    try:
        yield
    finally:
        task.task_grid = original


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument("--resolution", type=int, default=None, help="points per axis")
    args = args_parser.parse_args()
    resolution = args.resolution or (120 if args.quick else 1000)
    repeats = args.repeats or (2 if args.quick else 31)
    print(machine())

    from manip.arm import rr_arm
    from manip.workspace import IsotropyTally, task_space_grid

    scratch = Path(tempfile.mkdtemp(prefix="manip-bench-indices-"))
    out = scratch / "job"

    def clean() -> None:
        shutil.rmtree(out, ignore_errors=True)  # else the job skips itself

    def without(cfg):
        with indices_off():
            return run_whole_job(cfg, out)

    shares = {}
    try:
        for metric in ("yoshikawa", "isotropy"):
            cfg = compose_config("arm=rr", f"metric={metric}", f"grid.resolution={resolution}")
            sides = {
                "with": lambda cfg=cfg: run_whole_job(cfg, out),
                "without": lambda cfg=cfg: without(cfg),
            }
            for run in sides.values():  # warm up
                run()
                clean()
            times = paired_runs(sides, repeats, between=clean)
            shares[metric] = paired_share(times, "wall")
            print(
                f"metric={metric}: job {resolution}², median of {repeats} interleaved rounds: "
                f"with the indices {seconds(np.median(times['with']['wall']))} wall "
                f"({seconds(np.median(times['with']['cpu']))} CPU), without "
                f"{seconds(np.median(times['without']['wall']))} wall "
                f"({seconds(np.median(times['without']['cpu']))} CPU): "
                f"{shares[metric]:+.1f} % wall, {paired_share(times, 'cpu'):+.1f} % CPU "
                "(median of the rounds' differences)"
            )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    # The library level: Yoshikawa's measure with and without the isotropy tally of its blocks.
    arm = rr_arm()
    fields = {
        "field with the tally": lambda: task_space_grid(
            arm, "yoshikawa", resolution, tally=IsotropyTally(0.5)
        ),
        "field": lambda: task_space_grid(arm, "yoshikawa", resolution),
    }
    library = interleaved_min(fields, repeats)
    extra = library["field with the tally"] - library["field"]
    print(
        f"library: the field {seconds(library['field'])}, with the isotropy tally "
        f"{seconds(library['field with the tally'])}: {100 * extra / library['field']:+.1f} %"
    )
    target_line(
        7,
        f"global indices' extra cost in a {resolution}² workspace job (metric=yoshikawa)",
        shares["yoshikawa"],
        "<= 10",
        unit="%",
        digits=2,
    )


if __name__ == "__main__":
    main()
