"""hydra/sweeper=optuna through the real command line: the objective is what Optuna optimises,
a failed job is a failed trial and a failed row, the study goes on, the sweep gets its table."""

import pandas as pd
import pytest
from omegaconf import OmegaConf

pytestmark = pytest.mark.slow  # every test starts manip-run

OPTUNA = ["-m", "hydra/sweeper=optuna"]
#: A seed whose first 8 trials of interval(-0.6, 1.5) include negative lengths (seed 0's don't)
SEED = "hydra.sweeper.sampler.seed=1"


def job_dirs(sweep):
    return sorted(path for path in sweep.iterdir() if path.is_dir() and path.name.isdigit())


def test_the_30_trial_study_of_the_issue_runs_into_one_sweep_with_a_30_row_table(
    manip_run, tmp_path
):
    """The issue's command, at a tiny grid: 30 trials, 30 rows, Optuna's best is the table's."""
    done = manip_run(
        *OPTUNA, "hydra.sweeper.n_trials=30", "hydra.sweeper.direction=maximize",
        "hydra.sweeper.sampler.seed=0",
        "objective=max", "arm.lengths.0=1.0", "arm.lengths.1=interval(0.3,1.5)",
        "grid.resolution=41", f"hydra.sweep.dir={tmp_path}",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    table = pd.read_parquet(tmp_path / "summary.parquet")
    assert len(table) == 30 and len(job_dirs(tmp_path)) == 30
    assert (table["status"] == "ok").all() and (table["objective"] == "max").all()
    assert (table["objective_value"] == table["max"]).all()
    best = OmegaConf.load(tmp_path / "optimization_results.yaml")
    assert best.best_value == pytest.approx(table["objective_value"].max())
    # Salisbury & Craig: a2/a1 = 1/sqrt(2) is isotropic somewhere; the study finds it nearby.
    assert 0.6 < best.best_params["arm.lengths.1"] < 0.82 and best.best_value > 0.9
    assert (tmp_path / "sweep.rrd").exists()


def test_a_failed_trial_is_a_failed_row_and_the_study_goes_on(manip_run, tmp_path):
    """Negative lengths in the search space: those trials fail (Optuna logs them), the others
    complete; manip-run exits 1 naming the failed jobs, as for any sweep."""
    done = manip_run(
        *OPTUNA, SEED, "hydra.sweeper.n_trials=8", "hydra.sweeper.direction=maximize",
        "objective=max", "arm.lengths.0=1.0", "arm.lengths.1=interval(-0.6,1.5)",
        "grid.resolution=21", f"hydra.sweep.dir={tmp_path}",
    )  # fmt: skip
    assert done.returncode == 1, done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    table = pd.read_parquet(tmp_path / "summary.parquet")
    assert len(table) == 8
    failed = table[table["status"] == "failed"]
    ok = table[table["status"] == "ok"]
    assert len(failed) >= 1 and len(ok) >= 1
    assert failed["error"].str.startswith("arm.lengths:").all()
    assert f"{len(failed)} job(s) failed" in done.stderr
    assert "Failed experiment: Return value must be float-castable" in done.stdout + done.stderr
    best = OmegaConf.load(tmp_path / "optimization_results.yaml")
    assert best.best_value == pytest.approx(ok["objective_value"].max())


def test_a_study_whose_every_trial_failed_still_gets_its_table(manip_run, tmp_path):
    done = manip_run(
        *OPTUNA, "hydra.sweeper.n_trials=2", "arm.lengths.1=interval(-2,-1)",
        "grid.resolution=11", f"hydra.sweep.dir={tmp_path}",
    )  # fmt: skip
    assert done.returncode == 1
    assert "No trials are completed yet" in done.stderr  # Optuna's, printed by Hydra
    assert "2 job(s) failed" in done.stderr and "arm.lengths:" in done.stderr
    table = pd.read_parquet(tmp_path / "summary.parquet")
    assert list(table["status"]) == ["failed", "failed"]
    assert not (tmp_path / "optimization_results.yaml").exists()


@pytest.mark.parametrize(
    "sweep",
    [
        [*OPTUNA, "hydra.sweeper.n_trials=2", "arm.lengths.1=interval(0.3,1.5)"],
        ["-m", "arm=rr,rp"],
        ["-m", "task=tracking", "controller=pseudoinverse,dls"],
    ],
)
def test_a_sweep_with_an_objective_its_jobs_lack_stops_before_any_job(manip_run, tmp_path, sweep):
    done = manip_run(*sweep, "objective=gcii", f"hydra.sweep.dir={tmp_path / 'sweep'}")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr[-2000:]
    assert lines[0].startswith("manip-run: error: objective: 'gcii'") and "allowed:" in lines[0]
    assert not (tmp_path / "sweep").exists() or not job_dirs(tmp_path / "sweep")
