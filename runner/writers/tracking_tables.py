"""A tracking result as tables (its recording: :mod:`runner.writers.tracking_view`).

- :func:`summary_frame` — ``summary.parquet``: one row per rollout (before the config columns);
- :func:`timeseries_columns` — ``timeseries.parquet``: every step of the chosen rollouts.

Which rollouts get full series (:func:`runner.tasks.tracking.chosen_rollouts`): the worst, the
best, then the first few — every rollout's outcome is in the summary.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd

from runner.tasks.tracking import TrackingResult


def summary_frame(result: TrackingResult) -> pd.DataFrame:
    """One row per rollout: its status, statistics, start and the path as placed."""
    spec = result.spec
    count = len(result.q_initial)
    return pd.DataFrame(
        {
            "task": "tracking",
            "rollout": np.arange(count),
            "status": result.status,
            "error": None,  # NA: not set; a failed job's row says why
            "arm": spec.arm.name,
            "metric": spec.metric,
            "engine": result.engine,
            **spec.task_space.summary_columns(),  # none under position
            **_summary_statistics(result.statistics),
            **{f"q{i + 1}_initial": result.q_initial[:, i] for i in range(spec.arm.dof)},
            # The path as placed (centre and radii are derived from the arm when null).
            "path": json.dumps(
                {"kind": type(spec.trajectory).__name__, **dataclasses.asdict(spec.trajectory)}
            ),
            "in_timeseries": np.isin(np.arange(count), result.in_timeseries),
        }
    )


def _summary_statistics(statistics: dict[str, np.ndarray]) -> dict[str, object]:
    """The statistics as summary columns: a count that may be null is a nullable integer."""
    columns: dict[str, object] = dict(statistics)
    # NaN (no complete cycle) becomes <NA>.
    columns["singular_steps_per_cycle"] = pd.array(
        statistics["singular_steps_per_cycle"], dtype="Int64"
    )
    return columns


def timeseries_columns(result: TrackingResult) -> dict[str, np.ndarray]:
    """``timeseries.parquet``'s columns for the rollouts ``result.in_timeseries``,
    rollout-major (one rollout's rows are contiguous)."""
    recorded = result.recorded
    columns = [recorded.column(r) for r in result.in_timeseries]
    states = recorded.states
    samples = len(states.t)
    dof = result.spec.arm.dof
    metric = result.spec.metric

    def long(values: np.ndarray) -> np.ndarray:
        """``(T, R)`` → the chosen rollouts' samples one after another, ``(C T,)``."""
        # One copy from the rollout-major view, whichever layout the engine recorded in; a
        # column of several components is gathered one component at a time (component_longs)
        # so that every table column comes out contiguous, not as a strided view to copy again.
        return np.swapaxes(values, 0, 1)[columns].reshape(-1)

    def component_longs(values: np.ndarray) -> list[np.ndarray]:
        """``(T, R, c)`` → ``c`` long columns."""
        return [long(values[..., i]) for i in range(values.shape[-1])]

    table = {
        "rollout": np.repeat(np.asarray(result.in_timeseries, dtype=np.int32), samples),
        "step": np.tile(recorded.steps.astype(np.int32), len(columns)),
        "t": np.tile(states.t, len(columns)),
    }
    q_long, qdot_long = component_longs(states.q), component_longs(states.qdot)
    for i in range(dof):
        table[f"q{i + 1}"] = q_long[i]
    for i in range(dof):
        table[f"qdot{i + 1}"] = qdot_long[i]
    x_long, xd_long = component_longs(states.x), component_longs(states.x_desired)
    e_long = component_longs(states.error)
    table.update(
        {
            "x": x_long[0],
            "y": x_long[1],
            "x_d": xd_long[0],
            "y_d": xd_long[1],
            "error": long(recorded.error_norm),
            "error_x": e_long[0],
            "error_y": e_long[1],
            # metric=sigma_min is the position Jacobian's; "sigma_min" is the controller's
            # (of [J; C] for the augmented one), so the metric gets its own column name.
            (metric if metric != "sigma_min" else "metric_sigma_min"): long(recorded.metric),
            "yoshikawa": long(recorded.derived["yoshikawa"]),  # the same as the metric's, if so
            "sigma_min": long(states.sigma_min),
            "singular": long(states.singular),
            "near_singular": long(states.near_singular),
            "speed_jump": long(states.speed_jump),
            "at_limit": long(recorded.derived["at_limit"]),
        }
    )
    if states.secondary_error is not None:
        table["secondary_error"] = long(states.secondary_error)
    if states.orientation is not None:  # task_space=pose
        assert states.orientation_desired is not None and states.orientation_error is not None
        table["phi"] = long(states.orientation)
        table["phi_d"] = long(states.orientation_desired)
        table["error_phi"] = long(states.orientation_error)
    return table
