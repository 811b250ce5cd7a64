"""``manip-run`` (and ``python -m runner``), ``manip-sweep`` and ``manip-plot``: the console
entry points.

``manip-run`` pins BLAS to one thread per process, then runs the Hydra app
(:mod:`runner.cli`). manip's arrays are batches of 2 x n matrices, where BLAS threads only add
overhead, and a parallel sweep (``hydra/launcher=parallel``) runs one process per core:
without the pin each worker would start a thread per core and they would fight. The variables
must be set before NumPy is first imported (OpenBLAS reads them when it loads), so this module
imports nothing that imports NumPy; every process the command starts (joblib's and
submitit's workers, Slurm jobs submitted from it) inherits them. A user's own setting wins.
Importing :mod:`runner` itself changes nothing: a notebook keeps its BLAS threads.

Each command holds Python's garbage collector while it imports
(:func:`runner.collector.hold_garbage_collector`).
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

from runner.collector import hold_garbage_collector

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


def sweep_main() -> None:
    """Console entry point of ``manip-sweep`` (:func:`runner.sweep.table.main`)."""
    hold_garbage_collector()
    from runner.sweep.table import main as rebuild_sweep

    rebuild_sweep()


def plot_main() -> None:
    """Console entry point of ``manip-plot`` (:func:`runner.figures.cli.main`)."""
    hold_garbage_collector()
    from runner.figures.cli import main as plot_figures

    plot_figures()


if __name__ == "__main__":
    main()
