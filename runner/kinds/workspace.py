"""``task=workspace``: a metric over the reachable workspace, its ellipses and extrema.

The computation is :func:`runner.tasks.workspace.compute`; its result is written as
``grid.parquet`` (band by band while the grid is computed), ``run.rrd`` and a one-row summary
(:mod:`runner.writers.workspace_tables`, :mod:`runner.writers.workspace_view`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np
from omegaconf import DictConfig, OmegaConf

from manip.arm import Arm
from manip.compiled.selfmotion_plan import KERNEL_METRICS, supports_self_motion
from manip.metrics import METRICS
from manip.selfmotion import SelfMotionBudget, turns_freely
from runner.build import build_arm, build_metric, build_task_space, frozen_config_columns
from runner.config.schema import GridConfig
from runner.errors import require
from runner.kinds.base import TASKS, Aggregate, JobFiles, TaskKind
from runner.memory import Estimate, total_estimate
from runner.specs import GridSpec, WorkspaceSpec
from runner.writers.tables import GRID

if TYPE_CHECKING:
    import logging

    import pandas as pd


class WorkspaceTask(TaskKind):
    """A metric over the reachable workspace of an arm; the objective is a column of its one
    summary row."""

    name = "workspace"
    description = "a metric over the reachable workspace, its ellipses and extrema"
    config_nodes = ("task", "objective", "arm", "metric", "grid")
    config_schemas: ClassVar[dict[str, type]] = {"grid": GridConfig}
    default_objective = "gci"
    objectives: ClassVar[dict[str, Aggregate]] = dict.fromkeys(
        (
            "min",
            "max",
            "mean",
            "median",
            "gci",
            "area",
            "dexterous_fraction",
            "dexterous_area",
        ),
        "value",
    )
    long_table = GRID

    def build(self, cfg: DictConfig) -> WorkspaceSpec:
        objective = self.check_objective(str(cfg.objective))
        arm = build_arm(cfg.arm)
        metric = build_metric(cfg.metric)
        pose = str(cfg.task_space.value) == "pose"
        grid = build_grid(cfg.grid, pose=pose)
        if pose and arm.dof >= 3:  # before the search of characteristic_length=auto
            check_pose_workspace(arm, metric)
        task_space = build_task_space(cfg, arm)
        check_grid_engine(grid.engine, arm, metric, pose=pose)
        return WorkspaceSpec(
            arm=arm,
            metric=metric,
            grid=grid,
            config=frozen_config_columns(cfg, self.config_nodes),
            objective=objective,
            task_space=task_space,
        )

    def memory(self, spec: WorkspaceSpec) -> Estimate:
        """Per task-grid point ``40 + 16 n`` (closed-form IK; the global indices are summed
        block by block, no map) or, for the best over the self-motion (:mod:`manip.selfmotion`),
        ``80 + 36 n`` where the arm may turn as a whole (the search runs once per radius; what
        grows is the grid's configurations, gathered, turned and written) and ``40 + 100 n``
        where a joint limit stops it (a search at every point, each keeping its start, its best
        configuration and its score), plus ``8`` for the isotropy map of the global indices
        unless the metric is the isotropy index; per joint-grid sample ``40 (n + 2)``, plus the
        same ``8``; per node of the sparse ellipse grid ``40 + 100 n``, and ``3 x 1024`` for
        its outline (64 points: computed, batched and encoded); a pose map (task_space=pose)
        ``49 + 8 n`` per point. The search's own arrays are per
        block of points, not per point: in the fixed part. Its budget (``grid.samples``,
        ``grid.starts``, ``grid.refine_steps``) costs time, not memory."""
        arm, grid = spec.arm, spec.grid
        n = arm.dof
        points = grid.resolution**2
        isotropy_map = 0.0 if spec.metric == "isotropy" else 8.0  # the global indices' input
        # The sparse grid's nodes (one extra per side) and, per ellipse, its outline of 64
        # points: computed, batched into line strips and encoded by rerun (about 3 copies).
        ellipse_nodes = float(grid.ellipse_resolution + 2) ** 2
        ellipses = (
            ellipse_nodes * (40.0 + 100.0 * n + 3.0 * 64 * 2 * 8),
            "lower grid.ellipse_resolution",
        )
        if spec.task_space.is_pose:
            # The map's values, configurations, tip angles, ranges and isotropy; a block's
            # (tip angle x elbow) candidates are in the fixed part.
            per_point = 48.0 + 8.0 * n + 1.0
        elif n == 2:
            per_point = 40.0 + 16.0 * n
        elif arm.joints == "R" * n:
            per_point = (80.0 + 36.0 * n if turns_freely(arm) else 40.0 + 100.0 * n) + isotropy_map
        else:  # the joint-space grid, binned into the task grid
            samples = float(grid.joint_resolution) ** n
            return total_estimate(
                {
                    "grid.joint_resolution": (
                        samples * (40.0 * (n + 2) + isotropy_map),
                        f"lower grid.joint_resolution ({n} joints: its {n}th power of samples)",
                    ),
                    "grid.resolution": (points * 24.0, "lower grid.resolution"),
                    "grid.ellipse_resolution": ellipses,
                }
            )
        return total_estimate(
            {
                "grid.resolution": (points * per_point, "lower grid.resolution"),
                "grid.ellipse_resolution": ellipses,
            }
        )

    def run(self, spec: WorkspaceSpec, files: JobFiles) -> pd.DataFrame:
        import pandas as pd

        from runner.progress import progress_bar
        from runner.tasks.workspace import compute
        from runner.writers import workspace_tables, workspace_view

        grid_table = workspace_tables.GridTable(files.append_table, spec.metric)
        with progress_bar(f"{spec.metric} grid", "pt") as progress:
            # grid.parquet goes out band by band while the rest of the grid is computed.
            result = compute(spec, progress=progress, rows_done=grid_table.rows_done)
        grid_table.finish(result)
        files.start_recording(workspace_view.blueprint(result))
        workspace_view.log_workspace(files.recording, result)
        return pd.DataFrame([workspace_tables.summary_row(result)])

    def log_summary(self, summary: pd.DataFrame, log: logging.Logger) -> None:
        row = summary.iloc[0]
        log.info(
            "%s %s: min %.4g at (%.3g, %.3g), max %.4g at (%.3g, %.3g), mean %.4g",
            row["arm"],
            row["metric"],
            row["min"],
            row["argmin_x"],
            row["argmin_y"],
            row["max"],
            row["argmax_x"],
            row["argmax_y"],
            row["mean"],
        )
        log.info(
            "gci %.4g, area %.4g, %.1f %% of it with isotropy >= %g; objective %s = %.6g",
            row["gci"],
            row["area"],
            100.0 * row["dexterous_fraction"],
            row["grid.dexterous_threshold"],
            row["objective"],
            row["objective_value"],
        )


def build_grid(grid_cfg: DictConfig, *, pose: bool = False) -> GridSpec:
    """The workspace grids of the ``grid`` node, every value checked; ``pose``: whether the
    job's ``task_space`` is pose (``grid.orientation`` is a pose key)."""
    grid: GridConfig = OmegaConf.to_object(grid_cfg)  # type: ignore[assignment]
    orientation = build_orientation(grid.orientation, pose=pose)
    require(
        4 <= grid.orientation_samples <= 10_000,
        f"grid.orientation_samples: {grid.orientation_samples} must be in [4, 10000] tip "
        "angles per point",
    )
    require(
        1 <= grid.pose_samples <= 10_000,
        f"grid.pose_samples: {grid.pose_samples} must be in [1, 10000] self-motion samples per "
        "tip angle",
    )
    require(
        2 <= grid.resolution <= 10_000,
        f"grid.resolution: {grid.resolution} must be in [2, 10000] points per axis",
    )
    require(
        2 <= grid.joint_resolution <= 1_000,
        f"grid.joint_resolution: {grid.joint_resolution} must be in [2, 1000] samples per joint",
    )
    require(
        1 <= grid.ellipse_resolution <= 1_000,
        f"grid.ellipse_resolution: {grid.ellipse_resolution} must be in [1, 1000] ellipses per "
        "axis",
    )
    require(grid.ellipse_scale > 0, f"grid.ellipse_scale: {grid.ellipse_scale} must be > 0")
    require(
        0 < grid.dexterous_threshold <= 1,
        f"grid.dexterous_threshold: {grid.dexterous_threshold} must be in (0, 1] "
        "(an isotropy index)",
    )
    require(
        1 <= grid.samples <= 1_000_000,
        f"grid.samples: {grid.samples} must be in [1, 1000000] distal samples per point",
    )
    require(
        1 <= grid.starts <= min(64, 2 * grid.samples),
        f"grid.starts: {grid.starts} must be in [1, {min(64, 2 * grid.samples)}] starts per "
        f"point (at most 64 and 2 x grid.samples, the samples' two branches)",
    )
    require(
        0 <= grid.refine_steps <= 10_000,
        f"grid.refine_steps: {grid.refine_steps} must be in [0, 10000] ascent steps",
    )
    return GridSpec(
        resolution=int(grid.resolution),
        joint_resolution=int(grid.joint_resolution),
        elbow=grid.elbow.value,
        ellipse_resolution=int(grid.ellipse_resolution),
        ellipse_scale=float(grid.ellipse_scale),
        dexterous_threshold=float(grid.dexterous_threshold),
        self_motion=SelfMotionBudget(int(grid.samples), int(grid.starts), int(grid.refine_steps)),
        orientation=orientation,
        orientation_samples=int(grid.orientation_samples),
        pose_samples=int(grid.pose_samples),
        engine=grid.engine.value,
    )


def check_grid_engine(engine: str, arm: Arm, metric: str, *, pose: bool) -> None:
    """``grid.engine=compiled`` needs a job whose map is the self-motion search and a kernel
    that fits its arm and metric (:func:`manip.compiled.selfmotion_plan.supports_self_motion`)."""
    if engine != "compiled":
        return
    searched = not pose and arm.dof >= 3 and arm.joints == "R" * arm.dof
    require(
        searched and supports_self_motion(arm, metric),
        f"grid.engine: compiled has a kernel for the self-motion search of redundant revolute "
        f"arms only (task_space=position, metrics {', '.join(KERNEL_METRICS)}, no limits in "
        f"absolute angles, at most 129 joints), not arm {arm.joints} with metric {metric}; "
        "allowed: auto or reference",
    )


def build_orientation(value: object, *, pose: bool) -> float | None:
    """``grid.orientation``: ``None`` (best over orientations) or a tip angle in ``(−π, π]``."""
    if not pose:
        require(
            value is None,
            f"grid.orientation: {value!r} is a task_space=pose key; a position job has no "
            "orientation (set task_space=pose, or leave it null)",
        )
        return None
    if value is None or value == "best":
        return None
    number = isinstance(value, int | float) and not isinstance(value, bool)
    require(
        number and bool(np.isfinite(value)) and -np.pi < value <= np.pi,  # type: ignore[operator]
        f"grid.orientation: {value!r} must be best or a tip angle in (-pi, pi] radians",
    )
    return float(value)  # type: ignore[arg-type]


def check_pose_workspace(arm: Arm, metric: str) -> None:
    """What a pose map supports: chains of revolute joints (RRR square, RRRR+ by sampling the
    self-motion) and metrics of singular values."""
    require(
        arm.joints == "R" * arm.dof,
        f"arm.joints: a task_space=pose workspace maps chains of revolute joints (RRR, RRRR, "
        f"...) so far; arm {arm.name or arm.joints} is {arm.joints}",
    )
    require(
        METRICS[metric].of_singular_values is not None,
        f"metric: {metric!r} is defined for position Jacobians only; under task_space=pose "
        f"allowed: {', '.join(name for name, m in METRICS.items() if m.of_singular_values)}",
    )


TASKS.register(WorkspaceTask.name, WorkspaceTask())
