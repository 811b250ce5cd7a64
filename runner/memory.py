"""How much memory a job needs, estimated from its spec before any work starts.

A job that cannot fit fails at once with one line naming the keys to change and the estimate,
instead of dying in an allocation an hour in (or taking a shared, swapless machine down). The
models count what grows with the job's size, in bytes; their coefficients are peak-RSS
measurements of jobs on this project's machines (``benchmarks/README.md``, "Memory"; for the
self-motion search "n-link workspace maps"), rounded up, and the total gets :data:`SAFETY` on
top:

- tracking: ``R (400 + 300 n)`` for the rollouts simulated together (their state, the
  controller's temporaries of one step, the summary table) plus ``S K (180 + 120 n)`` for the
  series of the ``S`` recorded rollouts, ``K`` samples each (kept, made into the time-series
  table, and recorded);
- workspace: per task-grid point ``40 + 16 n`` (closed-form IK; the global indices are summed
  block by block, no map) or, for the best over the self-motion (:mod:`manip.selfmotion`),
  ``80 + 36 n`` where the arm may turn as a whole (the search runs once per radius; what grows
  is the grid's configurations, gathered, turned and written) and ``40 + 100 n`` where a joint
  limit stops it (a search at every point, each keeping its start, its best configuration and
  its score), plus ``8`` for the isotropy map of the global indices unless the metric is the
  isotropy index; per joint-grid sample ``40 (n + 2)``, plus the same ``8``. The search's own
  arrays are per block of points, not per point: in the fixed part. Its budget
  (``grid.samples``, ``grid.starts``, ``grid.refine_steps``) costs time, not memory.

What the process already holds (the interpreter, NumPy, pandas: about 150 MiB) is not counted:
it is not part of the available memory any more when the check runs. On a cluster the check
runs where the job runs, against its allocation (the control group's memory limit).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from manip.selfmotion import turns_freely
from runner.errors import ConfigError
from runner.specs import Spec, TrackingSpec, WorkspaceSpec

GIB = 2**30
#: What any job allocates whatever its size (blocks of steps or grid rows, the recording).
FIXED_BYTES = 100 * 2**20
#: On top of the models: they are fitted, not bounds.
SAFETY = 1.25


@dataclass(frozen=True)
class Estimate:
    """The bytes a job needs, and the config key whose part is the largest (with its advice)."""

    bytes: float
    key: str
    advice: str


def estimate(spec: Spec) -> Estimate:
    """The memory ``spec``'s job needs beyond what the process holds already."""
    if isinstance(spec, TrackingSpec):
        return _tracking(spec)
    return _workspace(spec)


def _tracking(spec: TrackingSpec) -> Estimate:
    n, rollouts = spec.arm.dof, spec.sim.rollouts
    recording = spec.recording
    samples = round(spec.sim.duration / spec.sim.dt) // recording.decimation + 1
    limits = [recording.timeseries_rollouts, recording.max_rollouts]
    recorded = rollouts if None in limits else min(rollouts, sum(limits))  # type: ignore[arg-type]
    parts = {
        "sim.rollouts": (
            rollouts * (400.0 + 300.0 * n),
            "lower sim.rollouts (or run the starts as several jobs: seed=0,1,...)",
        ),
        "recording.timeseries_rollouts": (
            recorded * samples * (180.0 + 120.0 * n),
            "lower recording.timeseries_rollouts (null keeps every rollout) or "
            "recording.max_rollouts, raise recording.decimation, or shorten sim.duration",
        ),
    }
    return _total(parts)


def _workspace(spec: WorkspaceSpec) -> Estimate:
    arm, grid = spec.arm, spec.grid
    n = arm.dof
    points = grid.resolution**2
    isotropy_map = 0.0 if spec.metric == "isotropy" else 8.0  # the global indices' input
    if n == 2:
        per_point = 40.0 + 16.0 * n
    elif arm.joints == "R" * n:
        per_point = (80.0 + 36.0 * n if turns_freely(arm) else 40.0 + 100.0 * n) + isotropy_map
    else:  # the joint-space grid, binned into the task grid
        samples = float(grid.joint_resolution) ** n
        return _total(
            {
                "grid.joint_resolution": (
                    samples * (40.0 * (n + 2) + isotropy_map),
                    f"lower grid.joint_resolution ({n} joints: its {n}th power of samples)",
                ),
                "grid.resolution": (points * 24.0, "lower grid.resolution"),
            }
        )
    return _total({"grid.resolution": (points * per_point, "lower grid.resolution")})


def _total(parts: dict[str, tuple[float, str]]) -> Estimate:
    key = max(parts, key=lambda name: parts[name][0])
    total = SAFETY * (FIXED_BYTES + sum(size for size, _ in parts.values()))
    return Estimate(total, key, parts[key][1])


def available_memory() -> float | None:
    """The memory this process can allocate now, in bytes; None if unknown.

    Linux: the machine's ``MemAvailable``, or less where the process's control group has a
    memory limit (a Slurm job's allocation, ``hydra.launcher.mem_gb``; a container's): its
    limit less its usage. Elsewhere the free physical pages.
    """
    machine = None
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    machine = float(line.split()[1]) * 1024.0
                    break
    except OSError:
        pass
    if machine is None:
        try:
            machine = float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (ValueError, OSError, AttributeError):
            return None
    room = _control_group_room()
    return machine if room is None else min(machine, room)


def _control_group_room(
    groups: str = "/proc/self/cgroup", root: str = "/sys/fs/cgroup"
) -> float | None:
    """The memory limit of this process's control group (cgroup v2 or v1) less its usage, if it
    has a limit; ``groups`` and ``root`` are where Linux keeps them."""
    try:
        lines = Path(groups).read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        _, controllers, path = line.split(":", 2)
        path = path.rstrip("/")
        if controllers == "":  # v2: one hierarchy
            limit_file, usage_file = f"{root}{path}/memory.max", f"{root}{path}/memory.current"
        elif "memory" in controllers.split(","):
            base = f"{root}/memory{path}"
            limit_file, usage_file = (
                f"{base}/memory.limit_in_bytes",
                f"{base}/memory.usage_in_bytes",
            )
        else:
            continue
        try:
            limit_text = Path(limit_file).read_text().strip()
            usage = float(Path(usage_file).read_text().strip())
        except (OSError, ValueError):
            continue
        if limit_text == "max" or float(limit_text) >= 2.0**60:  # no limit
            continue
        return max(float(limit_text) - usage, 0.0)
    return None


def check_memory(spec: Spec, available: float | None = None) -> None:
    """Raise :class:`ConfigError` if ``spec``'s job needs more memory than is available."""
    available = available_memory() if available is None else available
    if available is None:
        return
    needed = estimate(spec)
    if needed.bytes > available:
        raise ConfigError(
            f"{needed.key}: the job needs an estimated {needed.bytes / GIB:.1f} GiB of memory, "
            f"the machine has {available / GIB:.1f} GiB available; {needed.advice}"
        )
