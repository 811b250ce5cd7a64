"""From a composed config to manip objects, with every value check done before any work.

Hydra and the schemas in :mod:`runner.schema` have already checked types and keys; what
is left needs values: positive lengths, ``dt > 0``, a path inside the workspace, a
controller that fits the arm. Each check raises :class:`ConfigError` whose message starts
with the key and says what is allowed, e.g. ``sim.dt: -0.1 must be > 0``.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from manip.arm import REVOLUTE_LIMITS, Arm
from manip.controllers import (
    Augmented,
    Controller,
    DampedLeastSquares,
    JointSpace,
    NullSpace,
    Pseudoinverse,
    TaskSpace,
)
from manip.errors import ManipError
from manip.trajectories import Ellipse, Figure8, Line, Trajectory, check_in_workspace
from runner.schema import ManipConfig


class ConfigError(ManipError):
    """A config value outside what is allowed; the message starts with the key."""


def plain(value: Any) -> Any:
    """A config value as plain Python (Enums as their value, containers as lists/dicts)."""
    if isinstance(value, DictConfig) or OmegaConf.is_list(value):
        return plain(OmegaConf.to_container(value, resolve=True, enum_to_str=True))
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


@dataclass(frozen=True)
class Job:
    """Everything a job needs, built and checked."""

    task: str
    arm: Arm
    metric: str
    trajectory: Trajectory | None
    controller: Controller | None


def build_arm(cfg: DictConfig) -> Arm:
    arm_cfg = cfg.arm
    joints = str(arm_cfg.joints).upper()
    lengths = [float(v) for v in arm_cfg.lengths]
    _require(
        bool(joints) and not set(joints) - {"R", "P"},
        f"arm.joints: {arm_cfg.joints!r} must be a string of R and P (e.g. RR, RP, RRR)",
    )
    _require(
        len(lengths) == len(joints),
        f"arm.lengths: {lengths} has {len(lengths)} values; arm.joints={joints} needs "
        f"{len(joints)} (one per joint)",
    )
    _require(
        all(np.isfinite(v) and v >= 0.0 for v in lengths),
        f"arm.lengths: {lengths} must be finite and >= 0",
    )
    raw_limits = plain(arm_cfg.limits)
    if raw_limits is None:
        raw_limits = [None] * len(joints)
    _require(
        isinstance(raw_limits, list) and len(raw_limits) == len(joints),
        f"arm.limits: {raw_limits} must be null or one [lower, upper] (or null) per joint "
        f"({len(joints)})",
    )
    limits = []
    for i, (joint, pair) in enumerate(zip(joints, raw_limits, strict=True)):
        if pair is None:
            _require(
                joint == "R",
                f"arm.limits[{i}]: the prismatic joint {i + 1} needs [lower, upper] limits",
            )
            limits.append(REVOLUTE_LIMITS)
            continue
        _require(
            isinstance(pair, list) and len(pair) == 2,
            f"arm.limits[{i}]: {pair} must be [lower, upper]",
        )
        lower, upper = float(pair[0]), float(pair[1])
        _require(lower < upper, f"arm.limits[{i}]: {pair} must have lower < upper")
        limits.append((lower, upper))
    try:
        arm = Arm(
            joints,
            tuple(lengths),
            limits=tuple(limits),
            angle_convention=plain(arm_cfg.angle_convention),
            name=str(arm_cfg.name),
        )
    except ManipError as error:
        raise ConfigError(str(error)) from None
    _require(
        arm.reach > 0.0,
        f"arm.lengths: {lengths} with arm.limits {raw_limits} reach nothing; "
        "at least one link or extension must be > 0",
    )
    return arm


def build_trajectory(cfg: DictConfig, arm: Arm) -> Trajectory:
    """The configured path, placed in the arm's annulus where the config leaves it open."""
    traj = cfg.trajectory
    name = plain(traj.name)
    _require(traj.period > 0, f"trajectory.period: {traj.period} must be > 0 (seconds)")
    _require(0 < traj.size < 1, f"trajectory.size: {traj.size} must be in (0, 1)")
    _require(traj.aspect > 0, f"trajectory.aspect: {traj.aspect} must be > 0")
    inner, outer = arm.radial_range
    half_width = 0.5 * (outer - inner)
    if traj.center is None:
        center = (0.5 * (inner + outer), 0.0)
    else:
        _require(len(traj.center) == 2, f"trajectory.center: {list(traj.center)} must be [x, y]")
        center = (float(traj.center[0]), float(traj.center[1]))
    if traj.radii is None:
        radii = (traj.size * half_width, traj.size * half_width * traj.aspect)
    else:
        radii = tuple(float(r) for r in traj.radii)
        _require(
            len(radii) == 2 and min(radii) > 0,
            f"trajectory.radii: {list(traj.radii)} must be [rx, ry], both > 0",
        )
    if name == "line":
        start = (center[0], center[1] - radii[0]) if traj.start is None else tuple(traj.start)
        end = (center[0], center[1] + radii[0]) if traj.end is None else tuple(traj.end)
        _require(len(start) == 2, f"trajectory.start: {list(start)} must be [x, y]")
        _require(len(end) == 2, f"trajectory.end: {list(end)} must be [x, y]")
        _require(not np.allclose(start, end), "trajectory.end: must differ from trajectory.start")
        trajectory: Trajectory = Line(start, end, traj.period, traj.phase)  # type: ignore[arg-type]
    elif name == "figure8":
        trajectory = Figure8(center, radii, traj.rotation, traj.period, traj.phase)  # type: ignore[arg-type]
    else:
        if name == "circle":
            radii = (radii[0], radii[0]) if traj.radii is None else radii
        trajectory = Ellipse(center, radii, traj.rotation, traj.period, traj.phase)  # type: ignore[arg-type]
    elbow = plain(cfg.controller.elbow)
    try:
        check_in_workspace(arm, trajectory, cfg.sim.duration, elbow=elbow)
    except ManipError as error:
        raise ConfigError(
            f"{error}; move it with trajectory.center / trajectory.radii (or trajectory.size)"
        ) from None
    return trajectory


def build_controller(cfg: DictConfig, arm: Arm) -> Controller:
    ctrl = cfg.controller
    name = plain(ctrl.name)
    _require(ctrl.gain >= 0, f"controller.gain: {ctrl.gain} must be >= 0 (1/s)")
    _require(
        ctrl.singular_tolerance > 0,
        f"controller.singular_tolerance: {ctrl.singular_tolerance} must be > 0",
    )
    if plain(cfg.sim.integrator) == "euler":
        _require(
            ctrl.gain * cfg.sim.dt < 2.0,
            f"controller.gain: {ctrl.gain} with sim.dt={cfg.sim.dt} gives K*dt="
            f"{ctrl.gain * cfg.sim.dt:.3g}; explicit Euler needs K*dt < 2 "
            "(lower the gain or dt, or use sim.integrator=rk4)",
        )
    common = {"gain": float(ctrl.gain), "singular_tolerance": float(ctrl.singular_tolerance)}
    if name == "joint_space":
        controller: Controller = JointSpace(**common, elbow=plain(ctrl.elbow))
    elif name == "task_space":
        controller = TaskSpace(**common)
    elif name == "pseudoinverse":
        controller = Pseudoinverse(**common)
    elif name == "dls":
        _require(ctrl.damping > 0, f"controller.damping: {ctrl.damping} must be > 0")
        controller = DampedLeastSquares(**common, damping=float(ctrl.damping))
    elif name == "nullspace":
        _require(
            ctrl.potential_gain >= 0,
            f"controller.potential_gain: {ctrl.potential_gain} must be >= 0",
        )
        weights = None if ctrl.weights is None else tuple(float(w) for w in ctrl.weights)
        controller = NullSpace(**common, potential_gain=float(ctrl.potential_gain), weights=weights)
    else:
        rows = plain(ctrl.constraint)
        _require(
            len(rows) > 0
            and all(
                isinstance(row, list)
                and len(row) == arm.dof
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in row)
                for row in rows
            ),
            f"controller.constraint: {rows} must be rows of {arm.dof} numbers "
            f"(one per joint of arm {arm.name})",
        )
        controller = Augmented(**common, constraint=tuple(tuple(row) for row in rows))
        if len(rows) + 2 == arm.dof:
            _check_not_always_singular(arm, np.asarray(rows, dtype=float), rows)
    try:
        controller.check(arm)
    except ManipError as error:
        raise ConfigError(str(error)) from None
    return controller


def _check_not_always_singular(arm: Arm, rows: np.ndarray, shown: list) -> None:
    """Reject constraint rows that make ``[J; C]`` singular at every configuration.

    That happens when a row lies in the row space of ``J`` identically (e.g. a combination
    of the task rows). Checked on a fixed sample over the joint limits.
    """
    lower = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    upper = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    q = np.random.default_rng(0).uniform(lower, upper, size=(64, arm.dof))
    jacobian = arm.jacobian(q)
    augmented = np.concatenate([jacobian, np.broadcast_to(rows, (64, *rows.shape))], axis=-2)
    sigma = np.linalg.svd(augmented, compute_uv=False)
    _require(
        bool(np.any(sigma[:, -1] > 1e-9 * sigma[:, 0])),
        f"controller.constraint: {shown} is parallel to the task rows; [J; C] is singular "
        "at every configuration",
    )


def check_known_keys(cfg: DictConfig, schema: type = ManipConfig, prefix: str = "") -> None:
    """Reject keys the schema does not have, including ones added with ``+key=value``.

    Hydra rejects ``arm.foo=1`` on its own but lets ``+arm.foo=1`` through; a typo there
    would silently run a different experiment than the one asked for.
    """
    hints = typing.get_type_hints(schema)
    allowed = {f.name for f in dataclasses.fields(schema)}
    for key in cfg:
        if prefix == "" and key == "hydra":
            continue
        _require(
            key in allowed,
            f"{prefix}{key}: unknown key; {prefix.rstrip('.') or 'the config'} has "
            f"{', '.join(sorted(allowed))}",
        )
        if dataclasses.is_dataclass(hints[key]) and isinstance(cfg[key], DictConfig):
            check_known_keys(cfg[key], hints[key], f"{prefix}{key}.")


def build_job(cfg: DictConfig) -> Job:
    """Check every value the job will use and build its objects; raises :class:`ConfigError`."""
    check_known_keys(cfg)
    task = plain(cfg.task.name)
    arm = build_arm(cfg)
    grid = cfg.grid
    _require(
        2 <= grid.resolution <= 10_000,
        f"grid.resolution: {grid.resolution} must be in [2, 10000] points per axis",
    )
    _require(
        2 <= grid.joint_resolution <= 1_000,
        f"grid.joint_resolution: {grid.joint_resolution} must be in [2, 1000] samples per joint",
    )
    _require(
        grid.ellipse_resolution >= 1,
        f"grid.ellipse_resolution: {grid.ellipse_resolution} must be >= 1",
    )
    _require(grid.ellipse_scale > 0, f"grid.ellipse_scale: {grid.ellipse_scale} must be > 0")
    _require(
        cfg.recording.max_rollouts >= 0,
        f"recording.max_rollouts: {cfg.recording.max_rollouts} must be >= 0",
    )
    _require(
        cfg.recording.timeseries_rollouts is None or cfg.recording.timeseries_rollouts >= 1,
        f"recording.timeseries_rollouts: {cfg.recording.timeseries_rollouts} must be >= 1 "
        "or null (all rollouts)",
    )
    if task == "workspace":
        return Job(task, arm, plain(cfg.metric.name), None, None)
    sim = cfg.sim
    _require(sim.dt > 0, f"sim.dt: {sim.dt} must be > 0 (seconds)")
    _require(
        sim.duration >= sim.dt,
        f"sim.duration: {sim.duration} must be >= sim.dt ({sim.dt}) seconds",
    )
    _require(
        sim.duration / sim.dt <= 10_000_000,
        f"sim.duration: {sim.duration} / sim.dt {sim.dt} exceeds 1e7 steps",
    )
    _require(sim.rollouts >= 1, f"sim.rollouts: {sim.rollouts} must be >= 1")
    _require(sim.initial_error >= 0, f"sim.initial_error: {sim.initial_error} must be >= 0")
    _require(sim.speed_jump > 0, f"sim.speed_jump: {sim.speed_jump} must be > 0 (rad/s)")
    controller = build_controller(cfg, arm)
    trajectory = build_trajectory(cfg, arm)
    return Job(task, arm, plain(cfg.metric.name), trajectory, controller)
