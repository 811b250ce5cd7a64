# manip-run's primary config. Groups: task, arm, metric, trajectory, controller, experiment.
defaults:
  - manip_schema
  # Right after the schema: this file's values (seed, ...) are defaults that the groups and
  # presets below may override, not the other way round.
  - _self_
  - task: workspace
  - arm: rr
  - metric: isotropy
  - trajectory: circle
  - controller: pseudoinverse
  - optional experiment: null
  # The sweep preset, which also picks the sweeper: sweep=default (none) is manip's, Hydra's
  # basic sweeper with a cheaper check of the sweep before it starts (hydra/sweeper=fast,
  # hydra_plugins/manip_sweeper) and manip's warm-up of parallel workers
  # (hydra/sweeper/manip.yaml); an Optuna study's preset picks hydra/sweeper=optuna.
  - sweep: default
  - override hydra/help: manip

seed: 0

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    # The name of each job's log file (<name>.log) and of its Slurm job.
    name: manip-run
    chdir: false
  callbacks:
    # The garbage collector, held while manip-run imports, on again for a sweep's process.
    sweep_garbage_collector:
      _target_: runner.callbacks.SweepGarbageCollector
    output_directory_check:
      _target_: runner.callbacks.OutputDirectoryCheck
    slurm_status_polling:
      _target_: runner.callbacks.SlurmStatusPolling
    # A sweep whose objective its jobs do not have stops before any job (one line, exit 2).
    objective_check:
      _target_: runner.callbacks.ObjectiveCheck
    # Last: a sweep is recorded as started only once the checks passed.
    sweep_table:
      _target_: runner.callbacks.SweepTableCallback
