"""``manip-run`` (and ``python -m runner``): the console entry point.

It pins BLAS to one thread per process, then runs the Hydra app (:mod:`runner.cli`). manip's
arrays are batches of 2 x n matrices, where BLAS threads only add overhead, and a parallel
sweep (``hydra/launcher=parallel``) runs one process per core: without the pin each worker
would start a thread per core and they would fight. The variables must be set before NumPy
is first imported (OpenBLAS reads them when it loads), so this module imports nothing that
imports NumPy; every process the command starts (joblib's and submitit's workers, Slurm jobs
submitted from it) inherits them. A user's own setting wins. Importing :mod:`runner` itself
changes nothing: a notebook keeps its BLAS threads.
"""

from __future__ import annotations

import gc
import os
from collections.abc import MutableMapping

#: The thread-count variables of the BLAS builds NumPy ships with (OpenBLAS, MKL, OpenMP).
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def pin_blas_threads(environ: MutableMapping[str, str] = os.environ) -> None:
    """One BLAS thread per process, unless the variable is set already."""
    for variable in BLAS_THREAD_VARIABLES:
        environ.setdefault(variable, "1")


#: Loggers of libraries an Optuna study imports that report their own set-up at INFO (alembic's
#: plugins, matplotlib's font cache): a study's console shows its trials, not those.
QUIET_LOGGERS = ("alembic", "matplotlib")


def quiet_console(environ: MutableMapping[str, str] = os.environ, *, terminal: bool) -> None:
    """No colour codes where the output is not a terminal (``NO_COLOR``, which Optuna's
    colorlog and Rerun's log lines follow, unless the user set it), and the set-up lines of
    :data:`QUIET_LOGGERS` at WARNING."""
    import logging

    if not terminal:
        environ.setdefault("NO_COLOR", "1")
    for name in QUIET_LOGGERS:
        logging.getLogger(name).setLevel(logging.WARNING)


#: Whether :func:`hold_garbage_collector` holds the collector (until
#: :func:`release_garbage_collector`).
_garbage_collector_held = False


def hold_garbage_collector() -> None:
    """Hold Python's cyclic garbage collector while the command imports what a job needs,
    composes its config and checks it (``runner.build``), until
    :func:`release_garbage_collector`.

    Those imports (Hydra, pandas, pyarrow, rerun) leave about 200 000 objects that live as long
    as the process, and every full collection walks all of them again: a fifth of a small
    job's start (``benchmarks/README.md``, start-up). What the imports leave as garbage (about
    15 000 objects, 2.5 MB) is kept. A job releases the collector once it has imported what it
    needs (:func:`runner.api.execute`), a sweep when it starts
    (:class:`runner.callbacks.SweepGarbageCollector`).
    """
    global _garbage_collector_held
    if gc.isenabled():
        gc.disable()
        _garbage_collector_held = True


def release_garbage_collector() -> None:
    """Everything alive now out of the collector's sight for good (``gc.freeze``: the imported
    libraries), and the collector on again for what the job creates. Does nothing unless
    :func:`hold_garbage_collector` held it: the Python API and a notebook keep theirs."""
    global _garbage_collector_held
    if _garbage_collector_held:
        _garbage_collector_held = False
        gc.freeze()
        gc.enable()


def main() -> None:
    """Console entry point of ``manip-run``."""
    import sys

    hold_garbage_collector()
    pin_blas_threads()
    quiet_console(terminal=sys.stderr.isatty())
    from runner.help import wants_help

    if wants_help(sys.argv[1:]) and "--hydra-help" not in sys.argv:
        # Without Hydra (runner.help): it would take seconds to list the groups.
        from runner.config import CONFIG_DIR, register_schemas
        from runner.help import help_text

        register_schemas()
        print(help_text(sys.argv[1:], CONFIG_DIR))
        return
    from runner.cli import run_cli

    run_cli()


if __name__ == "__main__":
    main()
