"""Every benchmark in benchmarks/ runs once at its --quick sizes, so none of them can rot.

The scripts run in child processes, all at once (they mostly wait on interpreter starts and
small jobs); each must exit 0 and print its ``target N`` lines in the fixed format. No time
is asserted: the figures at these sizes mean nothing, and the machine is shared.

Where the environment forbids bytecode caches (``PYTHONDONTWRITEBYTECODE``, set on these
machines), every interpreter would compile pandas, rerun and hydra from source again, about
4 s of CPU each; the children get a private cache under pytest's temporary directory instead
(``PYTHONPYCACHEPREFIX``), filled once before they start.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCHMARKS = ROOT / "benchmarks"

pytestmark = pytest.mark.slow

#: script -> the targets whose lines it prints
SCRIPTS = {
    "grid_field.py": {"1", "2"},
    "workspace_job.py": {"3", "3b"},
    "rollouts.py": {"4"},
    "logging_share.py": {"5", "5b"},
    "sweep_overhead.py": {"6"},
    "parallel_sweep.py": {"6a"},
    "global_indices.py": {"7"},
    "streaming.py": {"8"},
    "nlink_workspace.py": {"9", "9a", "9b", "9c"},
    "compiled.py": {"10a", "10b", "10c", "10d"},
    "startup.py": {"20a", "20b"},
}
#: profiles.py subcommands run at their --quick sizes (the helper behind the README's profiles)
PROFILES = ["grid", "tracking"]
#: ``target N <label>: <figure><unit> (goal <op> <bound><unit>) [met|MISSED]``
LINE = re.compile(
    r"^target (?P<target>\d+[a-z]?)(?: \(optional\))? (?P<label>.+): (?P<figure>[-+0-9.e]+) ?"
    r"(?P<unit>x|%|MiB|s) \(goal (?:<=|<|>=|>) [0-9.]+ ?(?:x|%|MiB|s)\) \[(?:met|MISSED)\]$"
)


def child_environment(cache: Path) -> dict[str, str]:
    env = dict(os.environ)
    if env.pop("PYTHONDONTWRITEBYTECODE", None) is not None:
        env["PYTHONPYCACHEPREFIX"] = str(cache)
    return env


@pytest.fixture(scope="module")
def quick_runs(tmp_path_factory) -> dict[str, subprocess.CompletedProcess]:
    env = child_environment(tmp_path_factory.mktemp("pycache"))
    # Fill the bytecode cache once: what a sweep process and the scripts import.
    subprocess.run(
        [sys.executable, "-m", "runner", "--cfg", "job"], cwd=ROOT, env=env, capture_output=True
    )
    subprocess.run(
        [
            sys.executable,
            "-c",
            "import runner.cli, runner.job, runner.sweep.view, rerun.chunk, pyarrow.parquet",
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
    )
    commands = {name: [name, "--quick"] for name in SCRIPTS}
    commands.update({f"profiles.py {what}": ["profiles.py", what, "--quick"] for what in PROFILES})
    started = {
        name: subprocess.Popen(
            [sys.executable, str(BENCHMARKS / command[0]), *command[1:]],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name, command in commands.items()
    }
    finished = {}
    for name, process in started.items():
        try:
            stdout, stderr = process.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            process.kill()
            stdout, stderr = process.communicate()
        finished[name] = subprocess.CompletedProcess(
            process.args, process.returncode, stdout, stderr
        )
    return finished


def target_lines(output: str) -> list[re.Match]:
    return [m for line in output.splitlines() if (m := LINE.match(line))]


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_benchmark_runs_quick_and_prints_its_targets(quick_runs, script):
    result = quick_runs[script]
    assert result.returncode == 0, result.stderr[-2000:]
    printed = target_lines(result.stdout)
    targets = {m["target"] for m in printed}
    assert targets == SCRIPTS[script], result.stdout
    # Every line that starts like a target line is in the fixed format.
    started = [line for line in result.stdout.splitlines() if line.startswith("target ")]
    assert len(started) == len(printed), started
    # A timer that found nothing to wrap, or a phase that was never timed: the code moved.
    warnings = [line for line in result.stdout.splitlines() if "warning:" in line]
    assert not warnings, warnings
    assert result.stdout.startswith("machine: "), result.stdout[:200]


def test_rollouts_covers_every_controller_and_the_whole_job(quick_runs):
    labels = [m["label"] for m in target_lines(quick_runs["rollouts.py"].stdout)]
    for case in [
        "rr/joint_space",
        "rr/task_space",
        "rrr/pseudoinverse",
        "rrr/augmented",
        "rrr/nullspace",
        "rrr/nullspace manipulability",
        "rrr/nullspace joint_limits",
        "rrr/task_priority",
        "rrr/task_priority robust",
        "rrr/dls",
    ]:
        assert any(f"library {case} " in label for label in labels), (case, labels)
    assert any(label.startswith("whole tracking job") for label in labels), labels


def test_grid_field_and_workspace_job_report_both_sides(quick_runs):
    grid = quick_runs["grid_field.py"].stdout
    assert "sin+cos floor" in grid and "per-point svd loop" in grid
    workspace = [m["label"] for m in target_lines(quick_runs["workspace_job.py"].stdout)]
    assert any("marginal cost per point" in label for label in workspace), workspace
    assert any("peak memory" in label for label in workspace), workspace


def test_sweep_overhead_compares_layouts(quick_runs):
    output = quick_runs["sweep_overhead.py"].stdout
    assert "the same as basic" in output, output
    assert "where the time of a basic" in output and "compose for the launch" in output


@pytest.mark.parametrize("what", PROFILES)
def test_profiles_run_quick(quick_runs, what):
    result = quick_runs[f"profiles.py {what}"]
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Timer unit" in result.stdout  # line_profiler's report


def test_global_indices_compare_both_metrics(quick_runs):
    output = quick_runs["global_indices.py"].stdout
    assert "metric=yoshikawa: job" in output and "metric=isotropy: job" in output
