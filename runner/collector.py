"""Python's cyclic garbage collector held while a command imports what its work needs.

The imports of a job or a command (Hydra, pandas, pyarrow, rerun, matplotlib) leave about
200 000 objects that live as long as the process, and every full collection walks all of them
again: a fifth of a small job's start (``benchmarks/README.md``, start-up). Only the console
entry points (:mod:`runner.app`) hold it; a release without a hold does nothing, so the same
code called from Python (a notebook, a study, the tests) leaves the collector as it is.
"""

from __future__ import annotations

import gc

#: Whether :func:`hold_garbage_collector` holds the collector (until
#: :func:`release_garbage_collector`).
_garbage_collector_held = False


def hold_garbage_collector() -> None:
    """Hold the collector until :func:`release_garbage_collector` (if it is on: one the user
    turned off stays off).

    What the imports leave as garbage (about 15 000 objects, 2.5 MB) is kept. ``manip-run``
    releases it once a job has imported what it needs and its config is checked
    (:func:`runner.api.execute`), or when a sweep starts
    (:class:`runner.callbacks.SweepGarbageCollector`); ``manip-sweep`` and ``manip-plot`` once
    they have imported theirs (:func:`runner.sweep.table.main`, :func:`runner.figures.cli.plot`).
    """
    global _garbage_collector_held
    if gc.isenabled():
        gc.disable()
        _garbage_collector_held = True


def release_garbage_collector() -> None:
    """Everything alive now out of the collector's sight for good (``gc.freeze``: the imported
    libraries), and the collector on again for the work. Does nothing unless
    :func:`hold_garbage_collector` held it."""
    global _garbage_collector_held
    if _garbage_collector_held:
        _garbage_collector_held = False
        gc.freeze()
        gc.enable()
