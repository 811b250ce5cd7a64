"""runner.writers.tables: atomic writes and the table appended band by band on a thread."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest

from runner.writers.tables import TableAppender, atomic_output, write_parquet


def bands(count: int, size: int = 5):
    return [
        {"x": np.arange(i * size, (i + 1) * size, dtype=float), "k": np.full(size, i)}
        for i in range(count)
    ]


def test_appended_bands_read_back_as_one_table_in_order(tmp_path):
    path = tmp_path / "table.parquet"
    with ThreadPoolExecutor(max_workers=1) as writer, atomic_output(path) as temporary:
        table = TableAppender(temporary, writer)
        for band in bands(3):
            table.append(lambda band=band: band)
        table.close()
    read = pd.read_parquet(path)
    np.testing.assert_array_equal(read["x"], np.arange(15, dtype=float))
    np.testing.assert_array_equal(read["k"], np.repeat([0, 1, 2], 5))


def test_finish_closes_the_file_on_the_writer_thread_and_refuses_more_rows(tmp_path):
    path = tmp_path / "table.parquet"
    with ThreadPoolExecutor(max_workers=1) as writer, atomic_output(path) as temporary:
        table = TableAppender(temporary, writer)
        table.append(lambda: bands(1)[0])
        table.finish()
        with pytest.raises(RuntimeError, match="after finish"):
            table.append(lambda: bands(2)[1])
        table.finish()  # again: nothing more queued
        table.close()
    np.testing.assert_array_equal(pd.read_parquet(path)["x"], np.arange(5, dtype=float))


def test_a_failed_band_fails_close_and_leaves_no_file(tmp_path):
    path = tmp_path / "table.parquet"
    later = []

    def broken():
        raise ZeroDivisionError("band 1")

    def last():
        later.append("ran")
        return bands(3)[2]

    with pytest.raises(ZeroDivisionError, match="band 1"):
        with ThreadPoolExecutor(max_workers=1) as writer, atomic_output(path) as temporary:
            table = TableAppender(temporary, writer)
            table.append(lambda: bands(1)[0])
            table.append(broken)
            table.append(last)
            table.close()
    assert later == []  # the band after the failure was not written
    assert list(tmp_path.iterdir()) == []  # neither the table nor a temporary file


def test_a_table_without_rows_is_an_error_not_an_empty_file(tmp_path):
    path = tmp_path / "table.parquet"
    with pytest.raises(RuntimeError, match="no rows"):
        with ThreadPoolExecutor(max_workers=1) as writer, atomic_output(path) as temporary:
            TableAppender(temporary, writer).close()
    assert list(tmp_path.iterdir()) == []


def test_write_parquet_reads_back_what_pandas_wrote(tmp_path):
    frame = pd.DataFrame(
        {
            "name": ["a", None, "c"],
            "flag": [True, False, True],
            "count": np.array([1, 2, 3], dtype=np.int32),
            "value": [0.5, np.nan, 2.0],
            "none": [None, None, None],
        }
    )
    write_parquet(frame, tmp_path / "ours.parquet")
    frame.to_parquet(tmp_path / "pandas.parquet", index=False)
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "ours.parquet"), pd.read_parquet(tmp_path / "pandas.parquet")
    )


def test_finish_syncs_the_file_on_the_writer_thread(tmp_path, monkeypatch):
    """After finish the writer thread has closed the file and synced it (before close
    returns); appending then is an error; a table without rows is still one at close."""
    import threading

    from runner import disk

    synced = []
    real_sync = disk.fsync_file

    def recorded_sync(path):
        synced.append((path, threading.current_thread().name))
        real_sync(path)

    monkeypatch.setattr(disk, "fsync_file", recorded_sync)
    path = tmp_path / "table.parquet"
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="writer") as writer:
        with atomic_output(path) as temporary:
            table = TableAppender(temporary, writer)
            for band in bands(2):
                table.append(lambda band=band: band)
            table.finish()
            with pytest.raises(RuntimeError, match="appended to after finish"):
                table.append(lambda: bands(1)[0])
            table.close()
            assert [(p, name[:6]) for p, name in synced] == [(temporary, "writer")]
        np.testing.assert_array_equal(pd.read_parquet(path)["x"], np.arange(10, dtype=float))
        with pytest.raises(RuntimeError, match="no rows"):
            with atomic_output(tmp_path / "empty.parquet") as temporary:
                empty = TableAppender(temporary, writer)
                empty.finish()
                empty.close()
