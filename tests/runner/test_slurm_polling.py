"""runner.slurm: submitit's failing sacct polls are one line, not one a poll (no cluster
needed: a stand-in ``sacct`` on PATH); the Slurm test cluster's helper says why it cannot run."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pytest
import slurm_cluster
from submitit.slurm.slurm import SlurmJob

from runner import slurm
from runner.callbacks import SLURM_LAUNCHER


def fake_sacct(directory: Path, stderr: str, status: int) -> None:
    script = directory / "sacct"
    script.write_text(f"#!/bin/sh\necho '{stderr}' >&2\nexit {status}\n")
    script.chmod(0o755)


@pytest.fixture
def clean_submitit(monkeypatch: pytest.MonkeyPatch):
    """The submitit logger without manip's filter, the shared watcher's command restored."""
    logger = logging.getLogger(slurm.SUBMITIT_LOGGER)
    monkeypatch.setattr(logger, "filters", [])
    monkeypatch.setattr(SlurmJob.watcher, "_make_command", SlurmJob.watcher._make_command)
    return logger


def test_first_sacct_warning_passes_with_a_note_and_later_ones_are_dropped(
    clean_submitit, tmp_path, monkeypatch, caplog
):
    fake_sacct(tmp_path, "sacct: error: slurmdbd: connection refused", 1)  # accounting on
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    assert slurm.quiet_sacct_polling() is False  # sacct failing now and then: keep polling
    assert slurm.quiet_sacct_polling() is False  # idempotent: one filter
    assert len(clean_submitit.filters) == 1
    with caplog.at_level(logging.WARNING, logger=slurm.SUBMITIT_LOGGER):
        for call in range(1, 6):
            clean_submitit.warning(f"Call #{call} - Bypassing sacct error X, status may be ...")
        clean_submitit.warning("another submitit warning")
    messages = [r.getMessage() for r in caplog.records]
    assert messages == [
        "Call #1 - Bypassing sacct error X, status may be ... "
        "(later sacct errors of this sweep are not shown)",
        "another submitit warning",
    ]
    assert SlurmJob.watcher._make_command.__name__ == "_make_command"  # still polling


def test_without_accounting_sacct_is_not_polled(clean_submitit, tmp_path, monkeypatch, caplog):
    fake_sacct(tmp_path, "Slurm accounting storage is disabled", 1)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    assert slurm.accounting_disabled()
    with caplog.at_level(logging.INFO, logger="runner.slurm"):
        assert slurm.quiet_sacct_polling() is True
    assert SlurmJob.watcher._make_command() is None  # update() then runs no command
    [line] = [r.getMessage() for r in caplog.records]
    assert "accounting is disabled" in line and "not polled" in line


def test_no_sacct_at_all_is_not_accounting_disabled(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert not slurm.accounting_disabled()


def test_the_callback_knows_the_plugins_slurm_launcher():
    from hydra_plugins.hydra_submitit_launcher.submitit_launcher import SlurmLauncher

    assert f"{SlurmLauncher.__module__}.{SlurmLauncher.__qualname__}" == SLURM_LAUNCHER


def test_the_cluster_helper_says_why_it_cannot_install(monkeypatch):
    monkeypatch.setattr(os, "geteuid", lambda: 1000)
    for installed in (True, False):  # the daemons need root, installed or not
        monkeypatch.setattr(slurm_cluster, "_installed", lambda installed=installed: installed)
        with pytest.raises(slurm_cluster.Unavailable, match="needs root, this is uid 1000"):
            slurm_cluster.ensure_packages()
    monkeypatch.setattr(slurm_cluster, "_installed", lambda: False)
    monkeypatch.setattr(os, "geteuid", lambda: 0)
    monkeypatch.setattr(slurm_cluster.shutil, "which", lambda name: None)
    with pytest.raises(slurm_cluster.Unavailable, match="no apt-get"):
        slurm_cluster.ensure_packages()
