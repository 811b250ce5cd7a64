"""``manip-run``: the Hydra application.

The Hydra task function gathers the job's runtime facts (output directory, overrides, job
number) and hands the config to :func:`runner.api.execute`. A bad value is a user's mistake,
not a bug: a single run prints one line naming the key and exits with status 2; in a sweep
the job records the failure (a failed row in the sweep table) and the others go on, and the
command exits with status 1 naming every failed job.

The task function returns the job's objective (``objective_value``, :mod:`runner.objective`),
so that Hydra's optimising sweepers can use it (``hydra/sweeper=optuna``). A job without a
value — it failed, or its objective has no value — returns a :class:`FailedTrial` instead.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import signal
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from manip.errors import ManipError
from runner.api import execute
from runner.callbacks import FINISHED_SWEEPS, STARTED_SWEEPS, finish_sweep_of
from runner.config import CONFIG_DIR, register_schemas
from runner.context import JobContext
from runner.disk import install_atomic_hydra_files
from runner.errors import EXIT_BAD_INPUT, EXIT_FAILED_JOBS
from runner.interrupts import (
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    Terminated,
    catch_interrupts,
    raise_if_interrupted,
    raise_received,
    restore_handlers,
)

log = logging.getLogger("manip-run")

# The app's schemas, as every Hydra app registers its structured configs: Hydra composes with
# them (and hands the ConfigStore to the launchers' workers).
register_schemas()
# Hydra's .hydra/*.yaml to a temporary name, synced, renamed (and a full disk one line).
install_atomic_hydra_files()


@dataclass(frozen=True)
class FailedTrial:
    """What the task function returns for a job that has no objective value: the reason.

    Not a number, on purpose. hydra-optuna-sweeper 1.3.0 turns a job's return value into the
    trial's value with ``float()``; a value that cannot be cast raises there, and the plugin
    tells Optuna the trial FAILED, logs ``Failed experiment: Return value must be
    float-castable. Got '<this text>'`` and goes on with the study (a failed trial counts
    against ``hydra.sweeper.max_failure_rate`` only when the job itself raised, and manip's
    jobs never raise into Hydra). NaN would not do: ``float(nan)`` succeeds, Optuna 2.10
    refuses the value, and the plugin's own error path then stops the whole study.
    """

    reason: str

    def __str__(self) -> str:
        return self.reason


@hydra.main(version_base="1.3", config_path=str(CONFIG_DIR), config_name="config")
def hydra_task(cfg: DictConfig) -> float | FailedTrial | None:
    raise_received()  # a Ctrl-C that a finaliser swallowed in the job before stops the sweep
    runtime = HydraConfig.get()
    single_run = runtime.mode != RunMode.MULTIRUN
    context = JobContext(
        output_dir=Path(runtime.runtime.output_dir),
        overrides=list(runtime.overrides.task),
        job_number=0 if single_run else int(runtime.job.num),
    )
    if not single_run:
        # manip's sweeper says how many jobs; an Optuna study how many trials it runs.
        total = os.environ.get("MANIP_SWEEP_JOBS") or runtime.sweeper.get("n_trials", "?")
        log.info("job %d of %s: %s", context.job_number + 1, total, context.name)
    try:
        summary = execute(cfg, context)
    except ManipError as error:
        if single_run:
            print(f"manip-run: error: {error}", file=sys.stderr)
            raise SystemExit(getattr(error, "exit_status", EXIT_BAD_INPUT)) from None
        log.error("job %d (%s) failed: %s", context.job_number, context.name, error)
        return FailedTrial(f"job {context.job_number} ({context.name}) failed: {error}")
    except Exception as error:
        raise_if_interrupted(error)
        # A bug, not a user's mistake: keep the traceback in the job's log and failure record.
        if single_run:
            raise
        log.error(
            "job %d (%s) crashed:\n%s", context.job_number, context.name, traceback.format_exc()
        )
        return FailedTrial(
            f"job {context.job_number} ({context.name}) crashed: {type(error).__name__}: {error}"
        )
    recording = (context.output_dir / "run.rrd").resolve()
    log.info("%s: results in %s", context.name, context.output_dir.resolve())
    if single_run:
        log.info("open the recording with: rerun %s", recording)
    _log_job_summary(summary)
    value = float(summary["objective_value"].iloc[0])
    if math.isnan(value):
        return FailedTrial(
            f"job {context.job_number} ({context.name}): objective {cfg.objective} has no value"
        )
    return value


def _log_job_summary(summary) -> None:
    from runner.kinds import TASKS

    TASKS[str(summary["task"].iloc[0])].log_summary(summary, log)


#: Hydra's command-line flags that take a value, and those that take none.
_FLAGS_WITH_VALUE = frozenset(
    {"--config-dir", "-cd", "--config-path", "-cp", "--config-name", "-cn", "--cfg", "-c",
     "--package", "-p", "--experimental-rerun"}
)  # fmt: skip
_FLAGS = frozenset({"--multirun", "-m", "--run", "-r", "--resolve"})


def flags_first(arguments: list[str]) -> list[str]:
    """``arguments`` with Hydra's flags (and their values) before the overrides, in their order.

    Hydra parses its flags only before the first override: ``manip-run arm=my3r --config-dir
    myconf`` would be "unrecognized arguments". Moved to the front, a flag means what it says
    wherever it stands.
    """
    flags: list[str] = []
    overrides: list[str] = []
    position = 0
    while position < len(arguments):
        argument = arguments[position]
        name = argument.split("=", 1)[0]
        if name in _FLAGS_WITH_VALUE and "=" not in argument and position + 1 < len(arguments):
            flags += arguments[position : position + 2]
            position += 2
            continue
        if name in _FLAGS_WITH_VALUE or argument in _FLAGS:
            flags.append(argument)
        else:
            overrides.append(argument)
        position += 1
    return flags + overrides


#: The optional plugins by the choice that needs them: (group, option) -> (module, extra).
EXTRAS: dict[tuple[str, str], tuple[str, str]] = {
    ("hydra/sweeper", "optuna"): ("hydra_plugins.hydra_optuna_sweeper", "optuna"),
    **{
        ("hydra/launcher", name): ("hydra_plugins.hydra_submitit_launcher", "slurm")
        for name in ("slurm", "local", "submitit_slurm", "submitit_local")
    },
}


def missing_extra(arguments: list[str], config_dir: Path = CONFIG_DIR) -> str | None:
    """The one-line error for a choice on the command line, or made by the ``sweep=`` preset
    it names, that needs an optional plugin not installed; None if all is there."""
    import importlib.util

    choices: list[tuple[str, str]] = []
    for argument in arguments:
        key, _, value = argument.partition("=")
        key = key.lstrip("+~")
        if key in ("hydra/sweeper", "hydra/launcher"):
            choices.append((key, value))
        elif key == "sweep" and value:
            preset = config_dir / "sweep" / f"{value}.yaml"
            text = preset.read_text() if preset.is_file() else ""
            for group in ("hydra/sweeper", "hydra/launcher"):
                for line in text.splitlines():
                    if line.strip().startswith(f"- override /{group}:"):
                        choices.append((group, line.split(":", 1)[1].strip()))
    for group, option in choices:
        needed = EXTRAS.get((group, option))
        if needed is not None and importlib.util.find_spec(needed[0]) is None:
            module, extra = needed
            return (
                f"{group}={option} needs the {extra} extra ({module} is not installed): "
                f"pip install 'manip-jacobians[{extra}]'"
            )
    return None


def run_cli() -> None:
    """Run Hydra, then report failed sweep jobs in the exit status.

    A sweeper that raises after its jobs ran skips Hydra's ``on_multirun_end``: Hydra has
    printed its error, and the sweep's table and ``sweep.rrd`` are written here (with
    hydra/sweeper=optuna that happens when no trial completed: "No trials are completed yet").
    """
    FINISHED_SWEEPS.clear()
    STARTED_SWEEPS.clear()
    register_schemas()  # what the registries hold now, entries added since import included
    sys.argv[1:] = flags_first(sys.argv[1:])
    problem = missing_extra(sys.argv[1:])
    if problem is not None:
        print(f"manip-run: error: {problem}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)
    previous_handlers = catch_interrupts()
    try:
        with _mode_from_the_command_line(sys.argv[1:]), _interrupts_stay_interrupts():
            hydra_task()
            raise_received()  # ... and in the last job: the run still ends as interrupted
    except KeyboardInterrupt as interrupt:
        _exit_interrupted(interrupt)
    except SystemExit:
        finished = {sweep_dir for sweep_dir, _ in FINISHED_SWEEPS}
        unfinished = [config for sweep_dir, config in STARTED_SWEEPS if sweep_dir not in finished]
        if not unfinished:
            raise
        before = len(FINISHED_SWEEPS)
        for config in unfinished:
            finish_sweep_of(config)  # nothing where no job ran (no sweep directory)
        if len(FINISHED_SWEEPS) > before:
            print(
                "manip-run: the sweeper stopped with the error above; the sweep table has "
                "every job that ran",
                file=sys.stderr,
            )
            _exit_naming_failed_jobs()
        raise
    finally:
        restore_handlers(previous_handlers)
    _exit_naming_failed_jobs()


@contextlib.contextmanager
def _mode_from_the_command_line(arguments: list[str]):
    """Hydra composes the whole config once only to read ``hydra.mode`` before composing it
    again to run (``Hydra.get_mode``, a third of a small job's start). manip's configs never set
    ``hydra.mode``: unless the command line sets it or adds a config folder that could,
    ``-m`` alone says the mode, and the first compose is skipped."""
    from hydra._internal.hydra import Hydra

    own_configs = any(
        argument.split("=", 1)[0].lstrip("+~") in ("--config-dir", "-cd", "hydra.searchpath",
                                                   "hydra.mode", "--config-path", "-cp")
        for argument in arguments
    )  # fmt: skip
    if own_configs:
        yield
        return
    composing = Hydra.get_mode
    Hydra.get_mode = lambda self, config_name, overrides: None  # type: ignore[method-assign]
    try:
        yield
    finally:
        Hydra.get_mode = composing  # type: ignore[method-assign]


@contextlib.contextmanager
def _interrupts_stay_interrupts():
    """Hydra prints any ``Exception`` escaping the sweep and exits with status 1
    (``run_and_report``). An exception raised after a signal arrived is the interrupt's doing:
    it is raised as the interrupt, which Hydra lets through to :func:`_exit_interrupted`."""
    from hydra._internal import utils

    reporting = utils.run_and_report

    def run_and_report(func):
        def guarded():
            try:
                return func()
            except Exception as error:
                raise_if_interrupted(error)
                raise

        return reporting(guarded)

    utils.run_and_report = run_and_report
    try:
        yield
    finally:
        utils.run_and_report = reporting


def _exit_interrupted(interrupt: KeyboardInterrupt) -> None:
    """One line saying how far the run got, the table of the sweep's finished jobs, and the
    signal's exit status. A job stopped midway left no file (its temporary files are removed
    as the interrupt unwinds) and no failure record: the same command runs it again."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut the table short
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    finished, total = 0, 1
    finished_sweeps = {sweep_dir for sweep_dir, _ in FINISHED_SWEEPS}
    for sweep_dir, config in STARTED_SWEEPS:
        if sweep_dir in finished_sweeps:
            continue
        counts = finish_sweep_of(config)
        if counts is not None:
            jobs, failed = counts
            planned = os.environ.get("MANIP_SWEEP_JOBS") or config.hydra.sweeper.get("n_trials")
            finished, total = jobs - len(failed), max(jobs, int(planned or 0))
    print(
        f"manip-run: interrupted: {finished} of {total} jobs finished; rerun the same command "
        "to finish",
        file=sys.stderr,
    )
    raise SystemExit(EXIT_TERMINATED if isinstance(interrupt, Terminated) else EXIT_INTERRUPTED)


def _exit_naming_failed_jobs() -> None:
    """Exit with :data:`EXIT_FAILED_JOBS`, a line per failed job, if a finished sweep had any."""
    failed = [line for _, lines in FINISHED_SWEEPS for line in lines]
    if failed:
        print(f"manip-run: {len(failed)} job(s) failed:", file=sys.stderr)
        for line in failed:
            print(f"  {line}", file=sys.stderr)
        raise SystemExit(EXIT_FAILED_JOBS)
