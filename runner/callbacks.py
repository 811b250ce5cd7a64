"""Hydra callbacks of ``manip-run`` (``hydra.callbacks`` in ``conf/config.yaml``).

Hydra imports this module for every run, sweep or not: it imports nothing heavy.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from runner.errors import EXIT_BAD_INPUT, EXIT_DIRECTORY_IN_USE
from runner.interrupts import raise_if_interrupted
from runner.outputs import check_writable

log = logging.getLogger(__name__)

#: Sweeps finished in this process, each with one line per failed job (read by
#: ``runner.cli.main`` for its exit status).
FINISHED_SWEEPS: list[tuple[Path, list[str]]] = []
#: Sweeps started in this process, with their config: a sweeper that raises after its jobs
#: ran (hydra-optuna-sweeper when no trial completed) skips ``on_multirun_end``, and
#: ``runner.cli.run_cli`` finishes those sweeps itself.
STARTED_SWEEPS: list[tuple[Path, DictConfig]] = []


def _exit_unless_writable(directory: Path, key: str) -> None:
    problem = check_writable(directory)
    if problem is not None:
        print(f"manip-run: error: {key}: {problem}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)
    from runner.lock import DirectoryInUse, acquire

    try:
        acquire(directory)  # held until this process ends: its log, .hydra/ and results
    except DirectoryInUse as error:
        print(f"manip-run: error: {key}: {error}", file=sys.stderr)
        raise SystemExit(EXIT_DIRECTORY_IN_USE) from None


class SweepGarbageCollector(Callback):
    """A sweep's own process lives as long as its jobs (hours under Slurm, while it polls):
    the garbage collector that ``manip-run`` held for its imports
    (:func:`runner.collector.hold_garbage_collector`) is on again from the start of a sweep, whether
    or not a job runs in this process."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        from runner.collector import release_garbage_collector

        release_garbage_collector()


class OutputDirectoryCheck(Callback):
    """Fail with a clear message before any compute when the output directory is not writable
    (Hydra itself would fail creating it, but with a traceback), or when another run holds it
    (:mod:`runner.lock`); otherwise take it for this run before Hydra writes there."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        _exit_unless_writable(Path(config.hydra.run.dir), "hydra.run.dir")

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        from runner.errors import ConfigError
        from runner.study import check_sweep

        _exit_unless_writable(Path(config.hydra.sweep.dir), "hydra.sweep.dir")
        try:
            check_sweep(config)  # a study that would lose trials, a search cancelled
        except ConfigError as error:
            print(f"manip-run: error: {error}", file=sys.stderr)
            raise SystemExit(EXIT_BAD_INPUT) from None


def _finish_sweep(config: DictConfig, sweep_dir: Path) -> tuple[int, list[str]]:
    """:func:`runner.sweep.table.finish_sweep`, in one of the joblib launcher's workers if the
    sweep ran there.

    The sweep's own process has not needed pandas or rerun (the jobs ran in the workers), and
    importing them would delay the end of the sweep by seconds (benchmarks/README.md); the
    workers have them loaded, and loky keeps them alive between calls with the same settings.
    Any other launcher: here.
    """
    from hydra_plugins.manip_sweeper import joblib_settings
    from runner.sweep.table import finish_sweep

    settings = joblib_settings(config.hydra.launcher)
    if settings is None:
        return finish_sweep(sweep_dir)
    from joblib import Parallel, delayed

    (result,) = Parallel(**settings)([delayed(finish_sweep)(sweep_dir)])
    return result


#: The Slurm launcher of hydra-submitit-launcher (``hydra/launcher=slurm`` and its own
#: ``submitit_slurm``).
SLURM_LAUNCHER = "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"


class SlurmStatusPolling(Callback):
    """A Slurm sweep: submitit's failing ``sacct`` polls logged once, not on every poll
    (:func:`runner.slurm.quiet_sacct_polling`). In the submitting process, before the launch."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        if config.hydra.launcher.get("_target_") == SLURM_LAUNCHER:
            from runner.slurm import quiet_sacct_polling

            quiet_sacct_polling()


def finish_sweep_of(config: DictConfig) -> tuple[int, list[str]] | None:
    """Write the sweep table and ``sweep.rrd`` of the sweep ``config`` describes and record its
    failed jobs in :data:`FINISHED_SWEEPS` (nothing if the sweep directory does not exist);
    returns the number of jobs and a line per job without a result, if the table was written."""
    sweep_dir = Path(config.hydra.sweep.dir)
    if not sweep_dir.is_dir():
        return None
    from runner.disk import is_no_space

    try:
        jobs, failed = _finish_sweep(config, sweep_dir)
    except Exception as error:
        raise_if_interrupted(error)
        # The jobs' own files stand: manip-sweep writes the table once there is room (or the
        # bug is fixed). Hydra would only warn about an error raised here, and exit 0.
        if is_no_space(error):
            line = f"sweep table: no space left on device: {sweep_dir}"
            log.error("no space left on device: %s: the sweep table was not written", sweep_dir)
        else:
            line = f"sweep table: not written: {type(error).__name__}: {error}"
            log.error("the sweep table of %s was not written", sweep_dir, exc_info=True)
        FINISHED_SWEEPS.append((sweep_dir, [line]))
        return None
    FINISHED_SWEEPS.append((sweep_dir, failed))
    log.info(
        "sweep table: %s (%d jobs, %d failed)",
        (sweep_dir / "summary.parquet").resolve(),
        jobs,
        len(failed),
    )
    recording = (sweep_dir / "sweep.rrd").resolve()
    if recording.exists():
        log.info("open the sweep's recording with: rerun %s", recording)
    return jobs, failed


class SweepTableCallback(Callback):
    """Writes the sweep table and ``sweep.rrd`` at the end of a multirun, whatever the sweeper
    (manip's, Hydra's basic one, an optimising one such as hydra/sweeper=optuna)."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        STARTED_SWEEPS.append((Path(config.hydra.sweep.dir), config))

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        finish_sweep_of(config)


#: Keys whose sweep makes the objective of the sweep's jobs differ from the sweep's composed
#: config: the objective check leaves those sweeps to each job's own check.
_KEYS_THAT_CHANGE_THE_OBJECTIVE = frozenset(
    {"objective", "task", "task.name", "experiment", "sweep"}
)


def swept_keys(config: DictConfig) -> set[str]:
    """The keys a multirun sets per job: the command line's sweep overrides
    (``arm=rr,rp``, ``interval(0.3,1.5)``) and the sweeper's ``params``."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = OverridesParser.create().parse_overrides(list(config.hydra.overrides.task))
    keys = {override.get_key_element() for override in overrides if override.is_sweep_override()}
    params = config.hydra.sweeper.get("params") if "sweeper" in config.hydra else None
    keys |= {str(key) for key in (params or {})}
    return {key.lstrip("+~") for key in keys}


def sweep_objective_problem(config: DictConfig) -> str | None:
    """The one-line error for a sweep whose every job would fail on its ``objective``, or None.

    Checked against the sweep's composed config by its task kind
    (:meth:`~runner.kinds.base.TaskKind.check_objective_of_sweep`: a sweep over controllers is
    checked against the columns any controller produces); when the sweep varies a key that
    changes the objective or the task (a preset may set either), each job checks its own
    (:func:`runner.build.build`).
    """
    from manip.errors import ManipError
    from runner.kinds import TASKS

    swept = swept_keys(config)
    kinds = [str(config.task.name)]
    others = _KEYS_THAT_CHANGE_THE_OBJECTIVE - {"task", "task.name"}
    if swept & {"task", "task.name"} and not swept & others and _objective_given(config):
        # Every job has the command line's objective, whatever its task: check each kind.
        kinds = swept_task_kinds(config)
    elif swept & _KEYS_THAT_CHANGE_THE_OBJECTIVE:
        return None  # each task option sets its own default objective
    try:
        for kind in kinds:
            TASKS[kind].check_objective_of_sweep(config, swept)
    except ManipError as error:
        return str(error)
    return None


def _objective_given(config: DictConfig) -> bool:
    """Whether the command line sets ``objective`` (to one value)."""
    return any(
        override.split("=", 1)[0].lstrip("+~") == "objective"
        for override in config.hydra.overrides.task
    )


def swept_task_kinds(config: DictConfig) -> list[str]:
    """The task kinds a sweep over ``task`` (or ``task.name``) runs, in the order given."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    params = config.hydra.sweeper.get("params") if "sweeper" in config.hydra else None
    arguments = [f"{key}={value}" for key, value in (params or {}).items()]
    arguments += list(config.hydra.overrides.task)
    kinds: list[str] = []
    for override in OverridesParser.create().parse_overrides(arguments):
        if override.get_key_element().lstrip("+~") not in ("task", "task.name"):
            continue
        values = (
            override.sweep_string_iterator()
            if override.is_sweep_override()
            else [override.get_value_element_as_str()]
        )
        kinds += [value for value in values if value not in kinds]
    return kinds


class ObjectiveCheck(Callback):
    """Stop a sweep before any job when its ``objective`` is not a column its jobs have: one
    line naming ``objective`` and the allowed names, exit status 2 (a single run gets the same
    line from :func:`runner.build.build`)."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        problem = sweep_objective_problem(config)
        if problem is not None:
            print(f"manip-run: error: {problem}", file=sys.stderr)
            raise SystemExit(EXIT_BAD_INPUT)
