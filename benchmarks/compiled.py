"""Targets 10a – 10d: whole tracking jobs on the compiled path against fused loops (issue 24).

Floors: a fused, single-thread numba loop of the same step, written here and not in manip
(forward kinematics, Jacobian, error, ``σ_min``, the controller's solve, an Euler update,
keeping ``x``, ``|e|`` and ``σ_min`` of every step) for

- RR ``task_space`` (``q̇ = J⁻¹ (ẋ_d + K e)``, damped where ``σ_min < 10⁻³``);
- RRR ``nullspace`` (``q̇ = J⁺ v − k₀ (I − J⁺J) q``);
- RRR ``task_priority`` (``q̇ = J⁺ v + (J₂N)⁺ (K₂ e₂ − J₂ J⁺ v)``, ``J₂ = (1, 1, 1)``);
- RRR ``pseudoinverse`` under ``task_space=pose`` (``q̇ = J_L⁻¹ v``, ``J_L = [1 1 1; J / L]``,
  ``v = (φ̇_d + K wrap(φ_d − φ), (ẋ_d + K e) / L)``, ``φ_d`` the path's heading − π/2, ``σ_min``
  of ``J_L`` from the invariants of ``J_L J_Lᵀ``, damped where ``σ_min < 10⁻³``), keeping also
  ``|e_φ|``.

Jobs: ``python -m runner task=tracking ...`` from the command line (a fresh interpreter per
job), with ``R`` rollouts and with one, ``S`` steps, interleaved; the marginal cost per
rollout-step is ``(t(R) − t(1)) / ((R − 1)(S + 1))``, compared with the floor's cost per
rollout-step measured in the same run (10a – 10c and the pose row "10a pose": goal ≤ 4x), in
wall seconds and, beside it, in CPU seconds (user + system of the job against the floor's
``process_time``: the figure to read on a loaded machine). 10d: a one-rollout job of ``S``
steps against one of 10 steps (goal ≤ 1.5x: start-up dominates). Then the compile cost: the
first compiled job in a fresh numba cache folder, the same job again (kernels loaded from the
cache), and the cores numba uses. ``--quick`` and ``--skip-compile`` skip the fresh-cache
compile (minutes).

Usage: ``uv run python benchmarks/compiled.py [--quick] [--rollouts R] [--steps S]
[--cases pose,...]`` (``--cases`` picks the whole-job rows by their floor: rr, nullspace,
task_priority, pose; ``--cases pose`` runs the pose row alone and skips 10d and the compile).
"""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
from _bench import ROOT, machine, parser, ratio_line, seconds
from numba import njit

DT = 0.01
#: The pose job: a path the RRR arm follows at its heading − π/2 (tests/runner's pose jobs).
POSE = ["task_space=pose", "characteristic_length=0.7", "trajectory.center=[0.9,0]",
        "trajectory.radius=0.2", "trajectory.orientation=tangent-1.5708"]  # fmt: skip
#: (label, overrides, floor) of each whole-job case
CASES = [
    ("rr task_space", ["arm=rr", "controller=task_space"], "rr"),
    ("rrr nullspace", ["arm=rrr", "controller=nullspace"], "nullspace"),
    ("rrr task_priority", ["arm=rrr", "controller=task_priority"], "task_priority"),
    ("rrr pose pseudoinverse", ["arm=rrr", *POSE, "controller=pseudoinverse"], "pose"),
]


# ------------------------------------------------------------------------------------ floors
@njit
def _path(t, cx, cy, radius, period):
    psi = 2.0 * math.pi * t / period
    rate = 2.0 * math.pi / period
    return (cx + radius * math.cos(psi), cy + radius * math.sin(psi),
            -radius * rate * math.sin(psi), radius * rate * math.cos(psi))  # fmt: skip


@njit
def floor_rr(q0, lengths, path, gain, dt, steps, tolerance, xs, errors, sigmas):
    a1, a2 = lengths[0], lengths[1]
    for r in range(q0.shape[0]):
        q1, q2 = q0[r, 0], q0[r, 1]
        for k in range(steps + 1):
            xd, yd, vxd, vyd = _path(k * dt, path[0], path[1], path[2], path[3])
            c1, s1 = math.cos(q1), math.sin(q1)
            c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
            j00, j01 = -a1 * s1 - a2 * s12, -a2 * s12
            j10, j11 = a1 * c1 + a2 * c12, a2 * c12
            x, y = j10, -j00
            ex, ey = xd - x, yd - y
            a, b, c = j00 * j00 + j01 * j01, j00 * j10 + j01 * j11, j10 * j10 + j11 * j11
            lambda_max = 0.5 * (a + c) + math.sqrt((0.5 * (a - c)) ** 2 + b * b)
            det = j00 * j11 - j01 * j10
            sigma = math.sqrt(det * det / lambda_max)
            damping = 0.0 if sigma >= tolerance else tolerance * tolerance
            a += damping
            c += damping
            g = a * c - b * b
            vx, vy = vxd + gain * ex, vyd + gain * ey
            w0, w1 = (c * vx - b * vy) / g, (a * vy - b * vx) / g
            xs[k, r, 0], xs[k, r, 1] = x, y
            errors[k, r] = math.sqrt(ex * ex + ey * ey)
            sigmas[k, r] = sigma
            q1 += dt * (j00 * w0 + j10 * w1)
            q2 += dt * (j01 * w0 + j11 * w1)


@njit
def floor_rrr(q0, lengths, path, gain, dt, steps, tolerance, secondary_gain, priority, xs,
              errors, sigmas):  # fmt: skip
    n = 3
    jac = np.empty((2, n))
    pinv = np.empty((n, 2))
    projector = np.empty((n, n))
    qdot = np.empty(n)
    extra = np.empty(n)
    for r in range(q0.shape[0]):
        q = q0[r].copy()
        for k in range(steps + 1):
            xd, yd, vxd, vyd = _path(k * dt, path[0], path[1], path[2], path[3])
            tail_x = tail_y = 0.0
            phi = q[0] + q[1] + q[2]
            angles = (q[0], q[0] + q[1], phi)
            for j in range(n - 1, -1, -1):
                tail_x += lengths[j] * math.cos(angles[j])
                tail_y += lengths[j] * math.sin(angles[j])
                jac[0, j], jac[1, j] = -tail_y, tail_x
            x, y = jac[1, 0], -jac[0, 0]
            ex, ey = xd - x, yd - y
            a = b = c = 0.0
            for j in range(n):
                a += jac[0, j] * jac[0, j]
                b += jac[0, j] * jac[1, j]
                c += jac[1, j] * jac[1, j]
            det = a * c - b * b
            lambda_max = 0.5 * (a + c) + math.sqrt((0.5 * (a - c)) ** 2 + b * b)
            sigma = math.sqrt(max(det, 0.0) / lambda_max)
            damping = 0.0 if sigma >= tolerance else tolerance * tolerance
            g = (a + damping) * (c + damping) - b * b
            vx, vy = vxd + gain * ex, vyd + gain * ey
            for j in range(n):
                pinv[j, 0] = (jac[0, j] * (c + damping) - jac[1, j] * b) / g
                pinv[j, 1] = (jac[1, j] * (a + damping) - jac[0, j] * b) / g
                qdot[j] = pinv[j, 0] * vx + pinv[j, 1] * vy
            for i in range(n):
                for j in range(n):
                    projector[i, j] = (1.0 if i == j else 0.0) - (
                        pinv[i, 0] * jac[0, j] + pinv[i, 1] * jac[1, j])
            if priority:  # (J₂N)⁺ (K₂ e₂ − J₂ q̇), J₂ = (1, 1, 1), e₂ = 0 − φ₃ wrapped
                error = -phi - 2.0 * math.pi * np.round(-phi / (2.0 * math.pi))
                residual = secondary_gain * error - (qdot[0] + qdot[1] + qdot[2])
                norm_sq = 0.0
                for j in range(n):
                    extra[j] = projector[0, j] + projector[1, j] + projector[2, j]
                    norm_sq += extra[j] * extra[j]
                weight = residual / norm_sq if norm_sq > 0.0 else 0.0
                for j in range(n):
                    qdot[j] += extra[j] * weight
            else:  # − k₀ N q
                for i in range(n):
                    total = 0.0
                    for j in range(n):
                        total += projector[i, j] * q[j]
                    qdot[i] -= total
            xs[k, r, 0], xs[k, r, 1] = x, y
            errors[k, r] = math.sqrt(ex * ex + ey * ey)
            sigmas[k, r] = sigma
            for j in range(n):
                q[j] += dt * qdot[j]


@njit
def floor_pose(q0, lengths, path, gain, dt, steps, tolerance, length, offset, xs, errors,
               sigmas, orientation_errors):  # fmt: skip
    rate = 2.0 * math.pi / path[3]
    jac = np.empty((3, 3))
    for r in range(q0.shape[0]):
        q = q0[r].copy()
        for k in range(steps + 1):
            xd, yd, vxd, vyd = _path(k * dt, path[0], path[1], path[2], path[3])
            phid = math.atan2(vyd, vxd) + offset
            angles = (q[0], q[0] + q[1], q[0] + q[1] + q[2])
            tail_x = tail_y = 0.0
            for j in range(2, -1, -1):
                tail_x += lengths[j] * math.cos(angles[j])
                tail_y += lengths[j] * math.sin(angles[j])
                jac[0, j] = 1.0
                jac[1, j], jac[2, j] = -tail_y / length, tail_x / length
            x, y = tail_x, tail_y
            phi = angles[2]
            ex, ey = xd - x, yd - y
            ephi = phid - phi
            ephi -= 2.0 * math.pi * np.round(ephi / (2.0 * math.pi))
            # σ_min of J_L from the invariants of G = J_L J_Lᵀ (Smith 1961) and det J_L.
            g = np.empty((3, 3))
            for i in range(3):
                for m in range(3):
                    g[i, m] = jac[i, 0] * jac[m, 0] + jac[i, 1] * jac[m, 1] + jac[i, 2] * jac[m, 2]
            c00 = jac[1, 1] * jac[2, 2] - jac[1, 2] * jac[2, 1]
            c01 = jac[1, 2] * jac[2, 0] - jac[1, 0] * jac[2, 2]
            c02 = jac[1, 0] * jac[2, 1] - jac[1, 1] * jac[2, 0]
            det = jac[0, 0] * c00 + jac[0, 1] * c01 + jac[0, 2] * c02
            mean = (g[0, 0] + g[1, 1] + g[2, 2]) / 3.0
            b00, b11, b22 = g[0, 0] - mean, g[1, 1] - mean, g[2, 2] - mean
            p = (b00 * b00 + b11 * b11 + b22 * b22
                 + 2.0 * (g[0, 1] ** 2 + g[0, 2] ** 2 + g[1, 2] ** 2)) / 6.0  # fmt: skip
            det_b = (b00 * (b11 * b22 - g[1, 2] * g[1, 2])
                     - g[0, 1] * (g[0, 1] * b22 - g[1, 2] * g[0, 2])
                     + g[0, 2] * (g[0, 1] * g[1, 2] - b11 * g[0, 2]))  # fmt: skip
            spread = math.sqrt(p)
            ratio = min(max(det_b / max(2.0 * p * spread, 1e-300), -1.0), 1.0)
            lambda_1 = mean + 2.0 * spread * math.cos(math.acos(ratio) / 3.0)
            half_sum = 0.5 * (3.0 * mean - lambda_1)
            product = det * det / lambda_1
            lambda_2 = half_sum + math.sqrt(max(half_sum * half_sum - product, 0.0))
            sigma = math.sqrt(product / lambda_2)
            v0 = rate + gain * ephi
            v1, v2 = (vxd + gain * ex) / length, (vyd + gain * ey) / length
            if sigma >= tolerance:  # J_L⁻¹ v by Cramer's rule
                c10 = jac[2, 1] * jac[0, 2] - jac[2, 2] * jac[0, 1]
                c11 = jac[2, 2] * jac[0, 0] - jac[2, 0] * jac[0, 2]
                c12 = jac[2, 0] * jac[0, 1] - jac[2, 1] * jac[0, 0]
                c20 = jac[0, 1] * jac[1, 2] - jac[0, 2] * jac[1, 1]
                c21 = jac[0, 2] * jac[1, 0] - jac[0, 0] * jac[1, 2]
                c22 = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
                qd0 = (c00 * v0 + c10 * v1 + c20 * v2) / det
                qd1 = (c01 * v0 + c11 * v1 + c21 * v2) / det
                qd2 = (c02 * v0 + c12 * v1 + c22 * v2) / det
            else:  # damped: J_Lᵀ (G + λ² I)⁻¹ v
                a = g.copy()
                for i in range(3):
                    a[i, i] += tolerance * tolerance
                w = np.linalg.solve(a, np.array([v0, v1, v2]))
                qd0 = jac[0, 0] * w[0] + jac[1, 0] * w[1] + jac[2, 0] * w[2]
                qd1 = jac[0, 1] * w[0] + jac[1, 1] * w[1] + jac[2, 1] * w[2]
                qd2 = jac[0, 2] * w[0] + jac[1, 2] * w[1] + jac[2, 2] * w[2]
            xs[k, r, 0], xs[k, r, 1] = x, y
            errors[k, r] = math.sqrt(ex * ex + ey * ey)
            sigmas[k, r] = sigma
            orientation_errors[k, r] = abs(ephi)
            q[0] += dt * qd0
            q[1] += dt * qd1
            q[2] += dt * qd2


def floor_seconds(kind: str, rollouts: int, steps: int, repeats: int) -> tuple[float, float]:
    """The floor's best wall and CPU seconds for ``rollouts`` × ``steps`` (compiled
    beforehand, untimed)."""
    from runner.build import build
    from runner.tasks.tracking import initial_configurations

    overrides = next(case[1] for case in CASES if case[2] == kind)
    spec = build(_compose("task=tracking", *overrides, f"sim.rollouts={rollouts}",
                          f"sim.duration={steps * DT:g}"))  # fmt: skip
    q0 = initial_configurations(spec)
    trajectory = spec.trajectory
    path = np.array([*trajectory.center, trajectory.radii[0], trajectory.period])
    lengths = np.asarray(spec.arm.lengths)
    gain = float(spec.controller.gain)
    tolerance = float(spec.controller.singular_tolerance)
    xs = np.empty((steps + 1, rollouts, 2))
    errors = np.empty((steps + 1, rollouts))
    sigmas = np.empty((steps + 1, rollouts))

    def once(count: int) -> None:
        if kind == "pose":
            task = spec.pose_task
            floor_pose(q0, lengths, path, gain, DT, count, tolerance,
                       task.characteristic_length, task.orientation.offset, xs, errors, sigmas,
                       np.empty((steps + 1, rollouts)))  # fmt: skip
        elif kind == "rr":
            floor_rr(q0, lengths, path, gain, DT, count, tolerance, xs, errors, sigmas)
        else:
            secondary_gain = float(getattr(spec.controller, "secondary_gain", 0.0))
            floor_rrr(q0, lengths, path, gain, DT, count, tolerance, secondary_gain,
                      kind == "task_priority", xs, errors, sigmas)  # fmt: skip

    once(1)
    best = best_cpu = math.inf
    for _ in range(repeats):
        started, started_cpu = time.perf_counter(), time.process_time()
        once(steps)
        best = min(best, time.perf_counter() - started)
        best_cpu = min(best_cpu, time.process_time() - started_cpu)
    return best, best_cpu


def _compose(*overrides: str):
    from runner.api import compose_config

    return compose_config(list(overrides))


# ------------------------------------------------------------------------------------ jobs
def job_seconds(overrides: list[str], env: dict[str, str] | None = None) -> float:
    """One ``python -m runner`` job from the command line, in a fresh directory; the compiled
    path unless ``overrides`` choose the engine. Its wall seconds; :func:`job_times` gives
    the CPU seconds too."""
    return job_times(overrides, env)[0]


def job_times(overrides: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """:func:`job_seconds`: wall and CPU seconds (the child's user + system) of the job."""
    if not any(item.startswith("sim.engine=") for item in overrides):
        overrides = ["sim.engine=compiled", *overrides]
    with tempfile.TemporaryDirectory(prefix="manip-bench-compiled-") as directory:
        command = [sys.executable, "-m", "runner", "task=tracking", *overrides,
                   f"hydra.run.dir={directory}/run"]  # fmt: skip
        started, cpu_started = time.perf_counter(), _child_cpu_seconds()
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True,
                              env=env)  # fmt: skip
        elapsed, cpu = time.perf_counter() - started, _child_cpu_seconds() - cpu_started
    if done.returncode != 0:
        raise SystemExit(f"job failed: {' '.join(overrides)}: {done.stderr.strip()[-400:]}")
    return elapsed, cpu


def interleaved_jobs(
    sides: dict[str, list[str]], repeats: int, cpu: dict[str, float] | None = None
) -> dict[str, float]:
    """The best wall seconds of each side's job, the sides interleaved ``repeats`` times, and
    the best CPU seconds (user + system, all threads; under load they move less) under
    ``<side> cpu``; ``cpu``, if given, gets those CPU seconds by side as well."""
    job_seconds(next(iter(sides.values())))  # warm-up, untimed: the OS's file caches
    best = {name: math.inf for name in sides}
    best_cpu = {name: math.inf for name in sides}
    for _ in range(repeats):
        for name, overrides in sides.items():
            wall, used = job_times(overrides)
            best[name] = min(best[name], wall)
            best_cpu[name] = min(best_cpu[name], used)
    best.update({f"{name} cpu": used for name, used in best_cpu.items()})
    if cpu is not None:
        cpu.update(best_cpu)
    return best


def main() -> None:
    args_parser = parser(__doc__.splitlines()[0])
    args_parser.add_argument("--rollouts", type=int, default=None, help="the batch (1024)")
    args_parser.add_argument("--steps", type=int, default=None, help="steps per job (20000)")
    args_parser.add_argument("--skip-compile", action="store_true",
                             help="no fresh-cache compile (it takes minutes)")  # fmt: skip
    args_parser.add_argument(
        "--cases", default=None,
        help="whole-job rows by floor, comma-separated (rr, nullspace, task_priority, pose); "
        "given: no 10d, no compile",
    )  # fmt: skip
    args = args_parser.parse_args()
    rollouts = args.rollouts or (16 if args.quick else 1024)
    steps = args.steps or (50 if args.quick else 20000)
    repeats = args.repeats or (1 if args.quick else 2)
    import numba

    print(machine())
    print(f"numba {numba.__version__}: the kernels use {numba.config.NUMBA_NUM_THREADS} threads "
          "(one per core); the floors one")
    floor_rollouts = min(rollouts, 256)
    floor_steps = min(steps, 2000)
    targets = {"rr": "10a", "nullspace": "10b", "task_priority": "10c", "pose": "10a pose"}
    chosen = args.cases.split(",") if args.cases else [case[2] for case in CASES]
    for label, overrides, kind in CASES:
        if kind not in chosen:
            continue
        floor, floor_cpu = floor_seconds(kind, floor_rollouts, floor_steps, repeats)
        per_floor = floor / (floor_rollouts * (floor_steps + 1))
        per_floor_cpu = floor_cpu / (floor_rollouts * (floor_steps + 1))
        sizes = [f"sim.duration={steps * DT:g}", f"sim.dt={DT}"]
        best = interleaved_jobs(
            {"one": [*overrides, "sim.rollouts=1", *sizes],
             "many": [*overrides, f"sim.rollouts={rollouts}", *sizes]},
            repeats,
        )  # fmt: skip
        marginal = (best["many"] - best["one"]) / ((rollouts - 1) * (steps + 1))
        marginal_cpu = (best["many cpu"] - best["one cpu"]) / ((rollouts - 1) * (steps + 1))
        print(f"    {label}: floor {per_floor * 1e9:.1f} ns per rollout-step (one thread, "
              f"{floor_rollouts} x {floor_steps}); job of 1 rollout {seconds(best['one'])}, "
              f"{rollouts} rollouts {seconds(best['many'])}: marginal "
              f"{marginal * 1e9:.1f} ns per rollout-step")  # fmt: skip
        print(f"    {label}, CPU seconds: floor {per_floor_cpu * 1e9:.1f} ns per rollout-step; "
              f"job of 1 rollout {best['one cpu']:.2f} s, {rollouts} rollouts "
              f"{best['many cpu']:.2f} s (all threads): marginal {marginal_cpu * 1e9:.1f} ns "
              f"per rollout-step, {marginal_cpu / per_floor_cpu:.2f}x the floor")  # fmt: skip
        if marginal <= 0:
            print("    (a marginal <= 0: the jobs' start-up noise exceeds the rollouts' cost; "
                  "raise --steps or --repeats)")
        ratio_line(targets[kind], f"{label} job marginal / fused loop", marginal / per_floor,
                   "<= 4")  # fmt: skip
    if args.cases:
        return
    short_cpu: dict[str, float] = {}
    short = interleaved_jobs(
        {"short": ["sim.rollouts=1", f"sim.duration={10 * DT:g}", f"sim.dt={DT}"],
         "long": ["sim.rollouts=1", f"sim.duration={steps * DT:g}", f"sim.dt={DT}"]},
        repeats, short_cpu,
    )  # fmt: skip
    cpu_ratio = short_cpu["long"] / short_cpu["short"]
    print(f"    one rollout: 10 steps {seconds(short['short'])}, {steps} steps "
          f"{seconds(short['long'])}; CPU {seconds(short_cpu['short'])}, "
          f"{seconds(short_cpu['long'])}: {cpu_ratio:.2f}x")  # fmt: skip
    ratio_line("10d", f"1-rollout job {steps} / 10 steps", short["long"] / short["short"],
               "<= 1.5")  # fmt: skip
    compile_costs(args.quick or args.skip_compile, repeats)


def _child_cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def compile_costs(quick: bool, repeats: int) -> None:
    """A small job with the kernels cached against the same job on the reference path
    (interleaved, the best of ``repeats``); then, unless ``quick``, the first job of each law
    in a fresh numba cache folder (it compiles that law's loop) and the same job again
    (loads it), wall and CPU seconds."""
    small = ["sim.rollouts=2", f"sim.duration={10 * DT:g}"]
    sides = {"cached": small, "reference": [*small, "sim.engine=reference"]}
    job_seconds(small)  # warm-up, untimed (and it compiles the law if the cache lacks it)
    wall = {name: math.inf for name in sides}
    cpu = {name: math.inf for name in sides}
    for _ in range(max(repeats, 3)):
        for name, overrides in sides.items():
            before = _child_cpu_seconds()
            wall[name] = min(wall[name], job_seconds(overrides))
            cpu[name] = min(cpu[name], _child_cpu_seconds() - before)
    print(f"    start of a small job (best of {max(repeats, 3)}, interleaved): compiled path, "
          f"kernels cached {seconds(wall['cached'])} wall, {cpu['cached']:.2f} s CPU; "
          f"reference path (no numba import) {seconds(wall['reference'])} wall, "
          f"{cpu['reference']:.2f} s CPU: {wall['cached'] - wall['reference']:+.2f} s wall, "
          f"{cpu['cached'] - cpu['reference']:+.2f} s CPU")  # fmt: skip
    if quick:
        return
    with tempfile.TemporaryDirectory(prefix="manip-numba-cache-") as folder:
        env = dict(os.environ, NUMBA_CACHE_DIR=folder)
        for label, overrides, _ in CASES:
            costs = []
            for _ in range(2):
                cpu_before = _child_cpu_seconds()
                elapsed = job_seconds([*overrides, *small], env)
                costs.append(
                    f"{seconds(elapsed)} wall, {_child_cpu_seconds() - cpu_before:.1f} s CPU"
                )
            print(f"    fresh cache folder, {label}: first job {costs[0]} (compiles its law's "
                  f"loop), second {costs[1]} (loads it)")  # fmt: skip

if __name__ == "__main__":
    main()
