"""manip as an installed tool: the wheel in a fresh virtual environment outside the checkout,
run from an empty folder — a job, a sweep and ``manip-sweep``, ``--help``, ``runner.run``, a
user's config folder with an arm of its own, a plugin package's options, and a missing extra
(``manip-run``'s and ``manip-plot``'s)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = ROOT / "tests" / "plugin_fixture"

pytestmark = pytest.mark.slow


def _run(command: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    environment = {key: value for key, value in os.environ.items() if key != "VIRTUAL_ENV"}
    return subprocess.run(
        command, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=environment
    )


@pytest.fixture(scope="module")
def venv(tmp_path_factory) -> Path:
    """The ``bin`` folder of a fresh virtual environment with manip's wheel (no extras) and the
    fixture plugin installed."""
    uv = shutil.which("uv")
    if uv is None:
        pytest.skip("uv is not on PATH (.ci/run installs it)")
    base = tmp_path_factory.mktemp("installed")
    built = _run([uv, "build", "--wheel", "--out-dir", str(base / "dist"), str(ROOT)], cwd=base)
    assert built.returncode == 0, built.stderr
    (wheel,) = (base / "dist").glob("manip_jacobians-*.whl")
    environment = base / "venv"
    made = _run([uv, "venv", "--python", sys.executable, str(environment)], cwd=base)
    assert made.returncode == 0, made.stderr
    python = environment / "bin" / "python"
    installed = _run(
        [uv, "pip", "install", "--python", str(python), str(wheel), str(PLUGIN)], cwd=base
    )
    assert installed.returncode == 0, installed.stderr
    return environment / "bin"


@pytest.fixture
def folder(tmp_path) -> Path:
    """An empty working folder outside the checkout."""
    work = tmp_path / "work"
    work.mkdir()
    return work


def test_a_job_runs_from_any_folder_and_says_how_to_open_it(venv, folder):
    done = _run([str(venv / "manip-run"), "grid.resolution=21", "hydra.run.dir=job"], folder)
    assert done.returncode == 0, done.stderr
    assert (folder / "job" / "summary.parquet").exists()
    recording = (folder / "job" / "run.rrd").resolve()
    assert recording.exists()
    assert f"rerun {recording}" in done.stdout + done.stderr


def test_the_default_outputs_go_under_the_folder(venv, folder):
    done = _run([str(venv / "manip-run"), "grid.resolution=11"], folder)
    assert done.returncode == 0, done.stderr
    assert list((folder / "outputs").rglob("summary.parquet"))


def test_a_sweep_writes_its_table_and_says_where(venv, folder):
    done = _run(
        [str(venv / "manip-run"), "-m", "arm=rr,rp", "grid.resolution=11", "hydra.sweep.dir=sw"],
        folder,
    )
    assert done.returncode == 0, done.stderr
    table = pd.read_parquet(folder / "sw" / "summary.parquet")
    assert sorted(table["arm"]) == ["rp", "rr"]
    output = done.stdout + done.stderr
    assert str((folder / "sw" / "summary.parquet").resolve()) in output
    assert f"rerun {(folder / 'sw' / 'sweep.rrd').resolve()}" in output
    (folder / "sw" / "summary.parquet").unlink()
    rebuilt = _run([str(venv / "manip-sweep"), "sw"], folder)
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert sorted(pd.read_parquet(folder / "sw" / "summary.parquet")["arm"]) == ["rp", "rr"]


def test_help_lists_the_plugins_options(venv, folder):
    done = _run([str(venv / "manip-run"), "--help"], folder)
    assert done.returncode == 0, done.stderr
    # A group's line, with its continuation lines (a long group is wrapped, indented).
    lines: dict[str, str] = {}
    group = None
    for line in done.stdout.split("== Configuration groups ==")[1].splitlines():
        if line.startswith("    ") and group is not None:
            lines[group] += " " + line.strip()
        elif ": " in line:
            group = line.split(":")[0]
            lines[group] = line
    assert "jacobian_trace" in lines["metric"]
    assert "speed_limited" in lines["controller"]
    assert "set_point" in lines["trajectory"]
    assert "rrrr_plugin" in lines["arm"]


def test_runner_run_works_installed(venv, folder):
    code = (
        "import runner; s = runner.run(['grid.resolution=11'], 'py'); "
        "print(s['gci'].iloc[0])"
    )
    done = _run([str(venv / "python"), "-c", code], folder)
    assert done.returncode == 0, done.stderr
    assert 0.0 < float(done.stdout.strip().splitlines()[-1]) < 1.0


def test_a_users_config_folder_adds_an_arm(venv, folder):
    arms = folder / "myconf" / "arm"
    arms.mkdir(parents=True)
    (arms / "my3r.yaml").write_text(
        "name: my3r\njoints: RRR\nlengths: [1.5, 1.0, 0.5]\nlimits: null\n"
        "angle_convention: relative\n"
    )
    # The flag after the overrides, as a user may type it.
    done = _run(
        [str(venv / "manip-run"), "arm=my3r", "grid.resolution=15", "grid.samples=64",
         "hydra.run.dir=mine", "--config-dir", "myconf"],
        folder,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    row = pd.read_parquet(folder / "mine" / "summary.parquet").iloc[0]
    assert row["arm"] == "my3r" and row["arm.lengths"] == "[1.5, 1.0, 0.5]"


def test_the_plugins_metric_maps_a_workspace(venv, folder):
    done = _run(
        [str(venv / "manip-run"), "metric=jacobian_trace", "grid.resolution=21", "hydra.run.dir=t"],
        folder,
    )
    assert done.returncode == 0, done.stderr
    grid = pd.read_parquet(folder / "t" / "grid.parquet")
    # The RR arm (3, 2): tr(J Jᵀ) = |x|² + a2².
    radius_sq = grid["x"] ** 2 + grid["y"] ** 2
    assert ((grid["jacobian_trace"] - (radius_sq + 4.0)).abs() < 1e-9).all()


def test_the_plugins_controller_path_and_arm_run_a_tracking_job(venv, folder):
    done = _run(
        [
            str(venv / "manip-run"),
            "task=tracking",
            "arm=rrrr_plugin",
            "controller=speed_limited",
            "controller.speed_limit=1.5",
            "controller.gain=5",
            "trajectory=set_point",
            "sim.duration=3",
            "sim.rollouts=4",
            "hydra.run.dir=track",
        ],
        folder,
    )
    assert done.returncode == 0, done.stderr
    summary = pd.read_parquet(folder / "track" / "summary.parquet")
    assert (summary["arm"] == "rrrr_plugin").all() and len(summary) == 4
    assert (summary["qdot_max"] <= 1.5 + 1e-12).all()
    assert (summary["error_final"] < 1e-3).all()  # the set point is reached


def test_a_missing_extra_is_one_line_naming_it(venv, folder):
    done = _run([str(venv / "manip-run"), "-m", "sweep=design/rr_gci_optuna"], folder)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "optuna extra" in lines[0] and "manip-jacobians[optuna]" in lines[0]
    (folder / "job").mkdir()
    done = _run([str(venv / "manip-plot"), "job"], folder)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "figures extra" in lines[0]
    assert "manip-jacobians[figures]" in lines[0]
