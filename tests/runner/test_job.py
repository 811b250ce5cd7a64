"""runner.job: workspace and tracking jobs run in-process on small sizes; their files are read
back."""

import json
import shutil
import subprocess
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from manip.arm import rr_arm, rrr_arm
from manip.metrics import isotropy_index, yoshikawa_manipulability
from runner import results
from runner.build import build
from runner.config.controllers import CONTROLLER_OPTIONS
from runner.context import JobContext
from runner.errors import ConfigError
from runner.job import run_job as run_spec


def temporal_rows(path: Path) -> tuple[Counter, set[str]]:
    """Rows per entity of the temporal chunks, and every entity path of the recording."""
    rows: Counter = Counter()
    entities: set[str] = set()
    for chunk in RrdReader(path).stream():
        entities.add(str(chunk.entity_path))
        if not chunk.is_static:
            rows[str(chunk.entity_path)] += chunk.num_rows
    return rows, entities


def rerun_verify(path: Path) -> None:
    rerun = shutil.which("rerun")
    assert rerun, "the rerun CLI comes with rerun-sdk"
    subprocess.run([rerun, "rrd", "verify", str(path)], check=True, capture_output=True)


def test_workspace_job_writes_summary_grid_and_recording(run_job):
    returned, out = run_job("grid.resolution=41", "metric=isotropy", job_number=3)
    assert {p.name for p in out.iterdir()} >= {"summary.parquet", "grid.parquet", "run.rrd"}

    table = pd.read_parquet(out / "summary.parquet")
    assert len(table) == 1
    row = table.iloc[0]
    for column in [
        "arm",
        "metric",
        "min",
        "max",
        "mean",
        "argmin_x",
        "argmin_y",
        "argmax_x",
        "argmax_y",
        "argmin_q1",
        "argmin_q2",
        "argmax_q1",
        "argmax_q2",
        "arm.name",
        "grid.resolution",
        "job",
        "wall_time_s",
        "status",
    ]:
        assert column in table.columns, column
    assert row["arm"] == "rr" and row["metric"] == "isotropy" and row["status"] == "ok"
    assert row["job"] == 3 and row["grid.resolution"] == 41 and row["wall_time_s"] > 0
    assert row["wall_time_s"] == returned["wall_time_s"].iloc[0]  # the file's is the frame's
    assert row["arm.lengths"] == "[3.0, 2.0]"
    # The joint coordinates of the maximum reproduce its value and its task coordinates.
    arm = rr_arm()
    q_max = np.array([row["argmax_q1"], row["argmax_q2"]])
    assert isotropy_index(arm.jacobian(q_max)) == pytest.approx(row["max"], abs=1e-12)
    np.testing.assert_allclose(
        arm.forward_kinematics(q_max), [row["argmax_x"], row["argmax_y"]], atol=1e-9
    )
    assert 0.9 < row["max"] <= 0.92013 and row["min"] == pytest.approx(0.0, abs=0.05)

    grid = pd.read_parquet(out / "grid.parquet")
    assert list(grid.columns) == ["x", "y", "q1", "q2", "isotropy"]
    assert all(grid[c].dtype == np.float64 for c in grid.columns)
    radius = np.hypot(grid["x"], grid["y"])
    assert radius.min() >= 1.0 - 1e-9 and radius.max() <= 5.0 + 1e-9
    assert grid["isotropy"].max() == row["max"] and not grid.isna().any().any()

    recording = RrdReader(out / "run.rrd")
    assert len(recording.recordings()) == 1 and len(recording.blueprints()) == 1
    _, entities = temporal_rows(out / "run.rrd")
    for entity in [
        "/workspace/world/heatmap",
        "/workspace/world/boundary",
        "/workspace/world/ellipses",
        "/workspace/world/ellipses/axes",
        "/workspace/world/arm/min",
        "/workspace/world/arm/max",
        "/__properties/config",
    ]:
        assert entity in entities, entity
    rerun_verify(out / "run.rrd")


def test_workspace_job_of_a_redundant_arm_maps_the_best_over_the_self_motion(run_job):
    summary, out = run_job("arm=rrr", "metric=yoshikawa", "grid.resolution=31", "grid.samples=64")
    row = summary.iloc[0]
    assert row["samples"] == "task_grid_best_over_self_motion"
    assert {"argmax_q3", "argmin_q3"} <= set(summary.columns)
    grid = pd.read_parquet(out / "grid.parquet")
    assert list(grid.columns) == ["x", "y", "q1", "q2", "q3", "yoshikawa"]
    # One row per reachable node (the disc of radius 3), each with the configuration that
    # attains the value there.
    assert len(grid) == row["points"] and np.hypot(grid["x"], grid["y"]).max() <= 3 + 1e-9
    arm = rrr_arm()
    q = grid[["q1", "q2", "q3"]].to_numpy()
    np.testing.assert_allclose(arm.forward_kinematics(q), grid[["x", "y"]], atol=1e-9)
    np.testing.assert_allclose(
        yoshikawa_manipulability(arm.jacobian(q)), grid["yoshikawa"], atol=1e-12
    )
    assert grid["yoshikawa"].max() == row["max"] and row["max"] > 2.5


def test_tracking_job_writes_per_rollout_summary_and_timeseries(run_job):
    _, out = run_job(
        "task=tracking",
        "arm=rrr",
        "controller=nullspace",
        "sim.duration=2",
        "sim.dt=0.01",
        "sim.rollouts=3",
    )
    table = pd.read_parquet(out / "summary.parquet")
    assert len(table) == 3 and list(table["rollout"]) == [0, 1, 2]
    for column in [
        "rollout",
        "error_initial",
        "error_final",
        "error_max",
        "error_rms",
        "qdot_max",
        "sigma_min",
        "singular_steps",
        "status",
        "controller.name",
        "job",
        "wall_time_s",
        "q1_initial",
        "q3_initial",
    ]:
        assert column in table.columns, column
    assert (table["controller.name"] == "nullspace").all()
    assert (table["error_final"] < table["error_initial"]).all()
    assert table["status"].isin(["ok", "singular", "diverged"]).all()

    series = pd.read_parquet(out / "timeseries.parquet")
    steps = 201
    assert len(series) == 3 * steps
    for column in [
        "rollout",
        "t",
        "q1",
        "q2",
        "q3",
        "x",
        "y",
        "x_d",
        "y_d",
        "error",
        "sigma_min",
        "singular",
        "isotropy",
    ]:
        assert column in series.columns, column
    assert series["singular"].dtype == bool and series["rollout"].dtype == np.int32
    first = series[series["rollout"] == 0]
    assert first["error"].iloc[0] == pytest.approx(table["error_initial"].iloc[0])
    assert first["error"].iloc[-1] == pytest.approx(table["error_final"].iloc[0])
    np.testing.assert_allclose(
        np.hypot(first["x_d"] - first["x"], first["y_d"] - first["y"]), first["error"]
    )
    assert np.isfinite(series.select_dtypes("number").to_numpy()).all()

    rows, entities = temporal_rows(out / "run.rrd")
    for r in range(3):
        for kind in ["error", "q", "qdot", "metric", "singular"]:
            assert rows[f"/tracking/{kind}/rollout_{r}"] == steps, (kind, r)
        assert rows[f"/tracking/world/arm/rollout_{r}"] == steps
        assert f"/tracking/world/path/rollout_{r}" in entities
    assert "/tracking/world/path/desired" in entities
    assert "/tracking/outcomes/world/map" in entities
    rerun_verify(out / "run.rrd")


def test_recording_keeps_a_bounded_subset_of_rollouts(run_job):
    summary, out = run_job(
        "task=tracking",
        "arm=rr",
        "controller=task_space",
        "sim.duration=0.5",
        "sim.rollouts=12",
        "recording.max_rollouts=4",
    )
    rows, _ = temporal_rows(out / "run.rrd")
    animated = sorted(e for e in rows if e.startswith("/tracking/world/arm/"))
    assert len(animated) == 4
    final = summary["error_final"]
    for r in (int(final.idxmin()), int(final.idxmax())):
        assert f"/tracking/world/arm/rollout_{r}" in animated
    assert len(pd.read_parquet(out / "timeseries.parquet")["rollout"].unique()) == 12
    assert summary["in_timeseries"].all()


def test_timeseries_table_keeps_a_bounded_subset_when_asked(run_job):
    summary, out = run_job(
        "task=tracking",
        "arm=rr",
        "controller=task_space",
        "sim.duration=0.5",
        "sim.rollouts=12",
        "recording.timeseries_rollouts=3",
    )
    series = pd.read_parquet(out / "timeseries.parquet")
    kept = sorted(series["rollout"].unique())
    assert len(kept) == 3 and kept == sorted(summary.loc[summary["in_timeseries"], "rollout"])
    final = summary["error_final"]
    assert {int(final.idxmin()), int(final.idxmax())} <= set(kept)
    assert len(series) == 3 * 51


def test_bad_value_leaves_no_result_only_its_failure_record(run_job, tmp_path):
    with pytest.raises(ConfigError, match=r"^sim\.dt"):
        run_job("task=tracking", "sim.dt=-1")
    out = tmp_path / "job1"
    assert sorted(p.name for p in out.iterdir()) == [".manip.lock", "failure.json"]
    record = json.loads((out / "failure.json").read_text())
    assert record["error"].startswith("sim.dt: -1") and record["config"]["sim.dt"] == -1


def test_loader_reads_a_job_directory(run_job):
    _, out = run_job("grid.resolution=21")
    loaded = results.load(out)
    pd.testing.assert_frame_equal(loaded, pd.read_parquet(out / "summary.parquet"))
    grid = results.load(out, table="grid")
    assert "isotropy" in grid.columns
    assert json.loads(loaded["arm.lengths"].iloc[0]) == [3.0, 2.0]


def test_grid_table_written_in_bands_is_the_reachable_grid_in_row_order(compose, tmp_path):
    """A grid large enough for several row groups: grid.parquet must be every reachable node,
    bottom row first, exactly as the library grid has it."""
    import pyarrow.parquet as pq

    from manip.workspace import task_space_grid
    from runner.writers.workspace_tables import BAND_POINTS

    resolution = 700  # 490 000 points: two bands of 2**18
    assert resolution**2 > BAND_POINTS
    run_spec(
        build(compose("task=workspace", f"grid.resolution={resolution}")), JobContext(tmp_path)
    )
    stored = pq.ParquetFile(tmp_path / "grid.parquet")
    assert stored.metadata.num_row_groups == 2
    table = pd.read_parquet(tmp_path / "grid.parquet")
    grid = task_space_grid(rr_arm(), "isotropy", resolution)
    reachable = grid.reachable
    np.testing.assert_array_equal(table["x"], grid.points[..., 0][reachable])
    np.testing.assert_array_equal(table["y"], grid.points[..., 1][reachable])
    np.testing.assert_array_equal(table["q1"], grid.q[..., 0][reachable])
    np.testing.assert_array_equal(table["q2"], grid.q[..., 1][reachable])
    np.testing.assert_array_equal(table["isotropy"], grid.values[reachable])


def test_a_failed_job_reports_its_own_error_and_leaves_no_result_files(
    compose, tmp_path, monkeypatch
):
    """The recording fails while a band of the grid table fails on the writer thread: the
    job's error is the one raised; no table, recording or summary is left, not even the
    summary of an earlier run with another config."""
    import runner.writers.workspace_tables as workspace_tables
    import runner.writers.workspace_view as workspace_view

    out = tmp_path / "job"
    run_spec(build(compose("grid.resolution=11")), JobContext(out))
    assert (out / "summary.parquet").exists()

    def broken_band(*args):
        raise ZeroDivisionError("a band")

    def broken_heatmap(*args, **kwargs):
        raise ValueError("the job's own error")

    monkeypatch.setattr(workspace_tables, "task_grid_rows", broken_band)
    monkeypatch.setattr(workspace_view.rerun_common, "log_heatmap", broken_heatmap)
    with pytest.raises(ValueError, match="the job's own error"):
        run_spec(build(compose("grid.resolution=13")), JobContext(out))
    left = {p.name for p in out.iterdir()}
    assert not left & {"summary.parquet", "grid.parquet", "run.rrd"}, left
    assert not [name for name in left if name.endswith(".tmp")], left


def test_metric_sigma_min_keeps_its_column_beside_the_controllers(run_job):
    _, out = run_job(
        "task=tracking", "arm=rrr", "controller=augmented", "metric=sigma_min",
        "sim.duration=0.2", "sim.rollouts=2",
    )  # fmt: skip
    table = pd.read_parquet(out / "timeseries.parquet")
    assert {"metric_sigma_min", "sigma_min"} <= set(table.columns)
    # The augmented controller's is σ_min of [J; C], the metric's that of J: not the same.
    assert not np.allclose(table["metric_sigma_min"], table["sigma_min"])


def test_a_workspace_summary_carries_only_the_keys_the_job_used(run_job):
    summary, _ = run_job("controller.gain=7", "grid.resolution=11")
    used = [column for column in summary.columns if "." in column]
    assert {column.split(".")[0] for column in used} == {"task", "arm", "metric", "grid"}
    assert "controller.gain" not in summary.columns and "seed" not in summary.columns


def test_a_tracking_summary_carries_its_controllers_keys_only(run_job):
    short = ["task=tracking", "sim.duration=0.1"]
    pinv, _ = run_job(*short, "controller=pseudoinverse")
    dls, _ = run_job(*short, "controller=dls", "controller.damping=0.2")
    assert "controller.damping" not in pinv.columns
    assert (dls["controller.damping"] == 0.2).all() and "grid.resolution" not in dls.columns
    assert {"trajectory.radius", "sim.dt", "recording.max_rollouts", "seed"} <= set(pinv.columns)


def test_a_key_the_job_does_not_use_does_not_make_it_run_again(compose, tmp_path):
    first = run_spec(build(compose("grid.resolution=11")), JobContext(tmp_path))
    again = run_spec(
        build(compose("grid.resolution=11", "controller.gain=7")), JobContext(tmp_path)
    )
    pd.testing.assert_frame_equal(first, again)  # the stored summary, wall time and all
    other = run_spec(build(compose("grid.resolution=13")), JobContext(tmp_path))
    assert other["grid.resolution"].iloc[0] == 13


@pytest.mark.parametrize("controller", CONTROLLER_OPTIONS.names)
def test_every_controller_option_runs_a_short_job(run_job, controller):
    arm = "rr" if controller in ("joint_space", "task_space") else "rrr"
    summary, out = run_job(
        "task=tracking", f"arm={arm}", f"controller={controller}", "sim.duration=0.05",
        "sim.rollouts=2",
    )  # fmt: skip
    assert (summary["controller.name"] == controller).all() and len(summary) == 2
    assert (summary["error_final"] < summary["error_initial"]).all()
    assert (out / "timeseries.parquet").exists() and (out / "run.rrd").exists()


def test_a_rerun_removes_what_a_killed_run_left_behind(compose, tmp_path):
    """A job killed while writing leaves hidden temporary files (they can be GBs): the next
    run of that job directory removes them, whether it runs the job or finds it finished."""
    spec = build(compose("task=tracking", "sim.duration=0.1"))
    left = [tmp_path / ".run.rrd.k1l2.tmp", tmp_path / ".timeseries.parquet.x9.tmp"]
    tmp_path.mkdir(exist_ok=True)
    for path in left:
        path.write_bytes(b"half a file")
    run_spec(spec, JobContext(tmp_path))
    assert not [path for path in left if path.exists()]
    assert not list(tmp_path.glob(".*.tmp"))
    left[0].write_bytes(b"again")
    run_spec(spec, JobContext(tmp_path))  # finished already: skipped, still cleaned
    assert not left[0].exists()


def test_decimation_thins_the_table_and_the_recording_not_the_summary(run_job):
    overrides = ["task=tracking", "sim.duration=1", "sim.rollouts=3"]
    full, _ = run_job(*overrides)
    thin, thin_dir = run_job(*overrides, "recording.decimation=10")
    series = pd.read_parquet(thin_dir / "timeseries.parquet")
    assert len(series) == 3 * 11 and sorted(series["step"].unique()) == list(range(0, 101, 10))
    np.testing.assert_allclose(series["t"].unique(), np.arange(0, 101, 10) * 0.01)
    rows, _ = temporal_rows(thin_dir / "run.rrd")
    assert rows["/tracking/error/rollout_0"] == 11 and rows["/tracking/world/arm/rollout_0"] == 11
    columns = ["error_final", "error_rms", "singular_steps", "metric_mean"]
    pd.testing.assert_frame_equal(thin[columns], full[columns])


def test_tracking_recording_has_the_manipulability_ellipse_at_the_end_effector(run_job):
    """One outline per recorded step and shown rollout, around the end effector, semi-axes
    the workspace's ellipse scale times the Jacobian's singular values: thin where the arm is
    near its singular (stretched) configuration, as on this circle touching the outer reach."""
    from manip.ellipses import DEFAULT_ELLIPSE_SCALE as ELLIPSE_SCALE
    from manip.metrics import singular_values

    summary, out = run_job(
        "task=tracking", "arm=rr", "controller=task_space", "trajectory.center=[3.4,0]",
        "trajectory.radius=1.58", "sim.duration=2", "sim.rollouts=3", "recording.max_rollouts=2",
        "recording.decimation=4",
    )  # fmt: skip
    assert ELLIPSE_SCALE == pytest.approx(1 / 15)  # grid.ellipse_scale's default
    series = pd.read_parquet(out / "timeseries.parquet")
    arm = results.arm(summary.iloc[0])
    shown = []
    for chunk in RrdReader(out / "run.rrd").stream():
        path = chunk.entity_path
        if path.startswith("/tracking/world/ellipse/") and path.endswith("/axes"):
            if not chunk.is_static:  # two semi-axes a step, as long as the outline's extremes
                vectors = chunk.to_record_batch().column("Arrows2D:vectors").to_pylist()
                lengths = np.linalg.norm(np.array(vectors), axis=-1)  # (T, 2)
                assert lengths.shape[1] == 2 and (lengths[:, 0] >= lengths[:, 1]).all()
            continue
        if path.startswith("/tracking/world/ellipse/") and not chunk.is_static:
            shown.append(int(path.rsplit("_", 1)[1]))
            batch = chunk.to_record_batch()
            steps = np.array(batch.column("step").to_pylist())
            outlines = np.array([row[0] for row in batch.column("LineStrips2D:strips").to_pylist()])
            ours = series[series["rollout"] == shown[-1]].set_index("step").loc[steps]
            np.testing.assert_array_equal(steps, np.arange(0, 201, 4))  # every kept sample
            # Centred on the end effector (the outline is closed: its last point is its first).
            np.testing.assert_allclose(
                outlines[:, :-1].mean(axis=1), ours[["x", "y"]].to_numpy(), atol=1e-5
            )
            q = ours[[f"q{i + 1}" for i in range(arm.dof)]].to_numpy()
            sigma = singular_values(arm.jacobian(q))  # (T, 2)
            radius = np.linalg.norm(outlines - ours[["x", "y"]].to_numpy()[:, None], axis=-1)
            np.testing.assert_allclose(radius.max(axis=1), ELLIPSE_SCALE * sigma[:, 0], rtol=1e-4)
            np.testing.assert_allclose(radius.min(axis=1), ELLIPSE_SCALE * sigma[:, 1], atol=1e-5)
            # Thinnest where the arm is nearest its stretched singularity (the start).
            ratio = sigma[:, 1] / sigma[:, 0]
            assert ratio.min() < 0.1 < ratio.max() and ratio.argmin() == 0
    rows, _ = temporal_rows(out / "run.rrd")
    animated = {int(e.rsplit("_", 1)[1]) for e in rows if e.startswith("/tracking/world/arm/")}
    assert len(shown) == 2 and set(shown) == animated  # an ellipse for each animated arm
