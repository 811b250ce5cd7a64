"""Tidy tables: atomic parquet writes, a table appended band by band, failure records."""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from concurrent.futures import Executor, Future, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any

from runner import disk
from runner.disk import atomic_output, write_bytes_atomically

if TYPE_CHECKING:  # pandas costs seconds to import; a bad-input run must not wait for it
    import numpy as np
    import pandas as pd
    import pyarrow as pa

SUMMARY = "summary.parquet"
GRID = "grid.parquet"
TIMESERIES = "timeseries.parquet"
RECORDING = "run.rrd"
FAILURE = "failure.json"


#: The dtypes of the summary columns every job has (a job's own columns are typed by
#: :func:`typed_summary` from their values, its config columns by their schema).
SUMMARY_DTYPES = {
    "job_dir": "str",
    "job": "Int64",
    "task": "str",
    "status": "str",
    "error": "str",
    "overrides": "str",
    "objective_value": "float64",
    "wall_time_s": "float64",
}


def typed_summary(frame: pd.DataFrame, dtypes: Mapping[str, str] = SUMMARY_DTYPES) -> pd.DataFrame:
    """``frame`` with the dtypes a summary table has wherever it comes from (a job, a sweep,
    :func:`runner.results.load`): integers ``Int64``, booleans ``boolean``, text ``str``,
    numbers ``float64``, NA meaning "not set".

    A column that is NA throughout has no values to tell its type: it takes its type from
    ``dtypes`` (:data:`SUMMARY_DTYPES` and the config schema's), or stays as it is.
    """
    import pandas as pd

    typed = {}
    for column in frame.columns:
        values = frame[column]
        if values.isna().all():
            dtype = dtypes.get(column) or SUMMARY_DTYPES.get(column)
        elif values.dtype.kind in "iu":
            dtype = "Int64"
        elif values.dtype.kind == "b":
            dtype = "boolean"
        elif values.dtype.kind == "f":
            dtype = None
        else:
            dtype = _INFERRED.get(pd.api.types.infer_dtype(values, skipna=True))
        if dtype is not None and values.dtype != dtype:
            typed[column] = values.astype(dtype)
    return frame.assign(**typed) if typed else frame


#: Object columns by what their values are (pandas' ``infer_dtype``).
_INFERRED = {"integer": "Int64", "boolean": "boolean", "string": "str", "floating": "float64"}


def remove_temporaries(directory: Path, names: tuple[str, ...]) -> list[Path]:
    """Remove what :func:`atomic_output` left for ``names`` in ``directory`` (a job killed while
    writing leaves its temporary files, which can be GBs); returns what was removed."""
    removed = []
    for name in names:
        for temporary in directory.glob(f".{name}.*.tmp"):
            temporary.unlink(missing_ok=True)
            removed.append(temporary)
    return removed


def _encoding(schema) -> dict[str, Any]:
    """Dictionary encoding and min/max statistics only for integer, boolean and string columns.

    The float columns of a grid or a time series (coordinates, angles, metric) are nearly all
    distinct, so a dictionary of one is as large as the column and trying one costs most of
    the write (benchmarks/README.md, target 3); and these files are read whole, not filtered
    by row group on those columns, so their statistics would go unread.
    """
    import pyarrow as pa

    repeated = [
        field.name
        for field in schema
        if pa.types.is_integer(field.type)
        or pa.types.is_boolean(field.type)
        or pa.types.is_string(field.type)
        or pa.types.is_large_string(field.type)
    ]
    return {"use_dictionary": repeated or False, "write_statistics": repeated or False}


def arrow_table(table: pd.DataFrame | Mapping[str, np.ndarray] | pa.Table) -> pa.Table:
    """``table`` (a frame, equal-length columns by name, or already an arrow table) as the
    arrow table :func:`write_parquet` writes."""
    import pyarrow as pa

    if isinstance(table, pa.Table):
        return table
    if isinstance(table, Mapping):
        return pa.table(dict(table))
    return pa.Table.from_pandas(table, preserve_index=False)


def write_parquet(table: pd.DataFrame | Mapping[str, np.ndarray] | pa.Table, path: Path) -> None:
    """Write ``table`` (a frame, equal-length columns by name, or an :func:`arrow_table`) to
    ``path`` atomically."""
    import pyarrow.parquet as pq

    arrow = arrow_table(table)
    with atomic_output(path) as temporary:
        pq.write_table(arrow, temporary, **_encoding(arrow.schema))


class TableAppender:
    """Row groups appended to one parquet file, in order, on ``executor``'s thread.

    ``append(columns)`` queues ``columns()`` (equal-length arrays by name) and returns at once:
    the caller goes on computing while the rows are gathered and written (pyarrow releases
    the GIL). ``finish()`` queues closing the file and syncing it to the disk, and returns at
    once (the job goes on while that runs); ``close()`` finishes, waits for every queued write,
    and re-raises the first failure; after a failure the writes still queued do nothing.
    ``path`` is a temporary one (see :func:`atomic_output`): the file is complete only when
    closed without an error.
    """

    def __init__(self, path: Path, executor: Executor) -> None:
        self._path = path
        self._executor = executor
        self._pending: list[Future] = []
        self._writer = None
        self._failed = False
        self._finished = False

    def append(self, columns: Callable[[], Mapping[str, np.ndarray]]) -> None:
        if self._finished:
            raise RuntimeError(f"{self._path.name}: appended to after finish()")
        self._pending.append(self._executor.submit(self._write, columns))

    def _write(self, columns: Callable[[], Mapping[str, np.ndarray]]) -> None:
        if self._failed:
            return  # an earlier band failed: the file will not be completed
        import pyarrow.parquet as pq

        try:
            arrow = arrow_table(columns())
            if self._writer is None:
                self._writer = pq.ParquetWriter(self._path, arrow.schema, **_encoding(arrow.schema))
            self._writer.write_table(arrow)
        except BaseException:
            self._failed = True
            raise

    def finish(self) -> None:
        """Queue closing the file and syncing it (after the writes queued); nothing can be
        appended afterwards."""
        if not self._finished:
            self._finished = True
            self._pending.append(self._executor.submit(self._finish))

    def _finish(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            if not self._failed:
                # Through the module, as atomic_output syncs: one place to fail (or inject) it.
                disk.fsync_file(self._path)  # the rename's own sync then finds nothing to write

    def close(self) -> None:
        self.finish()
        wait(self._pending)  # every write has finished or failed: none touches the file now
        for future in self._pending:
            future.result()  # the first failure, if any
        if len(self._pending) == 1:  # the finish alone
            # A zero-byte file under the table's name would look complete to a reader.
            raise RuntimeError(f"{self._path.name}: no rows were appended to the table")


def write_failure(output_dir: Path, record: dict[str, Any]) -> None:
    """Record why a job failed (read back into the sweep table as a failed row).

    A summary left by an earlier run of this job directory is removed: it would otherwise
    stand for this attempt in the sweep table.
    """
    output_dir.mkdir(parents=True, exist_ok=True)
    (output_dir / SUMMARY).unlink(missing_ok=True)
    write_bytes_atomically(
        output_dir / FAILURE, json.dumps(record, default=str, indent=1).encode()
    )
