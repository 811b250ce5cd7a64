"""Sweeps beyond one core: an 8-job sweep of ~2 s jobs, sequential against parallel.

Both sides are the same ``manip-run`` multirun in a fresh process,

    python -m runner -m seed=range(8) task=tracking arm=rrr controller=nullspace \
        sim.duration=D hydra/launcher=<basic|parallel> hydra.sweep.dir=...

``parallel`` is conf/hydra/launcher/parallel.yaml (hydra-joblib-launcher, one loky worker per
core; runner pins BLAS to one thread per process). Goal (issue: sweeps beyond one core): on
2 cores at least 1.5x faster than the sequential basic launcher. The two sweep tables are
also compared value for value (same rows, same numbers), since a parallel sweep must give
the sequential one's results.

Usage: ``uv run python benchmarks/parallel_sweep.py [--quick] [--repeats N]``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import ROOT, machine, parser, ratio_line, seconds


def sweep(launcher: str, jobs: int, duration: float, sweep_dir: Path) -> float:
    command = [
        sys.executable, "-m", "runner", "-m", f"seed=range({jobs})", "task=tracking", "arm=rrr",
        "controller=nullspace", f"sim.duration={duration}", f"hydra/launcher={launcher}",
        f"hydra.sweep.dir={sweep_dir}",
    ]  # fmt: skip
    started = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    elapsed = time.perf_counter() - started
    if result.returncode != 0:
        tail = " | ".join(result.stderr.strip().splitlines()[-5:])
        raise SystemExit(f"error: {launcher} sweep exited {result.returncode}: {tail}")
    return elapsed


def _spin(seconds_of_work: float) -> float:
    """A pure-Python loop of about ``seconds_of_work`` on an idle core; returns its time."""
    started = time.perf_counter()
    total = 0
    for i in range(int(seconds_of_work * 25_000_000)):
        total += i
    return time.perf_counter() - started


def parallel_capacity(work: float) -> float:
    """How many processes' worth of throughput two concurrent processes get right now.

    2.0 on two free cores; less when the host's other tenants (or two vCPUs sharing one
    physical core) slow both down. The sweep ratio cannot exceed it.
    """
    import multiprocessing

    alone = min(_spin(work) for _ in range(2))
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        together = max(pool.map(_spin, [work, work]))
    return 2.0 * alone / together


def same_tables(left: Path, right: Path) -> bool:
    import pandas as pd

    a = pd.read_parquet(left / "summary.parquet").drop(columns=["wall_time_s"])
    b = pd.read_parquet(right / "summary.parquet").drop(columns=["wall_time_s"])
    return a.equals(b)


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    jobs, duration = (2, 0.2) if args.quick else (8, 40.0)
    repeats = args.repeats or (1 if args.quick else 2)
    print(machine())
    print(f"{jobs} jobs, tracking rrr nullspace, sim.duration={duration} s, {os.cpu_count()} cores")
    work = Path(tempfile.mkdtemp(prefix="manip-parallel-"))
    try:
        best = {"basic": float("inf"), "parallel": float("inf")}
        for round_ in range(repeats):  # interleaved: basic, parallel, basic, parallel ...
            for launcher in best:
                directory = work / f"{launcher}{round_}"
                best[launcher] = min(best[launcher], sweep(launcher, jobs, duration, directory))
        for launcher, value in best.items():
            print(f"{launcher:>8} launcher: {seconds(value)}")
        capacity = parallel_capacity(0.05 if args.quick else 1.0)
        print(
            f"two concurrent CPU-bound processes ran at {capacity:.2f}x the throughput of one "
            "(measured just now; 2.0 = two free cores, the ceiling of the ratio below)"
        )
        ratio_line(
            "6a", f"{jobs}-job sweep, sequential / parallel", best["basic"] / best["parallel"],
            ">= 1.5",
        )  # fmt: skip
        identical = same_tables(work / "basic0", work / "parallel0")
        print(f"sweep tables identical (all columns but wall_time_s): {identical}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
