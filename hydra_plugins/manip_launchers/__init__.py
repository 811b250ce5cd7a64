"""``hydra/launcher=submitit_slurm`` and ``hydra/launcher=submitit_local`` with manip's defaults.

hydra-submitit-launcher registers both configs in Hydra's ConfigStore. manip re-registers them
under the same names, as subclasses of the plugin's own schemas: every key of the plugin keeps
its type check, and the defaults below suit manip's jobs (single-threaded NumPy, minutes long)
and keep submitit's logs beside the sweep. (A YAML file of the same name in ``conf/`` would
instead trigger Hydra's deprecated "automatic schema matching".) The plugin's module is
imported first so that these entries replace its own whatever order Hydra imports plugins in.

Slurm, one array task per job::

    manip-run -m hydra/launcher=submitit_slurm hydra.launcher.partition=cpu \\
        hydra.launcher.timeout_min=30 hydra.launcher.cpus_per_task=1 \\
        hydra.launcher.array_parallelism=32 hydra.sweep.dir=/shared/$USER/manip/sweep1 ...

Outputs must land on a filesystem every node sees (``hydra.sweep.dir``); the sweep table is
assembled from the job directories when the sweep ends, or later with ``manip-sweep DIR``.
``manip-run hydra/launcher=submitit_slurm --cfg hydra -p hydra.launcher`` prints every key.
"""

# No `from __future__ import annotations`: Hydra imports plugin modules in a way that
# dataclasses cannot resolve string annotations in.

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore
from hydra_plugins.hydra_submitit_launcher.config import LocalQueueConf, SlurmQueueConf

#: submitit's pickles and logs, one folder per Slurm job id, inside the sweep directory.
SUBMITIT_FOLDER = "${hydra.sweep.dir}/.submitit/%j"


@dataclass
class ManipSlurmConf(SlurmQueueConf):
    """Slurm through submitit; the keys a manip sweep usually sets."""

    # Slurm partition (queue) to submit to; None = the cluster's default.
    partition: str | None = None
    # Wall-time limit of one job, minutes.
    timeout_min: int = 60
    # Cores per job: manip jobs are single-threaded NumPy (BLAS pinned to one thread).
    cpus_per_task: int | None = 1
    # Memory per job, GB: a 1000 x 1000 workspace job peaks near 0.3 GiB, 1024 rollouts of
    # 20000 steps near 3.5 GiB.
    mem_gb: int | None = 4
    # How many jobs of the array may run at once.
    array_parallelism: int = 64
    submitit_folder: str = SUBMITIT_FOLDER


@dataclass
class ManipLocalConf(LocalQueueConf):
    """submitit's local mode: each job a fresh process on this machine, as on a cluster."""

    timeout_min: int = 60
    cpus_per_task: int | None = 1
    submitit_folder: str = SUBMITIT_FOLDER


store = ConfigStore.instance()
store.store(group="hydra/launcher", name="submitit_slurm", node=ManipSlurmConf, provider="manip")
store.store(group="hydra/launcher", name="submitit_local", node=ManipLocalConf, provider="manip")
