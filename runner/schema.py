"""Structured-config schemas: the types and the keys every config must have.

The root schema ``manip_schema`` is stored at the root of Hydra's ConfigStore (not in a
config group, so ``--help`` does not list it as an option) and is the first entry of
``conf/config.yaml``'s defaults. Every group option (``conf/arm/rr.yaml``, ...) merges into a
typed node, so Hydra itself rejects a wrong type (``arm.lengths=abc``), an unknown key
(``arm.foo=1``) or an unknown option (``arm=xyz``) before any job starts. Groups whose
options differ in what they use (controllers, trajectories) share one schema with every key;
each option reads the keys it needs (see the option's YAML).

Value checks that need more than a type (positive lengths, a path inside the workspace, ...)
live in :mod:`runner.build`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING


class Task(Enum):
    workspace = "workspace"
    tracking = "tracking"


class AngleConvention(Enum):
    relative = "relative"
    absolute = "absolute"


class Elbow(Enum):
    up = "up"
    down = "down"


class Integrator(Enum):
    euler = "euler"
    rk4 = "rk4"


class MetricName(Enum):
    isotropy = "isotropy"
    yoshikawa = "yoshikawa"
    condition = "condition"
    sigma_min = "sigma_min"


class ControllerName(Enum):
    joint_space = "joint_space"
    task_space = "task_space"
    pseudoinverse = "pseudoinverse"
    augmented = "augmented"
    nullspace = "nullspace"
    dls = "dls"


class TrajectoryName(Enum):
    circle = "circle"
    ellipse = "ellipse"
    line = "line"
    figure8 = "figure8"


@dataclass
class TaskConfig:
    name: Task = MISSING


@dataclass
class ArmConfig:
    name: str = MISSING
    #: one letter per joint, base first: "RR", "RP", "RRR", ...
    joints: str = MISSING
    #: link length after each joint (a prismatic joint's link is added to its extension)
    lengths: list[float] = MISSING
    #: [lower, upper] per joint; null (for the whole list or one joint) = a full turn
    limits: list[Any] | None = None
    angle_convention: AngleConvention = AngleConvention.relative


@dataclass
class MetricConfig:
    name: MetricName = MISSING


@dataclass
class TrajectoryConfig:
    name: TrajectoryName = MISSING
    #: centre [x, y]; null = on the +x axis at the middle of the arm's reachable annulus
    center: list[float] | None = None
    #: [rx, ry]; null = size * (half-width of the annulus) * [1, aspect]
    radii: list[float] | None = None
    #: path size relative to the half-width of the reachable annulus (0, 1)
    size: float = 0.5
    #: ry / rx when radii is null (ellipse, figure8)
    aspect: float = 1.0
    #: rotation of the path about its centre, radians
    rotation: float = 0.0
    #: seconds per cycle
    period: float = 10.0
    #: phase at t = 0, radians
    phase: float = 0.0
    #: line end points; null = a segment through the centre along y of half-length rx
    start: list[float] | None = None
    end: list[float] | None = None


@dataclass
class ControllerConfig:
    name: ControllerName = MISSING
    #: K in qdot = ... + K e (1/s); 0 gives the open loop
    gain: float = 5.0
    #: sigma_min below which a step is flagged and damped instead of inverted exactly
    singular_tolerance: float = 1e-3
    #: dls: lambda
    damping: float = 0.05
    #: nullspace: k0 in -(I - J+J) k0 grad V
    potential_gain: float = 1.0
    #: nullspace: k_i in V = sum k_i/2 q_i^2; null = all ones
    weights: list[float] | None = None
    #: augmented: rows c of the extra task c . qdot = 0, one number per joint
    #: (list[Any]: OmegaConf does not convert ints inside nested lists; runner.build checks)
    constraint: list[Any] = field(default_factory=lambda: [[0.0, 1.0, 1.0]])
    #: joint_space: IK branch of the desired joint path
    elbow: Elbow = Elbow.up


@dataclass
class GridConfig:
    #: points per axis of the task-plane grid
    resolution: int = 201
    #: samples per joint of the joint-space grid (arms without closed-form IK)
    joint_resolution: int = 48
    #: IK branch of the task-plane grid
    elbow: Elbow = Elbow.up
    #: points per axis of the sparser ellipse grid
    ellipse_resolution: int = 9
    #: ellipse drawing scale (the report drew them at 1:15)
    ellipse_scale: float = 1.0 / 15.0


@dataclass
class SimConfig:
    dt: float = 0.01
    duration: float = 20.0
    #: number of initial configurations simulated as one batch
    rollouts: int = 1
    integrator: Integrator = Integrator.euler
    #: offset (rad, or length for a prismatic joint) added to every joint of the start
    #: configuration, so that tracking starts with an error; rollouts after the first add a
    #: random offset of at most this per joint
    initial_error: float = 0.05
    #: a step whose commanded joint speed changes by more than this (rad/s) is flagged
    speed_jump: float = 5.0


@dataclass
class RecordingConfig:
    #: rollouts whose full time series and arm animation go into run.rrd: the worst, the
    #: best, then the first few (every rollout's outcome is in summary.parquet)
    max_rollouts: int = 8
    #: rollouts whose full time series go into timeseries.parquet, chosen the same way;
    #: null = all of them (1024 rollouts x 20000 steps is 20 million rows)
    timeseries_rollouts: int | None = 64


@dataclass
class ManipConfig:
    task: TaskConfig = MISSING
    arm: ArmConfig = MISSING
    metric: MetricConfig = MISSING
    trajectory: TrajectoryConfig = MISSING
    controller: ControllerConfig = MISSING
    grid: GridConfig = field(default_factory=GridConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    recording: RecordingConfig = field(default_factory=RecordingConfig)
    seed: int = 0


def register_schemas() -> None:
    """Store the root schema as ``manip_schema`` (idempotent)."""
    ConfigStore.instance().store(name="manip_schema", node=ManipConfig)
