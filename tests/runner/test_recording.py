"""Tests of the recordings of runner.writers (rerun_common, workspace_view, tracking_view): build
small recordings, read the .rrd files back."""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from runner.writers import rerun_common, tracking_view, workspace_view

# e.g. "RRD file has no footer/manifest": the file was not finalised.
pytestmark = pytest.mark.filterwarnings("error::rerun.error_utils.RerunWarning")

# Recordings kept alive until the end of the session: their files must be complete because
# save_recording finalised them, not because garbage collection did.
_OPEN_RECORDINGS: list[rr.RecordingStream] = []

PROPERTIES: dict[str, object] = {
    "arm.name": "rrr",
    "arm.links": [1.0, 0.8, 0.5],
    "controller.gain": 5.0,
    "controller.damped": True,
    "grid.n": 40,
    "seed": None,
}


def _rerun_cli() -> str:
    """The ``rerun`` executable of the interpreter's environment."""
    exe = pathlib.Path(sys.executable).parent / "rerun"
    if exe.exists():
        return str(exe)
    found = shutil.which("rerun")
    if found is None:
        pytest.skip("rerun CLI not found")
    return found


def _verify(path: pathlib.Path) -> None:
    """``rerun rrd verify`` accepts the file."""
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    result = subprocess.run(
        [_rerun_cli(), "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr


def _save(rec: rr.RecordingStream, path: pathlib.Path, blueprint: rrb.Blueprint) -> None:
    """``save_recording``, keeping ``rec`` referenced so only the call can complete the file."""
    rerun_common.save_recording(rec, path, blueprint)
    _OPEN_RECORDINGS.append(rec)


def _chunks(path: pathlib.Path) -> dict[str, list]:
    """Chunks of the file's (only) recording, by entity path."""
    # ``store()`` needs the footer (manifest) that is written when the file is finalised.
    assert RrdReader(path).store().summary()
    by_entity: dict[str, list] = {}
    for chunk in RrdReader(path).stream():
        by_entity.setdefault(chunk.entity_path, []).append(chunk)
    return by_entity


def _column(chunks: list, component: str) -> list:
    """All values of ``component`` over ``chunks`` (one entry per row that has it)."""
    values: list = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if component in batch.schema.names:
            values.extend(v for v in batch.column(component).to_pylist() if v is not None)
    return values


def _temporal_rows(chunks: list) -> int:
    return sum(c.num_rows for c in chunks if not c.is_static)


def _check_recording_info(path: pathlib.Path, name: str) -> None:
    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    assert reader.recordings()[0].application_id == "manip-test"
    assert len(reader.blueprints()) == 1, "no default blueprint stored"
    chunks = _chunks(path)
    assert _column(chunks["/__properties"], "RecordingInfo:name") == [[name]]
    config = chunks["/__properties/config"]
    assert _column(config, "arm.name") == [["rrr"]]
    assert _column(config, "arm.links") == [["[1.0, 0.8, 0.5]"]]
    assert _column(config, "controller.gain") == [["5.0"]]
    assert _column(config, "controller.damped") == [["true"]]
    assert _column(config, "grid.n") == [["40"]]
    assert _column(config, "seed") == [["null"]]


# ---------------------------------------------------------------------------------------------
# Workspace recording
# ---------------------------------------------------------------------------------------------


def _workspace_data() -> dict[str, np.ndarray]:
    nx, ny = 30, 20
    xs = np.linspace(-2.0, 2.0, nx)
    ys = np.linspace(-1.0, 2.0, ny)
    x, y = np.meshgrid(xs, ys)  # (ny, nx)
    radius = np.hypot(x, y)
    values = np.where((radius > 0.3) & (radius < 1.8), y, np.nan)  # (ny, nx)
    theta = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    circle = np.stack([np.cos(theta), np.sin(theta)], axis=-1)  # (64, 2)
    centers = np.array([[1.0, 0.5], [-1.0, 1.0], [0.0, -0.7]])  # (N, 2)
    axes = np.array([[[0.2, 0.1], [-0.05, 0.1]]] * len(centers))  # (N, 2, 2)
    s = np.linspace(0.0, 2.0 * np.pi, 33)  # (K,)
    outlines = (
        centers[:, None, :]
        + np.cos(s)[None, :, None] * axes[:, None, 0]
        + np.sin(s)[None, :, None] * axes[:, None, 1]
    )  # (N, K, 2)
    return {
        "values": values,
        "outer": 1.8 * circle,
        "inner": 0.3 * circle,
        "centers": centers,
        "axes": axes,
        "outlines": outlines,
    }


@pytest.fixture(scope="module")
def workspace_rrd(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    data = _workspace_data()
    path = tmp_path_factory.mktemp("workspace") / "nested" / "workspace.rrd"
    rec = rerun_common.open_recording("manip-test", "workspace test", PROPERTIES)
    rerun_common.log_heatmap(
        rec, data["values"], (-2.0, 2.0), (-1.0, 2.0), "height", root=workspace_view.WORKSPACE_ROOT
    )
    workspace_view.log_boundary(rec, [data["outer"], data["inner"]])
    workspace_view.log_ellipses(rec, data["outlines"], data["centers"], data["axes"])
    workspace_view.log_arm_poses(rec, "min", np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.7]]), "min")
    workspace_view.log_arm_poses(rec, "max", np.array([[0.0, 0.0], [0.0, 1.0], [0.7, 1.0]]), "max")
    rerun_common.log_points(
        rec,
        "markers/argmax",
        np.array([[0.0, 1.7]]),
        ["argmax"],
        frame=workspace_view.WORKSPACE_WORLD,
    )
    blueprint = workspace_view.workspace_blueprint(
        "height", x_range=(-2.0, 2.0), y_range=(-1.0, 2.0)
    )
    _save(rec, path, blueprint)
    return path


def test_workspace_recording_info(workspace_rrd: pathlib.Path) -> None:
    _check_recording_info(workspace_rrd, "workspace test")


def test_workspace_entities(workspace_rrd: pathlib.Path) -> None:
    chunks = _chunks(workspace_rrd)
    expected = {
        "/workspace/world",
        "/workspace/world/heatmap",
        "/workspace/world/heatmap/no_data",
        "/workspace/world/boundary",
        "/workspace/world/ellipses",
        "/workspace/world/ellipses/axes",
        "/workspace/world/arm/min",
        "/workspace/world/arm/max",
        "/workspace/world/markers/argmax",
    }
    assert expected <= set(chunks)
    for entity in expected:
        assert all(c.is_static for c in chunks[entity]), entity
    # The y flip is logged once, however many functions needed it.
    assert _column(chunks["/workspace/world"], "Transform3D:scale") == [[[1.0, -1.0, 1.0]]]


def test_workspace_geometry(workspace_rrd: pathlib.Path) -> None:
    data = _workspace_data()
    chunks = _chunks(workspace_rrd)
    heatmap = chunks["/workspace/world/heatmap"]
    # Pixel (i, j) centred on (x0 + j dx, y0 + i dy): row 0 at the bottom, y up after the flip.
    dx, dy = 4.0 / 29, 3.0 / 19
    [[translation]] = _column(heatmap, "Transform3D:translation")
    [[scale]] = _column(heatmap, "Transform3D:scale")
    np.testing.assert_allclose(translation, [-2.0 - dx / 2, -1.0 - dy / 2, 0.0], rtol=1e-6)
    np.testing.assert_allclose(scale, [dx, dy, 1.0], rtol=1e-6)
    finite = np.isfinite(data["values"])
    [[depth_range]] = _column(heatmap, "DepthImage:depth_range")
    np.testing.assert_allclose(
        depth_range, [data["values"][finite].min(), data["values"][finite].max()], rtol=1e-6
    )
    [[buffer]] = _column(heatmap, "DepthImage:buffer")
    pixels = np.frombuffer(bytes(buffer), dtype=np.float32).reshape(20, 30)
    # The cells without data at the low end of the colour range (no bright NaN colour that
    # could show at the mask's edges), the others as they are.
    low = np.float32(data["values"][finite].min())
    expected = np.where(finite, data["values"], low).astype(np.float32)
    np.testing.assert_array_equal(pixels, expected)
    [[mask]] = _column(chunks["/workspace/world/heatmap/no_data"], "Image:buffer")
    alpha = np.frombuffer(bytes(mask), dtype=np.uint8).reshape(20, 30, 4)[..., 3]
    np.testing.assert_array_equal(alpha == 255, ~finite)

    [strips] = _column(chunks["/workspace/world/boundary"], "LineStrips2D:strips")
    assert [len(s) for s in strips] == [65, 65]  # closed: first point repeated
    [strips] = _column(chunks["/workspace/world/ellipses"], "LineStrips2D:strips")
    assert len(strips) == 3 and all(len(s) == 33 for s in strips)
    axes = chunks["/workspace/world/ellipses/axes"]
    [vectors] = _column(axes, "Arrows2D:vectors")
    [origins] = _column(axes, "Arrows2D:origins")
    np.testing.assert_allclose(vectors, data["axes"].reshape(-1, 2), rtol=1e-6)
    np.testing.assert_allclose(origins, np.repeat(data["centers"], 2, axis=0), rtol=1e-6)
    [labels] = _column(chunks["/workspace/world/markers/argmax"], "Points2D:labels")
    assert labels == ["argmax"]


def test_workspace_rrd_verifies(workspace_rrd: pathlib.Path) -> None:
    _verify(workspace_rrd)


def test_heatmap_without_nan_has_no_mask(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "full.rrd"
    rec = rerun_common.open_recording("manip-test", "full", {})
    values = np.arange(12.0).reshape(3, 4)
    rerun_common.log_heatmap(rec, values, (0.0, 1.0), (0.0, 1.0), "index", root="workspace")
    _save(rec, path, workspace_view.workspace_blueprint("index"))
    chunks = _chunks(path)
    assert "/workspace/world/heatmap" in chunks
    assert "/workspace/world/heatmap/no_data" not in chunks
    [[depth_range]] = _column(chunks["/workspace/world/heatmap"], "DepthImage:depth_range")
    assert depth_range == [0.0, 11.0]


# ---------------------------------------------------------------------------------------------
# Tracking recording
# ---------------------------------------------------------------------------------------------

T = 500
N_JOINTS = 3
ROLLOUTS = 2
OUTCOME_STARTS = 16
ELLIPSE_POINTS = 17


def _tracking_data() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    t = np.arange(T) * 0.01  # (T,)
    desired = np.stack([1.5 * np.cos(t), 1.5 * np.sin(t)], axis=-1)  # (T, 2)
    actual = desired[None] + 0.01 * rng.standard_normal((ROLLOUTS, T, 2))  # (R, T, 2)
    q = np.stack([t, 0.3 + 0.0 * t, -0.3 + 0.0 * t], axis=-1)  # (T, n)
    angles = np.cumsum(q, axis=-1)  # (T, n)
    links = 0.5 * np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # (T, n, 2)
    joints = np.concatenate([np.zeros((T, 1, 2)), np.cumsum(links, axis=1)], axis=1)
    phase = np.linspace(0.0, 2.0 * np.pi, ELLIPSE_POINTS)
    return {
        "t": t,
        "desired": desired,
        "actual": actual,
        "q": q,
        "joints": joints,  # (T, n + 1, 2)
        "error": rng.random((T, 3)),
        "metric": rng.random(T),
        "singular": (rng.random(T) > 0.9).astype(float),
        # (T, K, 2) an ellipse about the end effector whose minor axis shrinks over time
        "ellipses": joints[:, -1:, :]
        + np.stack(
            [
                0.2 * np.cos(phase)[None, :] + 0.0 * t[:, None],
                np.outer(1.0 - t / t[-1], np.sin(phase)),
            ],
            axis=-1,
        ),
        "start": rng.uniform(-np.pi, np.pi, (OUTCOME_STARTS, 2)),
        "status": ["ok"] * 12 + ["singular"] * 3 + ["diverged"],
        "singular_steps": np.array([0] * 12 + [4, 5, 6, 0]),
    }


@pytest.fixture(scope="module")
def tracking_rrd(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    data = _tracking_data()
    path = tmp_path_factory.mktemp("tracking") / "tracking.rrd"
    rec = rerun_common.open_recording("manip-test", "tracking test", PROPERTIES)
    tracking_view.log_paths(rec, data["desired"], data["actual"])
    tracking_view.log_outcomes(
        rec, data["start"], data["status"], data["singular_steps"], ("q1 at start", "q3 at start")
    )
    for r in range(ROLLOUTS):
        tracking_view.log_arm_animation(rec, data["t"], data["joints"], r)
        tracking_view.log_ellipse_animation(rec, data["t"], data["ellipses"], r)
        entity = tracking_view.tracking_series_entity
        rerun_common.log_time_series(
            rec,
            entity("error", r),
            data["t"],
            data["error"],
            ["norm", "x", "y"],
            visible=[True, False, False],
        )
        rerun_common.log_time_series(rec, entity("q", r), data["t"], data["q"], ["q1", "q2", "q3"])
        rerun_common.log_time_series(rec, entity("metric", r), data["t"], data["metric"], ["w"])
        rerun_common.log_time_series(
            rec, entity("singular", r), data["t"], data["singular"], ["singular"], style="points"
        )
    _save(rec, path, tracking_view.tracking_blueprint(list(range(ROLLOUTS))))
    return path


def test_tracking_recording_info(tracking_rrd: pathlib.Path) -> None:
    _check_recording_info(tracking_rrd, "tracking test")


def test_tracking_entities(tracking_rrd: pathlib.Path) -> None:
    chunks = _chunks(tracking_rrd)
    expected = {"/tracking/world", "/tracking/world/path/desired"}
    for r in range(ROLLOUTS):
        expected |= {
            f"/tracking/world/path/rollout_{r}",
            f"/tracking/world/arm/rollout_{r}",
            f"/tracking/world/ellipse/rollout_{r}",
            f"/tracking/error/rollout_{r}",
            f"/tracking/q/rollout_{r}",
            f"/tracking/metric/rollout_{r}",
            f"/tracking/singular/rollout_{r}",
        }
    assert expected <= set(chunks)
    assert _column(chunks["/tracking/world"], "Transform3D:scale") == [[[1.0, -1.0, 1.0]]]
    [strips] = _column(chunks["/tracking/world/path/rollout_1"], "LineStrips2D:strips")
    np.testing.assert_allclose(strips[0], _tracking_data()["actual"][1])


def test_time_series_columns(tracking_rrd: pathlib.Path) -> None:
    data = _tracking_data()
    chunks = _chunks(tracking_rrd)
    error = chunks["/tracking/error/rollout_0"]
    assert _temporal_rows(error) == T
    assert all(set(c.timeline_names) == {"time", "step"} for c in error if not c.is_static)
    scalars = np.array(_column(error, "Scalars:scalars"))  # (T, 3)
    np.testing.assert_allclose(scalars, data["error"])
    assert _column(error, "SeriesLines:names") == [["norm", "x", "y"]]
    # Only the norm drawn at first; the components are a click away.
    assert _column(error, "SeriesLines:visible_series") == [[True, False, False]]
    assert _column(chunks["/tracking/q/rollout_0"], "SeriesLines:visible_series") == []
    assert _temporal_rows(chunks["/tracking/q/rollout_1"]) == T
    metric = chunks["/tracking/metric/rollout_0"]
    assert _temporal_rows(metric) == T
    np.testing.assert_allclose(np.array(_column(metric, "Scalars:scalars"))[:, 0], data["metric"])
    singular = chunks["/tracking/singular/rollout_0"]
    assert _temporal_rows(singular) == T
    assert _column(singular, "SeriesPoints:names") == [["singular"]]


def test_time_column_is_exact_nanoseconds(tracking_rrd: pathlib.Path) -> None:
    chunks = _chunks(tracking_rrd)
    times: list[pa.Array] = []
    steps: list[pa.Array] = []
    for chunk in chunks["/tracking/error/rollout_0"]:
        if not chunk.is_static:
            batch = chunk.to_record_batch()
            times.append(batch.column("time").cast(pa.int64()))
            steps.append(batch.column("step"))
    nanos = np.concatenate([t.to_numpy() for t in times])
    step = np.concatenate([s.to_numpy() for s in steps])
    np.testing.assert_array_equal(nanos, np.arange(T) * 10_000_000)  # 0.01 s steps, rounded
    np.testing.assert_array_equal(step, np.arange(T))


def test_arm_animation_columns(tracking_rrd: pathlib.Path) -> None:
    data = _tracking_data()
    arm = _chunks(tracking_rrd)["/tracking/world/arm/rollout_0"]
    assert _temporal_rows(arm) == T
    strips = _column(arm, "LineStrips2D:strips")  # T rows of one strip each
    assert len(strips) == T and all(len(row) == 1 for row in strips)
    np.testing.assert_allclose(np.array([row[0] for row in strips]), data["joints"])
    points = _column(arm, "Points2D:positions")  # T rows of n + 1 points
    np.testing.assert_allclose(np.array(points), data["joints"])
    assert _column(arm, "LineStrips2D:colors"), "styling not logged as static"
    assert all(
        "LineStrips2D:colors" not in c.to_record_batch().schema.names
        for c in arm
        if not c.is_static
    )


def test_ellipse_animation_columns(tracking_rrd: pathlib.Path) -> None:
    data = _tracking_data()
    ellipse = _chunks(tracking_rrd)["/tracking/world/ellipse/rollout_1"]
    assert _temporal_rows(ellipse) == T  # one row per step
    assert all(set(c.timeline_names) == {"time", "step"} for c in ellipse if not c.is_static)
    strips = _column(ellipse, "LineStrips2D:strips")  # T rows of one closed outline each
    assert len(strips) == T and all(len(row) == 1 for row in strips)
    outlines = np.array([row[0] for row in strips])  # (T, K, 2)
    np.testing.assert_allclose(outlines, data["ellipses"], rtol=1e-6, atol=1e-6)
    assert _column(ellipse, "LineStrips2D:colors") == [[_rgba(tracking_view.rollout_color(1))]]
    assert all(
        "LineStrips2D:colors" not in c.to_record_batch().schema.names
        for c in ellipse
        if not c.is_static
    )


def _rgba(rgb: np.ndarray) -> int:
    """A colour as rerun stores it: 0xRRGGBBAA."""
    r, g, b = (int(v) for v in rgb)
    return (r << 24) | (g << 16) | (b << 8) | 0xFF


def test_outcome_labels_on_hover_and_a_legend_of_the_colours(tracking_rrd: pathlib.Path) -> None:
    data = _tracking_data()
    chunks = _chunks(tracking_rrd)
    points = chunks["/tracking/outcomes/world/map"]
    [labels] = _column(points, "Points2D:labels")
    assert len(labels) == OUTCOME_STARTS and labels[13] == "rollout 13: singular (5 singular steps)"
    assert _column(points, "Points2D:show_labels") == [[False]]  # on hover or selection only
    [colors] = _column(points, "Points2D:colors")
    assert colors[0] == _rgba(tracking_view.OUTCOME_COLORS["ok"])
    assert colors[15] == _rgba(tracking_view.OUTCOME_COLORS["diverged"])
    legend = chunks["/tracking/outcomes/world/legend"]
    # The text beside the markers in light grey (a label takes its point's colour).
    text = chunks["/tracking/outcomes/world/legend/labels"]
    assert _column(text, "Points2D:colors") == [[_rgba(tracking_view.LEGEND_TEXT_COLOR)]]
    assert _column(text, "Points2D:labels") == [
        [
            "ok, no singular step: 12",
            "with singular steps: 3",
            "at or beyond a joint limit: 0",
            "diverged: 1",
            "x: q1 at start, y: q3 at start",
        ]
    ]
    assert _column(text, "Points2D:show_labels") == [[True]]
    [legend_colors] = _column(legend, "Points2D:colors")
    outcomes = len(tracking_view.OUTCOME_COLORS)
    assert legend_colors[:outcomes] == [_rgba(c) for c in tracking_view.OUTCOME_COLORS.values()]
    # One column right of the points, top to bottom, spread over the points' height.
    [positions] = _column(legend, "Points2D:positions")
    positions = np.array(positions)
    start = data["start"]
    assert (positions[:, 0] > start[:, 0].max()).all()
    assert (np.diff(positions[:, 1]) < 0).all()
    spacing = -np.diff(positions[:, 1])
    np.testing.assert_allclose(spacing, np.ptp(start[:, 1]) / outcomes, rtol=1e-6)


def test_outcome_colors_differ_from_each_other_and_the_background() -> None:
    colors = [c.astype(int) for c in tracking_view.OUTCOME_COLORS.values()]
    background = rerun_common.NO_DATA_COLOR.astype(int)
    for i, color in enumerate(colors):
        assert np.abs(color - background).sum() > 200  # visible on the dark view
        for other in colors[i + 1 :]:
            assert np.abs(color - other).sum() > 150


def test_paths_take_rollout_numbers(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "subset.rrd"
    rec = rerun_common.open_recording("manip-test", "subset", {})
    desired = np.zeros((4, 2))
    tracking_view.log_paths(rec, desired, np.ones((2, 4, 2)), rollouts=[3, 7])
    with pytest.raises(ValueError, match="rollout numbers"):
        tracking_view.log_paths(rec, desired, np.ones((2, 4, 2)), rollouts=[3])
    _save(rec, path, tracking_view.tracking_blueprint([3, 7]))
    paths = {e for e in _chunks(path) if e.startswith("/tracking/world/path/")}
    assert paths == {f"/tracking/world/path/{n}" for n in ("desired", "rollout_3", "rollout_7")}


def test_tracking_rrd_verifies(tracking_rrd: pathlib.Path) -> None:
    _verify(tracking_rrd)


# ---------------------------------------------------------------------------------------------
# Input validation and blueprints
# ---------------------------------------------------------------------------------------------


def test_bad_shapes_raise() -> None:
    rec = rerun_common.open_recording("manip-test", "bad", {})
    t = np.arange(5.0)
    with pytest.raises(ValueError, match="names"):
        rerun_common.log_time_series(rec, "tracking/q/rollout_0", t, np.zeros((5, 3)), ["q1"])
    with pytest.raises(ValueError, match="steps"):
        rerun_common.log_time_series(rec, "tracking/q/rollout_0", t, np.zeros((4, 1)), ["q1"])
    with pytest.raises(ValueError, match="joint_positions"):
        tracking_view.log_arm_animation(rec, t, np.zeros((5, 3)), 0)
    with pytest.raises(ValueError, match="outlines must be"):
        tracking_view.log_ellipse_animation(rec, t, np.zeros((5, 8)), 0)
    with pytest.raises(ValueError, match="steps"):
        tracking_view.log_ellipse_animation(rec, t, np.zeros((4, 8, 2)), 0)
    with pytest.raises(ValueError, match="visibility flags"):
        rerun_common.log_time_series(
            rec, "tracking/q/rollout_0", t, np.zeros((5, 2)), "ab", visible=[1]
        )
    with pytest.raises(ValueError, match="axes"):
        workspace_view.log_ellipses(rec, np.zeros((2, 8, 2)), np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="values"):
        rerun_common.log_heatmap(rec, np.zeros(4), (0.0, 1.0), (0.0, 1.0), "m", root="workspace")
    with pytest.raises(ValueError, match="unknown tracking series"):
        tracking_view.tracking_series_entity("torque", 0)


def test_workspace_blueprint_in_file(workspace_rrd: pathlib.Path) -> None:
    views = _blueprint_views(workspace_rrd)
    assert [(v["class"], v["origin"]) for v in views] == [("2D", "workspace")]
    assert views[0]["name"] == "height over the workspace"


def test_tracking_blueprint_in_file(tracking_rrd: pathlib.Path) -> None:
    views = {v["origin"]: v for v in _blueprint_views(tracking_rrd)}
    assert views["tracking"]["class"] == "2D"
    assert "+ tracking/world/arm/rollout_1" in views["tracking"]["query"]
    assert "+ tracking/world/ellipse/rollout_1/**" in views["tracking"]["query"]
    assert views["tracking/outcomes"]["name"] == "initial configuration → outcome"
    for kind in tracking_view.TRACKING_SERIES:
        view = views[f"tracking/{kind}"]
        assert view["class"] == "TimeSeries"
        assert view["query"] == [
            *(f"+ tracking/{kind}/rollout_{r}/**" for r in range(ROLLOUTS)),
            f"+ tracking/{kind}/reference",
        ]
        assert view["legend"] == (True, 2)  # two rollouts: the legend, top right


def test_time_plots_have_no_legend_over_their_curves_for_many_rollouts(
    tmp_path: pathlib.Path,
) -> None:
    path = tmp_path / "many.rrd"
    rec = rerun_common.open_recording("manip-test", "many", {})
    rollouts = list(range(16))
    _save(rec, path, tracking_view.tracking_blueprint(rollouts))
    plots = [v for v in _blueprint_views(path) if v["class"] == "TimeSeries"]
    assert len(plots) == len(tracking_view.TRACKING_SERIES)
    assert all(v["legend"] == (False, 2) for v in plots)
    spatial = {v["origin"]: v for v in _blueprint_views(path)}["tracking"]
    assert spatial["query"][-1] == "+ tracking/world/ellipse/rollout_15/**"


def _blueprint_views(path: pathlib.Path) -> list[dict[str, object]]:
    """The views of the file's default blueprint: class, origin, name, contents query and, for
    a time plot, its legend (visible, corner)."""
    reader = RrdReader(path)
    [blueprint] = reader.blueprints()
    views: dict[str, dict[str, object]] = {}
    fields = {
        "ViewBlueprint:class_identifier": "class",
        "ViewBlueprint:space_origin": "origin",
        "ViewBlueprint:display_name": "name",
        "ViewContents:query": "query",
    }
    for chunk in reader.stream(store=blueprint):
        parts = chunk.entity_path.strip("/").split("/")
        if parts[0] != "view":
            continue
        batch = chunk.to_record_batch()
        view = views.setdefault(parts[1], {})
        if parts[2:] == ["PlotLegend"]:
            [visible] = batch.column("PlotLegend:visible").to_pylist()
            [corner] = batch.column("PlotLegend:corner").to_pylist()
            view["legend"] = (visible[0], corner[0])
        for component, key in fields.items():
            if component in batch.schema.names:
                [value] = batch.column(component).to_pylist()
                view[key] = value if key == "query" else value[0]
    return sorted(views.values(), key=lambda v: str(v.get("origin")))


def test_properties_survive_a_key_changing_type_between_recordings(tmp_path: pathlib.Path) -> None:
    # A sweep in one process: trajectory.center is null in one job and a list in the next.
    for number, center in enumerate([None, [3.0, 0.0], 2]):
        path = tmp_path / f"job{number}.rrd"
        rec = rerun_common.open_recording(
            "manip-test", f"job {number}", {"trajectory.center": center}
        )
        _save(rec, path, workspace_view.workspace_blueprint("isotropy"))
        config = _chunks(path)["/__properties/config"]
        assert _column(config, "trajectory.center") == [[json.dumps(center)]]


def test_strips_column_is_the_array_rerun_builds() -> None:
    from rerun.components import LineStrip2DBatch

    strips = np.random.default_rng(0).standard_normal((7, 4, 2))
    built = rerun_common.strips_column(strips)
    assert built.equals(LineStrip2DBatch(strips).as_arrow_array())
    with pytest.raises(ValueError, match="strips must be"):
        rerun_common.strips_column(strips[..., 0])


def test_time_indexes_kept_are_those_of_the_same_instants() -> None:
    t = np.arange(5) * 0.01
    fresh = [c.as_arrow_array() for c in rerun_common.time_indexes(t, with_step=True)]
    for _ in range(2):  # the kept columns, then again
        again = rerun_common.time_indexes(t.copy(), with_step=True)
        assert [c.as_arrow_array() for c in again] == fresh
    other = rerun_common.time_indexes(t, with_step=True, steps=np.arange(5) * 10)
    assert other[1].as_arrow_array().to_pylist() == [0, 10, 20, 30, 40]
    assert len(rerun_common.time_indexes(t + 1.0, with_step=False)) == 1


@pytest.mark.parametrize(
    ("pixels", "archetype"),
    [
        (np.arange(35, dtype=np.float32).reshape(5, 7), lambda p: rr.DepthImage(p, meter=1.0)),
        (
            np.arange(140, dtype=np.uint8).reshape(5, 7, 4),
            lambda p: rr.Image(p, color_model="RGBA"),
        ),
        (  # not contiguous: the bytes in C order, as rerun's tobytes gives them
            np.arange(70, dtype=np.float32).reshape(5, 14)[:, ::2],
            lambda p: rr.DepthImage(p, meter=1.0),
        ),
    ],
)
def test_the_image_buffer_without_copies_is_rerun_s_own(pixels, archetype) -> None:
    expected = archetype(pixels).buffer.as_arrow_array()
    got = rerun_common.image_buffer(pixels).as_arrow_array()
    assert got.type == expected.type and got.equals(expected)


def test_a_float32_heat_map_passed_in_is_left_as_it_was(tmp_path: pathlib.Path) -> None:
    values = np.array([[1.0, np.nan], [3.0, 4.0]], dtype=np.float32)
    before = values.copy()
    rec = rerun_common.open_recording("manip-test", "in-place", {})
    rerun_common.log_heatmap(rec, values, (0.0, 1.0), (0.0, 1.0), "index", root="workspace")
    _save(rec, tmp_path / "in_place.rrd", workspace_view.workspace_blueprint("index"))
    np.testing.assert_array_equal(values, before)
    [[buffer]] = _column(_chunks(tmp_path / "in_place.rrd")["/workspace/world/heatmap"],
                         "DepthImage:buffer")  # fmt: skip
    pixels = np.frombuffer(bytes(buffer), dtype=np.float32).reshape(2, 2)
    np.testing.assert_array_equal(pixels, [[1.0, 1.0], [3.0, 4.0]])
