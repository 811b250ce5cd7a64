"""Shared helpers of the benchmark scripts: timing, ratio lines, configs, phase timers.

Every script prints each target's ratio on a line of its own, in one format::

    target 1 grid field / sin+cos floor: 3.92x (goal <= 4x) [met]

Both sides of a ratio are measured in the same run, interleaved (A B A B ...), and the
minimum of the repeats is kept: the machine is shared, and the minimum is the measurement
least disturbed by the other work on it. Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import resource
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "benchmarks"


# ---------------------------------------------------------------------------------- arguments
def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser with the flags every script has (``--quick``, ``--repeats``)."""
    result = argparse.ArgumentParser(description=description)
    result.add_argument(
        "--quick",
        action="store_true",
        help="tiny sizes (CI: finishes in seconds; the figures mean nothing)",
    )
    result.add_argument(
        "--repeats", type=int, default=None, help="interleaved repeats per side (min is kept)"
    )
    return result


# ---------------------------------------------------------------------------------- timing
def interleaved_min(
    sides: dict[str, Callable[[], Any]], repeats: int, between: Callable[[], None] | None = None
) -> dict[str, float]:
    """Run every side once per round, ``repeats`` rounds; the minimum seconds of each side.

    ``between`` (e.g. cleaning an output directory) runs after every call, untimed.
    """
    best = {name: float("inf") for name in sides}
    for _ in range(repeats):
        for name, run in sides.items():
            started = time.perf_counter()
            run()
            best[name] = min(best[name], time.perf_counter() - started)
            if between is not None:
                between()
    return best


def seconds(value: float) -> str:
    """``value`` seconds as a short human figure (``812 ms``, ``3.41 s``, ``26.1 µs``)."""
    if value >= 1.0:
        return f"{value:.3g} s"
    if value >= 1e-3:
        return f"{value * 1e3:.3g} ms"
    return f"{value * 1e6:.3g} µs"


def ratio_line(target: int | str, label: str, ratio: float, goal: str) -> str:
    """``target N <label>: <ratio>x (goal <op> <bound>x) [met|MISSED]``; printed and returned.

    ``goal`` is ``"<= 4"``, ``">= 200"`` or ``"< 1024"`` (the unit is the ratio's, ``x``,
    unless ``label`` says otherwise via :func:`value_line`).
    """
    return value_line(target, label, ratio, goal, unit="x")


def value_line(
    target: int | str, label: str, value: float, goal: str, unit: str, digits: int = 3
) -> str:
    """Like :func:`ratio_line` for any unit (``MiB``, ``%``)."""
    operator, bound_text = goal.split()
    bound = float(bound_text)
    met = {
        "<=": value <= bound,
        "<": value < bound,
        ">=": value >= bound,
        ">": value > bound,
    }[operator]
    figure = f"{value:.{digits}g}"
    space = "" if unit == "x" else " "
    line = (
        f"target {target} {label}: {figure}{space}{unit} "
        f"(goal {operator} {bound_text}{space}{unit}) [{'met' if met else 'MISSED'}]"
    )
    print(line, flush=True)
    return line


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far, MiB.

    Linux: ``VmHWM`` of ``/proc/self/status``, the high-water mark of this process's own
    address space. ``getrusage(RUSAGE_SELF).ru_maxrss`` is not used there: it survives
    ``execve``, so a child started from a big parent reports at least the parent's resident
    size at the fork (measured: a 5 x 5 job "peaking" at the 423 MiB of its parent).
    Elsewhere ``ru_maxrss``.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return maxrss / (1024.0 * 1024.0 if sys.platform == "darwin" else 1024.0)


# ---------------------------------------------------------------------------------- machine
def machine() -> str:
    """One line about the machine: cores, CPU model, memory, load, Python and NumPy."""
    import numpy as np

    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    memory = "?"
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                memory = f"{int(line.split()[1]) / 2**20:.1f} GiB"
                break
    except OSError:
        pass
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    return (
        f"machine: {os.cpu_count()} cores, {model}, {memory} RAM, load {load}; "
        f"Python {platform.python_version()}, NumPy {np.__version__}"
    )


# ---------------------------------------------------------------------------------- configs
def compose_config(*overrides: str):
    """The job config ``manip-run`` would compose for ``overrides`` (no Hydra runtime)."""
    from runner.api import compose_config as compose

    return compose(list(overrides))


def run_whole_job(cfg, out: Path):
    """One whole job, as ``manip-run`` runs it once Hydra has composed ``cfg``: the spec
    built (every value checked) and the job run into ``out``; returns its summary.

    ``runner.build.build`` and ``runner.job.run_job`` are looked up when called, so that the
    phase timers patched over them see this call.
    """
    import gc

    import runner.build
    import runner.job
    from runner.context import JobContext

    spec = runner.build.build(cfg)
    if gc.get_freeze_count() == 0:  # about the heap manip-run leaves (its import garbage is
        gc.freeze()  # kept there, collected here): runner.collector.release_garbage_collector
    return runner.job.run_job(spec, JobContext(out))


# ---------------------------------------------------------------------------------- phases
@contextmanager
def phase_timers(
    patches: Sequence[tuple[Any, str, str | Callable[..., str]]],
) -> Iterator[dict[str, float]]:
    """Wrap ``getattr(owner, name)`` with a timer for the duration of the ``with`` block.

    Each patch is ``(owner, attribute, label)``; ``label`` may be a function of the call's
    arguments (to split one function's time by what it writes). Yields ``{label: seconds}``,
    summed over calls; the originals are restored on exit. An attribute that does not exist
    (the code moved on) is skipped, so that the benchmark still runs, with a ``warning:``
    line naming it (``tests/benchmarks`` fails on such a line).
    """
    totals: dict[str, float] = defaultdict(float)
    originals = []
    for owner, name, label in patches:
        original = getattr(owner, name, None)
        if original is None:
            owner_name = getattr(owner, "__name__", type(owner).__name__)
            print(f"warning: not timed: {owner_name}.{name} does not exist", flush=True)
            continue
        originals.append((owner, name, original))

        def wrapper(*args, _original=original, _label=label, **kwargs):
            key = _label(*args, **kwargs) if callable(_label) else _label
            started = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                totals[key] += time.perf_counter() - started

        functools.update_wrapper(wrapper, original)
        setattr(owner, name, wrapper)
    try:
        yield totals
    finally:
        for owner, name, original in reversed(originals):
            setattr(owner, name, original)


class TimedPandas:
    """A stand-in for the ``pandas`` module whose ``DataFrame(...)`` calls are timed.

    Patch it over the ``pd`` of the modules that build the tables (``runner.job.pd``,
    ``runner.writers.tracking_tables.pd``) to see what that costs; every other attribute is pandas'
    own.
    """

    def __init__(self, totals: dict[str, float], label: str) -> None:
        import pandas

        self._pandas = pandas
        self._totals = totals
        self._label = label

    def DataFrame(self, *args, **kwargs):  # mirrors pandas.DataFrame
        started = time.perf_counter()
        try:
            return self._pandas.DataFrame(*args, **kwargs)
        finally:
            self._totals[self._label] += time.perf_counter() - started

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pandas, name)


#: Label suffix of a phase that runs on the job's writer thread, overlapping the others.
WRITER_THREAD = "(writer thread)"


def print_phases(
    title: str, phases: dict[str, float], total: float, inside: Mapping[str, str] | None = None
) -> None:
    """A small table: each phase's seconds and share of ``total``, then the remainder.

    Phases labelled ``... (writer thread)`` ran beside the others, and a phase in ``inside``
    (``{label: the label of the phase that calls it}``) is part of another: neither counts
    towards the remainder.
    """
    inside = inside or {}
    print(f"{title} (total {seconds(total)}):")
    accounted = 0.0
    for label, value in sorted(phases.items(), key=lambda item: -item[1]):
        shown = label
        if label in inside:
            shown = f"{label} (in {inside[label]})"
        elif not label.endswith(WRITER_THREAD):
            accounted += value
        print(f"    {shown:<44} {seconds(value):>10}  {100.0 * value / total:5.1f} %")
    rest = total - accounted
    label = "(rest: inline code of the job)"
    print(f"    {label:<44} {seconds(rest):>10}  {100 * rest / total:5.1f} %")


def missing_phases(expected: Sequence[str], phases: Mapping[str, float]) -> list[str]:
    """The labels of ``expected`` that no timer recorded (a function moved or was renamed:
    :func:`phase_timers` skips what it cannot find). Printed as a warning line; returned."""
    missing = [label for label in dict.fromkeys(expected) if label not in phases]
    if missing:
        print(f"warning: phases not timed (moved or not called?): {', '.join(missing)}")
    return missing
