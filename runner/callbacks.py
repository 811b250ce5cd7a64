"""Hydra callbacks that guard a run before any work starts."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

EXIT_BAD_INPUT = 2


def check_writable(directory: Path, key: str) -> None:
    """Create ``directory`` and write a probe file in it, or exit with one line naming ``key``."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / ".manip-write-probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        print(
            f"manip-run: error: {key}: cannot write to {directory} ({error.strerror or error}); "
            "choose a writable directory",
            file=sys.stderr,
        )
        raise SystemExit(EXIT_BAD_INPUT) from None


class OutputDirectoryCheck(Callback):
    """Fail with a clear message before any compute when the output directory is not writable.

    Hydra itself would fail creating it, but with a traceback.
    """

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        check_writable(Path(config.hydra.run.dir), "hydra.run.dir")

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        check_writable(Path(config.hydra.sweep.dir), "hydra.sweep.dir")
