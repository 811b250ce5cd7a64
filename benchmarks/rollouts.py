"""Target 4: batched rollouts, at the library level and as a whole tracking job.

Library level: ``manip.simulation.simulate`` for every controller — ``joint_space`` and
``task_space`` on the RR arm, ``pseudoinverse``, ``augmented``, ``nullspace`` and ``dls`` on
the redundant RRR arm — tracking the default circle for 2000 steps (``sim.duration=20``,
``sim.dt=0.01``) from 1024 initial configurations at once, against the same from one
(goal: at most 8x, i.e. at least 128x the throughput of running them one by one). Arm,
trajectory, controller and start configurations come from the job's own code
(``runner.build.build``, ``runner.tasks.tracking.initial_configurations``), outside the
timing; what is timed is ``manip.simulation.simulate`` with the job's ``sim.*`` settings.
The new controllers of the redundancy issue are cases too (null-space manipulability and
joint-limit objectives, task priority in both forms).

Whole job: ``runner.job.run_job(runner.build.build(cfg), ...)`` of ``task=tracking`` (the
config's defaults: RR arm, circle, pseudoinverse) with 1024 rollouts of 20000 steps
(``sim.duration=200``) against the same job with one rollout (goal: at most 6x). The jobs
run interleaved in one fresh child process, which reports each job's time and its peak
resident memory (the one-rollout job runs first, so each side's first run shows its own
peak); the child's address space is capped (``--memory-limit-gib``) so that a job too big
for the machine fails with a MemoryError instead of pushing the shared, swapless machine out
of memory.

Usage: ``uv run python benchmarks/rollouts.py [--quick] [--skip-job] [--job-steps N]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import (
    ROOT,
    compose_config,
    interleaved_min,
    machine,
    parser,
    peak_rss_mib,
    ratio_line,
    run_whole_job,
    seconds,
)

#: Joint limits for the joint-limit objective's case (the rrr preset has none).
LIMITED_RRR = "arm.limits=[[-2.5,2.5],[-2.0,2.0],[-2.0,2.0]]"
#: (arm, controller, extra overrides, label) of every library-level case.
CASES = [
    ("rr", "joint_space", (), "joint_space"),
    ("rr", "task_space", (), "task_space"),
    ("rrr", "pseudoinverse", (), "pseudoinverse"),
    ("rrr", "augmented", (), "augmented"),
    ("rrr", "nullspace", (), "nullspace"),
    ("rrr", "nullspace", ("controller.objective=manipulability",), "nullspace manipulability"),
    ("rrr", "nullspace", ("controller.objective=joint_limits", LIMITED_RRR),
     "nullspace joint_limits"),
    ("rrr", "task_priority", (), "task_priority"),
    ("rrr", "task_priority", ("controller.robust=true",), "task_priority robust"),
    ("rrr", "dls", (), "dls"),
]  # fmt: skip
DT = 0.01


def tracking_config(rollouts: int, steps: int, *extra: str):
    return compose_config(
        "task=tracking",
        f"sim.rollouts={rollouts}",
        f"sim.duration={steps * DT:g}",
        f"sim.dt={DT}",
        *extra,
    )


def library_case(arm_name: str, controller: str, extra, rollouts: int, steps: int):
    """A zero-argument function that runs ``simulate`` once for this case (set up here)."""
    from manip.simulation import simulate
    from runner.build import build
    from runner.tasks.tracking import initial_configurations

    cfg = tracking_config(rollouts, steps, f"arm={arm_name}", f"controller={controller}", *extra)
    spec = build(cfg)
    q_initial = initial_configurations(spec)
    sim = spec.sim

    def run():
        return simulate(spec.arm, spec.trajectory, spec.controller, q_initial, sim.dt,
                        sim.duration, sim.integrator, sim.speed_jump)  # fmt: skip

    return run


def child(args) -> None:
    """Run the whole-job comparison in this (fresh) process; print one JSON line per job.

    Rounds of (one rollout, many rollouts); each job writes into a fresh directory, removed
    afterwards. ``peak_mib`` is this process's high-water mark after the job, so the first
    one-rollout job reports its own peak and the first many-rollout job (the larger) its own.
    """
    if args.memory_limit_gib > 0:
        limit = int(args.memory_limit_gib * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    many, steps, repeats = args.child
    configs = {
        "one": tracking_config(1, steps, *args.job_override),
        "many": tracking_config(many, steps, *args.job_override),
    }
    with tempfile.TemporaryDirectory(prefix="manip-bench-tracking-") as directory:
        # Warm up, untimed: rerun's first log call in a process costs about 0.3 s once.
        run_whole_job(tracking_config(1, 10, *args.job_override), Path(directory) / "job")
    print(json.dumps({"before_mib": peak_rss_mib()}), flush=True)
    for _ in range(repeats):
        for side, cfg in configs.items():
            report: dict = {"side": side}
            with tempfile.TemporaryDirectory(prefix="manip-bench-tracking-") as directory:
                out = Path(directory) / "job"
                started = time.perf_counter()
                try:
                    run_whole_job(cfg, out)
                except MemoryError:
                    report["error"] = (
                        f"MemoryError (address space capped at {args.memory_limit_gib:g} GiB)"
                    )
                report["seconds"] = time.perf_counter() - started
                report["peak_mib"] = peak_rss_mib()
                if out.is_dir():
                    report["files_mib"] = {p.name: p.stat().st_size / 2**20 for p in out.iterdir()}
            print(json.dumps(report), flush=True)
            if "error" in report:
                return


def run_child(args, many: int, steps: int, repeats: int) -> list[dict]:
    command = [sys.executable, __file__, "--child", str(many), str(steps), str(repeats)]
    command += ["--memory-limit-gib", str(args.memory_limit_gib)]
    command += [f"--job-override={o}" for o in args.job_override]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    reports = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    if result.returncode != 0:
        tail = " | ".join((result.stderr or "").strip().splitlines()[-3:])
        reports.append({"side": "?", "error": f"child exited {result.returncode}: {tail}"})
    return reports


def library_level(repeats: int, many: int, steps: int) -> None:
    print(
        f"library level: simulate(), {many} rollouts vs 1, {steps} steps, "
        f"min of {repeats} interleaved repeats"
    )
    for arm_name, controller, extra, label in CASES:
        sides = {
            "one": library_case(arm_name, controller, extra, 1, steps),
            "many": library_case(arm_name, controller, extra, many, steps),
        }
        for run in sides.values():
            run()  # warm up
        best = interleaved_min(sides, repeats)
        ratio = best["many"] / best["one"]
        print(
            f"    {arm_name}/{label}: 1 rollout {seconds(best['one'])}, {many} rollouts "
            f"{seconds(best['many'])}; throughput {many / ratio:.0f}x one by one "
            f"(goal >= {many // 8})"
        )
        ratio_line(
            4,
            f"library {arm_name}/{label} {many} / 1 rollouts of {steps} steps",
            ratio,
            "<= 8",
        )


def job_level(args, repeats: int, many: int, steps: int) -> None:
    label = " ".join(["task=tracking", *args.job_override])
    print(
        f"whole job: run_job({label}), {many} rollouts vs 1, {steps} steps, in one fresh child "
        f"process, min of {repeats} interleaved repeats"
    )
    reports = run_child(args, many, steps, repeats)
    failed = [r["error"] for r in reports if "error" in r]
    if failed:
        print(f"    the job did not complete: {failed[0]}")
        print(f"target 4 whole tracking job {many} / 1 rollouts of {steps} steps: n/a (failed)")
        return
    before = reports[0]["before_mib"]
    runs = reports[1:]
    for side, count in (("one", 1), ("many", many)):
        mine = [r for r in runs if r["side"] == side]
        best = min(r["seconds"] for r in mine)
        first = mine[0]
        files = ", ".join(f"{name} {size:.1f} MiB" for name, size in first["files_mib"].items())
        print(
            f"    {count} rollout(s): {seconds(best)}, peak RSS {first['peak_mib']:.0f} MiB "
            f"(after imports and a warm-up job {before:.0f} MiB); {files}"
        )
    best = {side: min(r["seconds"] for r in runs if r["side"] == side) for side in ("one", "many")}
    ratio = best["many"] / best["one"]
    ratio_line(4, f"whole tracking job {many} / 1 rollouts of {steps} steps", ratio, "<= 6")


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument("--rollouts", type=int, default=None, help="the batch (1024)")
    args_parser.add_argument("--steps", type=int, default=None, help="library steps (2000)")
    args_parser.add_argument("--job-steps", type=int, default=None, help="job steps (20000)")
    args_parser.add_argument("--skip-job", action="store_true", help="library level only")
    args_parser.add_argument("--skip-library", action="store_true", help="whole job only")
    args_parser.add_argument(
        "--job-override",
        action="append",
        default=[],
        help="extra override of the whole job (repeatable), e.g. --job-override=arm=rrr",
    )
    args_parser.add_argument(
        "--memory-limit-gib",
        type=float,
        default=16.0,
        help="address-space cap of each job's child process (0: none)",
    )
    args_parser.add_argument("--child", type=int, nargs=3, default=None, help=argparse.SUPPRESS)
    args = args_parser.parse_args()
    if args.child is not None:
        child(args)
        return
    many = args.rollouts or (64 if args.quick else 1024)
    print(machine())
    if not args.skip_library:
        steps = args.steps or (50 if args.quick else 2000)
        library_level(args.repeats or (1 if args.quick else 3), many, steps)
    if not args.skip_job:
        job_steps = args.job_steps or (100 if args.quick else 20000)
        job_level(args, args.repeats or (1 if args.quick else 2), many, job_steps)


if __name__ == "__main__":
    main()
