"""Progress bars for long computations, on the terminal only.

:func:`progress_bar` gives a ``progress(done, total)`` callback for the library's loops. The
bar appears only after two seconds (short jobs stay quiet) and only when stderr is a
terminal, so logs and CI output get no bar at all.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from tqdm import tqdm

#: Seconds of work before a bar appears.
DELAY_S = 2.0


@contextmanager
def progress_bar(description: str, unit: str) -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback drawing one bar; closed when the block ends."""
    bar = tqdm(
        desc=description,
        unit=unit,
        delay=DELAY_S,
        disable=not sys.stderr.isatty(),
        leave=False,
        dynamic_ncols=True,
    )

    def progress(done: int, total: int) -> None:
        if bar.total != total:
            bar.reset(total=total)
        bar.update(done - bar.n)

    try:
        yield progress
    finally:
        bar.close()
