"""Running one job from a composed config, and :func:`run`, the Python entry point.

:func:`execute` is what every job goes through, from ``manip-run`` (:mod:`runner.cli`) or
from Python: build the spec (every value checked before any work), run the job, and record a
failure as ``failure.json`` in the job directory — a failed row of the sweep table.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from omegaconf import DictConfig, OmegaConf

from manip.errors import ManipError
from runner.build import build, config_columns
from runner.collector import release_garbage_collector
from runner.config import CONFIG_DIR, register_schemas
from runner.context import JobContext
from runner.disk import NoSpaceError, is_no_space
from runner.errors import ConfigError
from runner.interrupts import raise_if_interrupted
from runner.lock import directory_lock
from runner.outputs import check_writable
from runner.specs import ConfigColumns
from runner.writers.tables import write_failure

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)


def execute(cfg: DictConfig, context: JobContext) -> pd.DataFrame:
    """Build the job ``cfg`` describes and run it into ``context.output_dir``.

    Returns the job's summary table. A bad value raises :class:`runner.errors.ConfigError`
    (a :class:`manip.errors.ManipError`) before any work; any failure is recorded in
    ``failure.json`` first.
    """
    # Another run's directory is left as it is: not even a failure record.
    with directory_lock(context.output_dir):
        try:
            spec = build(cfg)
            # pandas and rerun take seconds to import: only once the config passed its checks,
            # so that a mistake is reported at once.
            from runner.job import run_job

            release_garbage_collector()  # held by manip-run while it imported, composed, checked
            return run_job(spec, context)
        except ManipError as error:
            _record_failure(cfg, context, str(error))
            raise
        except Exception as error:
            raise_if_interrupted(error)  # an interrupt leaves no failure record
            if is_no_space(error):
                full = NoSpaceError(getattr(error, "filename", None) or context.output_dir)
                _record_failure(cfg, context, str(full))
                raise full from None
            _record_failure(cfg, context, f"{type(error).__name__}: {error}")
            raise


def _record_failure(cfg: DictConfig, context: JobContext, message: str) -> None:
    try:
        config = config_columns(cfg)
    except Exception:  # a config that cannot even be flattened: the message says why
        config = ConfigColumns({}, {})
    try:
        write_failure(
            context.output_dir,
            {
                "job": context.job_number,
                "overrides": context.name,
                "error": message,
                "config": dict(config),
                "dtypes": dict(config.dtypes),
            },
        )
    except OSError as error:
        if not is_no_space(error):
            raise
        # Nothing partial is left: the job reads as missing in the sweep table.
        log.error("%s: no room for its failure record (%s)", context.name, message)


def compose_config(overrides: Sequence[str] = ()) -> DictConfig:
    """The job config ``manip-run <overrides>`` composes (Hydra's errors as Hydra raises them).

    Works inside another Hydra app too: its global state is set aside and restored.
    """
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register_schemas()
    global_hydra = GlobalHydra.instance()
    outer = global_hydra.hydra if global_hydra.is_initialized() else None
    global_hydra.clear()
    try:
        with initialize_config_dir(
            config_dir=str(CONFIG_DIR), version_base="1.3", job_name="manip-run"
        ):
            return compose("config", overrides=list(overrides))
    finally:
        if outer is not None:
            GlobalHydra.instance().hydra = outer


def run(overrides: Sequence[str], output_dir: str | os.PathLike) -> pd.DataFrame:
    """Run one job as ``manip-run <overrides> hydra.run.dir=<output_dir>`` would; return its
    summary.

    The job directory gets the same files as from the command line (``run.rrd``,
    ``summary.parquet``, ``grid.parquet`` or ``timeseries.parquet``, ``.hydra/config.yaml`` and
    ``.hydra/overrides.yaml``; ``failure.json`` if it failed). A job that already finished there
    with the same config is not run again. Raises Hydra's ``ConfigCompositionException`` for an
    unknown key, option or a wrong type, :class:`runner.errors.ConfigError` for a bad value.

    >>> import runner
    >>> summary = runner.run(["arm=rp"], "outputs/notebook/rp")  # doctest: +SKIP
    >>> summary[["min", "max", "mean"]]  # doctest: +SKIP
    """
    if isinstance(overrides, str | bytes):
        raise ConfigError(
            f"overrides: {overrides!r} is one string; pass a list of overrides, "
            f"e.g. [{overrides!r}]"
        )
    overrides = [str(item) for item in overrides]
    output_dir = Path(output_dir)
    cfg = compose_config(overrides)
    problem = check_writable(output_dir)
    if problem is not None:
        raise ConfigError(f"output_dir: {problem}")
    with directory_lock(output_dir):
        saved = output_dir / ".hydra"
        saved.mkdir(exist_ok=True)
        OmegaConf.save(cfg, saved / "config.yaml")
        (saved / "overrides.yaml").write_text(
            "".join(f"- {json.dumps(item)}\n" for item in overrides) if overrides else "[]\n"
        )
        return execute(cfg, JobContext(output_dir, overrides))
