"""The command line as users meet it, in subprocesses: sweeps, --help, bad input."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from runner import results

ROOT = Path(__file__).resolve().parent.parent


def manip_run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "runner", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_four_job_sweep_writes_one_table(tmp_path):
    sweep = tmp_path / "sweep"
    done = manip_run(
        "-m",
        "arm=rr,rp",
        "metric=isotropy,yoshikawa",
        "grid.resolution=31",
        f"hydra.sweep.dir={sweep}",
    )
    assert done.returncode == 0, done.stderr
    table = pd.read_parquet(sweep / "summary.parquet")
    assert len(table) == 4 and (table["status"] == "ok").all()
    assert sorted(table["job"]) == [0, 1, 2, 3]
    assert set(zip(table["arm"], table["metric"], strict=True)) == {
        ("rr", "isotropy"),
        ("rr", "yoshikawa"),
        ("rp", "isotropy"),
        ("rp", "yoshikawa"),
    }
    by_job = table.set_index(["arm", "metric"])
    # The RP arm's closed forms (kinematics notes): isotropy in [0.5, 1], Yoshikawa = d.
    assert by_job.loc[("rp", "isotropy"), "min"] == pytest.approx(0.5, abs=0.04)
    assert by_job.loc[("rp", "isotropy"), "max"] == pytest.approx(1.0, abs=0.01)
    assert by_job.loc[("rp", "yoshikawa"), "max"] == pytest.approx(1.5, abs=0.04)
    assert by_job.loc[("rr", "yoshikawa"), "max"] == pytest.approx(6.0, abs=0.01)
    for job in range(4):
        assert (sweep / str(job) / "run.rrd").exists()
    loaded = results.load(sweep)
    pd.testing.assert_frame_equal(loaded, table)
    assert loaded.groupby("arm")["max"].max().to_dict().keys() == {"rr", "rp"}
    grids = results.load(sweep, table="grid")
    assert set(grids["job_dir"]) == {"0", "1", "2", "3"} and "arm.name" in grids.columns


def test_a_failed_job_is_a_row_and_the_others_keep_their_results(tmp_path):
    sweep = tmp_path / "sweep"
    done = manip_run(
        "-m", "task=tracking", "sim.duration=0.5", "sim.dt=0.01,-1", f"hydra.sweep.dir={sweep}"
    )
    assert done.returncode == 1
    assert "1 job(s) failed" in done.stderr and "sim.dt: -1" in done.stderr
    assert "Traceback" not in done.stderr
    table = pd.read_parquet(sweep / "summary.parquet")
    assert list(table.drop_duplicates("job")["status"]) == ["ok", "failed"]
    failed = table[table["status"] == "failed"].iloc[0]
    assert failed["error"].startswith("sim.dt: -1") and failed["sim.dt"] == -1
    assert not (sweep / "1" / "summary.parquet").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["arm.lengths=[-3,2]"], "arm.lengths:"),
        (["task=tracking", "sim.dt=0"], "sim.dt:"),
        (["task=tracking", "arm=rrr", "controller=joint_space"], "controller=joint_space"),
        (["task=tracking", "trajectory.center=[4.5,0]"], "trajectory:"),
        (["grid.resolution=0"], "grid.resolution:"),
    ],
)
def test_bad_value_is_one_line_and_exit_2(tmp_path, args, message):
    run_dir = tmp_path / "run"
    done = manip_run(*args, f"hydra.run.dir={run_dir}")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("manip-run: error: ") and message in lines[0]
    assert not (run_dir / "summary.parquet").exists() and not (run_dir / "run.rrd").exists()


@pytest.mark.parametrize("args", [["arm=xyz"], ["arm.lengths=abc"], ["arm.foo=1"]])
def test_hydra_rejects_bad_structure_before_any_work(tmp_path, args):
    run_dir = tmp_path / "run"
    done = manip_run(*args, f"hydra.run.dir={run_dir}")
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert not run_dir.exists()


def test_help_lists_groups_and_options():
    done = manip_run("--help")
    assert done.returncode == 0
    for line in [
        "arm: rp, rr, rrr",
        "controller: augmented, dls, joint_space, nullspace, pseudoinverse, task_space",
        "metric: condition, isotropy, sigma_min, yoshikawa",
        "task: tracking, workspace",
        "trajectory: circle, ellipse, figure8, line",
    ]:
        assert line in done.stdout, line
    assert "manip_schema" not in done.stdout
