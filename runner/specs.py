"""Resolved job specs: everything a task computes from, checked, frozen, free of Hydra.

:func:`runner.build.build` turns a composed config into one of these; from then on nothing
reads the config. A spec holds manip objects (the arm, the path, the controller) and plain
values, plus ``config``: the config keys the task uses, flattened to the dotted columns of its
summary (``{"arm.name": "rr", "controller.gain": 5.0, ...}``) — and no others, so a workspace
row has no ``controller.*`` column.
"""

from __future__ import annotations

import types
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

from manip.arm import Arm
from manip.controllers import Controller
from manip.pose_tracking import PoseTask
from manip.selfmotion import SelfMotionBudget
from manip.trajectories import Trajectory


class ConfigColumns(Mapping[str, Any]):
    """Read-only config columns by dotted key, with :attr:`dtypes`: the pandas dtype of each
    column whose schema types it (``Int64``, ``float64``, ``boolean``, ``str``)."""

    def __init__(self, values: dict[str, Any], dtypes: dict[str, str]) -> None:
        self._values = values
        self.dtypes: Mapping[str, str] = types.MappingProxyType(dtypes)

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"ConfigColumns({self._values!r})"


@dataclass(frozen=True)
class TaskSpaceSpec:
    """``task_space`` resolved: ``name`` is ``position`` or ``pose``; under pose,
    ``characteristic_length`` is the length used (``auto`` computed) and ``length_source``
    says whether it was ``given`` or ``auto``."""

    name: str = "position"
    characteristic_length: float | None = None
    length_source: str | None = None

    @property
    def is_pose(self) -> bool:
        return self.name == "pose"

    def summary_columns(self) -> dict[str, Any]:
        """The pose columns of a summary (none under position, whose summaries are as before)."""
        if not self.is_pose:
            return {}
        return {
            "task_space": self.name,
            "characteristic_length": self.characteristic_length,
            "characteristic_length_source": self.length_source,
        }


@dataclass(frozen=True)
class GridSpec:
    """The workspace grids: ``resolution²`` task-plane points (closed-form IK on the ``elbow``
    branch for 2-DOF arms; for redundant all-revolute arms the best over the self-motion,
    searched with ``self_motion``), ``joint_resolution`` samples per joint for other arms,
    ``ellipse_resolution²`` ellipses drawn at ``ellipse_scale``; a point is well conditioned
    (``dexterous_fraction``) where its isotropy index is ``>= dexterous_threshold``.
    """

    resolution: int
    joint_resolution: int
    elbow: str
    ellipse_resolution: int
    ellipse_scale: float
    dexterous_threshold: float = 0.5
    self_motion: SelfMotionBudget = field(default_factory=SelfMotionBudget)
    #: under task_space=pose: ``None`` for the best over orientations, else the fixed tip angle
    orientation: float | None = None
    orientation_samples: int = 72
    pose_samples: int = 32
    #: ``grid.engine``: what runs the self-motion search's ascent (auto, reference, compiled)
    engine: str = "auto"


@dataclass(frozen=True)
class WorkspaceSpec:
    """A metric over the reachable workspace of an arm; ``objective`` is the summary column
    the job reports (:mod:`runner.objective`)."""

    task: ClassVar[str] = "workspace"
    arm: Arm
    metric: str
    grid: GridSpec
    config: ConfigColumns
    objective: str = "gci"
    task_space: TaskSpaceSpec = field(default_factory=TaskSpaceSpec)


@dataclass(frozen=True)
class SimSpec:
    """Fixed-step simulation of ``rollouts`` starts for ``duration`` seconds; ``elbow`` is the
    IK branch of the starts of a 2-DOF arm (resolved); ``engine`` is ``sim.engine``."""

    dt: float
    duration: float
    rollouts: int
    integrator: str
    initial_error: float
    speed_jump: float
    elbow: str
    engine: str = "auto"


@dataclass(frozen=True)
class RecordingSpec:
    """How many rollouts get full series: in ``run.rrd`` and in ``timeseries.parquet``
    (``None``: all), every ``decimation``-th step of them."""

    max_rollouts: int
    timeseries_rollouts: int | None
    decimation: int = 1
    #: of the ``max_rollouts``, how many draw their manipulability ellipse (``None``: all)
    ellipse_rollouts: int | None = 2


@dataclass(frozen=True)
class TrackingSpec:
    """A path followed by a controller from ``sim.rollouts`` starts at once; ``objective`` is
    the summary column the job reports, aggregated over the rollouts (:mod:`runner.objective`).
    """

    task: ClassVar[str] = "tracking"
    arm: Arm
    metric: str
    trajectory: Trajectory
    controller: Controller
    sim: SimSpec
    recording: RecordingSpec
    seed: int
    config: ConfigColumns
    objective: str = "error_final"
    #: ``task_space`` resolved, and under pose the task the controllers follow (its tip angle
    #: profile and characteristic length)
    task_space: TaskSpaceSpec = TaskSpaceSpec()
    pose_task: PoseTask | None = None


class Spec(Protocol):
    """What every job's spec has: its task kind's name, the config columns it records and the
    summary column it reports as its objective."""

    task: ClassVar[str]
    config: ConfigColumns
    objective: str
