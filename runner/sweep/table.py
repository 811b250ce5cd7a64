"""One table for a whole sweep, assembled from the job directories on disk.

Every job writes its own ``summary.parquet`` (or ``failure.json`` when it failed), so the
sweep table can be rebuilt by anyone who can read the sweep directory — no step assumes
that one process saw every job. :class:`runner.callbacks.SweepTableCallback` builds it when
Hydra's sweep ends (jobs never raise into Hydra: they record their failure instead, so
``on_multirun_end`` always runs); ``manip-sweep DIR`` builds it afterwards.

Jobs of different tasks or options have different config columns: the table is their union,
a job's missing columns null. Integer and boolean columns stay integer and boolean where
other jobs lack them (pandas' nullable ``Int64`` / ``boolean``), so a column's type does not
depend on which jobs a sweep happens to hold.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from runner.collector import release_garbage_collector
from runner.context import JobContext
from runner.errors import EXIT_FAILED_JOBS
from runner.sweep.statuses import FAILED_STATUSES
from runner.verify import output_problem, read_summary
from runner.writers.tables import (
    FAILURE,
    SUMMARY,
    SUMMARY_DTYPES,
    remove_temporaries,
    typed_summary,
    write_parquet,
)

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)


def job_directories(sweep_dir: Path) -> list[Path]:
    """Job directories of a sweep (those with Hydra's ``.hydra`` or a result), by job number."""
    found = [
        path
        for path in sweep_dir.iterdir()
        if path.is_dir()
        and ((path / ".hydra").is_dir() or (path / SUMMARY).exists() or (path / FAILURE).exists())
    ]
    return sorted(found, key=lambda p: _directory_order(p.name))


def failure_row(record: dict[str, Any]) -> dict[str, Any]:
    """A sweep-table row for a failed job: its config columns, ``status`` and ``error``."""
    row = {"job": record.get("job"), "status": "failed", "error": record.get("error", "")}
    row["overrides"] = record.get("overrides", "")
    row.update(record.get("config", {}))
    return row


#: Job directories named by job number (Hydra's default ``hydra.sweep.subdir``).
SUBDIR_BY_NUMBER = "${hydra.job.num}"
NEVER_STARTED = "never started: no job directory"


def planned_jobs(sweep_dir: Path) -> list[list[str]] | None:
    """The overrides of every job of the sweep, in job order, as Hydra's basic sweeper (and
    manip's fast one) expands the ``multirun.yaml`` it saved: ``hydra.sweeper.params``, then
    the command line's overrides. None where that cannot be told: no ``multirun.yaml``, job
    directories not named by job number, or a sweep that is not a plain list product."""
    saved = sweep_dir / "multirun.yaml"
    if not saved.exists():
        return None
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    try:
        hydra = OmegaConf.to_container(OmegaConf.load(saved).hydra, resolve=False)
        if hydra["sweep"]["subdir"] != SUBDIR_BY_NUMBER:
            return None
        params = hydra["sweeper"].get("params") or {}
        arguments = [f"{key}={value}" for key, value in params.items()]
        arguments += hydra["overrides"]["task"]
        overrides = OverridesParser.create().parse_overrides(arguments)
        return [job for batch in BasicSweeper.split_arguments(overrides, None) for job in batch]
    except Exception as error:  # a sweep this cannot expand (glob choices, another sweeper)
        log.debug("cannot tell the jobs of %s from multirun.yaml: %s", sweep_dir, error)
        return None


def collect(sweep_dir: Path) -> pd.DataFrame:
    """Every job's summary rows (failed jobs as one failed row each), in job order.

    A job of the sweep's ``multirun.yaml`` (:func:`planned_jobs`) with no directory — never
    started: a Slurm task cancelled while pending, a sweep killed before it launched it — is
    a ``missing`` row named by its overrides.
    """
    import pandas as pd  # here: Hydra loads this module for every run, sweep or not

    frames = []
    directories = job_directories(sweep_dir)
    present = {path.name for path in directories}
    never_started = [
        (number, overrides)
        for number, overrides in enumerate(planned_jobs(sweep_dir) or [])
        if str(number) not in present
    ]
    for number, overrides in never_started:
        frames.append(
            pd.DataFrame(
                [
                    {
                        "job_dir": str(number),
                        "job": number,
                        "status": "missing",
                        "error": NEVER_STARTED,
                        "overrides": JobContext(sweep_dir, overrides).name,
                    }
                ]
            )
        )
    for job_dir in directories:
        summary = job_dir / SUMMARY
        failure = job_dir / FAILURE
        frame, problem = read_summary(job_dir) if summary.exists() else (None, None)
        if frame is not None:
            problem = output_problem(job_dir, frame)
        if problem is not None:
            # Unreadable results stand for nothing: the next run of the sweep redoes the job.
            frame = pd.DataFrame(
                [
                    {
                        "job": _job_number(job_dir),
                        "status": "corrupt",
                        "error": problem,
                        "overrides": _overrides_of(job_dir),
                    }
                ]
            )
        elif frame is not None:
            pass
        elif failure.exists():
            record = json.loads(failure.read_text())
            dtypes = {**SUMMARY_DTYPES, **record.get("dtypes", {})}
            frame = typed_summary(pd.DataFrame([failure_row(record)]), dtypes)
        else:
            # Started but neither finished nor recorded a failure: killed, or still running.
            frame = pd.DataFrame(
                [
                    {
                        "job": _job_number(job_dir),
                        "status": "missing",
                        "error": "no result on disk",
                        "overrides": _overrides_of(job_dir),
                    }
                ]
            )
        frame.insert(0, "job_dir", job_dir.name)
        frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=["job_dir", "job", "status", "error"])
    # In job order, the jobs that never started among the others.
    frames.sort(key=lambda frame: _directory_order(str(frame["job_dir"].iloc[0])))
    return union(frames)


def _directory_order(name: str) -> tuple[bool, int, str]:
    return (not name.isdigit(), int(name) if name.isdigit() else 0, name)


def union(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """The frames one under the other, columns the union (null where a frame lacks one).

    A column that holds integers (or booleans) wherever it has values becomes pandas'
    nullable ``Int64`` (``boolean``), whether or not a frame lacks it: concatenating would
    turn it into floats only where some job lacks it. Then every column has the dtype of
    :func:`runner.writers.tables.typed_summary`, as in a single job's table.
    """
    import pandas as pd

    kinds: dict[str, set[str]] = {}
    declared: dict[str, str] = {}  # a type a frame gave a column, for one NA throughout
    for frame in frames:
        empty = frame.isna().all()  # one pass per frame, not one call per column
        for column, dtype in frame.dtypes.items():
            if not empty[column]:
                kinds.setdefault(column, set()).add(dtype.kind)
            elif dtype.kind != "O" or str(dtype) == "str":
                declared.setdefault(column, str(dtype))
    table = pd.concat(frames, ignore_index=True)
    for column, found in kinds.items():
        if found <= {"i", "u"}:
            table[column] = table[column].astype("Int64")
        elif found == {"b"}:
            table[column] = table[column].astype("boolean")
    return typed_summary(table, declared)


def _overrides_of(job_dir: Path) -> str:
    """The job's overrides as Hydra saved them (``.hydra/overrides.yaml``), named as
    :attr:`runner.context.JobContext.name` names them; ``""`` if Hydra saved none."""
    saved = job_dir / ".hydra" / "overrides.yaml"
    if not saved.exists():
        return ""
    from omegaconf import OmegaConf

    return JobContext(job_dir, [str(item) for item in OmegaConf.load(saved)]).name


def _job_number(job_dir: Path) -> int | None:
    return int(job_dir.name) if job_dir.name.isdigit() else None


def write_sweep_table(sweep_dir: Path) -> pd.DataFrame:
    """Collect the sweep; write ``summary.parquet`` and ``sweep.rrd`` in the sweep directory."""
    from runner.sweep.view import SWEEP_RECORDING

    remove_temporaries(sweep_dir, (SUMMARY, SWEEP_RECORDING))  # of a sweep killed while writing
    table = collect(sweep_dir)
    write_parquet(table, sweep_dir / SUMMARY)
    # Imported here: the sweep recording needs rerun, the table does not.
    from runner.sweep.view import write_sweep_recording

    write_sweep_recording(sweep_dir, table)
    return table


def main(argv: list[str] | None = None) -> None:
    """``manip-sweep DIR``: rebuild a sweep's table and ``sweep.rrd`` from its job directories.

    For a sweep that was interrupted, or whose jobs finished on other machines.
    """
    parser = argparse.ArgumentParser(
        prog="manip-sweep",
        description="Rebuild summary.parquet and sweep.rrd of a manip-run sweep directory.",
    )
    parser.add_argument("sweep_dir", type=Path, help="the sweep directory (hydra.sweep.dir)")
    args = parser.parse_args(argv)
    sweep_dir: Path = args.sweep_dir
    if not sweep_dir.is_dir() or not job_directories(sweep_dir):
        print(
            f"manip-sweep: error: {sweep_dir}: not a sweep directory (no job directories)",
            file=sys.stderr,
        )
        raise SystemExit(2)
    import runner.sweep.view  # noqa: F401  pandas, pyarrow and rerun: what the table needs

    release_garbage_collector()  # held by manip-sweep while it imported them
    jobs, failed = finish_sweep(sweep_dir)
    for line in failed:
        print(f"manip-sweep: {line}", file=sys.stderr)
    print(f"{sweep_dir / SUMMARY}: {jobs} jobs, {len(failed)} failed, missing or corrupt")
    if failed:
        raise SystemExit(EXIT_FAILED_JOBS)


def finish_sweep(sweep_dir: Path) -> tuple[int, list[str]]:
    """:func:`write_sweep_table`; returns the number of jobs and a line per failed job."""
    table = write_sweep_table(sweep_dir)
    bad = table[table["status"].isin(FAILED_STATUSES)].drop_duplicates("job_dir")
    failed = [
        f"job {row.job_dir} ({row.overrides}): "
        + (f"corrupt: {row.error}" if row.status == "corrupt" else str(row.error))
        for row in bad.itertuples()
    ]
    return int(table["job_dir"].nunique()), failed
