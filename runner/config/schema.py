"""The root schema and the groups whose options share their keys.

``manip_schema`` (stored at the root of Hydra's ConfigStore, so ``--help`` does not list it as
an option) is the first entry of ``conf/config.yaml``'s defaults. Every group option merges
into a typed node, so Hydra itself rejects a wrong type (``arm.lengths=abc``), an unknown key
(``arm.foo=1``) or an unknown option (``arm=xyz``) before any job starts.

``task``, ``arm`` and ``metric`` options differ only in their values and share one schema
each. ``controller`` and ``trajectory`` options differ in their keys: each option has its own
schema (:mod:`runner.config.controllers`, :mod:`runner.config.trajectories`), stored as the
option itself, so ``controller=pseudoinverse controller.damping=0.5`` is Hydra's usual "Key
'damping' not in 'PseudoinverseConfig'". ``grid``, ``sim`` and ``recording`` have no options;
their defaults are here, and each belongs to the task kinds that read it.

Value checks that need more than a type (positive lengths, a path inside the workspace, ...)
are made by :mod:`runner.build`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING

from manip.ellipses import DEFAULT_ELLIPSE_SCALE
from runner.config.choices import AngleConvention, Elbow, Engine, Integrator, TaskSpace
from runner.config.controllers import ControllerConfig
from runner.config.trajectories import TrajectoryConfig


@dataclass
class TaskConfig:
    #: one of runner.kinds.TASKS (task=<name> picks it)
    name: str = MISSING


@dataclass
class ArmConfig:
    #: the arm's name in tables, titles and logs; one that spells other joints than arm.joints
    #: (rrr for arm.joints=RRRR) gives way to those (rrrr)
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
    #: one of manip.metrics.METRICS (metric=<name> picks it)
    name: str = MISSING


@dataclass
class GridConfig:
    #: points per axis of the task-plane grid
    resolution: int = 201
    #: samples per joint of the joint-space grid, binned into the task grid: only for arms that
    #: are neither 2-DOF nor all-revolute (RRP, PRR, ...); no effect on RR, RP, RRR, RRRR, ...
    joint_resolution: int = 48
    #: IK branch of the task-plane grid (2-DOF arms; a redundant arm searches both)
    elbow: Elbow = Elbow.up
    #: redundant all-revolute arms (RRR, RRRR, ...): distal-joint samples of the self-motion
    #: search at every grid point (each with the closed-form IK of the RR arm it leaves, on
    #: both branches)
    samples: int = 2048
    #: ... of which the best this many per point are refined by quasi-Newton ascent
    starts: int = 8
    #: ... for at most this many steps each (0: the best sample is the answer)
    refine_steps: int = 150
    #: the self-motion search's ascent: auto: the compiled kernel (manip.compiled) where one
    #: fits the metric and the arm and the search is large enough to gain from it, else the
    #: NumPy library; reference: the NumPy library; compiled: the kernel, or an error where
    #: none fits
    engine: Engine = Engine.auto
    #: points per axis of the sparser ellipse grid
    ellipse_resolution: int = 9
    #: ellipse drawing scale (the report drew them at 1:15)
    ellipse_scale: float = DEFAULT_ELLIPSE_SCALE
    #: isotropy index from which a point counts as well conditioned (dexterous_fraction)
    dexterous_threshold: float = 0.5
    #: task_space=pose only (null otherwise): best (the default under pose: at each point the
    #: best value over every reachable orientation) or a tip angle in (-pi, pi] radians
    orientation: Any = None
    #: task_space=pose only: tip angles sampled over the turn at each point (the orientation
    #: range, the dexterous workspace and the best over orientations are taken over them)
    orientation_samples: int = 72
    #: task_space=pose on chains of 4 or more revolute joints: samples of the self-motion (the
    #: directions of links 3 ... n-1, Halton points) tried with each tip angle
    pose_samples: int = 32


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
    #: IK branch of the start configurations of a 2-DOF arm; null = the controller's
    #: reference branch (controller=joint_space) or up
    elbow: Elbow | None = None
    #: auto: the compiled kernels (manip.compiled) where one fits the controller and the job
    #: is long enough to gain from them, else the NumPy library; reference: the NumPy library;
    #: compiled: the kernels, or an error where none fits
    engine: Engine = Engine.auto


@dataclass
class RecordingConfig:
    #: rollouts whose full time series and arm animation go into run.rrd: the worst, the
    #: best, then the first few (every rollout's outcome is in summary.parquet)
    max_rollouts: int = 8
    #: rollouts whose full time series go into timeseries.parquet, chosen the same way;
    #: null = all of them (1024 rollouts x 20000 steps is 20 million rows)
    timeseries_rollouts: int | None = 64
    #: of the rollouts in run.rrd, how many draw their manipulability ellipse and its principal
    #: axes in the tracking view: the worst, the best, then the first few; null = all of them
    #: (converged rollouts' ellipses pile up into one)
    ellipse_rollouts: int | None = 2
    #: keep every k-th step of those rollouts in run.rrd and timeseries.parquet (the summary's
    #: statistics are over every step whatever this is)
    decimation: int = 1


@dataclass
class ManipConfig:
    """The nodes every job's config has; :func:`runner.config.root_schema` adds each task
    kind's own (``grid``, ``sim``, ``recording``)."""

    task: TaskConfig = MISSING
    #: the summary column the job reports as its value (the Hydra task function returns it,
    #: for hydra/sweeper=optuna); each task option sets its own default; runner.kinds lists
    #: the names and the tracking aggregates
    objective: str = MISSING
    arm: ArmConfig = MISSING
    metric: MetricConfig = MISSING
    #: typed by the option's own schema (a subclass), which the option's node selects
    trajectory: TrajectoryConfig = MISSING
    controller: ControllerConfig = MISSING
    seed: int = 0
    #: position: the end effector's (x, y), the 2 x n Jacobian; pose: (phi, x, y), the 3 x n
    #: Jacobian [1 (revolute) / 0 (prismatic); position rows / characteristic_length]
    task_space: TaskSpace = TaskSpace.position
    #: task_space=pose only (null otherwise): the length dividing the position rows, in the
    #: arm's units, or auto (null under pose is auto): the length whose best isotropy over the
    #: joint limits is largest (Angeles), computed (manip.pose.best_isotropy_length)
    characteristic_length: Any = None
