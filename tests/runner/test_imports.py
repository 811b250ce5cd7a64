"""Importing manip or runner changes nothing; manip-run pins BLAS where its process starts;
the commands hold the garbage collector while they import."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from runner.app import BLAS_THREAD_VARIABLES, pin_blas_threads

#: The number of threads of the OpenBLAS that NumPy loaded, read from the library itself.
BLAS_THREADS = """
import ctypes
libraries = sorted({line.split()[-1] for line in open("/proc/self/maps") if "openblas" in line})
print(ctypes.CDLL(libraries[0]).scipy_openblas_get_num_threads64_())
"""


def python(code: str, env: dict[str, str] | None = None) -> str:
    environment = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment | (env or {})
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().splitlines()[-1]


def test_importing_manip_and_runner_leaves_the_environment_and_global_state_alone():
    state = """
import json, logging, os, sys, warnings
def snapshot():
    import numpy as np
    return {"environ": dict(os.environ), "handlers": len(logging.getLogger().handlers),
            "level": logging.getLogger().level, "warnings": len(warnings.filters),
            "numpy_errors": np.geterr(), "print": np.get_printoptions()["precision"]}
before = snapshot()
import manip, manip.arm, manip.simulation, manip.workspace
import runner, runner.results, runner.config, runner.build
from hydra.core.config_store import ConfigStore
after = snapshot()
registered = "manip_schema.yaml" in ConfigStore.instance().repo
print(json.dumps({"same": before == after, "registered": registered}))
"""
    assert json.loads(python(state)) == {"same": True, "registered": False}


def test_the_command_line_entry_imports_no_numpy_before_it_pins_blas():
    assert python("import sys, runner, runner.app; print('numpy' in sys.modules)") == "False"


def test_pin_blas_threads_sets_each_variable_unless_the_user_did():
    environ = {"OMP_NUM_THREADS": "4"}
    pin_blas_threads(environ)
    assert environ == {"OMP_NUM_THREADS": "4", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@pytest.mark.slow
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: one BLAS thread either way")
def test_manip_run_runs_numpy_on_one_blas_thread_and_a_notebook_keeps_its_own(tmp_path):
    notebook = python("import runner, runner.results, numpy\n" + BLAS_THREADS)
    assert int(notebook) > 1
    cli = python(
        "import sys\n"
        f"sys.argv = ['manip-run', 'grid.resolution=5', 'hydra.run.dir={tmp_path}']\n"
        "import runner.app\nrunner.app.main()\n" + BLAS_THREADS
    )
    assert cli == "1"
    assert (tmp_path / "summary.parquet").exists()


@pytest.mark.slow
def test_manip_run_holds_the_collector_for_its_imports_and_a_notebook_keeps_its_own(tmp_path):
    """manip-run checks the config with the collector held, then freezes what it imported
    (``gc.freeze``) and runs the job with the collector on; ``runner.run`` from Python leaves
    the collector as it was. Seen from the checks (``build``) and the job (``run_job``)."""
    seen = (
        "import gc, runner.api, runner.job\n"
        "seen = []\n"
        "def spy(name, function):\n"
        "    def wrapper(*args, **kwargs):\n"
        "        seen.append((name, gc.isenabled(), gc.get_freeze_count() > 100_000))\n"
        "        return function(*args, **kwargs)\n"
        "    return wrapper\n"
        "runner.api.build = spy('build', runner.api.build)\n"
        "runner.job.run_job = spy('run_job', runner.job.run_job)\n"
    )
    cli = python(
        seen + "import sys\n"
        f"sys.argv = ['manip-run', 'grid.resolution=5', 'hydra.run.dir={tmp_path / 'cli'}']\n"
        "import runner.app\nrunner.app.main()\nprint(seen, gc.isenabled())"
    )
    assert cli == "[('build', False, False), ('run_job', True, True)] True"
    notebook_dir = str(tmp_path / "nb")
    notebook = python(
        seen + f"import runner; runner.run(['grid.resolution=5'], {notebook_dir!r})\n"
        "print(seen, gc.get_freeze_count())"
    )
    assert notebook == "[('build', True, False), ('run_job', True, False)] 0"
    assert (tmp_path / "cli" / "summary.parquet").exists()
    assert (tmp_path / "nb" / "summary.parquet").exists()


#: Each command's entry point in ``runner.app``: the module of its function, and the libraries
#: it imports before its work (the collector released after them).
COMMANDS = {
    "sweep_main": ("runner.sweep.table", ("pandas", "pyarrow.parquet", "rerun")),
    "plot_main": ("runner.figures.cli", ("matplotlib.pyplot", "pandas", "rerun")),
}


@pytest.mark.slow
def test_manip_sweep_and_manip_plot_hold_the_collector_while_they_import(tmp_path):
    """Each command's entry point (``runner.app``) holds the collector until the command has
    imported its libraries, and releases it (freezing them) before its work: the sweep table
    and the figures are not written yet. The same functions called from Python leave the
    collector alone."""
    sweep_dir, figures = tmp_path / "sweep", tmp_path / "fig"
    subprocess.run(
        [sys.executable, "-m", "runner", "-m", "grid.resolution=5", "arm=rr,rp",
         f"hydra.sweep.dir={sweep_dir}"],
        check=True, capture_output=True,
    )  # fmt: skip
    arguments = {
        "sweep_main": [str(sweep_dir)],
        "plot_main": [str(sweep_dir / "0"), "--format", "png", "--out", str(figures)],
    }
    #: What each command's work writes.
    written = {"sweep_main": sweep_dir / "summary.parquet", "plot_main": figures}
    for entry, (module, libraries) in COMMANDS.items():
        spy = (
            "import gc, os, sys, runner.app as app, runner.collector as collector\n"
            "seen = []\n"
            "release = collector.release_garbage_collector\n"
            "def spy():\n"
            f"    imported = all(m in sys.modules for m in {libraries!r})\n"
            f"    work = os.path.exists({str(written[entry])!r})\n"
            "    seen.append((gc.isenabled(), imported, work))\n"
            "    release()\n"
            "    seen.append((gc.isenabled(), gc.get_freeze_count() > 100_000))\n"
            "collector.release_garbage_collector = spy\n"
            f"sys.argv = ['manip', *{arguments[entry]!r}]\n"
        )
        for call, expected in [
            (f"app.{entry}()\nprint(seen)", "[(False, True, False), (True, True)]"),
            (f"from {module} import main\nmain(sys.argv[1:])\n"
             "print(seen, gc.isenabled(), gc.get_freeze_count())",
             "[(True, True, False), (True, False)] True 0"),
        ]:  # fmt: skip
            shutil.rmtree(figures, ignore_errors=True)
            (sweep_dir / "summary.parquet").unlink(missing_ok=True)
            assert python(spy + call) == expected, entry
            assert written[entry].exists(), entry
    assert any(figures.glob("*.png"))


def test_a_sweep_turns_the_held_collector_on_when_it_starts():
    code = (
        "import gc, runner.collector as collector\n"
        "from runner.callbacks import SweepGarbageCollector\n"
        "collector.hold_garbage_collector(); held = gc.isenabled()\n"
        "SweepGarbageCollector().on_multirun_start(None)\n"
        "print(held, gc.isenabled(), gc.get_freeze_count() > 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "False True True", done.stderr


def test_holding_the_collector_leaves_one_the_user_turned_off_alone():
    code = (
        "import gc, runner.collector as collector\n"
        "gc.disable(); collector.hold_garbage_collector(); collector.release_garbage_collector()\n"
        "print(gc.isenabled(), gc.get_freeze_count())\n"
        "gc.enable(); collector.hold_garbage_collector(); held = gc.isenabled()\n"
        "collector.release_garbage_collector()\n"
        "print(held, gc.isenabled(), gc.get_freeze_count() > 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split("\n")[:2] == ["False 0", "False True True"], done.stderr


def _runner_imports() -> dict[str, set[str]]:
    """Module -> the modules of ``runner`` it imports, at module level or in a function."""
    import ast
    from pathlib import Path

    import runner

    root = Path(runner.__file__).parent.parent
    modules = {}
    for path in (root / "runner").rglob("*.py"):
        parts = path.relative_to(root).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in modules.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    found.add(full if full in modules else node.module)
            elif isinstance(node, ast.Import):
                found.update(alias.name for alias in node.names)
        graph[name] = {module for module in found if module in modules and module != name}
    return graph


def _reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    seen: set[str] = set()
    stack = [start]
    while stack:
        for module in graph[stack.pop()] - seen:
            seen.add(module)
            stack.append(module)
    return seen


def test_sweep_writers_and_tasks_import_no_loop_and_nothing_above_them():
    graph = _runner_imports()
    layered = [m for m in graph if m.startswith(("runner.sweep", "runner.writers", "runner.tasks"))]
    assert {"runner.sweep.view", "runner.writers.tracking_view", "runner.tasks.tracking"} <= set(
        layered
    )
    loops = [module for module in layered if module in _reachable(graph, module)]
    assert loops == []
    above = (
        "runner.config",
        "runner.callbacks",
        "runner.kinds",
        "runner.build",
        "runner.job",
        "runner.cli",
        "runner.api",
    )
    upward = {
        module: sorted(m for m in _reachable(graph, module) if m.startswith(above))
        for module in layered
        if module.startswith(("runner.writers", "runner.tasks"))
    }
    assert {module: found for module, found in upward.items() if found} == {}
