"""``task=tracking``: a path followed by a controller from ``sim.rollouts`` starts at once.

The computation is :func:`runner.tasks.tracking.compute`; its result is written as
``timeseries.parquet``, ``run.rrd`` and a summary of one row per rollout
(:mod:`runner.writers.tracking_tables`, :mod:`runner.writers.tracking_view`).

The objective of a tracking job is one number over its rollouts: each column has its own
aggregate (:attr:`TrackingTask.objectives`), by what the column measures — a typical error is
the median (one bad start does not decide the design), a largest value the largest, a smallest
value the smallest, a count of steps the total, a mean the mean (every rollout has the same
number of samples). Rollouts where a column is null (no complete cycle) are left out; a column
null in every rollout has no value, and the job's trial fails.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np
from omegaconf import DictConfig, OmegaConf

from manip.compiled import supports
from manip.errors import ManipError
from manip.pose_tracking import (
    ConstantOrientation,
    Orientation,
    PoseTask,
    TangentOrientation,
    check_pose_arm,
    check_pose_path,
)
from manip.trajectories import check_in_workspace
from runner.build import (
    build_arm,
    build_metric,
    build_task_space,
    check_fits,
    frozen_config_columns,
)
from runner.config.controllers import CONTROLLER_OPTIONS, ControllerConfig
from runner.config.schema import RecordingConfig, SimConfig
from runner.config.trajectories import TRAJECTORY_OPTIONS
from runner.errors import ConfigError, require
from runner.kinds.base import TASKS, Aggregate, JobFiles, TaskKind
from runner.memory import Estimate, total_estimate
from runner.specs import RecordingSpec, SimSpec, TrackingSpec
from runner.writers.tables import TIMESERIES

if TYPE_CHECKING:
    import logging

    import pandas as pd

#: Tracking columns only a controller with a secondary task produces (controller=task_priority).
SECONDARY_TASK_COLUMNS: tuple[str, ...] = (
    "secondary_error_initial",
    "secondary_error_final",
    "secondary_error_max",
)
#: Tracking columns only a task_space=pose job has.
POSE_TRACKING_COLUMNS: tuple[str, ...] = (
    "orientation_error_final",
    "orientation_error_max",
    "orientation_drift_per_cycle",
)


class TrackingTask(TaskKind):
    """A path followed by a controller from many starts; the objective aggregates a column of
    its summary over the rollouts."""

    name = "tracking"
    description = "a trajectory followed by a controller from many initial configurations"
    config_nodes = (
        "task",
        "objective",
        "arm",
        "metric",
        "trajectory",
        "controller",
        "sim",
        "recording",
        "seed",
    )
    config_schemas: ClassVar[dict[str, type]] = {"sim": SimConfig, "recording": RecordingConfig}
    default_objective = "error_final"
    objectives: ClassVar[dict[str, Aggregate]] = {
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
        "orientation_error_final": "median",
        "orientation_error_max": "max",
        "orientation_drift_per_cycle": "median",
    }
    long_table = TIMESERIES

    def objective_names(self, *, secondary_task: bool = True) -> tuple[str, ...]:
        """The columns; the secondary error's only if the controller has a secondary task."""
        return tuple(
            name for name in self.objectives if secondary_task or name not in SECONDARY_TASK_COLUMNS
        )

    def check_objective_of_sweep(self, config: DictConfig, swept: set[str]) -> str:
        """A sweep over controllers allows the columns any controller produces."""
        secondary = any(key.startswith("controller") for key in swept)
        name = config.controller.get("name")
        if not secondary and name in CONTROLLER_OPTIONS.registry:
            secondary = CONTROLLER_OPTIONS.schema(name).has_secondary_task
        return self.check_objective(str(config.objective), secondary_task=secondary)

    def check_objective(self, name: str, *, secondary_task: bool = True) -> str:
        allowed = self.objective_names(secondary_task=secondary_task)
        require(
            name not in SECONDARY_TASK_COLUMNS or name in allowed,
            f"objective: {name!r} needs a controller with a secondary task "
            f"(controller=task_priority); allowed here: {', '.join(allowed)}",
        )
        return super().check_objective(name, secondary_task=secondary_task)

    def build(self, cfg: DictConfig) -> TrackingSpec:
        controller_config = CONTROLLER_OPTIONS.instantiate(cfg.controller)
        objective = self.check_objective(
            str(cfg.objective), secondary_task=controller_config.has_secondary_task
        )
        arm = build_arm(cfg.arm)
        pose = str(getattr(cfg.task_space, "value", cfg.task_space)) == "pose"
        trajectory_config = TRAJECTORY_OPTIONS.instantiate(cfg.trajectory)
        orientation = build_orientation(trajectory_config.orientation, pose=pose)
        require(
            pose or objective not in POSE_TRACKING_COLUMNS,
            f"objective: {objective!r} is a column of task_space=pose jobs only; allowed here: "
            + ", ".join(n for n in self.objective_names() if n not in POSE_TRACKING_COLUMNS),
        )
        if pose:
            check_fits(check_pose_arm, arm)
        metric = build_metric(cfg.metric)
        recording = build_recording(cfg.recording)
        sim = build_sim(cfg.sim, controller_config)
        # An offset beyond a half turn wraps a revolute joint round; a prismatic one's is a
        # length, at most the arm's reach.
        largest_offset = max(np.pi, arm.reach)
        require(
            sim.initial_error <= largest_offset,
            f"sim.initial_error: {sim.initial_error} must be <= {largest_offset:.4g} (a half "
            f"turn, or the reach of arm {arm.name} for a prismatic joint)",
        )
        controller = controller_config.build(arm)
        check_fits(lambda a: controller.check_task(a, 3 if pose else 2), arm)
        kernel_task = PoseTask(orientation) if orientation is not None and pose else None
        require(
            sim.engine != "compiled" or supports(arm, controller, sim.integrator, kernel_task),
            f"sim.engine: no compiled kernel for controller {type(controller).__name__} with "
            f"sim.integrator={sim.integrator}{' under task_space=pose' if pose else ''}; "
            "allowed: auto or reference",
        )  # fmt: skip
        trajectory = trajectory_config.build(arm)
        elbow = controller_config.reference_elbow or sim.elbow
        try:
            check_in_workspace(arm, trajectory, sim.duration, elbow=elbow)
        except ManipError as error:
            raise ConfigError(
                f"{error}; move it with trajectory.center and the path's size keys "
                "(trajectory.size, trajectory.radius / radii)"
            ) from None
        pose_task = None
        if pose:
            assert orientation is not None
            try:  # before characteristic_length=auto, which takes a second or two
                check_pose_path(arm, trajectory, PoseTask(orientation), sim.duration, elbow)
            except ManipError as error:
                raise ConfigError(str(error)) from None
        task_space = build_task_space(cfg, arm)  # rejects the pose keys on a position job
        if pose:
            assert orientation is not None and task_space.characteristic_length is not None
            pose_task = PoseTask(orientation, task_space.characteristic_length)
        return TrackingSpec(
            arm=arm,
            metric=metric,
            trajectory=trajectory,
            controller=controller,
            sim=sim,
            recording=recording,
            seed=int(cfg.seed),
            config=frozen_config_columns(cfg, self.config_nodes),
            objective=objective,
            task_space=task_space,
            pose_task=pose_task,
        )

    def memory(self, spec: TrackingSpec) -> Estimate:
        """``R (400 + 300 n)`` for the rollouts simulated together (their state, the
        controller's temporaries of one step, the summary table) plus ``S K (180 + 120 n)`` for
        the series of the ``S`` recorded rollouts, ``K`` samples each (kept, made into the
        time-series table, and recorded), plus ``A K (400 + 16 (n + 1))`` for the arms and
        manipulability ellipses of the ``A`` animated rollouts (``recording.max_rollouts``)."""
        n, rollouts = spec.arm.dof, spec.sim.rollouts
        recording = spec.recording
        samples = round(spec.sim.duration / spec.sim.dt) // recording.decimation + 1
        limits = [recording.timeseries_rollouts, recording.max_rollouts]
        recorded = rollouts if None in limits else min(rollouts, sum(limits))  # type: ignore[arg-type]
        shown = min(rollouts, recording.max_rollouts)
        return total_estimate(
            {
                "sim.rollouts": (
                    rollouts * (400.0 + 300.0 * n),
                    "lower sim.rollouts (or run the starts as several jobs: seed=0,1,...)",
                ),
                "recording.timeseries_rollouts": (
                    recorded * samples * (180.0 + 120.0 * n)
                    + shown * samples * (400.0 + 16.0 * (n + 1)),
                    "lower recording.timeseries_rollouts (null keeps every rollout) or "
                    "recording.max_rollouts, raise recording.decimation, or shorten sim.duration",
                ),
            }
        )

    def run(self, spec: TrackingSpec, files: JobFiles) -> pd.DataFrame:
        from runner.progress import progress_bar
        from runner.tasks.tracking_compiled import compute_by_engine
        from runner.writers import tracking_tables, tracking_view

        with progress_bar(f"simulating {spec.sim.rollouts} rollout(s)", "step") as progress:
            result = compute_by_engine(spec, progress=progress)
        files.append_table(lambda: tracking_tables.timeseries_columns(result))
        files.start_recording(tracking_view.blueprint(result))
        tracking_view.log_tracking(files.recording, result)
        return tracking_tables.summary_frame(result)

    def log_summary(self, summary: pd.DataFrame, log: logging.Logger) -> None:
        row = summary.iloc[0]
        log.info(
            "%d rollout(s): final error median %.3g (max %.3g), %d with singular steps",
            len(summary),
            summary["error_final"].median(),
            summary["error_final"].max(),
            int((summary["singular_steps"] > 0).sum()),
        )
        if "orientation_error_final" in summary:  # task_space=pose
            log.info(
                "final orientation error median %.3g rad (max %.3g), L = %.4g (%s)",
                summary["orientation_error_final"].median(),
                summary["orientation_error_final"].max(),
                row["characteristic_length"],
                row["characteristic_length_source"],
            )
        log.info(
            "objective %s = %.6g", self.describe_objective(row["objective"]), row["objective_value"]
        )


def build_orientation(value: object, *, pose: bool) -> Orientation | None:
    """The tip-angle profile of ``trajectory.orientation`` (:mod:`manip.pose_tracking`): a
    constant in radians, or ``tangent[±offset]``; null under pose is the constant 0. None on a
    position job, where the key must be null."""
    if not pose:
        require(
            value is None,
            f"trajectory.orientation: {value!r} is a task_space=pose key; a position job has no "
            "orientation (set task_space=pose, or leave it null)",
        )
        return None
    if value is None:
        return ConstantOrientation(0.0)
    if isinstance(value, int | float) and not isinstance(value, bool):
        require(
            bool(np.isfinite(value)),
            f"trajectory.orientation: {value!r} must be a finite angle in radians",
        )
        return ConstantOrientation(float(value))
    offset = _tangent_offset(value)
    require(
        offset is not None,
        f"trajectory.orientation: {value!r} must be a tip angle in radians, tangent (the "
        "path's heading) or tangent+<radians> / tangent-<radians>",
    )
    return TangentOrientation(offset)  # type: ignore[arg-type]


def _tangent_offset(value: object) -> float | None:
    """The offset of ``tangent`` (0), ``tangent+0.5``, ``tangent-1.5708``; None for another
    value."""
    if not isinstance(value, str) or not value.startswith("tangent"):
        return None
    rest = value.removeprefix("tangent")
    if rest == "":
        return 0.0
    if rest[0] not in "+-":
        return None
    try:
        offset = float(rest)
    except ValueError:
        return None
    return offset if np.isfinite(offset) else None


def build_sim(sim_cfg: DictConfig, controller: ControllerConfig) -> SimSpec:
    """The simulation settings, and the gain's stability with explicit Euler."""
    sim: SimConfig = OmegaConf.to_object(sim_cfg)  # type: ignore[assignment]
    require(sim.dt > 0, f"sim.dt: {sim.dt} must be > 0 (seconds)")
    require(
        sim.duration >= sim.dt,
        f"sim.duration: {sim.duration} must be >= sim.dt ({sim.dt}) seconds",
    )
    require(
        sim.duration / sim.dt <= 10_000_000,
        f"sim.duration: {sim.duration} / sim.dt {sim.dt} exceeds 1e7 steps",
    )
    require(sim.rollouts >= 1, f"sim.rollouts: {sim.rollouts} must be >= 1")
    require(sim.initial_error >= 0, f"sim.initial_error: {sim.initial_error} must be >= 0")
    require(sim.speed_jump > 0, f"sim.speed_jump: {sim.speed_jump} must be > 0 (rad/s)")
    if sim.integrator.value == "euler":
        require(
            controller.gain * sim.dt < 2.0,
            f"controller.gain: {controller.gain} with sim.dt={sim.dt} gives K*dt="
            f"{controller.gain * sim.dt:.3g}; explicit Euler needs K*dt < 2 "
            "(lower the gain or dt, or use sim.integrator=rk4)",
        )
    elbow = sim.elbow.value if sim.elbow is not None else controller.reference_elbow or "up"
    return SimSpec(
        dt=float(sim.dt),
        duration=float(sim.duration),
        rollouts=int(sim.rollouts),
        integrator=sim.integrator.value,
        initial_error=float(sim.initial_error),
        speed_jump=float(sim.speed_jump),
        elbow=elbow,
        engine=sim.engine.value,
    )


def build_recording(recording_cfg: DictConfig) -> RecordingSpec:
    """What the ``recording`` node keeps of the rollouts, every value checked."""
    recording: RecordingConfig = OmegaConf.to_object(recording_cfg)  # type: ignore[assignment]
    require(
        recording.max_rollouts >= 0,
        f"recording.max_rollouts: {recording.max_rollouts} must be >= 0",
    )
    require(
        recording.timeseries_rollouts is None or recording.timeseries_rollouts >= 1,
        f"recording.timeseries_rollouts: {recording.timeseries_rollouts} must be >= 1 "
        "or null (all rollouts)",
    )
    require(
        recording.decimation >= 1,
        f"recording.decimation: {recording.decimation} must be >= 1 (keep every k-th step)",
    )
    require(
        recording.ellipse_rollouts is None or recording.ellipse_rollouts >= 0,
        f"recording.ellipse_rollouts: {recording.ellipse_rollouts} must be >= 0 "
        "or null (every rollout in run.rrd)",
    )
    return RecordingSpec(
        int(recording.max_rollouts),
        recording.timeseries_rollouts,
        int(recording.decimation),
        recording.ellipse_rollouts,
    )


TASKS.register(TrackingTask.name, TrackingTask())
