"""``manip-run``: the Hydra application.

``main`` is the console script. The Hydra task function gathers the job's runtime facts
(output directory, overrides, job number) and hands them to :func:`runner.jobs.run_job`.
A bad value is a user's mistake, not a bug: a single run prints one line naming the key and
exits with status 2; in a sweep the job records the failure (a failed row in the sweep
table) and the others go on, and ``main`` exits non-zero naming every failed job.
"""

from __future__ import annotations

import logging
import os
import sys
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from manip.errors import ManipError
from runner.build import build_job
from runner.callbacks import EXIT_BAD_INPUT
from runner.context import JobContext
from runner.schema import register_schemas
from runner.sweep import FINISHED_SWEEPS
from runner.tables import flatten_config, write_failure

# runner.jobs (pandas, rerun: seconds to import) is imported only once the config has passed
# its checks, so that a mistake is reported at once.

log = logging.getLogger("manip-run")
CONFIG_DIR = str(Path(__file__).resolve().parent.parent / "conf")
EXIT_FAILED_JOBS = 1

register_schemas()


def _fail(context: JobContext, cfg: DictConfig, message: str) -> None:
    write_failure(
        context.output_dir,
        {
            "job": context.job_number,
            "overrides": context.name,
            "error": message,
            "config": flatten_config(cfg),
        },
    )


@hydra.main(version_base="1.3", config_path=CONFIG_DIR, config_name="config")
def hydra_task(cfg: DictConfig) -> None:
    runtime = HydraConfig.get()
    context = JobContext(
        output_dir=Path(runtime.runtime.output_dir),
        overrides=list(runtime.overrides.task),
        job_number=int(runtime.job.num) if runtime.mode == RunMode.MULTIRUN else 0,
    )
    single_run = runtime.mode != RunMode.MULTIRUN
    if not single_run:
        total = os.environ.get("MANIP_SWEEP_JOBS", "?")
        log.info("job %d of %s: %s", context.job_number + 1, total, context.name)
    try:
        job = build_job(cfg)
        from runner.jobs import run_job

        summary = run_job(cfg, context, job)
    except ManipError as error:
        _fail(context, cfg, str(error))
        if single_run:
            print(f"manip-run: error: {error}", file=sys.stderr)
            raise SystemExit(EXIT_BAD_INPUT) from None
        log.error("job %d (%s) failed: %s", context.job_number, context.name, error)
        return
    except Exception as error:
        # A bug, not a user's mistake: keep the traceback in the job's log and failure record.
        _fail(context, cfg, f"{type(error).__name__}: {error}")
        if single_run:
            raise
        log.error(
            "job %d (%s) crashed:\n%s", context.job_number, context.name, traceback.format_exc()
        )
        return
    log.info("%s: results in %s", context.name, context.output_dir)
    _print_job_summary(summary)


def _print_job_summary(summary) -> None:
    row = summary.iloc[0]
    if row["task"] == "workspace":
        log.info(
            "%s %s: min %.4g at (%.3g, %.3g), max %.4g at (%.3g, %.3g), mean %.4g",
            row["arm"],
            row["metric"],
            row["min"],
            row["argmin_x"],
            row["argmin_y"],
            row["max"],
            row["argmax_x"],
            row["argmax_y"],
            row["mean"],
        )
    else:
        log.info(
            "%d rollout(s): final error median %.3g (max %.3g), %d with singular steps",
            len(summary),
            summary["error_final"].median(),
            summary["error_final"].max(),
            int((summary["singular_steps"] > 0).sum()),
        )


def main() -> None:
    """Console entry point: run Hydra, then report failed sweep jobs in the exit status."""
    FINISHED_SWEEPS.clear()
    hydra_task()
    failed = [line for _, lines in FINISHED_SWEEPS for line in lines]
    if failed:
        print(f"manip-run: {len(failed)} job(s) failed:", file=sys.stderr)
        for line in failed:
            print(f"  {line}", file=sys.stderr)
        raise SystemExit(EXIT_FAILED_JOBS)


if __name__ == "__main__":
    main()
