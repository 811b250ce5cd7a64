"""Tracking jobs under ``task_space=pose`` (issue 22): ``trajectory.orientation``, the engine,
the summary's orientation columns; each bad value one line naming its key. In process, with a
given characteristic length (``auto`` costs a second or two) and a few steps."""

import numpy as np
import pytest

from manip.pose_tracking import ConstantOrientation, TangentOrientation
from runner.build import build, config_columns
from runner.config import register_schemas
from runner.errors import ConfigError
from runner.kinds.tracking import POSE_TRACKING_COLUMNS, build_orientation
from runner.tasks.tracking import compute
from runner.tasks.tracking_compiled import compute_by_engine
from runner.writers.tracking_tables import summary_frame, timeseries_columns

register_schemas()

POSE = ("task=tracking", "arm=rrr", "task_space=pose", "characteristic_length=0.7")
SHORT = ("sim.dt=0.01", "sim.duration=1", "sim.rollouts=2", "trajectory.period=1")


def test_a_position_tracking_job_has_no_pose_columns(compose):
    cfg = compose("task=tracking", "arm=rrr", *SHORT)
    assert "trajectory.orientation" not in config_columns(cfg)
    result = compute(build(cfg))
    summary = summary_frame(result)
    assert not set(POSE_TRACKING_COLUMNS) & set(summary.columns)
    assert "task_space" not in summary.columns
    assert "phi" not in timeseries_columns(result)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (None, ConstantOrientation(0.0)),
        (0.25, ConstantOrientation(0.25)),
        ("tangent", TangentOrientation(0.0)),
        ("tangent-1.5708", TangentOrientation(-1.5708)),
        ("tangent+0.5", TangentOrientation(0.5)),
        ("tangent+.5e-1", TangentOrientation(0.05)),
    ],
)
def test_orientation_profiles(value, expected):
    assert build_orientation(value, pose=True) == expected


def test_the_profile_reaches_the_spec(compose):
    cfg = compose(*POSE, "trajectory.orientation=tangent+0.5")
    assert cfg.trajectory.orientation == "tangent+0.5"  # Hydra's grammar keeps it a string
    spec = build(compose(*POSE, "trajectory.center=[0.9,0]", "trajectory.radius=0.2",
                         "trajectory.orientation=tangent"))  # fmt: skip
    assert spec.pose_task is not None
    assert spec.pose_task.orientation == TangentOrientation(0.0)
    assert spec.pose_task.characteristic_length == 0.7


def test_a_pose_job_converges_in_position_and_orientation(compose, tmp_path):
    """The summary's orientation columns beside the position's, the drift over one cycle, and
    errors that decay (K = 5: e^(−5) after 1 s, down to the Euler lag of the position)."""
    cfg = compose(
        *POSE, *SHORT, "trajectory.orientation=tangent-1.5708", "sim.initial_error=0.1",
        "sim.engine=auto", "trajectory.center=[0.9,0]", "trajectory.radius=0.2",
    )  # fmt: skip
    result = compute_by_engine(build(cfg))
    assert result.engine == "reference"
    summary = summary_frame(result)
    columns = list(summary.columns)
    assert columns.index("orientation_error_final") == columns.index("error_rms") + 1
    assert columns.index("orientation_drift_per_cycle") == columns.index("task_drift_per_cycle") + 1
    assert (summary["task_space"] == "pose").all()
    assert (summary["characteristic_length"] == 0.7).all()
    initial = np.abs(result.recorded.states.orientation_error[0])
    assert np.all(summary["orientation_error_max"] >= initial - 1e-12)
    assert np.all(summary["orientation_error_final"] < 0.02 * summary["orientation_error_max"])
    assert np.all(summary["error_final"] < 0.35 * summary["error_max"])
    assert summary["orientation_drift_per_cycle"].notna().all()
    series = timeseries_columns(result)
    np.testing.assert_allclose(
        np.abs(series["error_phi"]).max(), summary["orientation_error_max"].max()
    )
    _check_tip_frames(result, tmp_path)


def _check_tip_frames(result, tmp_path):
    """run.rrd draws the tip's frame along the shown rollouts: static colours, one row of two
    arrows per recorded step, the x axis along the recorded tip angle."""
    from rerun.chunk import RrdReader

    from runner.writers import rerun_common, tracking_view

    path = tmp_path / "run.rrd"
    rec = rerun_common.open_recording("manip-test", "pose", {})
    tracking_view.log_tracking(rec, result)
    rerun_common.save_recording(rec, path, tracking_view.blueprint(result))
    states = result.recorded.states
    for r in result.shown:
        entity = tracking_view.tip_frame_entity(r)
        chunks = [c for c in RrdReader(path).stream() if str(c.entity_path) == f"/{entity}"]
        static = [c for c in chunks if c.is_static]
        assert static and "Arrows2D:colors" in static[0].to_record_batch().schema.names
        rows = [
            vectors
            for c in chunks
            if not c.is_static
            for vectors in c.to_record_batch().column("Arrows2D:vectors").to_pylist()
        ]
        assert len(rows) == len(states.t)
        angle = states.orientation[:, result.recorded.column(r)]
        x_axis = np.array([row[0] for row in rows])
        x_axis /= np.linalg.norm(x_axis, axis=-1, keepdims=True)
        np.testing.assert_allclose(x_axis, np.stack([np.cos(angle), np.sin(angle)], -1), atol=1e-6)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ["task=tracking", "arm=rrr", "trajectory.orientation=1"],
            r"^trajectory.orientation: 1 is a task_space=pose key",
        ),
        (
            [*POSE, "trajectory.orientation=sideways"],
            r"^trajectory.orientation: 'sideways' must be a tip angle in radians, tangent",
        ),
        (
            [*POSE, "trajectory.orientation=3.14159"],  # the tip pointing back at the base
            r"^trajectory.orientation: the path cannot be followed at the requested orientation",
        ),
        (
            [*POSE, "trajectory=line", "trajectory.orientation=tangent"],
            r"^trajectory.orientation: tangent needs a path that never stops",
        ),
        (
            ["task=tracking", "arm=rrr", "objective=orientation_error_final"],
            r"^objective: 'orientation_error_final' is a column of task_space=pose jobs only",
        ),
        ([*POSE, "controller=augmented"], r"^controller: augmented follows the position task only"),
        (
            [*POSE, "controller=task_space", "arm.joints=RRRR", "arm.lengths=[1,1,1,1]"],
            r"^controller=task_space inverts a square Jacobian: under task_space=pose",
        ),
        (
            [*POSE, "arm.joints=RRP", "arm.limits=[null,null,[0.1,1]]"],
            r"^arm.joints: task_space=pose tracking needs a chain of 3 or more revolute joints",
        ),
    ],
)
def test_bad_pose_tracking_input_is_one_line_naming_the_key(compose, overrides, message):
    with pytest.raises(ConfigError, match=message) as error:
        build(compose(*overrides))
    assert "\n" not in str(error.value)
