"""The objective: the one number a job reports, for Hydra's optimising sweepers.

The top-level key ``objective`` names a column of the job's summary; :func:`runner.build.build`
checks it against the columns the job's task produces (:func:`check_objective`), and the job
records its value as the summary's ``objective_value`` (:func:`objective_value`), which the
Hydra task function returns (``hydra/sweeper=optuna`` optimises it).

A workspace summary has one row: the objective is that row's value of the column
(:data:`WORKSPACE_OBJECTIVES`). A tracking summary has one row per rollout: each column has
its own aggregate over the rollouts (:data:`TRACKING_AGGREGATES`), by what the column measures
— a typical error is the median (one bad start does not decide the design), a largest value
the largest, a smallest value the smallest, a count of steps the total, a mean the mean (every
rollout has the same number of samples). Rollouts where a column is null (no complete cycle)
are left out; a column null in every rollout has no value, and the job's trial fails.

Importing this module imports nothing heavy (Hydra's callbacks check the objective of a sweep
before it starts).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from runner.errors import require

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

#: The summary columns of a workspace job that can be its objective.
WORKSPACE_OBJECTIVES: tuple[str, ...] = (
    "min",
    "max",
    "mean",
    "median",
    "gci",
    "area",
    "dexterous_fraction",
    "dexterous_area",
)

#: The summary columns of a tracking job that can be its objective, each with its aggregate
#: over the rollouts.
TRACKING_AGGREGATES: dict[str, str] = {
    "error_initial": "median",
    "error_final": "median",
    "error_max": "max",
    "error_rms": "median",
    "qdot_max": "max",
    "sigma_min": "min",
    "singular_steps": "sum",
    "near_singular_steps": "sum",
    "speed_jump_steps": "sum",
    "limit_steps": "sum",
    "metric_min": "min",
    "metric_mean": "mean",
    "yoshikawa_min": "min",
    "yoshikawa_mean": "mean",
    "joint_drift_per_cycle": "median",
    "task_drift_per_cycle": "median",
    "singular_steps_per_cycle": "sum",
    "secondary_error_initial": "median",
    "secondary_error_final": "median",
    "secondary_error_max": "max",
}

#: Tracking columns only a controller with a secondary task produces (controller=task_priority).
SECONDARY_TASK_COLUMNS: tuple[str, ...] = (
    "secondary_error_initial",
    "secondary_error_final",
    "secondary_error_max",
)


def objective_names(task: str, *, secondary_task: bool = True) -> tuple[str, ...]:
    """The columns of a ``task`` job that ``objective`` may name (a tracking job's secondary
    error columns only if its controller has a secondary task)."""
    if task == "workspace":
        return WORKSPACE_OBJECTIVES
    return tuple(
        name for name in TRACKING_AGGREGATES if secondary_task or name not in SECONDARY_TASK_COLUMNS
    )


def check_objective(name: str, task: str, *, secondary_task: bool = True) -> str:
    """``name`` if a ``task`` job has that column; else :class:`runner.errors.ConfigError`,
    one line naming ``objective`` and the allowed names."""
    allowed = objective_names(task, secondary_task=secondary_task)
    require(
        name not in SECONDARY_TASK_COLUMNS or name in allowed,
        f"objective: {name!r} needs a controller with a secondary task "
        f"(controller=task_priority); allowed here: {', '.join(allowed)}",
    )
    require(
        name in allowed,
        f"objective: {name!r} is not a column of a {task} job's summary; allowed: "
        f"{', '.join(allowed)}",
    )
    return name


def describe(name: str, task: str) -> str:
    """``"gci"`` or ``"error_final (median over rollouts)"``: what the objective's value is."""
    if task == "workspace":
        return name
    return f"{name} ({TRACKING_AGGREGATES[name]} over rollouts)"


def _reduce(kind: str) -> Callable[[np.ndarray], float]:
    import numpy as np

    return {
        "median": np.median,
        "max": np.max,
        "min": np.min,
        "sum": np.sum,
        "mean": np.mean,
    }[kind]


def objective_value(summary: pd.DataFrame, name: str, task: str) -> float:
    """The value of the objective ``name`` of a ``task`` job whose summary is ``summary``
    (before or after its config columns are added); NaN if the column has no value."""
    import numpy as np

    column = summary[name].to_numpy(dtype=float, na_value=np.nan)
    if task == "workspace":
        return float(column[0])
    present = column[~np.isnan(column)]
    if present.size == 0:
        return float("nan")
    return float(_reduce(TRACKING_AGGREGATES[name])(present))
