"""Target 8: tracking memory that does not grow with time (the scale issue).

The issue's job: ``task=tracking arm=rr controller=task_space trajectory=circle sim.dt=0.001
sim.duration=20`` with ``sim.rollouts=8192``, 20000 steps. Two sides, each in a fresh child
process that reports its wall time and its peak resident memory (``ru_maxrss``):

- **streamed**: the job as ``manip-run`` runs it now (``runner.job.run_job``): rollouts
  simulated a block of steps at a time, statistics accumulated, the recorded rollouts'
  series kept (or simulated again alone), ``summary.parquet``, ``timeseries.parquet`` and
  ``run.rrd`` written;
- **kept**: what the job did before (commit ``cc3107f``) on the issue's measured size, 2048
  rollouts: every state of every rollout kept (``manip.simulation.simulate``), the metric
  over every state and the statistics over the whole arrays — the simulation and analysis
  part only, without writing anything, so that it is a lower bound of the old job's time.

Goals: the streamed job's peak RSS ≤ 2 GiB, and its time per rollout-step no worse than the
kept pipeline's (ratio ≤ 1). The children's address space is capped (``--memory-limit-gib``)
so that a side too big for the machine ends in a MemoryError instead of taking the shared,
swapless machine down.

Usage: ``uv run python benchmarks/streaming.py [--quick] [--streamed N] [--kept N]``.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import ROOT, compose_config, machine, parser, peak_rss_mib, ratio_line, value_line

JOB = ["task=tracking", "arm=rr", "controller=task_space", "trajectory=circle", "sim.dt=0.001"]


def kept_pipeline(spec) -> None:
    """The previous tracking job's computing: every state kept, then analysed whole."""
    import numpy as np

    from manip.metrics import metric_function
    from manip.simulation import simulate
    from runner.tasks.tracking import initial_configurations

    q_initial = initial_configurations(spec)
    sim = spec.sim
    rollouts = simulate(spec.arm, spec.trajectory, spec.controller, q_initial, sim.dt,
                        sim.duration, sim.integrator, sim.speed_jump)  # fmt: skip
    steps, count = rollouts.sigma_min.shape
    metric = np.empty((steps, count))
    block = max(1, 2**18 // count)
    for start in range(0, steps, block):
        metric[start : start + block] = metric_function(spec.metric)(
            spec.arm.jacobian(rollouts.q[start : start + block])
        )
    error_norm = rollouts.error_norm
    speed = np.abs(rollouts.qdot).max(axis=-1)
    for value in (error_norm.max(0), np.sqrt(np.mean(error_norm**2, 0)), speed.max(0),
                  rollouts.singular.sum(0), metric.min(0), metric.mean(0)):  # fmt: skip
        value.sum()


def child(side: str, rollouts: int, duration: float, limit_gib: float) -> None:
    """One side in this fresh process; prints one JSON line."""
    if limit_gib > 0:
        limit = int(limit_gib * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    from runner.app import pin_blas_threads

    pin_blas_threads()  # as manip-run does
    from runner.build import build
    from runner.context import JobContext
    from runner.job import run_job

    spec = build(compose_config(*JOB, f"sim.rollouts={rollouts}", f"sim.duration={duration}"))
    before = peak_rss_mib()
    report: dict = {"side": side, "rollouts": rollouts, "before_mib": before}
    started = time.perf_counter()
    try:
        if side == "streamed":
            with tempfile.TemporaryDirectory(prefix="manip-bench-streaming-") as directory:
                run_job(spec, JobContext(Path(directory) / "job"))
        else:
            kept_pipeline(spec)
    except MemoryError:
        report["error"] = f"MemoryError (address space capped at {limit_gib:g} GiB)"
    report["seconds"] = time.perf_counter() - started
    report["peak_mib"] = peak_rss_mib()
    report["steps"] = round(duration / spec.sim.dt)
    print(json.dumps(report), flush=True)


def run_side(side: str, rollouts: int, duration: float, limit_gib: float) -> dict:
    command = [sys.executable, __file__, "--child", side, str(rollouts), str(duration)]
    command += ["--memory-limit-gib", str(limit_gib)]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    lines = [line for line in result.stdout.splitlines() if line.startswith("{")]
    if result.returncode != 0 or not lines:
        tail = " | ".join((result.stderr or "").strip().splitlines()[-3:])
        return {"side": side, "error": f"child exited {result.returncode}: {tail}"}
    return json.loads(lines[-1])


def main() -> None:
    arguments = parser(__doc__.splitlines()[0])
    arguments.add_argument("--streamed", type=int, default=8192, help="rollouts, streamed side")
    arguments.add_argument("--kept", type=int, default=2048, help="rollouts, kept side")
    arguments.add_argument("--duration", type=float, default=20.0, help="seconds simulated")
    arguments.add_argument("--memory-limit-gib", type=float, default=16.0)
    arguments.add_argument("--child", nargs=3, help=argparse_suppress())
    args = arguments.parse_args()
    if args.child:
        side, rollouts, duration = args.child
        child(side, int(rollouts), float(duration), args.memory_limit_gib)
        return
    if args.quick:
        args.streamed, args.kept, args.duration = 256, 64, 0.5
    print(machine())
    print(
        f"the issue's job (dt = 0.001 s, {args.duration:g} s): {args.streamed} rollouts "
        f"streamed vs {args.kept} kept, each side in a fresh process"
    )
    reports = {side: run_side(side, count, args.duration, args.memory_limit_gib)
               for side, count in (("kept", args.kept), ("streamed", args.streamed))}  # fmt: skip
    for side, report in reports.items():
        if "error" in report:
            print(f"    {side}: {report['error']}")
            continue
        per = report["seconds"] / (report["rollouts"] * report["steps"]) * 1e9
        print(
            f"    {side}: {report['rollouts']} rollouts x {report['steps']} steps in "
            f"{report['seconds']:.3g} s ({per:.0f} ns a rollout-step), peak RSS "
            f"{report['peak_mib']:.0f} MiB (imports {report['before_mib']:.0f} MiB)"
        )
    streamed, kept = reports["streamed"], reports["kept"]
    if "error" in streamed or "error" in kept:
        sys.exit("a side failed")
    value_line(
        8, f"peak RSS, {args.streamed} rollouts streamed", streamed["peak_mib"], "<= 2048",
        unit="MiB",
    )  # fmt: skip
    per_step = {
        side: report["seconds"] / (report["rollouts"] * report["steps"])
        for side, report in reports.items()
    }
    ratio_line(
        8,
        f"time per rollout-step, {args.streamed} streamed / {args.kept} kept",
        per_step["streamed"] / per_step["kept"],
        "<= 1",
    )


def argparse_suppress():
    import argparse

    return argparse.SUPPRESS


if __name__ == "__main__":
    main()
