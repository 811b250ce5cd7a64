"""Target 20: start-up of the installed commands, against importing numpy and pandas.

Each command in a fresh process, interleaved (A B C A B C ...), the minimum kept:

- the baseline, ``python -c "import numpy, pandas"``: what any pandas user's script pays;
- ``manip-run --help`` (goal: at most 1.5 s wall);
- ``manip-run grid.resolution=40 hydra.run.dir=<tmp>``, a whole 40² workspace job with its
  ``run.rrd``, ``grid.parquet`` and ``summary.parquet`` (goal: at most 2.5 s wall);
- ``manip-sweep`` of a two-job sweep of such jobs and ``manip-plot`` of one, each also as the
  same function called with the garbage collector left as Python starts it (``not held``): what
  holding it while the command imports (``runner.collector.hold_garbage_collector``) saves.
  ``--quick`` draws and sweeps 5² jobs, and runs no untimed round first.

The bytecode of the environment and of manip is compiled first, and the measured processes
run without ``PYTHONDONTWRITEBYTECODE``: a user's machine caches bytecode, these machines
set the variable, and compiling pandas, hydra and rerun from source would be most of what is
timed. Each command's ratio to the baseline is printed too (the machine is shared; the ratio
says more than the seconds).

``--install-size`` also builds the wheel, installs it with no extras into a fresh virtual
environment outside the checkout (``uv venv``, ``uv pip install``) and prints the size of that
environment.

Usage: ``uv run python benchmarks/startup.py [--quick] [--repeats N] [--install-size]``.
"""

from __future__ import annotations

import compileall
import os
import resource
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

from _bench import ROOT, interleaved_min, machine, parser, seconds, value_line

SCRIPTS = Path(sysconfig.get_path("scripts"))
JOB = ["grid.resolution=40"]
#: The commands' functions without their console entry points (``runner.app``): the collector
#: is not held.
NOT_HELD = {
    "manip-sweep": "import sys; from runner.sweep.table import main; main(sys.argv[1:])",
    "manip-plot": "import sys; from runner.figures.cli import main; main(sys.argv[1:])",
}
BASELINE = "import numpy, pandas"


def user_environment() -> dict[str, str]:
    """The environment of the measured processes: this one, bytecode caching on."""
    environment = dict(os.environ)
    environment.pop("PYTHONDONTWRITEBYTECODE", None)
    return environment


def compile_bytecode() -> None:
    """Compile every module the commands may import (once; later runs find it cached)."""
    for directory in {sysconfig.get_path("purelib"), sysconfig.get_path("platlib")}:
        compileall.compile_dir(directory, quiet=2, workers=0)
    for package in ("manip", "runner", "hydra_plugins"):
        compileall.compile_dir(ROOT / package, quiet=2, workers=0)


#: The least CPU time (user + system) each command took, over the repeats: on a loaded
#: machine the wall time waits for the other work, the CPU time much less.
CPU_SECONDS: dict[str, float] = {}


def run(name: str, command: list[str], cwd: Path) -> None:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(
        command, cwd=cwd, env=user_environment(), capture_output=True, text=True, check=False
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    CPU_SECONDS[name] = min(CPU_SECONDS.get(name, float("inf")), cpu)


def install_size_mib() -> float:
    """MiB of a fresh venv holding the wheel without extras."""
    uv = shutil.which("uv")
    if uv is None:
        raise SystemExit("--install-size needs uv on PATH")
    with tempfile.TemporaryDirectory(prefix="manip-size-") as scratch:
        scratch_path = Path(scratch)
        subprocess.run(
            [uv, "build", "--wheel", "--out-dir", str(scratch_path / "dist"), str(ROOT)],
            check=True, capture_output=True,
        )  # fmt: skip
        wheel = next((scratch_path / "dist").glob("*.whl"))
        venv = scratch_path / "venv"
        subprocess.run([uv, "venv", "--quiet", str(venv)], check=True, capture_output=True)
        subprocess.run(
            [uv, "pip", "install", "--quiet", "--python", str(venv / "bin" / "python"), str(wheel)],
            check=True, capture_output=True,
        )  # fmt: skip
        total = sum(path.stat().st_size for path in venv.rglob("*") if path.is_file())
    return total / 2**20


def main() -> None:
    arguments = parser(__doc__.splitlines()[0])
    arguments.add_argument("--install-size", action="store_true", help="also the base install")
    args = arguments.parse_args()
    repeats = args.repeats or (1 if args.quick else 5)
    print(machine())
    if not args.quick:  # --quick (CI) runs on the bytecode the environment has
        compile_bytecode()
    manip_run = str(SCRIPTS / "manip-run")
    with tempfile.TemporaryDirectory(prefix="manip-startup-") as scratch:
        folder = Path(scratch)
        job_dir, figures_dir = folder / "job", folder / "figures"
        drawn_job, sweep_dir = folder / "drawn", folder / "sweep"
        made = ["grid.resolution=5"] if args.quick else JOB
        run("set-up", [manip_run, *made, f"hydra.run.dir={drawn_job}"], folder)
        run("set-up", [manip_run, "-m", *made, "arm=rr,rp", f"hydra.sweep.dir={sweep_dir}"], folder)
        arguments = {"manip-sweep": [str(sweep_dir)],
                     "manip-plot": [str(drawn_job), "--out", str(figures_dir)]}  # fmt: skip

        def command(name: str, held: bool) -> list[str]:
            start = [str(SCRIPTS / name)] if held else [sys.executable, "-c", NOT_HELD[name]]
            return start + arguments[name]

        sides = {
            BASELINE: lambda: run(BASELINE, [sys.executable, "-c", BASELINE], folder),
            "manip-run --help": lambda: run("manip-run --help", [manip_run, "--help"], folder),
            "40² job": lambda: run(
                "40² job", [manip_run, *JOB, f"hydra.run.dir={job_dir}"], folder
            ),
        }
        for name in NOT_HELD:
            for held in (True, False):
                label = name if held else f"{name}, not held"
                sides[label] = lambda label=label, name=name, held=held: run(
                    label, command(name, held), folder
                )

        def clean() -> None:
            shutil.rmtree(job_dir, ignore_errors=True)
            shutil.rmtree(figures_dir, ignore_errors=True)

        # One untimed round: the first start after compiling reads everything from the disk.
        for side in sides.values() if not args.quick else ():
            side()
            clean()
        best = interleaved_min(sides, repeats, between=clean)
    baseline, baseline_cpu = best[BASELINE], CPU_SECONDS[BASELINE]
    for name, value in best.items():
        cpu = CPU_SECONDS[name]
        print(
            f"{name}: wall {seconds(value)} ({value / baseline:.2f}x {BASELINE}), "
            f"CPU {seconds(cpu)} ({cpu / baseline_cpu:.2f}x)"
        )
    for name in NOT_HELD:
        held, not_held = best[name], best[f"{name}, not held"]
        print(f"{name}, collector held while importing: {held / not_held:.3f}x not held (wall)")
    value_line("20a", "manip-run --help, wall", best["manip-run --help"], "<= 1.5", "s")
    value_line("20b", "40² workspace job, wall", best["40² job"], "<= 2.5", "s")
    if args.install_size:
        value_line("20c", "base install (wheel, no extras)", install_size_mib(), "< 966", "MiB")


if __name__ == "__main__":
    main()
