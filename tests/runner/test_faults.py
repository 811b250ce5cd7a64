"""Issue 21's faults: one writer per directory, a full disk, corrupt outputs, interrupts and
studies that resume. The processes are real ``manip-run``s; the full disk is a real tmpfs where
this machine lets the test mount one (root), and an ENOSPC injected at the write call always."""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import ClassVar

import pandas as pd
import pytest
from conftest import ROOT

from runner import cli, interrupts
from runner.api import compose_config, execute
from runner.context import JobContext
from runner.disk import NoSpaceError
from runner.interrupts import Terminated
from runner.lock import LOCK_FILE
from runner.sweep.table import collect

#: A tracking job that runs for tens of seconds: long enough to be raced and killed (on the
#: NumPy reference: the compiled kernels would finish it in a moment).
LONG_JOB = ("task=tracking", "sim.duration=400", "sim.dt=0.001", "sim.engine=reference")


def start(*args: str) -> subprocess.Popen:
    """``python -m runner <args>`` started, its output captured (the pid is the run's own)."""
    return subprocess.Popen(
        [sys.executable, "-m", "runner", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(condition, timeout: float = 120.0, process: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if process is not None and process.poll() is not None:
            raise AssertionError(f"exited {process.returncode}: {process.communicate()[1][-2000:]}")
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.1)


def temporaries(directory: Path) -> list[Path]:
    return sorted(directory.rglob("*.tmp"))


def stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.kill()
    process.communicate()


# ------------------------------------------------------------------ one writer per directory
@pytest.mark.slow
def test_a_second_run_into_a_directory_in_use_stops_and_touches_nothing(manip_run, tmp_path):
    job_dir = tmp_path / "job"
    first = start(*LONG_JOB, f"hydra.run.dir={job_dir}")
    try:
        # it is writing its results (Hydra has written .hydra/ by then)
        wait_for(lambda: len(list(job_dir.glob(".*.tmp"))) == 2, process=first)
        before = {p: p.stat().st_mtime_ns for p in job_dir.rglob("*") if p.suffix != ".tmp"}
        second = manip_run("task=tracking", "seed=7", f"hydra.run.dir={job_dir}")
        assert second.returncode == 3, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1, second.stderr
        assert str(job_dir) in lines[0] and f"process {first.pid}" in lines[0]
        assert "seed=7" not in (job_dir / "manip-run.log").read_text()
        after = {p: p.stat().st_mtime_ns for p in job_dir.rglob("*") if p.suffix != ".tmp"}
        assert {p: m for p, m in after.items() if p.name != "manip-run.log"} == {
            p: m for p, m in before.items() if p.name != "manip-run.log"
        }
        assert temporaries(job_dir), "the first run's temporary files are still there"
    finally:
        stop(first)


@pytest.mark.slow
def test_the_lock_dies_with_its_holder_and_only_dead_runs_files_are_removed(manip_run, tmp_path):
    job_dir = tmp_path / "job"
    first = start(*LONG_JOB, f"hydra.run.dir={job_dir}")
    wait_for(lambda: len(list(job_dir.glob(".*.tmp"))) == 2, process=first)  # rrd, table
    left = temporaries(job_dir)
    first.send_signal(signal.SIGKILL)
    first.communicate()
    assert (job_dir / LOCK_FILE).exists() and temporaries(job_dir) == left
    done = manip_run("task=tracking", f"hydra.run.dir={job_dir}")
    assert done.returncode == 0, done.stderr[-2000:]
    log = (job_dir / "manip-run.log").read_text()
    assert all(f"removed {path}" in log for path in left), (left, log)
    assert temporaries(job_dir) == []
    assert (job_dir / "summary.parquet").exists()


# ------------------------------------------------------------------ a full disk
@pytest.fixture
def small_tmpfs(tmp_path):
    """A 2 MiB tmpfs, where the test may mount one (root on Linux); skipped otherwise."""
    mount = tmp_path / "tmpfs"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root (the injected ENOSPC tests run anyway)")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mount)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


@pytest.mark.slow
def test_a_sweep_on_a_real_full_disk_keeps_the_finished_jobs(manip_run, small_tmpfs):
    sweep = small_tmpfs / "sweep"
    done = manip_run(
        "-m", "grid.resolution=101,201,301,401", "arm=rr,rp", f"hydra.sweep.dir={sweep}",
        timeout=300,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr[-2000:]
    assert "Traceback" not in done.stderr and "ERROR" not in done.stderr
    assert "no space left on device" in done.stderr
    assert temporaries(small_tmpfs) == []
    table = pd.read_parquet(sweep / "summary.parquet")
    assert len(table) == 8
    ok = table[table["status"] == "ok"]
    assert len(ok) >= 1 and (table["status"] != "ok").sum() >= 1
    for job_dir in ok["job_dir"]:  # every finished job's files are complete
        assert collect(sweep).set_index("job_dir").loc[job_dir, "status"] == "ok"
        verify = subprocess.run(["rerun", "rrd", "verify", str(sweep / job_dir / "run.rrd")])
        assert verify.returncode == 0


@pytest.mark.slow
def test_a_single_run_on_a_full_disk_is_one_line(manip_run, small_tmpfs):
    with contextlib.suppress(OSError), open(small_tmpfs / "fill", "wb") as fill:
        while True:  # until the disk is full
            fill.write(b"\0" * 4096)
            fill.flush()
    job_dir = small_tmpfs / "job"
    done = manip_run(f"hydra.run.dir={job_dir}", timeout=300)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [
        f"manip-run: error: no space left on device: {job_dir}/.hydra/config.yaml"
    ]
    assert not (job_dir / ".hydra" / "config.yaml").exists()
    assert temporaries(small_tmpfs) == []


def test_enospc_at_the_write_call_leaves_no_file(monkeypatch, tmp_path):
    """ENOSPC injected where each output is synced before its rename: no file under a final
    name, no temporary file, a NoSpaceError naming the job directory."""
    from runner import disk

    def full(path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(disk, "fsync_file", full)
    cfg = compose_config(["grid.resolution=11"])
    with pytest.raises(NoSpaceError, match=rf"^no space left on device: {tmp_path}"):
        execute(cfg, JobContext(tmp_path, ["grid.resolution=11"]))
    names = {p.name for p in tmp_path.iterdir()}
    assert names <= {LOCK_FILE, "failure.json"}, names


def test_enospc_writing_the_recording_leaves_no_file(monkeypatch, tmp_path):
    from runner.writers import rerun_common as recording

    real_open = open

    def full_open(path, mode="r", *args, **kwargs):
        if "w" in mode and str(path).endswith(".tmp") and ".run.rrd." in str(path):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(recording, "open", full_open, raising=False)
    cfg = compose_config(["grid.resolution=11"])
    with pytest.raises(NoSpaceError):
        execute(cfg, JobContext(tmp_path, ["grid.resolution=11"]))
    assert {p.name for p in tmp_path.iterdir()} <= {LOCK_FILE, "failure.json"}


# ------------------------------------------------------------------ corrupt outputs
@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        (["grid.resolution=11"], "summary.parquet"),
        (["grid.resolution=11"], "grid.parquet"),
        (["task=tracking", "sim.duration=1"], "timeseries.parquet"),
        (["grid.resolution=11"], "run.rrd"),
    ],
)
def test_a_truncated_output_is_redone_in_one_go_and_named_corrupt(tmp_path, overrides, name):
    sweep = tmp_path
    job_dir = sweep / "0"
    cfg = compose_config(overrides)
    first = execute(cfg, JobContext(job_dir, overrides))
    (job_dir / ".hydra").mkdir()
    path = job_dir / name
    with open(path, "r+b") as file:
        file.truncate(10)
    table = collect(sweep)
    assert table["status"].tolist() == ["corrupt"]
    assert table["error"].iloc[0].startswith(name)
    again = execute(cfg, JobContext(job_dir, overrides))
    assert again["wall_time_s"].iloc[0] != first["wall_time_s"].iloc[0]  # computed again
    assert path.stat().st_size > 10 and not (job_dir / "failure.json").exists()
    assert collect(sweep)["status"].iloc[0] == "ok"


def test_manip_sweep_names_a_corrupt_job_in_one_line_and_exits_1(tmp_path, capsys):
    from runner.sweep.table import main

    job_dir = tmp_path / "0"
    execute(compose_config(["grid.resolution=11"]), JobContext(job_dir, ["grid.resolution=11"]))
    (job_dir / ".hydra").mkdir()
    (job_dir / ".hydra" / "overrides.yaml").write_text("- grid.resolution=11\n")
    (job_dir / "summary.parquet").write_bytes(b"PAR1\0\0PAR1")
    with pytest.raises(SystemExit) as exit_status:
        main([str(tmp_path)])
    assert exit_status.value.code == 1
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 1 and errors[0].startswith("manip-sweep: job 0 (grid.resolution=11)")
    assert "corrupt: summary.parquet cannot be read" in errors[0]


# ------------------------------------------------------------------ SIGINT and SIGTERM
@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_sweep_says_how_far_it_got_and_the_rerun_finishes(
    manip_run, tmp_path, signum, status
):
    sweep = tmp_path / "sweep"
    args = ("-m", "task=tracking", "seed=0,1,2,3,4", "sim.duration=30", f"hydra.sweep.dir={sweep}")
    running = start(*args)
    wait_for(lambda: len(list(sweep.glob("*/summary.parquet"))) >= 2, process=running)
    running.send_signal(signum)
    _, stderr = running.communicate(timeout=120)
    assert running.returncode == status, stderr[-2000:]
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("manip-run: interrupted: ")
    assert lines[0].endswith("of 5 jobs finished; rerun the same command to finish")
    finished = int(lines[0].split()[2])
    assert finished >= 2
    table = pd.read_parquet(sweep / "summary.parquet")
    assert (table["status"] == "ok").sum() == finished
    assert temporaries(sweep) == []
    again = manip_run(*args)
    assert again.returncode == 0, again.stderr[-2000:]
    table = pd.read_parquet(sweep / "summary.parquet")
    assert len(table) == 5 and (table["status"] == "ok").all()
    assert again.stdout.count("already finished") + again.stderr.count("already finished") >= 2


@pytest.mark.parametrize(
    ("signum", "interrupt"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)]
)
def test_an_error_after_a_signal_is_reported_as_the_interrupt(monkeypatch, signum, interrupt):
    """A signal landing inside OmegaConf can surface as an ``AttributeError`` (seen in CI);
    Hydra would print it and exit 1. After a signal, it is the interrupt."""
    from hydra._internal import utils

    def omegaconf_cut_short():
        raise AttributeError("'NoneType' object has no attribute '_invalidate_flags_cache'")

    monkeypatch.setattr(interrupts, "RECEIVED_SIGNALS", [signum])
    with cli._interrupts_stay_interrupts(), pytest.raises(interrupt) as raised:
        utils.run_and_report(omegaconf_cut_short)
    assert isinstance(raised.value.__cause__, AttributeError)
    monkeypatch.setattr(interrupts, "RECEIVED_SIGNALS", [])
    with cli._interrupts_stay_interrupts(), pytest.raises(SystemExit):
        utils.run_and_report(omegaconf_cut_short)  # no signal: Hydra's own report, status 1


class _SwallowsAnInterrupt:
    """Sends this process ``signum`` from its finaliser. The handler's interrupt is raised
    inside ``__del__`` (``signal.raise_signal`` runs the handler before it returns), where
    Python drops it, as a signal landing in rerun's ``RecordingStream.__del__`` did in CI."""

    raised: ClassVar[list[type]] = []

    def __init__(self, signum: int) -> None:
        self.signum = signum

    def __del__(self) -> None:
        try:
            signal.raise_signal(self.signum)
        except BaseException as interrupt:
            _SwallowsAnInterrupt.raised.append(type(interrupt))
            raise  # into Python's "Exception ignored in ..."


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupt_that_a_finaliser_swallowed_still_stops_the_sweep(
    monkeypatch, tmp_path, capfd, signum, status
):
    monkeypatch.setattr(_SwallowsAnInterrupt, "raised", [])
    run_the_job = cli.execute

    def run_then_collect(cfg, context):
        summary = run_the_job(cfg, context)
        _SwallowsAnInterrupt(signum)  # collected at once: its interrupt never reaches Hydra
        return summary

    monkeypatch.setattr(cli, "execute", run_then_collect)
    sweep = tmp_path / "sweep"
    monkeypatch.setattr(sys, "argv", [
        "manip-run", "-m", "task=workspace", "grid.resolution=5", "grid.ellipse_resolution=2",
        "seed=0,1,2", f"hydra.sweep.dir={sweep}",
    ])  # fmt: skip
    with pytest.raises(SystemExit) as exited:
        cli.run_cli()
    interrupt = Terminated if signum == signal.SIGTERM else KeyboardInterrupt
    assert _SwallowsAnInterrupt.raised == [interrupt]
    assert exited.value.code == status
    stderr = capfd.readouterr().err
    assert "Exception ignored" not in stderr and "Traceback" not in stderr, stderr
    assert len(list(sweep.glob("*/summary.parquet"))) == 1  # the next job never started
    assert interrupts.RECEIVED_SIGNALS == []  # forgotten once the run is over
    assert signal.getsignal(signal.SIGINT) is not interrupts._raise_interrupt
    assert sys.unraisablehook is not interrupts._unraisable


# ------------------------------------------------------------------ Optuna studies
STUDY = (
    "-m", "hydra/sweeper=optuna", "hydra.sweeper.n_trials=6", "objective=max",
    "arm.lengths.1=interval(0.3,1.5)", "grid.resolution=21",
)  # fmt: skip


@pytest.mark.slow
def test_a_killed_seeded_study_resumes_reusing_its_finished_trials(manip_run, tmp_path):
    sweep = tmp_path / "study"
    args = (*STUDY, "hydra.sweeper.sampler.seed=3", f"hydra.sweep.dir={sweep}")
    running = start(*args)
    wait_for(lambda: len(list(sweep.glob("*/summary.parquet"))) >= 2, process=running)
    running.send_signal(signal.SIGKILL)
    running.communicate()
    finished = {
        path.parent.name: pd.read_parquet(path)["arm.lengths"].iloc[0]
        for path in sweep.glob("*/summary.parquet")
    }
    done = manip_run(*args)
    assert done.returncode == 0, done.stderr[-2000:]
    table = pd.read_parquet(sweep / "summary.parquet")
    assert len(table) == 6 and (table["status"] == "ok").all()
    for job_dir, lengths in finished.items():  # the same trials, not overwritten
        assert table.set_index("job_dir").loc[job_dir, "arm.lengths"] == lengths
    assert (done.stdout + done.stderr).count("already finished") >= len(finished)


@pytest.mark.slow
def test_an_unseeded_study_refuses_a_directory_with_finished_trials(manip_run, tmp_path):
    sweep = tmp_path / "study"
    args = (*STUDY, "hydra.sweeper.n_trials=2", "hydra.sweeper.sampler.seed=null")
    first = manip_run(*args, f"hydra.sweep.dir={sweep}")
    assert first.returncode == 0, first.stderr[-2000:]
    before = {p: p.stat().st_mtime_ns for p in sweep.rglob("*") if p.name != LOCK_FILE}
    again = manip_run(*args, f"hydra.sweep.dir={sweep}")
    assert again.returncode == 2
    assert again.stderr.strip().splitlines() == [
        "manip-run: error: hydra.sweeper.sampler.seed: null draws new trials, which would "
        f"overwrite the 2 finished trial(s) in {sweep}; set the seed the study ran with (it "
        "then resumes, reusing them) or choose another hydra.sweep.dir"
    ]
    assert {p: p.stat().st_mtime_ns for p in sweep.rglob("*") if p.name != LOCK_FILE} == before


@pytest.mark.slow
def test_fixing_a_key_the_study_searches_is_an_error_naming_both(manip_run, tmp_path):
    done = manip_run(*STUDY, "arm.lengths=[1,1]", f"hydra.sweep.dir={tmp_path / 'study'}")
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("manip-run: error: arm.lengths: ") and "arm.lengths.1" in line
    assert not (tmp_path / "study" / "0").exists()


def test_a_sweep_table_that_cannot_be_written_is_a_failure_not_a_warning(monkeypatch, tmp_path):
    """Hydra only warns about an error in ``on_multirun_end`` and exits 0: the sweep names it
    as a failure instead, and the command exits 1."""
    from omegaconf import OmegaConf

    from runner import callbacks

    def broken(config, sweep_dir):
        raise TypeError("Expected bytes, got a 'float' object")

    monkeypatch.setattr(callbacks, "_finish_sweep", broken)
    monkeypatch.setattr(callbacks, "FINISHED_SWEEPS", [])
    monkeypatch.setattr(cli, "FINISHED_SWEEPS", callbacks.FINISHED_SWEEPS)
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path)}}})
    assert callbacks.finish_sweep_of(config) is None
    assert callbacks.FINISHED_SWEEPS == [
        (tmp_path, ["sweep table: not written: TypeError: Expected bytes, got a 'float' object"])
    ]
    with pytest.raises(SystemExit) as exited:
        cli._exit_naming_failed_jobs()
    assert exited.value.code == 1
