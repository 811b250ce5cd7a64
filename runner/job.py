"""One job: a spec computed by its task and written to its output directory.

:func:`run_job` is the whole life of a job once its config has become a spec
(:func:`runner.build.build`): skip it if the directory already holds its results, compute,
write ``run.rrd``, the long table (``grid.parquet`` or ``timeseries.parquet``) and, last,
``summary.parquet``. It needs no Hydra: :mod:`runner.cli` (``manip-run``) and
:func:`runner.run` both call it.

The job's task kind (:mod:`runner.kinds`) computes and writes it; this module owns what every
job shares: resuming, the output files' life cycle and the summary's run columns.
"""

from __future__ import annotations

import contextlib
import logging
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from runner.context import JobContext
from runner.kinds import TASKS, JobFiles
from runner.kinds.base import objective_value
from runner.specs import Spec
from runner.verify import output_problem, read_summary
from runner.writers import rerun_common
from runner.writers.tables import (
    FAILURE,
    GRID,
    RECORDING,
    SUMMARY,
    SUMMARY_DTYPES,
    TIMESERIES,
    TableAppender,
    arrow_table,
    atomic_output,
    remove_temporaries,
    typed_summary,
    write_parquet,
)

APPLICATION_ID = "manip"
log = logging.getLogger(__name__)


def run_job(spec: Spec, context: JobContext) -> pd.DataFrame:
    """Run the job ``spec`` into ``context.output_dir``; returns its summary table.

    If the directory already holds the summary of the same config, that is returned and
    nothing is computed (an interrupted sweep resumes).
    """
    started = time.perf_counter()
    output_dir = context.output_dir
    config_columns = dict(spec.config)
    outputs = (SUMMARY, GRID, TIMESERIES, RECORDING)
    # The temporary files of a run killed while writing: the directory's lock is this run's
    # (runner.lock), so no live run owns them.
    if output_dir.is_dir():
        hydra_files = ("config.yaml", "hydra.yaml", "overrides.yaml")  # runner.disk's
        for temporary in [
            *remove_temporaries(output_dir, outputs),
            *remove_temporaries(output_dir / ".hydra", hydra_files),
        ]:
            log.info("%s: removed %s, left by a run that did not finish", context.name, temporary)
    previous = finished_summary(output_dir, config_columns)
    if previous is not None:
        log.info("%s: already finished in %s, skipped", context.name, output_dir)
        return previous
    # Results of another config would stand for this job until replaced: remove them now, so
    # that a run that fails or is killed midway reads as failed or missing, not as those.
    for name in outputs:
        (output_dir / name).unlink(missing_ok=True)
    output_dir.mkdir(parents=True, exist_ok=True)
    kind = TASKS[spec.task]
    table_name = kind.long_table
    rec = rerun_common.open_recording(APPLICATION_ID, context.name, config_columns)
    # The long table is written on a thread while the job goes on computing and logging
    # (pyarrow releases the GIL); the recording is encoded when it is closed, on this thread,
    # while the writer thread finishes and syncs the table.
    with (
        ThreadPoolExecutor(max_workers=1, thread_name_prefix="manip-table") as writer,
        atomic_output(output_dir / RECORDING) as recording_path,
        atomic_output(output_dir / table_name) as table_temporary,
    ):
        table = TableAppender(table_temporary, writer)
        files = JobFiles(
            append_table=table.append,
            recording=rec,
            start_recording=lambda blueprint: rerun_common.stream_recording(
                rec, recording_path, blueprint
            ),
        )
        try:
            summary = kind.run(spec, files)
            # The table is complete: its writer thread closes it and waits for the disk while
            # this thread builds the summary, makes it the arrow table to write and encodes the
            # recording; its wall time is set once both files are closed.
            table.finish()
            summary = _job_summary(spec, context, summary)
            summary_table = arrow_table(summary)
        except BaseException:
            # The job's own error is the one to report; the files are discarded either way.
            with contextlib.suppress(Exception):
                rerun_common.close_recording(rec)
            with contextlib.suppress(Exception):
                table.close()
            raise
        try:
            rerun_common.close_recording(rec)
        finally:
            table.close()  # waits for the writes; a failed one fails the job here
    wall_time = time.perf_counter() - started
    summary["wall_time_s"] = wall_time
    column = summary_table.schema.get_field_index("wall_time_s")
    summary_table = summary_table.set_column(
        column, summary_table.field(column), pa.array(np.full(len(summary), wall_time))
    )
    # The summary goes last: its presence means the job's other files are complete.
    write_parquet(summary_table, output_dir / SUMMARY)
    (output_dir / FAILURE).unlink(missing_ok=True)
    return summary


def _job_summary(spec: Spec, context: JobContext, summary: pd.DataFrame) -> pd.DataFrame:
    """The job's summary table: ``summary`` (the kind's rows) with the job's number, its
    objective value, overrides and config columns, typed; ``wall_time_s`` is NaN here."""
    config_columns = dict(spec.config)
    run_columns = {"overrides": context.name, "wall_time_s": float("nan"), **config_columns}
    kind = TASKS[spec.task]
    # The one number the job reports: what an optimising sweeper optimises.
    objective = objective_value(summary, spec.objective, kind.objectives[spec.objective])
    # One frame: column by column, pandas copies the frame for every config column.
    summary = pd.concat(
        [
            pd.DataFrame({"job": context.job_number}, index=summary.index),
            summary,
            pd.DataFrame({"objective_value": objective}, index=summary.index),
            pd.DataFrame(run_columns, index=summary.index),
        ],
        axis=1,
    )
    return typed_summary(summary, {**SUMMARY_DTYPES, **spec.config.dtypes})


def finished_summary(output_dir: Path, config_columns: dict) -> pd.DataFrame | None:
    """The summary a job with the same resolved config already left in ``output_dir``, if any.

    Only the keys the job uses are compared: changing a key the task does not read
    (``controller.gain`` of a workspace job) does not run it again. A job whose summary, long
    table or ``run.rrd`` cannot be read (:mod:`runner.verify`) is not finished.
    """
    summary, problem = read_summary(output_dir)
    if summary is None:
        if problem is not None:
            log.warning("%s: %s; the job is run again", output_dir, problem)
        return None
    if set(config_columns) - set(summary.columns):
        return None
    stored = summary.iloc[0]
    if not all(_same_value(stored[key], value) for key, value in config_columns.items()):
        return None
    problem = output_problem(output_dir, summary)
    if problem is not None:
        log.warning("%s: %s; the job is run again", output_dir, problem)
        return None
    return summary


def _same_value(stored: object, value: object) -> bool:
    """Equality of a config value and its parquet round trip (null may come back as NaN)."""
    missing = [v is None or (isinstance(v, float) and np.isnan(v)) for v in (stored, value)]
    return all(missing) if any(missing) else bool(stored == value)
