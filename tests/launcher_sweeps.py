"""One small sweep run through different launchers, and the check that their tables agree
(tests/runner/test_launchers.py, tests/runner/test_slurm.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent

#: A small sweep of both tasks: job 0 a workspace job, job 1 a tracking job.
LAUNCHER_SWEEP = [
    "task=workspace,tracking", "grid.resolution=21", "sim.duration=0.5", "sim.rollouts=2",
]  # fmt: skip
#: Columns that legitimately differ between runs of the same config.
VOLATILE = ["wall_time_s"]


def sweep_into(
    directory: Path, *extra: str, env: dict[str, str] | None = None, timeout: float = 900
) -> subprocess.CompletedProcess:
    """:data:`LAUNCHER_SWEEP` with ``extra`` arguments into ``directory``; must succeed."""
    done = subprocess.run(
        [sys.executable, "-m", "runner", "-m", *LAUNCHER_SWEEP, *extra,
         f"hydra.sweep.dir={directory}"],
        cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return done


def assert_same_results(left: Path, right: Path) -> None:
    """Two sweep directories of :data:`LAUNCHER_SWEEP` hold the same tables, value for value."""
    a = pd.read_parquet(left / "summary.parquet").drop(columns=VOLATILE)
    b = pd.read_parquet(right / "summary.parquet").drop(columns=VOLATILE)
    pd.testing.assert_frame_equal(a, b)
    for job, table in [("0", "grid.parquet"), ("1", "timeseries.parquet")]:
        pd.testing.assert_frame_equal(
            pd.read_parquet(left / job / table), pd.read_parquet(right / job / table)
        )
